/* glTF 2.0 out (.gltf with a .bin beside it, or one .glb): the model's nodes
 * as one mesh of one triangle primitive each, frame k as morph target k of
 * every mesh (the frame minus the reference positions), and one animation
 * whose weights channels put weight 1 on target k at time k / fps, STEP
 * interpolated. Written here rather than through assimp's exporter because
 * assimp 5.2 exports morph targets but not weights animations
 * (docs/files.md). Frames stream into a temporary file; the JSON, which needs
 * every length, is written at close. */
#include "meshio_private.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

uint64_t wfio_gltf_max_bytes = UINT32_MAX;

typedef struct GltfNode {
  char name[WF_NAME_MAX];
  uint32_t num_vertices, num_triangles;
  uint64_t index_offset, position_offset; /* in the binary buffer */
  float min[3], max[3];
} GltfNode;

struct WfGltfWriter {
  char *path, *bin_path; /* bin_path: the .bin of a .gltf, NULL for .glb */
  FILE *tmp;             /* the binary buffer as it grows */
  uint32_t num_nodes, num_vertices;
  GltfNode *nodes;
  float *reference; /* 3 * num_vertices */
  double fps;
  uint32_t frames;
  float *bounds;       /* per frame per node: min xyz, max xyz of the target */
  uint32_t bounds_cap; /* frames the array holds */
  uint64_t targets_offset, bin_len;
  float *delta; /* one frame */
  int failed;
};

static void gltf_free(WfGltfWriter *w)
{
  if (w->tmp)
    fclose(w->tmp);
  free(w->path);
  free(w->bin_path);
  free(w->nodes);
  free(w->reference);
  free(w->bounds);
  free(w->delta);
  free(w);
}

static int tmp_put(WfGltfWriter *w, const void *p, size_t n)
{
  if (fwrite(p, 1, n, w->tmp) != n)
    w->failed = 1;
  w->bin_len += n;
  return w->failed;
}

static void put_u32le(unsigned char *p, uint32_t v)
{
  p[0] = (unsigned char)v;
  p[1] = (unsigned char)(v >> 8);
  p[2] = (unsigned char)(v >> 16);
  p[3] = (unsigned char)(v >> 24);
}

/* Appends n 32-bit words (uint32 or float) little-endian, as glTF says. */
static int tmp_words(WfGltfWriter *w, const void *p, size_t n)
{
  unsigned char buf[4096];
  const unsigned char *src = p;
  while (n > 0) {
    size_t m = n < sizeof(buf) / 4 ? n : sizeof(buf) / 4;
    for (size_t i = 0; i < m; i++) {
      uint32_t u;
      memcpy(&u, src + 4 * i, 4);
      put_u32le(buf + 4 * i, u);
    }
    tmp_put(w, buf, 4 * m);
    src += 4 * m;
    n -= m;
  }
  return w->failed;
}

/* Bytes of the file with the given frame count: the binary buffer (times and
 * weights included) plus a bound on the JSON. */
static uint64_t gltf_bytes(const WfGltfWriter *w, uint64_t frames)
{
  uint64_t bin = w->targets_offset + frames * 12u * w->num_vertices + 4u * frames +
                 4u * frames * frames * w->num_nodes;
  uint64_t json = 1024u + 512u * w->num_nodes + (256u + 128u) * frames * w->num_nodes;
  return bin + json + 64u;
}

