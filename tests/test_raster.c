/* Tests of the wireframe rasteriser (render/wfraster.h): edge extraction,
 * camera fit and projection, clipping, depth cueing, formats, bad input.
 * Scenes are built by hand as WfScene structs so that the test exercises the
 * renderer alone. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wfraster.h"
#include "wftest.h"

#define MAX_NODES 4

typedef struct TestScene {
  WfScene scene;
  WfNode nodes[MAX_NODES];
} TestScene;

/* Points node n of ts at caller-owned arrays (face_start has faces+1 entries). */
static void set_node(TestScene *ts, uint32_t n, uint32_t nv, float *pos, uint32_t nf,
                     uint32_t *start, uint32_t *index)
{
  WfNode *node = &ts->nodes[n];
  memset(node, 0, sizeof *node);
  snprintf(node->name, sizeof node->name, "n%u", (unsigned)n);
  node->num_vertices = nv;
  node->positions = pos;
  node->num_faces = nf;
  node->face_start = start;
  node->face_index = index;
  ts->scene.nodes = ts->nodes;
  if (n + 1 > ts->scene.num_nodes)
    ts->scene.num_nodes = n + 1;
  ts->scene.capacity = MAX_NODES;
  ts->scene.num_vertices = 0;
  for (uint32_t i = 0; i < ts->scene.num_nodes; i++)
    ts->scene.num_vertices += ts->nodes[i].num_vertices;
}

/* A unit cube as 6 quads: 12 unique edges. */
static float cube_pos[24] = {-1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1,
                             -1, -1, 1,  1, -1, 1,  1, 1, 1,  -1, 1, 1};
static uint32_t cube_start[7] = {0, 4, 8, 12, 16, 20, 24};
static uint32_t cube_index[24] = {0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 5, 4,
                                  2, 3, 7, 6, 1, 2, 6, 5, 0, 3, 7, 4};

/* A tetrahedron as 4 triangles: 6 unique edges. */
static float tet_pos[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
static uint32_t tet_start[5] = {0, 3, 6, 9, 12};
static uint32_t tet_index[12] = {0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3};

enum {
  W = 160,
  H = 120,
  PAD = 64
};

/* Image with a sentinel margin after every row and after the last one, to
 * catch writes outside the image. */
typedef struct Image {
  uint8_t *buf;
  int stride;
} Image;

static Image image_new(void)
{
  Image im;
  im.stride = 4 * W + PAD;
  im.buf = malloc((size_t)im.stride * (H + 1));
  memset(im.buf, 0xa5, (size_t)im.stride * (H + 1));
  return im;
}

static int image_guard_ok(const Image *im)
{
  for (int y = 0; y <= H; y++) {
    int from = y < H ? 4 * W : 0;
    for (int x = from; x < im->stride; x++)
      if (im->buf[(size_t)y * im->stride + x] != 0xa5)
        return 0;
  }
  return 1;
}

static const uint8_t *px(const Image *im, int x, int y)
{
  return im->buf + (size_t)y * im->stride + 4 * x;
}

/* Pixels whose RGB differs from the background. */
static int count_lit(const Image *im, const uint8_t bg[3])
{
  int n = 0;
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      const uint8_t *p = px(im, x, y);
      if (p[0] != bg[0] || p[1] != bg[1] || p[2] != bg[2])
        n++;
    }
  return n;
}

static int max_red_in(const Image *im, int x0, int y0, int x1, int y1)
{
  int m = 0;
  for (int y = y0; y < y1; y++)
    for (int x = x0; x < x1; x++)
      if (px(im, x, y)[0] > m)
        m = px(im, x, y)[0];
  return m;
}

static void test_edges(void)
{
  TestScene ts;
  memset(&ts, 0, sizeof ts);
  set_node(&ts, 0, 8, cube_pos, 6, cube_start, cube_index);
  int st = 1;
  WfRaster *r = wf_raster_new(&ts.scene, W, H, &st);
  CHECK(r && st == WF_OK);
  CHECK_MSG(wf_raster_num_edges(r) == 12, "cube edges %zu", wf_raster_num_edges(r));
  wf_raster_free(r);

  /* Two nodes: the second's indices are offset by the first's vertices. */
  set_node(&ts, 1, 4, tet_pos, 4, tet_start, tet_index);
  r = wf_raster_new(&ts.scene, W, H, &st);
  CHECK(r && st == WF_OK);
  CHECK_MSG(wf_raster_num_edges(r) == 18, "cube+tet edges %zu", wf_raster_num_edges(r));
  wf_raster_free(r);

  /* The same face twice, and reversed, adds nothing. */
  uint32_t dup_start[4] = {0, 3, 6, 9};
  uint32_t dup_index[9] = {0, 1, 2, 2, 1, 0, 1, 2, 0};
  TestScene t2;
  memset(&t2, 0, sizeof t2);
  set_node(&t2, 0, 4, tet_pos, 3, dup_start, dup_index);
  r = wf_raster_new(&t2.scene, W, H, &st);
  CHECK(r && wf_raster_num_edges(r) == 3);
  wf_raster_free(r);
}

