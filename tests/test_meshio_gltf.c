/* glTF 2.0 and Collada in (meshio/assimp_io.cpp): two small glTF files written here, one with
 * morph-target animations (two primitives, two animations) and one skinned
 * (two joints, rotation and translation channels with different key times).
 * The frames wf_anim_read gives are checked against positions computed here
 * directly from the weights, joint transforms and inverse bind matrices the
 * files were written with; the largest error is printed. A Collada quad
 * checks the FBX/Collada path (vertices joined back, quads kept, a node
 * animation baked).
 *
 *   test_meshio_gltf            run the checks, .gltf and .glb (writes into $TMPDIR)
 *   test_meshio_gltf --write D  only write morph.gltf and skin.gltf into D */
#include "wfmeshio.h"
#include "wftest.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PI 3.14159265358979323846

/* ---------------------------------------------------------------- buffer */

typedef struct Buf {
  unsigned char *data;
  size_t len, cap;
} Buf;

/* Appends n bytes, then pads to 4. Returns the offset. */
static size_t buf_add(Buf *b, const void *p, size_t n)
{
  size_t off = b->len, need = off + n + 4;
  if (need > b->cap) {
    b->cap = need * 2;
    b->data = realloc(b->data, b->cap);
  }
  memcpy(b->data + off, p, n);
  b->len += n;
  while (b->len % 4)
    b->data[b->len++] = 0;
  return off;
}

static char *base64(const unsigned char *p, size_t n)
{
  static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  char *out = malloc(4 * ((n + 2) / 3) + 1), *o = out;
  for (size_t i = 0; i < n; i += 3) {
    unsigned v = (unsigned)p[i] << 16 | (i + 1 < n ? (unsigned)p[i + 1] << 8 : 0) |
                 (i + 2 < n ? p[i + 2] : 0);
    *o++ = t[v >> 18 & 63];
    *o++ = t[v >> 12 & 63];
    *o++ = i + 1 < n ? t[v >> 6 & 63] : '=';
    *o++ = i + 2 < n ? t[v & 63] : '=';
  }
  *o = 0;
  return out;
}

/* JSON text of the accessors and buffer views, built as the data is added. */
typedef struct Gltf {
  Buf bin;
  char views[8192], accessors[8192];
  int n;
} Gltf;

/* Adds data as a buffer view + accessor; returns the accessor index.
 * type: SCALAR VEC3 VEC4 MAT4; ctype 5126 float, 5123 u16. minmax for
 * POSITION accessors (count VEC3 floats). */
static int add_accessor(Gltf *g, const void *data, size_t count, const char *type, int ctype,
                        int comps, int minmax)
{
  size_t esz = (ctype == 5126 ? 4 : 2) * (size_t)comps;
  size_t off = buf_add(&g->bin, data, esz * count);
  char mm[256] = "";
  if (minmax) {
    const float *f = data;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < count; i++)
      for (int a = 0; a < 3; a++) {
        lo[a] = fminf(lo[a], f[3 * i + a]);
        hi[a] = fmaxf(hi[a], f[3 * i + a]);
      }
    snprintf(mm, sizeof(mm), ",\"min\":[%.9g,%.9g,%.9g],\"max\":[%.9g,%.9g,%.9g]", lo[0],
             lo[1], lo[2], hi[0], hi[1], hi[2]);
  }
  if (!strcmp(type, "SCALAR") && ctype == 5126 && count > 0) {
    const float *f = data;
    float lo = f[0], hi = f[0];
    for (size_t i = 0; i < count * (size_t)comps; i++) {
      lo = fminf(lo, f[i]);
      hi = fmaxf(hi, f[i]);
    }
    snprintf(mm, sizeof(mm), ",\"min\":[%.9g],\"max\":[%.9g]", lo, hi);
  }
  size_t vl = strlen(g->views), al = strlen(g->accessors);
  snprintf(g->views + vl, sizeof(g->views) - vl,
           "%s{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu}", g->n ? "," : "", off,
           esz * count);
  snprintf(g->accessors + al, sizeof(g->accessors) - al,
           "%s{\"bufferView\":%d,\"componentType\":%d,\"count\":%zu,\"type\":\"%s\"%s}",
           g->n ? "," : "", g->n, ctype, count, type, mm);
  return g->n++;
}