int wf_gltf_writer_open(const char *path, const WfScene *scene, double fps, WfGltfWriter **out)
{
  if (!out || !path || !scene || scene->num_nodes == 0 || scene->num_vertices == 0 ||
      !isfinite(fps) || fps <= 0.0 || fps > 1000.0)
    return wfio_fail(WF_ERR_BAD_ARG, "bad glTF writer arguments");
  *out = NULL;
  wfio_clear_error();
  int glb = wfio_has_ext(path, ".glb");
  if (!glb && !wfio_has_ext(path, ".gltf"))
    return wfio_fail(WF_ERR_UNSUPPORTED, "%s: not a .gltf or .glb name", path);
  WfGltfWriter *w = calloc(1, sizeof(*w));
  if (!w)
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  size_t plen = strlen(path);
  w->path = malloc(plen + 1);
  w->nodes = calloc(scene->num_nodes, sizeof(*w->nodes));
  w->reference = malloc(12u * (size_t)scene->num_vertices);
  w->delta = malloc(12u * (size_t)scene->num_vertices);
  if (!glb)
    w->bin_path = malloc(plen + 1);
  if (!w->path || !w->nodes || !w->reference || !w->delta || (!glb && !w->bin_path)) {
    gltf_free(w);
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  }
  memcpy(w->path, path, plen + 1);
  if (!glb) {
    memcpy(w->bin_path, path, plen + 1);
    strcpy(w->bin_path + plen - 5, ".bin");
    /* the buffer's URI is its file name: keep it to characters a URI holds
     * as they are (assimp 5.2 does not decode %XX) */
    char *slash = strrchr(w->bin_path, '/');
    for (char *c = slash ? slash + 1 : w->bin_path; *c; c++)
      if (!((*c >= 'A' && *c <= 'Z') || (*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') ||
            strchr("-._~", *c)))
        *c = '_';
  }
  w->num_nodes = scene->num_nodes;
  w->num_vertices = scene->num_vertices;
  w->fps = fps;
  wf_scene_reference_frame(scene, w->reference);
  w->tmp = tmpfile();
  if (!w->tmp) {
    gltf_free(w);
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot create a temporary file", path);
  }
  /* per node: triangle indices (polygons as fans), then reference positions */
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    const WfNode *src = &scene->nodes[n];
    GltfNode *g = &w->nodes[n];
    snprintf(g->name, sizeof(g->name), "%s", src->name);
    g->num_vertices = src->num_vertices;
    g->index_offset = w->bin_len;
    for (uint32_t f = 0; f < src->num_faces; f++) {
      uint32_t s = src->face_start[f], e = src->face_start[f + 1];
      for (uint32_t k = s + 1; k + 1 < e; k++) {
        uint32_t tri[3] = {src->face_index[s], src->face_index[k], src->face_index[k + 1]};
        tmp_words(w, tri, 3);
        g->num_triangles++;
      }
    }
    if (g->num_triangles == 0) {
      int rc = wfio_fail(WF_MESHIO_ERR_FORMAT,
                         "%s: node '%s' has no faces; glTF needs triangles", path, g->name);
      gltf_free(w);
      return rc;
    }
    g->position_offset = w->bin_len;
    const float *p = w->reference + 3u * (size_t)wf_scene_node_offset(scene, n);
    tmp_words(w, p, 3u * (size_t)g->num_vertices);
    for (int c = 0; c < 3; c++)
      g->min[c] = g->max[c] = p[c];
    for (uint32_t v = 0; v < g->num_vertices; v++)
      for (int c = 0; c < 3; c++) {
        g->min[c] = fminf(g->min[c], p[3 * v + c]);
        g->max[c] = fmaxf(g->max[c], p[3 * v + c]);
      }
  }
  w->targets_offset = w->bin_len;
  if (w->failed) {
    gltf_free(w);
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot write the temporary file", path);
  }
  if (gltf_bytes(w, 1) > wfio_gltf_max_bytes) {
    gltf_free(w);
    return wfio_fail(WF_MESHIO_ERR_FORMAT,
                     "%s: the model is too large for a glTF file (4 GiB)", path);
  }
  *out = w;
  return WF_OK;
}