static void test_bad_args(void)
{
  TestScene ts;
  memset(&ts, 0, sizeof ts);
  set_node(&ts, 0, 8, cube_pos, 6, cube_start, cube_index);
  int st = 0;
  CHECK(wf_raster_new(NULL, W, H, &st) == NULL && st == WF_ERR_BAD_ARG);
  CHECK(wf_raster_new(&ts.scene, 0, H, &st) == NULL && st == WF_ERR_BAD_ARG);
  CHECK(wf_raster_new(&ts.scene, W, -3, &st) == NULL && st == WF_ERR_BAD_ARG);
  CHECK(wf_raster_new(&ts.scene, WF_RASTER_MAX_SIZE + 1, H, &st) == NULL &&
        st == WF_ERR_BAD_ARG);

  /* Index out of range. */
  uint32_t bad_index[24];
  memcpy(bad_index, cube_index, sizeof bad_index);
  bad_index[13] = 8;
  set_node(&ts, 0, 8, cube_pos, 6, cube_start, bad_index);
  st = 0;
  CHECK(wf_raster_new(&ts.scene, W, H, &st) == NULL && st == WF_ERR_BAD_ARG);

  /* Non-monotone face_start. */
  uint32_t bad_start[7] = {0, 4, 8, 2, 16, 20, 24};
  set_node(&ts, 0, 8, cube_pos, 6, bad_start, cube_index);
  st = 0;
  CHECK(wf_raster_new(&ts.scene, W, H, &st) == NULL && st == WF_ERR_BAD_ARG);

  /* Vertex count that does not add up. */
  set_node(&ts, 0, 8, cube_pos, 6, cube_start, cube_index);
  ts.scene.num_vertices = 9;
  st = 0;
  CHECK(wf_raster_new(&ts.scene, W, H, &st) == NULL && st == WF_ERR_BAD_ARG);
  ts.scene.num_vertices = 8;

  WfRaster *r = wf_raster_new(&ts.scene, W, H, NULL);
  CHECK(r != NULL);
  Image im = image_new();
  CHECK(wf_raster_draw(r, NULL, NULL, im.stride, WF_RASTER_RGBA) == WF_ERR_BAD_ARG);
  CHECK(wf_raster_draw(r, NULL, im.buf, 4 * W - 1, WF_RASTER_RGBA) == WF_ERR_BAD_ARG);
  CHECK(wf_raster_draw(r, NULL, im.buf, im.stride, (WfRasterFormat)7) == WF_ERR_BAD_ARG);
  CHECK(wf_raster_set_camera(r, 0, 90, 1, 40) == WF_ERR_BAD_ARG);
  CHECK(wf_raster_set_camera(r, 0, 0, 0, 40) == WF_ERR_BAD_ARG);
  CHECK(wf_raster_set_camera(r, 0, 0, 1, 180) == WF_ERR_BAD_ARG);
  CHECK(wf_raster_set_camera(r, NAN, 0, 1, 40) == WF_ERR_BAD_ARG);
  CHECK(wf_raster_set_depth_cue(r, 1.5) == WF_ERR_BAD_ARG);
  CHECK(wf_raster_set_size(r, 0, 10) == WF_ERR_BAD_ARG);
  CHECK(image_guard_ok(&im));
  free(im.buf);
  wf_raster_free(r);
  wf_raster_free(NULL);
}