static void put_le32(FILE *f, uint32_t v)
{
  unsigned char b[4] = {(unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16),
                        (unsigned char)(v >> 24)};
  fwrite(b, 1, 4, f);
}

/* A path ending in .glb gets the binary container: header, JSON chunk
 * (padded with spaces), BIN chunk (padded with zeros). */
static void write_gltf(const char *path, Gltf *g, const char *body)
{
  size_t pl = strlen(path);
  if (pl > 4 && !strcmp(path + pl - 4, ".glb")) {
    size_t cap = strlen(body) + strlen(g->accessors) + strlen(g->views) + 256;
    char *json = malloc(cap + 4);
    int n =
        snprintf(json, cap,
                 "{\"asset\":{\"version\":\"2.0\",\"generator\":\"test_meshio_gltf\"},%s,"
                 "\"accessors\":[%s],\"bufferViews\":[%s],\"buffers\":[{\"byteLength\":%zu}]}",
                 body, g->accessors, g->views, g->bin.len);
    while (n % 4)
      json[n++] = ' ';
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (!f)
      exit(1);
    fwrite("glTF", 1, 4, f);
    put_le32(f, 2);
    put_le32(f, (uint32_t)(12 + 8 + n + 8 + g->bin.len));
    put_le32(f, (uint32_t)n);
    fwrite("JSON", 1, 4, f);
    fwrite(json, 1, (size_t)n, f);
    put_le32(f, (uint32_t)g->bin.len);
    fwrite("BIN\0", 1, 4, f);
    fwrite(g->bin.data, 1, g->bin.len, f);
    fclose(f);
    free(json);
    free(g->bin.data);
    return;
  }
  char *b64 = base64(g->bin.data, g->bin.len);
  FILE *f = fopen(path, "w");
  CHECK(f != NULL);
  if (!f)
    exit(1);
  fprintf(f,
          "{\"asset\":{\"version\":\"2.0\",\"generator\":\"test_meshio_gltf\"},%s,"
          "\"accessors\":[%s],\"bufferViews\":[%s],"
          "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"data:application/"
          "octet-stream;base64,%s\"}]}\n",
          body, g->accessors, g->views, g->bin.len, b64);
  fclose(f);
  free(b64);
  free(g->bin.data);
}

/* ---------------------------------------------------------------- morph */

/* Primitive A: a quad (4 vertices, 2 triangles); B: a triangle. Two targets
 * each. Node "morphy": translation T, uniform scale S. */