int wf_gltf_writer_write(WfGltfWriter *w, const float *frame)
{
  if (!w || !frame)
    return wfio_fail(WF_ERR_BAD_ARG, "no writer or frame given");
  if (gltf_bytes(w, (uint64_t)w->frames + 1) > wfio_gltf_max_bytes)
    return wfio_fail(WF_MESHIO_ERR_FORMAT,
                     "%s: frame %u would make the file larger than glTF allows (4 GiB); "
                     "write a point cache (.pc2, .mdd) instead",
                     w->path, w->frames);
  if (w->frames == w->bounds_cap) {
    uint32_t cap = w->bounds_cap ? 2 * w->bounds_cap : 64;
    float *b = realloc(w->bounds, (size_t)cap * w->num_nodes * 6 * sizeof(float));
    if (!b)
      return wfio_fail(WF_ERR_NOMEM, "out of memory");
    w->bounds = b;
    w->bounds_cap = cap;
  }
  const size_t n = 3u * (size_t)w->num_vertices;
  for (size_t i = 0; i < n; i++) {
    if (!isfinite(frame[i]))
      return wfio_fail(WF_ERR_BAD_ARG, "%s: frame %u has a non-finite position", w->path,
                       w->frames);
    w->delta[i] = frame[i] - w->reference[i];
  }
  size_t base = 0;
  for (uint32_t j = 0; j < w->num_nodes; j++) {
    float *b = w->bounds + ((size_t)w->frames * w->num_nodes + j) * 6;
    const float *d = w->delta + 3 * base;
    for (int c = 0; c < 3; c++)
      b[c] = b[3 + c] = d[c];
    for (uint32_t v = 0; v < w->nodes[j].num_vertices; v++)
      for (int c = 0; c < 3; c++) {
        b[c] = fminf(b[c], d[3 * v + c]);
        b[3 + c] = fmaxf(b[3 + c], d[3 * v + c]);
      }
    base += w->nodes[j].num_vertices;
  }
  if (tmp_words(w, w->delta, n))
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot write the temporary file", w->path);
  w->frames++;
  return WF_OK;
}

static void json_string(FILE *f, const char *s)
{
  fputc('"', f);
  for (; *s; s++) {
    unsigned char c = (unsigned char)*s;
    if (c == '"' || c == '\\')
      fprintf(f, "\\%c", c);
    else if (c < 0x20)
      fprintf(f, "\\u%04x", c);
    else
      fputc(c, f);
  }
  fputc('"', f);
}

static void json_vec(FILE *f, const char *key, const float *v)
{
  fprintf(f, ",\"%s\":[%.9g,%.9g,%.9g]", key, v[0], v[1], v[2]);
}