static void test_fit_and_draw(void)
{
  TestScene ts;
  memset(&ts, 0, sizeof ts);
  /* An off-centre cube: the fit must centre it. */
  float pos[24];
  for (int i = 0; i < 24; i++)
    pos[i] = cube_pos[i] * 2.0f + (i % 3 == 0 ? 10.0f : i % 3 == 1 ? -5.0f : 3.0f);
  set_node(&ts, 0, 8, pos, 6, cube_start, cube_index);
  WfRaster *r = wf_raster_new(&ts.scene, W, H, NULL);
  CHECK(r != NULL);
  const float centre[3] = {10.0f, -5.0f, 3.0f};
  float x = 0, y = 0, d = 0;
  CHECK_OK(wf_raster_project(r, centre, &x, &y, &d));
  CHECK_MSG(fabsf(x - W / 2.0f) < 1e-3f && fabsf(y - H / 2.0f) < 1e-3f,
            "centre projects to %f %f", x, y);
  CHECK(d > 0);

  /* The front face of the cube (z = 5) seen head-on: its corner (12, -3, 5)
   * is to the right of and above the centre; +y is up in the image. */
  const float corner[3] = {12.0f, -3.0f, 5.0f};
  CHECK_OK(wf_raster_project(r, corner, &x, &y, NULL));
  CHECK_MSG(x > W / 2.0f && y < H / 2.0f && x < W && y > 0, "corner at %f %f", x, y);

  /* The whole model is inside the image at distance 1 (auto-fit). */
  for (int i = 0; i < 8; i++) {
    CHECK_OK(wf_raster_project(r, &pos[3 * i], &x, &y, NULL));
    CHECK_MSG(x >= 0 && x <= W && y >= 0 && y <= H, "vertex %d at %f %f", i, x, y);
  }

  uint8_t line[4] = {255, 0, 0, 255}, bg[4] = {0, 0, 255, 128};
  wf_raster_set_colors(r, line, bg);
  CHECK_OK(wf_raster_set_depth_cue(r, 0.0));
  Image im = image_new();
  CHECK_OK(wf_raster_draw(r, NULL, im.buf, im.stride, WF_RASTER_RGBA));
  CHECK(image_guard_ok(&im));
  CHECK(wf_raster_drawn_edges(r) == 12);
  /* Corners of the image are background (RGBA order, background alpha). */
  const uint8_t *p = px(&im, 0, 0);
  CHECK(p[0] == 0 && p[1] == 0 && p[2] == 255 && p[3] == 128);
  /* The projected front corner is on a line: almost pure line colour. */
  CHECK_OK(wf_raster_project(r, corner, &x, &y, NULL));
  int m = max_red_in(&im, (int)x - 1, (int)y - 1, (int)x + 2, (int)y + 2);
  CHECK_MSG(m > 200, "red near corner %d", m);
  const uint8_t bg3[3] = {0, 0, 255};
  int lit = count_lit(&im, bg3);
  CHECK_MSG(lit > 100 && lit < W * H / 4, "lit pixels %d", lit);
  /* Lit pixels are blends of the two colours: green stays 0, red + blue
   * about 255, alpha between the background's and opaque. */
  int blend_ok = 1;
  for (int yy = 0; yy < H; yy++)
    for (int xx = 0; xx < W; xx++) {
      const uint8_t *q = px(&im, xx, yy);
      if (q[1] != 0 || abs(q[0] + q[2] - 255) > 1 || q[3] < 128)
        blend_ok = 0;
    }
  CHECK(blend_ok);

  /* Same picture in BGRx: channels swapped, padding byte 0xff. */
  Image im2 = image_new();
  CHECK_OK(wf_raster_draw(r, NULL, im2.buf, im2.stride, WF_RASTER_BGRX));
  CHECK(image_guard_ok(&im2));
  int same = 1;
  for (int yy = 0; yy < H; yy++)
    for (int xx = 0; xx < W; xx++) {
      const uint8_t *a = px(&im, xx, yy), *b = px(&im2, xx, yy);
      if (a[0] != b[2] || a[1] != b[1] || a[2] != b[0] || b[3] != 255)
        same = 0;
    }
  CHECK(same);

  /* Deterministic: drawing again gives the same bytes. */
  CHECK_OK(wf_raster_draw(r, NULL, im2.buf, im2.stride, WF_RASTER_RGBA));
  CHECK(memcmp(im.buf, im2.buf, (size_t)im.stride * H) == 0);

  /* Turning the camera changes the picture; 360 degrees brings it back. */
  CHECK_OK(wf_raster_set_camera(r, 30, 20, 1, 40));
  CHECK_OK(wf_raster_draw(r, NULL, im2.buf, im2.stride, WF_RASTER_RGBA));
  CHECK(memcmp(im.buf, im2.buf, (size_t)im.stride * H) != 0);
  CHECK_OK(wf_raster_set_camera(r, 360, 0, 1, 40));
  CHECK_OK(wf_raster_draw(r, NULL, im2.buf, im2.stride, WF_RASTER_RGBA));
  CHECK(memcmp(im.buf, im2.buf, (size_t)im.stride * H) == 0);

  /* Farther away: fewer lit pixels. */
  CHECK_OK(wf_raster_set_camera(r, 0, 0, 3, 40));
  CHECK_OK(wf_raster_draw(r, NULL, im2.buf, im2.stride, WF_RASTER_RGBA));
  int lit_far = count_lit(&im2, bg3);
  CHECK_MSG(lit_far > 0 && lit_far < lit, "lit far %d near %d", lit_far, lit);

  /* Line alpha 0: nothing but background. */
  uint8_t clear[4] = {255, 0, 0, 0};
  wf_raster_set_colors(r, clear, NULL);
  CHECK_OK(wf_raster_draw(r, NULL, im2.buf, im2.stride, WF_RASTER_RGBA));
  CHECK(count_lit(&im2, bg3) == 0);

  /* A frame that moves the cube off to the side: drawn where the frame is. */
  wf_raster_set_colors(r, line, NULL);
  CHECK_OK(wf_raster_set_camera(r, 0, 0, 1, 40));
  float moved[24];
  for (int i = 0; i < 24; i++)
    moved[i] = pos[i] + (i % 3 == 0 ? 1.5f : 0.0f);
  CHECK_OK(wf_raster_draw(r, moved, im2.buf, im2.stride, WF_RASTER_RGBA));
  const float mc[3] = {13.5f, -3.0f, 5.0f};
  CHECK_OK(wf_raster_project(r, mc, &x, &y, NULL));
  m = max_red_in(&im2, (int)x - 1, (int)y - 1, (int)x + 2, (int)y + 2);
  CHECK_MSG(m > 200, "red near moved corner %d", m);

  /* Non-finite vertices: their edges are skipped, the rest drawn. */
  moved[0] = NAN;
  moved[7] = INFINITY;
  CHECK_OK(wf_raster_draw(r, moved, im2.buf, im2.stride, WF_RASTER_RGBA));
  CHECK_MSG(wf_raster_drawn_edges(r) == 12 - 6, "drawn %zu", wf_raster_drawn_edges(r));
  CHECK(image_guard_ok(&im2));

  /* Resizing keeps the centre in the middle of the new image. */
  CHECK_OK(wf_raster_set_size(r, 60, 200));
  CHECK_OK(wf_raster_project(r, centre, &x, &y, NULL));
  CHECK(fabsf(x - 30.0f) < 1e-3f && fabsf(y - 100.0f) < 1e-3f);
  /* Tall image: fov is horizontal, the model still fits across. */
  for (int i = 0; i < 8; i++) {
    CHECK_OK(wf_raster_project(r, &pos[3 * i], &x, &y, NULL));
    CHECK_MSG(x >= 0 && x <= 60, "tall: vertex %d at x %f", i, x);
  }
  CHECK_OK(wf_raster_set_size(r, W, H));

  free(im.buf);
  free(im2.buf);
  wf_raster_free(r);
}