static const float MA[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
static const float MA_T[2][4][3] = {
    {{0, 0, 1}, {0, 0, 1}, {0, 0, 0}, {0, 0, 0}},
    {{0.5f, 0, 0}, {0, 0.25f, 0}, {-0.5f, 0, 0}, {0, 0, 0.75f}}};
static const float MB[3][3] = {{2, 0, 0}, {3, 0, 0}, {2, 1, 0}};
static const float MB_T[2][3][3] = {{{0, 1, 0}, {0, 0, 0}, {0, 0, 0}},
                                    {{0, 0, 0}, {0, 0, -1}, {1, 0, 0}}};
static const float MT[3] = {1, 2, 3};
static const float MS = 2.0f;
#define WAVE_KEYS 13 /* at k / 24 s */
#define BLINK_KEYS 6 /* at k / 10 s */

static void wave_weights(int k, float w[2])
{
  w[0] = 0.5f - 0.5f * cosf((float)(2 * PI * k / 12.0));
  w[1] = (float)k / 12.0f;
}

static void blink_weights(int k, float w[2])
{
  w[0] = (k % 2) ? 1.0f : 0.0f;
  w[1] = 0.1f * (float)k;
}

static void write_morph(const char *path)
{
  Gltf g;
  memset(&g, 0, sizeof(g));
  const uint16_t ia[6] = {0, 1, 2, 0, 2, 3}, ib[4] = {0, 1, 2, 0};
  int pa = add_accessor(&g, MA, 4, "VEC3", 5126, 3, 1);
  int xa = add_accessor(&g, ia, 6, "SCALAR", 5123, 1, 0);
  int ta0 = add_accessor(&g, MA_T[0], 4, "VEC3", 5126, 3, 1);
  int ta1 = add_accessor(&g, MA_T[1], 4, "VEC3", 5126, 3, 1);
  int pb = add_accessor(&g, MB, 3, "VEC3", 5126, 3, 1);
  int xb = add_accessor(&g, ib, 3, "SCALAR", 5123, 1, 0);
  int tb0 = add_accessor(&g, MB_T[0], 3, "VEC3", 5126, 3, 1);
  int tb1 = add_accessor(&g, MB_T[1], 3, "VEC3", 5126, 3, 1);
  float wt[WAVE_KEYS], wv[WAVE_KEYS * 2], bt[BLINK_KEYS], bv[BLINK_KEYS * 2];
  for (int k = 0; k < WAVE_KEYS; k++) {
    wt[k] = (float)k / 24.0f;
    wave_weights(k, wv + 2 * k);
  }
  for (int k = 0; k < BLINK_KEYS; k++) {
    bt[k] = (float)k / 10.0f;
    blink_weights(k, bv + 2 * k);
  }
  int awt = add_accessor(&g, wt, WAVE_KEYS, "SCALAR", 5126, 1, 0);
  int awv = add_accessor(&g, wv, WAVE_KEYS * 2, "SCALAR", 5126, 1, 0);
  int abt = add_accessor(&g, bt, BLINK_KEYS, "SCALAR", 5126, 1, 0);
  int abv = add_accessor(&g, bv, BLINK_KEYS * 2, "SCALAR", 5126, 1, 0);
  char body[4096];
  snprintf(body, sizeof(body),
           "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
           "\"nodes\":[{\"name\":\"morphy\",\"mesh\":0,\"translation\":[%g,%g,%g],"
           "\"scale\":[%g,%g,%g]}],"
           "\"meshes\":[{\"name\":\"blob\",\"weights\":[0,0],\"primitives\":["
           "{\"attributes\":{\"POSITION\":%d},\"indices\":%d,\"targets\":[{\"POSITION\":%d},{"
           "\"POSITION\":%d}]},"
           "{\"attributes\":{\"POSITION\":%d},\"indices\":%d,\"targets\":[{\"POSITION\":%d},{"
           "\"POSITION\":%d}]}]}],"
           "\"animations\":["
           "{\"name\":\"wave\",\"samplers\":[{\"input\":%d,\"output\":%d,\"interpolation\":"
           "\"LINEAR\"}],"
           "\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"weights\"}}]},"
           "{\"name\":\"blink\",\"samplers\":[{\"input\":%d,\"output\":%d,\"interpolation\":"
           "\"LINEAR\"}],"
           "\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"weights\"}}]}]",
           MT[0], MT[1], MT[2], MS, MS, MS, pa, xa, ta0, ta1, pb, xb, tb0, tb1, awt, awv, abt,
           abv);
  write_gltf(path, &g, body);
}

/* Expected frame: primitive A's 4 vertices then B's 3, world space. */
static void morph_expected(const float w[2], float *out)
{
  for (int v = 0; v < 7; v++) {
    const float *p = v < 4 ? MA[v] : MB[v - 4];
    for (int a = 0; a < 3; a++) {
      float d0 = v < 4 ? MA_T[0][v][a] : MB_T[0][v - 4][a];
      float d1 = v < 4 ? MA_T[1][v][a] : MB_T[1][v - 4][a];
      out[3 * v + a] = MT[a] + MS * (p[a] + w[0] * d0 + w[1] * d1);
    }
  }
}

/* ---------------------------------------------------------------- skin */

/* A 2 x 3 grid along y, two joints: root at the origin (translated by the
 * animation from (0,0,0) at t = 0 to (0.5,0,0) at t = 0.5) and child at
 * y = 1 (rotated about z from 0 to 45 degrees over 13 keys at k / 24 s). */
static const float SP[6][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0},
                               {1, 1, 0}, {0, 2, 0}, {1, 2, 0}};