/* The glTF JSON for the buffer as it stands. */
static void write_json(const WfGltfWriter *w, FILE *f, uint64_t times_offset,
                       uint64_t weights_offset)
{
  const uint32_t nn = w->num_nodes, nf = w->frames;
  /* accessors: per node indices, positions; then per frame per node a target;
   * then times; then per node weights. buffer views likewise: one per node
   * for indices and for positions, one for all targets, times, weights. */
  fprintf(f, "{\"asset\":{\"version\":\"2.0\",\"generator\":\"gst-wireframe\"},");
  fprintf(f, "\"scene\":0,\"scenes\":[{\"nodes\":[");
  for (uint32_t j = 0; j < nn; j++)
    fprintf(f, "%s%u", j ? "," : "", j);
  fprintf(f, "]}],\"nodes\":[");
  for (uint32_t j = 0; j < nn; j++) {
    fprintf(f, "%s{\"name\":", j ? "," : "");
    json_string(f, w->nodes[j].name);
    fprintf(f, ",\"mesh\":%u}", j);
  }
  fprintf(f, "],\"meshes\":[");
  for (uint32_t j = 0; j < nn; j++) {
    fprintf(f, "%s{\"name\":", j ? "," : "");
    json_string(f, w->nodes[j].name);
    fprintf(f, ",\"primitives\":[{\"attributes\":{\"POSITION\":%u},\"indices\":%u,\"mode\":4",
            2 * j + 1, 2 * j);
    if (nf) {
      fprintf(f, ",\"targets\":[");
      for (uint32_t k = 0; k < nf; k++)
        fprintf(f, "%s{\"POSITION\":%u}", k ? "," : "", 2 * nn + k * nn + j);
      fprintf(f, "]");
    }
    fprintf(f, "}]}");
  }
  fprintf(f, "],\"accessors\":[");
  for (uint32_t j = 0; j < nn; j++) {
    const GltfNode *g = &w->nodes[j];
    fprintf(f,
            "%s{\"bufferView\":%u,\"componentType\":5125,\"count\":%llu,\"type\":\"SCALAR\"}",
            j ? "," : "", 2 * j, 3ull * g->num_triangles);
    fprintf(f, ",{\"bufferView\":%u,\"componentType\":5126,\"count\":%u,\"type\":\"VEC3\"",
            2 * j + 1, g->num_vertices);
    json_vec(f, "min", g->min);
    json_vec(f, "max", g->max);
    fprintf(f, "}");
  }
  uint64_t off = 0;
  for (uint32_t k = 0; k < nf; k++)
    for (uint32_t j = 0; j < nn; j++) {
      const float *b = w->bounds + ((size_t)k * nn + j) * 6;
      fprintf(f,
              ",{\"bufferView\":%u,\"byteOffset\":%llu,\"componentType\":5126,\"count\":%u,"
              "\"type\":\"VEC3\"",
              2 * nn, (unsigned long long)off, w->nodes[j].num_vertices);
      json_vec(f, "min", b);
      json_vec(f, "max", b + 3);
      fprintf(f, "}");
      off += 12u * w->nodes[j].num_vertices;
    }
  if (nf) {
    fprintf(f,
            ",{\"bufferView\":%u,\"componentType\":5126,\"count\":%u,\"type\":\"SCALAR\","
            "\"min\":[0],\"max\":[%.9g]}",
            2 * nn + 1, nf, (float)((nf - 1) / w->fps));
    for (uint32_t j = 0; j < nn; j++)
      fprintf(f,
              ",{\"bufferView\":%u,\"byteOffset\":%llu,\"componentType\":5126,\"count\":%llu,"
              "\"type\":\"SCALAR\"}",
              2 * nn + 2, 4ull * nf * nf * j, (unsigned long long)nf * nf);
  }
  fprintf(f, "],\"bufferViews\":[");
  for (uint32_t j = 0; j < nn; j++) {
    const GltfNode *g = &w->nodes[j];
    fprintf(f, "%s{\"buffer\":0,\"byteOffset\":%llu,\"byteLength\":%llu,\"target\":34963}",
            j ? "," : "", (unsigned long long)g->index_offset, 12ull * g->num_triangles);
    fprintf(f, ",{\"buffer\":0,\"byteOffset\":%llu,\"byteLength\":%llu,\"target\":34962}",
            (unsigned long long)g->position_offset, 12ull * g->num_vertices);
  }
  if (nf) {
    fprintf(f, ",{\"buffer\":0,\"byteOffset\":%llu,\"byteLength\":%llu,\"target\":34962}",
            (unsigned long long)w->targets_offset,
            (unsigned long long)(times_offset - w->targets_offset));
    fprintf(f, ",{\"buffer\":0,\"byteOffset\":%llu,\"byteLength\":%llu}",
            (unsigned long long)times_offset, 4ull * nf);
    fprintf(f, ",{\"buffer\":0,\"byteOffset\":%llu,\"byteLength\":%llu}",
            (unsigned long long)weights_offset, 4ull * nf * nf * nn);
  }
  fprintf(f, "],\"buffers\":[{\"byteLength\":%llu", (unsigned long long)w->bin_len);
  if (w->bin_path) {
    const char *slash = strrchr(w->bin_path, '/');
    fprintf(f, ",\"uri\":");
    json_string(f, slash ? slash + 1 : w->bin_path); /* same folder */
  }
  fprintf(f, "}]");
  if (nf) {
    fprintf(f, ",\"animations\":[{\"name\":\"frames\",\"samplers\":[");
    for (uint32_t j = 0; j < nn; j++)
      fprintf(f, "%s{\"input\":%u,\"output\":%u,\"interpolation\":\"STEP\"}", j ? "," : "",
              2 * nn + nf * nn, 2 * nn + nf * nn + 1 + j);
    fprintf(f, "],\"channels\":[");
    for (uint32_t j = 0; j < nn; j++)
      fprintf(f, "%s{\"sampler\":%u,\"target\":{\"node\":%u,\"path\":\"weights\"}}",
              j ? "," : "", j, j);
    fprintf(f, "]}]");
  }
  fprintf(f, "}");
}