/* Two equal triangles, one near the camera (z = +1) and one far (z = -1),
 * side by side in the image: with depth cueing the near one is brighter. */
static void test_depth_cue(void)
{
  float pos[18] = {-1.0f, 0.2f, 1,  -0.2f, 0.2f, 1,  -0.6f, 0.8f, 1,
                   0.2f,  0.2f, -1, 1.0f,  0.2f, -1, 0.6f,  0.8f, -1};
  uint32_t start[3] = {0, 3, 6};
  uint32_t index[6] = {0, 1, 2, 3, 4, 5};
  TestScene ts;
  memset(&ts, 0, sizeof ts);
  set_node(&ts, 0, 6, pos, 2, start, index);
  WfRaster *r = wf_raster_new(&ts.scene, W, H, NULL);
  CHECK(r != NULL);
  uint8_t line[4] = {255, 255, 255, 255}, bg[4] = {0, 0, 0, 255};
  wf_raster_set_colors(r, line, bg);
  Image im = image_new();
  CHECK_OK(wf_raster_set_depth_cue(r, 0.8));
  CHECK_OK(wf_raster_draw(r, NULL, im.buf, im.stride, WF_RASTER_RGBA));
  /* Sum of brightness left (near triangle) and right (far one). */
  long left = 0, right = 0;
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++)
      *(x < W / 2 ? &left : &right) += px(&im, x, y)[0];
  /* The far triangle is smaller on screen too; compare per-length by
   * checking the cue strongly outweighs perspective shrinkage. */
  CHECK_MSG(left > right * 1.5, "near %ld far %ld", left, right);
  long left_cued = left, right_cued = right;

  CHECK_OK(wf_raster_set_depth_cue(r, 0.0));
  CHECK_OK(wf_raster_draw(r, NULL, im.buf, im.stride, WF_RASTER_RGBA));
  left = right = 0;
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++)
      *(x < W / 2 ? &left : &right) += px(&im, x, y)[0];
  CHECK_MSG(right > right_cued * 2, "far uncued %ld cued %ld", right, right_cued);
  CHECK(left >= left_cued);
  CHECK(image_guard_ok(&im));
  free(im.buf);
  wf_raster_free(r);
}