static const float SW[6][2] = {{1, 0},       {1, 0}, {0.5f, 0.5f},
                               {0.5f, 0.5f}, {0, 1}, {0.25f, 0.75f}};
#define SKIN_KEYS 13

static double skin_angle(double t)
{
  return (PI / 4.0) * (t * 24.0) / 12.0;
}

static void write_skin(const char *path)
{
  Gltf g;
  memset(&g, 0, sizeof(g));
  const uint16_t idx[12] = {0, 1, 3, 0, 3, 2, 2, 3, 5, 2, 5, 4};
  uint16_t joints[6][4];
  float weights[6][4];
  for (int v = 0; v < 6; v++) {
    joints[v][0] = 0;
    joints[v][1] = 1;
    joints[v][2] = joints[v][3] = 0;
    weights[v][0] = SW[v][0];
    weights[v][1] = SW[v][1];
    weights[v][2] = weights[v][3] = 0;
  }
  /* column-major inverse bind matrices: root identity, child T(0,-1,0) */
  const float ibm[32] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0,  0, 1,
                         1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1};
  int ap = add_accessor(&g, SP, 6, "VEC3", 5126, 3, 1);
  int ax = add_accessor(&g, idx, 12, "SCALAR", 5123, 1, 0);
  int aj = add_accessor(&g, joints, 6, "VEC4", 5123, 4, 0);
  int aw = add_accessor(&g, weights, 6, "VEC4", 5126, 4, 0);
  int ai = add_accessor(&g, ibm, 2, "MAT4", 5126, 16, 0);
  float rt[SKIN_KEYS], rq[SKIN_KEYS * 4];
  for (int k = 0; k < SKIN_KEYS; k++) {
    rt[k] = (float)k / 24.0f;
    double a = skin_angle(rt[k]);
    rq[4 * k + 0] = 0;
    rq[4 * k + 1] = 0;
    rq[4 * k + 2] = (float)sin(a / 2);
    rq[4 * k + 3] = (float)cos(a / 2);
  }
  const float tt[2] = {0, 0.5f}, tv[6] = {0, 0, 0, 0.5f, 0, 0};
  int art = add_accessor(&g, rt, SKIN_KEYS, "SCALAR", 5126, 1, 0);
  int arq = add_accessor(&g, rq, SKIN_KEYS, "VEC4", 5126, 4, 0);
  int att = add_accessor(&g, tt, 2, "SCALAR", 5126, 1, 0);
  int atv = add_accessor(&g, tv, 2, "VEC3", 5126, 3, 0);
  char body[4096];
  snprintf(body, sizeof(body),
           "\"scene\":0,\"scenes\":[{\"nodes\":[0,1]}],"
           "\"nodes\":[{\"name\":\"strip\",\"mesh\":0,\"skin\":0},"
           "{\"name\":\"root\",\"children\":[2]},"
           "{\"name\":\"child\",\"translation\":[0,1,0]}],"
           "\"skins\":[{\"joints\":[1,2],\"inverseBindMatrices\":%d}],"
           "\"meshes\":[{\"name\":\"strip\",\"primitives\":[{\"attributes\":{\"POSITION\":%d,"
           "\"JOINTS_0\":%d,\"WEIGHTS_0\":%d},\"indices\":%d}]}],"
           "\"animations\":[{\"name\":\"bend\",\"samplers\":["
           "{\"input\":%d,\"output\":%d,\"interpolation\":\"LINEAR\"},"
           "{\"input\":%d,\"output\":%d,\"interpolation\":\"LINEAR\"}],"
           "\"channels\":[{\"sampler\":0,\"target\":{\"node\":2,\"path\":\"rotation\"}},"
           "{\"sampler\":1,\"target\":{\"node\":1,\"path\":\"translation\"}}]}]",
           ai, ap, aj, aw, ax, art, arq, att, atv);
  write_gltf(path, &g, body);
}