/* Copies the temporary file to out; nonzero on failure. */
static int copy_tmp(FILE *tmp, FILE *out)
{
  char buf[65536];
  size_t n;
  if (fflush(tmp) || fseek(tmp, 0, SEEK_SET))
    return 1;
  while ((n = fread(buf, 1, sizeof(buf), tmp)) > 0)
    if (fwrite(buf, 1, n, out) != n)
      return 1;
  return ferror(tmp);
}

int wf_gltf_writer_close(WfGltfWriter *w)
{
  if (!w)
    return WF_OK;
  int bad = w->failed;
  /* times, then per node the weights: key k has 1 on target k */
  uint64_t times_offset = w->bin_len, weights_offset;
  for (uint32_t k = 0; k < w->frames; k++) {
    float t = (float)(k / w->fps);
    tmp_words(w, &t, 1);
  }
  weights_offset = w->bin_len;
  const float one = 1.0f, zero = 0.0f;
  for (uint32_t j = 0; j < w->num_nodes; j++)
    for (uint32_t k = 0; k < w->frames; k++)
      for (uint32_t t = 0; t < w->frames; t++)
        tmp_words(w, t == k ? &one : &zero, 1);
  bad |= w->failed;
  char *json = NULL;
  size_t json_len = 0;
  FILE *js = open_memstream(&json, &json_len);
  if (!js) {
    gltf_free(w);
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  }
  write_json(w, js, times_offset, weights_offset);
  if (fclose(js) || !json) {
    free(json);
    gltf_free(w);
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  }
  size_t json_pad = (4 - json_len % 4) % 4, bin_pad = (4 - w->bin_len % 4) % 4;
  uint64_t total = 12u + 8u + json_len + json_pad + 8u + w->bin_len + bin_pad;
  if (total > wfio_gltf_max_bytes) {
    free(json);
    int rc = wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %llu bytes: larger than glTF allows (4 GiB)",
                       w->path, (unsigned long long)total);
    gltf_free(w);
    return rc;
  }
  FILE *out = bad ? NULL : fopen(w->path, "wb");
  bad |= !out;
  if (!bad && w->bin_path) {
    bad |= fwrite(json, 1, json_len, out) != json_len;
    FILE *bin = fopen(w->bin_path, "wb");
    bad |= !bin || copy_tmp(w->tmp, bin);
    if (bin)
      bad |= fclose(bin) != 0;
  } else if (!bad) {
    unsigned char h[12 + 8];
    memcpy(h, "glTF", 4);
    put_u32le(h + 4, 2);
    put_u32le(h + 8, (uint32_t)total);
    put_u32le(h + 12, (uint32_t)(json_len + json_pad));
    memcpy(h + 16, "JSON", 4);
    bad |= fwrite(h, 1, 20, out) != 20;
    bad |= fwrite(json, 1, json_len, out) != json_len;
    bad |= fwrite("    ", 1, json_pad, out) != json_pad;
    put_u32le(h, (uint32_t)(w->bin_len + bin_pad));
    memcpy(h + 4, "BIN\0", 4);
    bad |= fwrite(h, 1, 8, out) != 8;
    bad |= copy_tmp(w->tmp, out);
    bad |= fwrite("\0\0\0", 1, bin_pad, out) != bin_pad;
  }
  if (out)
    bad |= fclose(out) != 0;
  free(json);
  int rc = bad ? wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot write the file", w->path) : WF_OK;
  gltf_free(w);
  return rc;
}