/* Hostile cameras: inside the model (near-plane clipping), huge and tiny
 * fields of view, every direction. Nothing may be written outside the image
 * and lines crossing the near plane must still show. */
static void test_clipping(void)
{
  /* A grid of quads in the plane y = 0, spanning [-1, 1]^2. */
  enum {
    G = 9
  };
  static float pos[G * G * 3];
  static uint32_t start[(G - 1) * (G - 1) + 1];
  static uint32_t index[(G - 1) * (G - 1) * 4];
  for (int j = 0; j < G; j++)
    for (int i = 0; i < G; i++) {
      float *p = &pos[3 * (j * G + i)];
      p[0] = -1.0f + 2.0f * i / (G - 1);
      p[1] = 0.1f * (float)((i * 7 + j * 3) % 5) / 5.0f;
      p[2] = -1.0f + 2.0f * j / (G - 1);
    }
  uint32_t f = 0;
  for (int j = 0; j + 1 < G; j++)
    for (int i = 0; i + 1 < G; i++, f++) {
      start[f] = 4 * f;
      uint32_t v = (uint32_t)(j * G + i);
      index[4 * f + 0] = v;
      index[4 * f + 1] = v + 1;
      index[4 * f + 2] = v + 1 + G;
      index[4 * f + 3] = v + G;
    }
  start[f] = 4 * f;
  TestScene ts;
  memset(&ts, 0, sizeof ts);
  set_node(&ts, 0, G * G, pos, f, start, index);
  WfRaster *r = wf_raster_new(&ts.scene, W, H, NULL);
  CHECK(r != NULL);
  CHECK(wf_raster_num_edges(r) == 2 * G * (G - 1));
  Image im = image_new();
  const uint8_t bg3[3] = {0, 0, 0};

  /* Camera inside the grid's bounding sphere, looking along it: most edges
   * cross the near plane or leave the viewport. */
  CHECK_OK(wf_raster_set_camera(r, 0, 5, 0.05, 90));
  CHECK_OK(wf_raster_draw(r, NULL, im.buf, im.stride, WF_RASTER_RGBA));
  CHECK(image_guard_ok(&im));
  CHECK_MSG(count_lit(&im, bg3) > 50, "inside: lit %d", count_lit(&im, bg3));
  CHECK(wf_raster_drawn_edges(r) < wf_raster_num_edges(r));

  /* A pseudo-random sweep of cameras (deterministic seed 12345). */
  uint64_t seed = 12345u;
  int failures = 0;
  for (int k = 0; k < 300; k++) {
    double az = wfrng_below(&seed, 7200) / 10.0 - 360.0;
    double el = wfrng_below(&seed, 1790) / 10.0 - 89.5;
    double dist = 0.01 + wfrng_below(&seed, 3000) / 1000.0;
    double fov = 1.0 + wfrng_below(&seed, 1690) / 10.0;
    CHECK_OK(wf_raster_set_camera(r, az, el, dist, fov));
    CHECK_OK(
        wf_raster_draw(r, NULL, im.buf, im.stride, k & 1 ? WF_RASTER_BGRX : WF_RASTER_RGBA));
    if (!image_guard_ok(&im)) {
      fprintf(stderr, "guard overwritten: seed step %d az %f el %f d %f fov %f\n", k, az, el,
              dist, fov);
      failures++;
    }
  }
  CHECK(failures == 0);

  /* A frame with vertices absurdly far away or at the camera. */
  static float wild[G * G * 3];
  memcpy(wild, pos, sizeof wild);
  wild[0] = 1e30f;
  wild[4] = -1e30f;
  wild[9] = 0.0f;
  CHECK_OK(wf_raster_set_camera(r, 0, 0, 1, 40));
  CHECK_OK(wf_raster_draw(r, wild, im.buf, im.stride, WF_RASTER_RGBA));
  CHECK(image_guard_ok(&im));
  free(im.buf);
  wf_raster_free(r);
}