/* Expected skinned positions at time t: v' = sum_j w_j G_j IBM_j v with
 * G_root = T(tx), G_child = T(tx) T(0,1,0) Rz(a); IBM_root = I,
 * IBM_child = T(0,-1,0). */
static void skin_expected(double t, float *out)
{
  double tx = t < 0.5 ? t : 0.5; /* linear from 0 to 0.5 over [0, 0.5] */
  double a = skin_angle(t), c = cos(a), s = sin(a);
  for (int v = 0; v < 6; v++) {
    double x = SP[v][0], y = SP[v][1], z = SP[v][2];
    /* root: translate */
    double r[3] = {x + tx, y, z};
    /* child: IBM -> (x, y-1, z); rotate about z; translate (0,1,0) then tx */
    double yy = y - 1;
    double ch[3] = {c * x - s * yy + tx, s * x + c * yy + 1, z};
    for (int k = 0; k < 3; k++)
      out[3 * v + k] = (float)(SW[v][0] * r[k] + SW[v][1] * ch[k]);
  }
}

/* ---------------------------------------------------------------- checks */

static double max_diff(const float *a, const float *b, size_t n)
{
  double m = 0;
  for (size_t i = 0; i < n; i++)
    m = fmax(m, fabs((double)a[i] - b[i]));
  return m;
}

static void check_morph(const char *path)
{
  WfScene *scene = NULL;
  CHECK_OK(wf_mesh_read(path, &scene));
  if (!scene)
    return;
  /* one node per primitive, in order, with its faces */
  CHECK(scene->num_nodes == 2 && scene->num_vertices == 7);
  CHECK(scene->nodes[0].num_vertices == 4 && scene->nodes[0].num_faces == 2);
  CHECK(scene->nodes[1].num_vertices == 3 && scene->nodes[1].num_faces == 1);
  printf("morph nodes: '%s' '%s'\n", scene->nodes[0].name, scene->nodes[1].name);
  /* the reference is the rest pose (weights 0) in world space */
  float ref[21], exp[21], got[21], w[2] = {0, 0};
  wf_scene_reference_frame(scene, ref);
  morph_expected(w, exp);
  CHECK_MSG(max_diff(ref, exp, 21) < 1e-5, "rest pose differs by %g", max_diff(ref, exp, 21));

  const char *sel[] = {"", "#0", "#wave", "#1", "#blink"};
  for (int i = 0; i < 5; i++) {
    char p[4096];
    snprintf(p, sizeof(p), "%s%s", path, sel[i]);
    int blink = i >= 3;
    WfAnim *anim = NULL;
    CHECK_OK(wf_anim_open(p, scene, &anim));
    if (!anim)
      continue;
    uint32_t frames = wf_anim_num_frames(anim);
    CHECK_MSG(frames == (blink ? BLINK_KEYS : WAVE_KEYS), "%s: %u frames", p, frames);
    CHECK_MSG(fabs(wf_anim_fps(anim) - (blink ? 10.0 : 24.0)) < 1e-9, "%s: fps %g", p,
              wf_anim_fps(anim));
    double err = 0;
    for (uint32_t k = 0; k < frames && k < 64; k++) {
      CHECK_OK(wf_anim_read(anim, k, got));
      if (blink)
        blink_weights((int)k, w);
      else
        wave_weights((int)k, w);
      morph_expected(w, exp);
      err = fmax(err, max_diff(got, exp, 21));
    }
    printf("morph %-8s %2u frames at %g fps: max error %.3g\n", sel[i][0] ? sel[i] : "(first)",
           frames, wf_anim_fps(anim), err);
    CHECK_MSG(err < 1e-5, "%s: max error %g", p, err);
    wf_anim_close(anim);
  }
  /* unknown selectors name what the file has */
  const char *bad[] = {"#2", "#run"};
  for (int i = 0; i < 2; i++) {
    char p[4096];
    snprintf(p, sizeof(p), "%s%s", path, bad[i]);
    WfAnim *anim = NULL;
    CHECK(wf_anim_open(p, scene, &anim) == WF_ERR_BAD_ARG && anim == NULL);
    CHECK_MSG(strstr(wf_meshio_last_error(), "blink") != NULL, "%s", wf_meshio_last_error());
  }
  /* a mesh with another vertex count is refused */
  WfScene *other = wf_scene_new();
  const float tri[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t ti[3] = {0, 1, 2};
  CHECK_OK(wf_scene_add_node(other, "t", 3, tri, 1, NULL, ti));
  WfAnim *anim = NULL;
  CHECK(wf_anim_open(path, other, &anim) == WF_ERR_MISMATCH);
  wf_scene_free(other);
  wf_scene_free(scene);
}

static void check_skin(const char *path)
{
  WfScene *scene = NULL;
  CHECK_OK(wf_mesh_read(path, &scene));
  if (!scene)
    return;
  CHECK(scene->num_nodes == 1 && scene->num_vertices == 6 && scene->nodes[0].num_faces == 4);
  float ref[18], exp[18], got[18];
  wf_scene_reference_frame(scene, ref);
  skin_expected(0.0, exp);
  CHECK_MSG(max_diff(ref, exp, 18) < 1e-5, "bind pose differs by %g", max_diff(ref, exp, 18));
  WfAnim *anim = NULL;
  CHECK_OK(wf_anim_open(path, scene, &anim));
  if (!anim) {
    wf_scene_free(scene);
    return;
  }
  uint32_t frames = wf_anim_num_frames(anim);
  CHECK_MSG(frames == SKIN_KEYS, "%u frames", frames);
  CHECK(fabs(wf_anim_fps(anim) - 24.0) < 1e-9);
  double err = 0, moved = 0;
  for (uint32_t k = 0; k < frames && k < 64; k++) {
    CHECK_OK(wf_anim_read(anim, k, got));
    skin_expected(k / 24.0, exp);
    err = fmax(err, max_diff(got, exp, 18));
    moved = fmax(moved, max_diff(got, ref, 18));
  }
  printf("skin  bend     %2u frames at %g fps: max error %.3g (largest motion %.3g)\n", frames,
         wf_anim_fps(anim), err, moved);
  CHECK_MSG(err < 1e-5, "max error %g", err);
  CHECK(moved > 0.4);
  wf_anim_close(anim);
  wf_scene_free(scene);
}

/* A quad node translated by (1, 2, 3), one polygon of 4 corners, with a
 * linear animation of its translation's x. */
static void check_collada(const char *path)
{
  FILE *f = fopen(path, "w");
  CHECK(f != NULL);
  if (!f)
    return;
  fputs(
      "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
      "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
      "<asset><up_axis>Y_UP</up_axis></asset>\n"
      /* translate.X keyed 1, 2, 4 at 0, 0.5, 1 s */
      "<library_animations><animation id=\"move\">\n"
      "<source id=\"move-in\"><float_array id=\"move-in-a\" count=\"3\">0 0.5 1</float_array>"
      "<technique_common><accessor source=\"#move-in-a\" count=\"3\" stride=\"1\">"
      "<param name=\"TIME\" type=\"float\"/></accessor></technique_common></source>\n"
      "<source id=\"move-out\"><float_array id=\"move-out-a\" count=\"3\">1 2 4</float_array>"
      "<technique_common><accessor source=\"#move-out-a\" count=\"3\" stride=\"1\">"
      "<param name=\"X\" type=\"float\"/></accessor></technique_common></source>\n"
      "<source id=\"move-ip\"><Name_array id=\"move-ip-a\" count=\"3\">LINEAR LINEAR LINEAR"
      "</Name_array><technique_common><accessor source=\"#move-ip-a\" count=\"3\" "
      "stride=\"1\">"
      "<param name=\"INTERPOLATION\" type=\"name\"/></accessor></technique_common></source>\n"
      "<sampler id=\"move-s\"><input semantic=\"INPUT\" source=\"#move-in\"/>"
      "<input semantic=\"OUTPUT\" source=\"#move-out\"/>"
      "<input semantic=\"INTERPOLATION\" source=\"#move-ip\"/></sampler>\n"
      "<channel source=\"#move-s\" target=\"quadnode/location.X\"/>\n"
      "</animation></library_animations>\n"
      "<library_geometries><geometry id=\"quad-mesh\" name=\"quad\"><mesh>\n"
      "<source id=\"quad-pos\"><float_array id=\"quad-pos-array\" count=\"12\">"
      "0 0 0 1 0 0 1 1 0 0 1 0</float_array>\n"
      "<technique_common><accessor source=\"#quad-pos-array\" count=\"4\" stride=\"3\">"
      "<param name=\"X\" type=\"float\"/><param name=\"Y\" type=\"float\"/>"
      "<param name=\"Z\" type=\"float\"/></accessor></technique_common></source>\n"
      "<vertices id=\"quad-verts\"><input semantic=\"POSITION\" "
      "source=\"#quad-pos\"/></vertices>\n"
      "<polylist count=\"1\"><input semantic=\"VERTEX\" source=\"#quad-verts\" offset=\"0\"/>"
      "<vcount>4</vcount><p>0 1 2 3</p></polylist>\n"
      "</mesh></geometry></library_geometries>\n"
      "<library_visual_scenes><visual_scene id=\"Scene\" name=\"Scene\">\n"
      "<node id=\"quadnode\" name=\"quadnode\"><translate sid=\"location\">1 2 3</translate>"
      "<instance_geometry url=\"#quad-mesh\"/></node>\n"
      "</visual_scene></library_visual_scenes>\n"
      "<scene><instance_visual_scene url=\"#Scene\"/></scene>\n"
      "</COLLADA>\n",
      f);
  fclose(f);
  WfScene *scene = NULL;
  CHECK_OK(wf_mesh_read(path, &scene));
  if (!scene)
    return;
  CHECK_MSG(scene->num_nodes == 1 && scene->num_vertices == 4, "%u nodes, %u vertices",
            scene->num_nodes, scene->num_vertices);
  CHECK(scene->nodes[0].num_faces == 1 && scene->nodes[0].face_start[1] == 4);
  /* every corner of the quad, translated, once */
  const float want[4][3] = {{1, 2, 3}, {2, 2, 3}, {2, 3, 3}, {1, 3, 3}};
  int found = 0;
  for (int w = 0; w < 4; w++)
    for (uint32_t v = 0; v < scene->num_vertices; v++) {
      const float *p = scene->nodes[0].positions + 3 * v;
      if (fabsf(p[0] - want[w][0]) < 1e-6f && fabsf(p[1] - want[w][1]) < 1e-6f &&
          fabsf(p[2] - want[w][2]) < 1e-6f) {
        found++;
        break;
      }
    }
  CHECK_MSG(found == 4, "%d of 4 corners found", found);
  /* the animation: 3 frames at 2 fps, the quad moved to x offsets 1, 2, 4 */
  WfAnim *anim = NULL;
  CHECK_OK(wf_anim_open(path, scene, &anim));
  double err = 0;
  if (anim) {
    CHECK_MSG(wf_anim_num_frames(anim) == 3 && wf_anim_fps(anim) == 2.0, "%u frames at %g fps",
              wf_anim_num_frames(anim), wf_anim_fps(anim));
    const float tx[3] = {1, 2, 4};
    float got[12];
    for (uint32_t k = 0; k < 3 && k < wf_anim_num_frames(anim); k++) {
      CHECK_OK(wf_anim_read(anim, k, got));
      for (uint32_t v = 0; v < 4; v++) {
        const float *ref = scene->nodes[0].positions + 3 * v;
        err = fmax(err, fabs(got[3 * v] - (ref[0] - 1 + tx[k])));
        err = fmax(err, fabs(got[3 * v + 1] - ref[1]));
        err = fmax(err, fabs(got[3 * v + 2] - ref[2]));
      }
    }
    CHECK_MSG(err < 1e-6, "max error %g", err);
  }
  wf_anim_close(anim);
  printf("collada quad: %u vertices, %u face(s) of %u corners; translate animation 3 frames "
         "at 2 fps, max error %.3g\n",
         scene->num_vertices, scene->nodes[0].num_faces, scene->nodes[0].face_start[1], err);
  wf_scene_free(scene);
}

int main(int argc, char **argv)
{
  if (argc == 3 && !strcmp(argv[1], "--write")) {
    char p[4096];
    snprintf(p, sizeof(p), "%s/morph.gltf", argv[2]);
    write_morph(p);
    snprintf(p, sizeof(p), "%s/skin.gltf", argv[2]);
    write_skin(p);
    return WFTEST_RESULT();
  }
  const char *tmp = getenv("TMPDIR");
  char morph[4096], skin[4096];
  snprintf(morph, sizeof(morph), "%s/wf-morph-%d.gltf", tmp && *tmp ? tmp : "/tmp",
           (int)getpid());
  snprintf(skin, sizeof(skin), "%s/wf-skin-%d.gltf", tmp && *tmp ? tmp : "/tmp",
           (int)getpid());
  write_morph(morph);
  write_skin(skin);
  check_morph(morph);
  check_skin(skin);
  remove(morph);
  remove(skin);
  /* the same files as .glb (binary glTF) */
  snprintf(morph, sizeof(morph), "%s/wf-morph-%d.glb", tmp && *tmp ? tmp : "/tmp",
           (int)getpid());
  snprintf(skin, sizeof(skin), "%s/wf-skin-%d.glb", tmp && *tmp ? tmp : "/tmp", (int)getpid());
  write_morph(morph);
  write_skin(skin);
  check_morph(morph);
  check_skin(skin);
  remove(morph);
  remove(skin);
  /* hostile or missing files: a status and a sentence naming the file */
  char bad[4096];
  snprintf(bad, sizeof(bad), "%s/wf-bad-%d.gltf", tmp && *tmp ? tmp : "/tmp", (int)getpid());
  const char *bodies[] = {"{",
                          "{\"asset\":{\"version\":\"2.0\"},\"meshes\":[{\"primitives\":"
                          "[{\"attributes\":{\"POSITION\":7}}]}],\"nodes\":[{\"mesh\":0}],"
                          "\"scenes\":[{\"nodes\":[0]}]}",
                          ""};
  for (int i = 0; i < 3; i++) {
    FILE *f = fopen(bad, "w");
    fputs(bodies[i], f);
    fclose(f);
    WfScene *sc = NULL;
    WfAnim *an = NULL;
    int rc = wf_mesh_read(bad, &sc);
    CHECK_MSG(rc == WF_MESHIO_ERR_FORMAT && sc == NULL, "body %d: %d", i, rc);
    CHECK(strstr(wf_meshio_last_error(), "wf-bad-") != NULL);
    CHECK(wf_anim_open(bad, NULL, &an) == WF_MESHIO_ERR_FORMAT && an == NULL);
  }
  remove(bad);
  WfScene *none = NULL;
  CHECK(wf_mesh_read("/nonexistent/walk.gltf", &none) == WF_MESHIO_ERR_IO && none == NULL);
  CHECK(strstr(wf_meshio_last_error(), "/nonexistent/walk.gltf") != NULL);
  char dae[4096];
  snprintf(dae, sizeof(dae), "%s/wf-quad-%d.dae", tmp && *tmp ? tmp : "/tmp", (int)getpid());
  check_collada(dae);
  remove(dae);
  return WFTEST_RESULT();
}