/* An empty scene renders background. */
static void test_empty(void)
{
  WfScene empty;
  memset(&empty, 0, sizeof empty);
  WfRaster *r = wf_raster_new(&empty, W, H, NULL);
  CHECK(r != NULL);
  CHECK(wf_raster_num_edges(r) == 0);
  Image im = image_new();
  uint8_t line[4] = {255, 255, 255, 255}, bg[4] = {10, 20, 30, 255};
  wf_raster_set_colors(r, line, bg);
  CHECK_OK(wf_raster_draw(r, NULL, im.buf, im.stride, WF_RASTER_RGBA));
  const uint8_t bg3[3] = {10, 20, 30};
  CHECK(count_lit(&im, bg3) == 0);
  CHECK(image_guard_ok(&im));
  free(im.buf);
  wf_raster_free(r);
}

/* Hidden lines: a square behind a larger square, seen head-on; with
 * hidden-line removal the back square's edges vanish, the front's stay. */
static void test_hidden_lines(void)
{
  float pos[24] = {-1,    -1,    1,  1,    -1,    1,  1,    1,    1,  -1,    1,    1,
                   -0.5f, -0.5f, -1, 0.5f, -0.5f, -1, 0.5f, 0.5f, -1, -0.5f, 0.5f, -1};
  uint32_t start[3] = {0, 4, 8};
  uint32_t index[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  TestScene ts;
  memset(&ts, 0, sizeof ts);
  set_node(&ts, 0, 8, pos, 2, start, index);
  WfRaster *r = wf_raster_new(&ts.scene, W, H, NULL);
  CHECK(r != NULL);
  CHECK_OK(wf_raster_set_depth_cue(r, 0.0));
  Image im = image_new();
  const uint8_t bg3[3] = {0, 0, 0};
  CHECK_OK(wf_raster_draw(r, NULL, im.buf, im.stride, WF_RASTER_RGBA));
  int all = count_lit(&im, bg3);
  const float back[3] = {0.5f, 0.0f, -1.0f}, front[3] = {1.0f, 0.0f, 1.0f};
  float bx, by, fx, fy;
  CHECK_OK(wf_raster_project(r, back, &bx, &by, NULL));
  CHECK_OK(wf_raster_project(r, front, &fx, &fy, NULL));
  CHECK(max_red_in(&im, (int)bx - 1, (int)by - 1, (int)bx + 2, (int)by + 2) > 200);
  wf_raster_set_hidden_lines(r, 1);
  CHECK_OK(wf_raster_draw(r, NULL, im.buf, im.stride, WF_RASTER_RGBA));
  int visible = count_lit(&im, bg3);
  CHECK_MSG(visible < all * 0.8 && visible > all * 0.4, "hidden: %d of %d", visible, all);
  CHECK(max_red_in(&im, (int)bx - 1, (int)by - 1, (int)bx + 2, (int)by + 2) == 0);
  CHECK(max_red_in(&im, (int)fx - 1, (int)fy - 1, (int)fx + 2, (int)fy + 2) > 200);
  /* From behind, the small square is in front and hides nothing of the
   * large one's outline, which lies outside it. */
  CHECK_OK(wf_raster_set_camera(r, 180, 0, 1, 40));
  CHECK_OK(wf_raster_draw(r, NULL, im.buf, im.stride, WF_RASTER_RGBA));
  CHECK_OK(wf_raster_project(r, back, &bx, &by, NULL));
  int m = max_red_in(&im, (int)bx - 1, (int)by - 1, (int)bx + 2, (int)by + 2);
  CHECK_MSG(m > 150, "back square from behind: %d at %f %f, lit %d", m, bx, by,
            count_lit(&im, bg3));
  CHECK(image_guard_ok(&im));
  free(im.buf);
  wf_raster_free(r);
}

int main(void)
{
  test_edges();
  test_bad_args();
  test_fit_and_draw();
  test_depth_cue();
  test_clipping();
  test_empty();
  test_hidden_lines();
  return WFTEST_RESULT();
}
