/* Scene model serialisation (WFM v2 written, v1 and v2 parsed), CRC-32 and
 * the WFC container. */
#include "wireframe.h"
#include "wfmeshio.h"
#include "wftest.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* An independent writer of the version 1 model (FORMAT.md "Model", version
 * 1), which the core no longer writes but still parses. Returns the size;
 * writes only when buf is non-NULL. */
static size_t v1_put(uint8_t *buf, size_t pos, const void *data, size_t n)
{
  if (buf)
    memcpy(buf + pos, data, n);
  return pos + n;
}

static size_t v1_varint(uint8_t *buf, size_t pos, uint32_t v)
{
  do {
    uint8_t b = (uint8_t)((v & 0x7Fu) | (v > 0x7Fu ? 0x80u : 0u));
    pos = v1_put(buf, pos, &b, 1);
    v >>= 7;
  } while (v);
  return pos;
}

static size_t write_v1(const WfScene *s, uint8_t *buf)
{
  size_t pos = v1_put(buf, 0, "WFM\x01", 4);
  pos = v1_varint(buf, pos, s->num_nodes);
  for (uint32_t i = 0; i < s->num_nodes; i++) {
    const WfNode *n = &s->nodes[i];
    uint8_t len = (uint8_t)strlen(n->name);
    pos = v1_put(buf, pos, &len, 1);
    pos = v1_put(buf, pos, n->name, len);
    pos = v1_varint(buf, pos, n->num_vertices);
    for (size_t k = 0; k < 3u * (size_t)n->num_vertices; k++) {
      uint32_t b;
      memcpy(&b, &n->positions[k], 4);
      uint8_t le[4] = {(uint8_t)b, (uint8_t)(b >> 8), (uint8_t)(b >> 16), (uint8_t)(b >> 24)};
      pos = v1_put(buf, pos, le, 4);
    }
    pos = v1_varint(buf, pos, n->num_faces);
    uint32_t total = n->face_start[n->num_faces];
    uint8_t tri = total == 3u * n->num_faces;
    pos = v1_put(buf, pos, &tri, 1);
    if (!tri)
      for (uint32_t f = 0; f < n->num_faces; f++)
        pos = v1_varint(buf, pos, n->face_start[f + 1] - n->face_start[f] - 3u);
    unsigned w = n->num_vertices <= 256u ? 1u : n->num_vertices <= 65536u ? 2u : 3u;
    for (uint32_t k = 0; k < total; k++) {
      uint8_t le[3] = {(uint8_t)n->face_index[k], (uint8_t)(n->face_index[k] >> 8),
                       (uint8_t)(n->face_index[k] >> 16)};
      pos = v1_put(buf, pos, le, w);
    }
  }
  return pos;
}

static int scenes_equal(const WfScene *a, const WfScene *b)
{
  if (a->num_nodes != b->num_nodes || a->num_vertices != b->num_vertices)
    return 0;
  for (uint32_t i = 0; i < a->num_nodes; i++) {
    const WfNode *x = &a->nodes[i], *y = &b->nodes[i];
    if (strcmp(x->name, y->name) || x->num_vertices != y->num_vertices ||
        x->num_faces != y->num_faces)
      return 0;
    if (memcmp(x->positions, y->positions, 12u * x->num_vertices))
      return 0;
    if (memcmp(x->face_start, y->face_start, 4u * (x->num_faces + 1u)))
      return 0;
    if (memcmp(x->face_index, y->face_index, 4u * x->face_start[x->num_faces]))
      return 0;
  }
  return 1;
}

/* Three nodes: triangles (1-byte indices), mixed polygons, and a 300-vertex
 * unnamed strip (2-byte indices). */
static WfScene *make_scene(void)
{
  WfScene *s = wf_scene_new();
  const float tri_pos[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  const uint32_t tri_idx[6] = {0, 1, 2, 0, 2, 3};
  CHECK_OK(wf_scene_add_node(s, "Skin", 4, tri_pos, 2, NULL, tri_idx));

  const float poly_pos[15] = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0, 0, 2, 0.5f};
  const uint32_t poly_start[3] = {0, 4, 7};
  const uint32_t poly_idx[7] = {0, 1, 2, 3, 3, 2, 4};
  CHECK_OK(wf_scene_add_node(s, "UpperLip", 5, poly_pos, 2, poly_start, poly_idx));

  static float strip_pos[900];
  static uint32_t strip_idx[3 * 298];
  for (uint32_t v = 0; v < 300; v++) {
    strip_pos[3 * v] = (float)(v / 2);
    strip_pos[3 * v + 1] = (float)(v % 2) * 3.0f;
    strip_pos[3 * v + 2] = -0.25f * (float)v;
  }
  for (uint32_t f = 0; f < 298; f++) {
    strip_idx[3 * f] = f;
    strip_idx[3 * f + 1] = f + 1;
    strip_idx[3 * f + 2] = f + 2;
  }
  CHECK_OK(wf_scene_add_node(s, NULL, 300, strip_pos, 298, NULL, strip_idx));
  return s;
}

static void test_crc(void)
{
  const uint8_t s[] = "123456789";
  CHECK(wf_crc32(0, s, 9) == 0xCBF43926u);
  /* Incremental equals one-shot. */
  CHECK(wf_crc32(wf_crc32(0, s, 4), s + 4, 5) == 0xCBF43926u);
  CHECK(wf_crc32(0, s, 0) == 0);
}

static void test_scene_basics(void)
{
  WfScene *s = make_scene();
  CHECK(s->num_nodes == 3 && s->num_vertices == 309);
  CHECK(strcmp(s->nodes[2].name, "node2") == 0);
  CHECK(s->nodes[1].face_start[2] == 7);
  CHECK(s->nodes[0].face_start[2] == 6); /* triangles get face_start too */
  CHECK(wf_scene_node_offset(s, 0) == 0);
  CHECK(wf_scene_node_offset(s, 1) == 4);
  CHECK(wf_scene_node_offset(s, 2) == 9);
  CHECK(wf_scene_node_offset(s, 3) == 309);
  float mn[3], mx[3];
  wf_scene_bounds(s, mn, mx);
  CHECK(mn[0] == -1 && mn[1] == -1 && mn[2] == -0.25f * 299);
  CHECK(mx[0] == 149 && mx[1] == 3 && mx[2] == 1);
  float frame[3 * 309];
  wf_scene_reference_frame(s, frame);
  CHECK(frame[3 * 4 + 0] == -1 && frame[3 * 8 + 2] == 0.5f && frame[3 * 9 + 1] == 0);

  /* Rejected nodes leave the scene unchanged. */
  const float p3[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t bad_idx[3] = {0, 1, 3};
  CHECK(wf_scene_add_node(s, "x", 3, p3, 1, NULL, bad_idx) == WF_ERR_BAD_ARG);
  const uint32_t two_start[2] = {0, 2};
  const uint32_t ok_idx[3] = {0, 1, 2};
  CHECK(wf_scene_add_node(s, "x", 3, p3, 1, two_start, ok_idx) == WF_ERR_BAD_ARG);
  float pnan[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  pnan[4] = NAN;
  CHECK(wf_scene_add_node(s, "x", 3, pnan, 1, NULL, ok_idx) == WF_ERR_BAD_ARG);
  CHECK(wf_scene_add_node(s, "x", WF_MAX_VERTICES, p3, 0, NULL, NULL) == WF_ERR_BAD_ARG);
  CHECK(s->num_nodes == 3 && s->num_vertices == 309);

  /* Long names are truncated. */
  char longname[100];
  memset(longname, 'n', sizeof(longname) - 1);
  longname[99] = '\0';
  CHECK_OK(wf_scene_add_node(s, longname, 3, p3, 1, NULL, ok_idx));
  CHECK(strlen(s->nodes[3].name) == WF_NAME_MAX - 1);
  wf_scene_free(s);
  wf_scene_free(NULL);
}

/* Every truncated prefix fails with WF_ERR_CORRUPT and *out NULL. */
static int bad_prefixes(const uint8_t *buf, size_t size)
{
  int bad = 0;
  for (size_t n = 0; n < size; n++) {
    WfScene *q = (WfScene *)1;
    int rc = wf_scene_parse(buf, n, &q);
    if (rc != WF_ERR_CORRUPT || q != NULL) {
      if (!bad)
        fprintf(stderr, "prefix %zu of %zu: rc %d\n", n, size, rc);
      bad++;
      if (rc == WF_OK)
        wf_scene_free(q);
    }
  }
  return bad;
}

/* serialize -> parse -> equal scene -> serialize again to the same bytes;
 * the checksum is the CRC of those bytes. Returns the model size. */
static size_t check_v2_round_trip(const WfScene *s, const char *what)
{
  size_t size = wf_scene_serialized_size(s);
  uint8_t *buf = malloc(size + 1), *again = malloc(size + 1);
  size_t written = 0;
  CHECK_MSG(size >= 5 && buf && again, "%s: size %zu", what, size);
  CHECK(wf_scene_serialize(s, buf, size - 1, &written) == WF_ERR_BUFFER_TOO_SMALL);
  CHECK_OK(wf_scene_serialize(s, buf, size, &written));
  CHECK(written == size);
  CHECK(memcmp(buf, "WFM\x02", 4) == 0);
  CHECK(wf_scene_checksum(s) == wf_crc32(0, buf, size));
  WfScene *p = NULL;
  CHECK_OK(wf_scene_parse(buf, size, &p));
  CHECK_MSG(p && scenes_equal(s, p), "%s: parsed scene differs", what);
  if (p) {
    CHECK_OK(wf_scene_serialize(p, again, size, &written));
    CHECK(written == size && memcmp(again, buf, size) == 0);
    wf_scene_free(p);
  }
  free(buf);
  free(again);
  return size;
}

static void test_round_trip(void)
{
  WfScene *s = make_scene();
  size_t size = check_v2_round_trip(s, "make_scene");
  uint8_t *buf = malloc(size + 1);
  size_t written = 0;
  CHECK_OK(wf_scene_serialize(s, buf, size, &written));
  CHECK(bad_prefixes(buf, size) == 0);

  WfScene *p = NULL;
  /* Trailing byte. */
  buf[size] = 0;
  CHECK(wf_scene_parse(buf, size + 1, &p) == WF_ERR_CORRUPT && p == NULL);
  /* Unknown versions. */
  buf[3] = 3;
  CHECK(wf_scene_parse(buf, size, &p) == WF_ERR_VERSION && p == NULL);
  buf[3] = 0;
  CHECK(wf_scene_parse(buf, size, &p) == WF_ERR_VERSION && p == NULL);
  buf[3] = 2;
  buf[0] = 'X';
  CHECK(wf_scene_parse(buf, size, &p) == WF_ERR_CORRUPT && p == NULL);
  free(buf);

  /* Empty scene: magic and a node count, no body. */
  WfScene *e = wf_scene_new();
  uint8_t eb[8];
  CHECK_OK(wf_scene_serialize(e, eb, sizeof(eb), &written));
  CHECK(written == 5 && memcmp(eb, "WFM\x02\x00", 5) == 0);
  CHECK_OK(wf_scene_parse(eb, written, &p));
  CHECK(p && p->num_nodes == 0);
  wf_scene_free(p);
  /* Nodes without vertices: headers only, still no body. */
  CHECK_OK(wf_scene_add_node(e, "empty", 0, NULL, 0, NULL, NULL));
  CHECK_OK(wf_scene_add_node(e, NULL, 0, NULL, 0, NULL, NULL));
  /* 5 + "empty": 1 + 5 + 3 counts and flags + "node1": 1 + 5 + 3 */
  CHECK(check_v2_round_trip(e, "empty nodes") == 5 + 9 + 9);
  wf_scene_free(e);
  wf_scene_free(s);
}

/* The version 1 model still parses, to the same scene, and re-serialises
 * as version 2. */
static void test_v1(void)
{
  WfScene *s = make_scene();
  size_t size = write_v1(s, NULL);
  /* header 4 + count 1; Skin: 1+4 +1 +48 +1+1 +6; UpperLip: 1+8 +1 +60 +1+1 +2 +7;
   * node2: 1+5 +2 +3600 +2+1 +298*3*2 */
  CHECK_MSG(size == 5 + 62 + 81 + 3611 + 1788, "size %zu", size);
  uint8_t *buf = malloc(size + 1);
  CHECK(write_v1(s, buf) == size);
  WfScene *p = NULL;
  CHECK_OK(wf_scene_parse(buf, size, &p));
  CHECK(p && scenes_equal(s, p));
  if (p) {
    CHECK(wf_scene_checksum(p) == wf_scene_checksum(s));
    size_t n2 = wf_scene_serialized_size(p), w = 0;
    uint8_t *v2 = malloc(n2), *orig2 = malloc(n2);
    CHECK_OK(wf_scene_serialize(p, v2, n2, &w));
    CHECK_OK(wf_scene_serialize(s, orig2, n2, &w));
    CHECK(w == n2 && memcmp(v2, orig2, n2) == 0 && v2[3] == 2);
    CHECK_MSG(n2 < size / 2, "v2 %zu bytes vs v1 %zu", n2, size);
    free(v2);
    free(orig2);
  }
  wf_scene_free(p);
  CHECK(bad_prefixes(buf, size) == 0);
  buf[size] = 0;
  CHECK(wf_scene_parse(buf, size + 1, &p) == WF_ERR_CORRUPT && p == NULL);
  free(buf);
  const uint8_t empty_v1[5] = {'W', 'F', 'M', 1, 0};
  CHECK_OK(wf_scene_parse(empty_v1, 5, &p));
  CHECK(p && p->num_nodes == 0);
  wf_scene_free(p);
  wf_scene_free(s);
}

/* Floats the integer prediction must carry exactly: signed zeros,
 * subnormals, the largest finite values, sign changes between neighbours;
 * polygons of many sizes, repeated indices, vertices used out of order or
 * not at all, a vertex in many faces. */
static void test_v2_exact(void)
{
  uint64_t x = 0x0123456789ABCDEFu;
  const float special[] = {0.0f,   -0.0f,   FLT_MIN, -FLT_MIN, FLT_MAX, -FLT_MAX,
                           1e-45f, -1e-45f, 1.0f,    -1.0f,    3.0e38f, -2.5e-39f};
  for (int round = 0; round < 20; round++) {
    WfScene *s = wf_scene_new();
    uint32_t nodes = 1 + round % 4;
    for (uint32_t n = 0; n < nodes; n++) {
      uint32_t nv = (uint32_t)(wfrng_next(&x) % 300u) + (n == 1 ? 0u : 1u);
      if (n == 1 && round % 2)
        nv = 0;
      float *pos = malloc((3u * nv + 1u) * sizeof(float));
      for (uint32_t k = 0; k < 3u * nv; k++) {
        uint64_t r = wfrng_next(&x);
        if (r % 7 == 0)
          pos[k] = special[(r >> 8) % (sizeof(special) / sizeof(special[0]))];
        else if (r % 7 == 1)
          pos[k] = (float)((int64_t)(r >> 20) % 2000001 - 1000000) * 1e-6f;
        else
          pos[k] = (float)(k / 3) * 0.01f + (float)((r >> 16) % 1000) * 1e-5f;
      }
      uint32_t nf = nv ? (uint32_t)(wfrng_next(&x) % (2u * nv + 1u)) : 0u;
      int poly = (round + (int)n) % 3 == 0;
      uint32_t *start = malloc((nf + 1u) * sizeof(uint32_t));
      uint32_t *idx = malloc((8u * nf + 1u) * sizeof(uint32_t));
      start[0] = 0;
      for (uint32_t f = 0; f < nf; f++) {
        uint32_t size = poly ? 3u + (uint32_t)(wfrng_next(&x) % 6u) : 3u;
        for (uint32_t k = 0; k < size; k++) {
          uint64_t r = wfrng_next(&x);
          uint32_t v;
          if (r % 5 == 0)
            v = 0; /* a hub */
          else if (r % 5 == 1 && f)
            v = idx[start[f] - 1u]; /* repeats */
          else
            v = (uint32_t)((f / 2u + (r >> 8) % 7u) % nv);
          idx[start[f] + k] = v;
        }
        start[f + 1u] = start[f] + size;
      }
      int rc =
          wf_scene_add_node(s, n == 2 ? NULL : "n", nv, pos, nf, poly ? start : NULL, idx);
      CHECK_OK(rc);
      free(pos);
      free(start);
      free(idx);
    }
    char what[32];
    snprintf(what, sizeof(what), "random scene %d", round);
    check_v2_round_trip(s, what);
    wf_scene_free(s);
  }
}

/* The shared meshes (when present): exact, and well under the v1 size. */
static void test_shared_meshes(void)
{
  const char *dir = wftest_data_dir();
  const char *names[3] = {"horse-gallop", "chickenCrossing", "pcow"};
  if (!dir)
    return;
  for (int i = 0; i < 3; i++) {
    char path[1024];
    snprintf(path, sizeof(path), "%s/%s/mesh.obj", dir, names[i]);
    FILE *f = fopen(path, "rb");
    if (!f)
      continue;
    fclose(f);
    WfScene *s = NULL;
    CHECK_OK(wf_mesh_read(path, &s));
    if (!s)
      continue;
    size_t v1 = write_v1(s, NULL);
    size_t v2 = check_v2_round_trip(s, names[i]);
    CHECK_MSG(v2 < v1 * 6 / 10, "%s: v2 %zu bytes, v1 %zu", names[i], v2, v1);
    wf_scene_free(s);
  }
}

/* One node "a", 3 vertices, one triangle, as version 1: 49 bytes; offsets
 * used below. */
static size_t small_model(uint8_t *buf)
{
  WfScene *s = wf_scene_new();
  const float p3[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t idx[3] = {0, 1, 2};
  CHECK_OK(wf_scene_add_node(s, "a", 3, p3, 1, NULL, idx));
  size_t n = write_v1(s, buf);
  wf_scene_free(s);
  return n;
}

static void expect_corrupt(const uint8_t *buf, size_t n, const char *what)
{
  WfScene *p = (WfScene *)1;
  int rc = wf_scene_parse(buf, n, &p);
  CHECK_MSG(rc == WF_ERR_CORRUPT && p == NULL, "%s: rc %d", what, rc);
  if (rc == WF_OK)
    wf_scene_free(p);
}

static void test_hostile(void)
{
  uint8_t b[64], h[64];
  size_t n = small_model(b);
  CHECK(n == 49);
  WfScene *p = NULL;
  CHECK_OK(wf_scene_parse(b, n, &p));
  wf_scene_free(p);

  memcpy(h, b, n);
  h[46 + 2] = 3; /* index == num_vertices */
  expect_corrupt(h, n, "bad index");

  memcpy(h, b, n);
  const float nan = NAN;
  memcpy(h + 8 + 4, &nan, 4);
  expect_corrupt(h, n, "NaN position");
  const float inf = INFINITY;
  memcpy(h + 8 + 4, &inf, 4);
  expect_corrupt(h, n, "Inf position");

  memcpy(h, b, n);
  h[45] = 0x03; /* unknown flag bit */
  expect_corrupt(h, n, "flags");

  memcpy(h, b, n);
  h[6] = 0; /* NUL inside the name */
  expect_corrupt(h, n, "name NUL");

  memcpy(h, b, n);
  h[5] = WF_NAME_MAX; /* name too long */
  expect_corrupt(h, n, "name length");

  memcpy(h, b, n);
  h[45] = 0; /* polygons: 1 size varint expected, then 3 + extra indices */
  expect_corrupt(h, n, "polygon flag without sizes");

  /* All triangles coded as polygons: not the canonical form. */
  memcpy(h, b, 45);
  const uint8_t as_poly[] = {0x00, 0x00, 0, 1, 2};
  memcpy(h + 45, as_poly, sizeof(as_poly));
  expect_corrupt(h, 45 + sizeof(as_poly), "triangles without the flag");

  /* 20 bytes claiming 4M vertices: fails on the byte count, fast. */
  const uint8_t big[20] = {'W', 'F', 'M', 1, 1, 0, 0x80, 0x80, 0x80, 0x02};
  expect_corrupt(big, sizeof(big), "4M vertices");
  const uint8_t huge[20] = {'W', 'F', 'M', 1, 1, 0, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F};
  expect_corrupt(huge, sizeof(huge), "2^32-1 vertices");
  /* Many nodes, few bytes. */
  const uint8_t many[12] = {'W', 'F', 'M', 1, 0xE8, 0x07};
  expect_corrupt(many, sizeof(many), "1000 nodes in 12 bytes");
  const uint8_t toomany[8] = {'W', 'F', 'M', 1, 0x81, 0x08};
  expect_corrupt(toomany, sizeof(toomany), "1025 nodes");
  /* Overlong varint for the node count (0 written in two bytes). */
  const uint8_t overlong[6] = {'W', 'F', 'M', 1, 0x80, 0x00};
  expect_corrupt(overlong, sizeof(overlong), "overlong varint");
  /* A face count larger than the bytes: 3 vertices, 2^31 faces. */
  memcpy(h, b, 44);
  const uint8_t faces[] = {0x80, 0x80, 0x80, 0x80, 0x08, 0x01, 0, 1, 2};
  memcpy(h + 44, faces, sizeof(faces));
  expect_corrupt(h, 44 + sizeof(faces), "2^31 faces");
  /* A polygon with a huge size varint. */
  memcpy(h, b, 45);
  const uint8_t poly[] = {0x00, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F, 0, 1, 2};
  memcpy(h + 45, poly, sizeof(poly));
  expect_corrupt(h, 45 + sizeof(poly), "huge polygon");

  WfScene *q = (WfScene *)1;
  CHECK(wf_scene_parse(NULL, 0, &q) == WF_ERR_CORRUPT && q == NULL);
}

/* Version 2 headers that lie about the body. */
static void test_hostile_v2(void)
{
  /* The small model as v2: "WFM" 2, 1 node, "a", 3 vertices, 1 face,
   * triangles, then the body. */
  WfScene *s = wf_scene_new();
  const float p3[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t idx[3] = {0, 1, 2};
  CHECK_OK(wf_scene_add_node(s, "a", 3, p3, 1, NULL, idx));
  uint8_t b[128], h[128];
  size_t n = 0;
  CHECK_OK(wf_scene_serialize(s, b, sizeof(b), &n));
  wf_scene_free(s);
  const uint8_t head[10] = {'W', 'F', 'M', 2, 1, 1, 'a', 3, 1, 1};
  CHECK(n > 10 && memcmp(b, head, 10) == 0);

  /* Unknown flag bits; polygon flag without an index count; polygons whose
   * index count is not above 3 per face (must use the flag); polygons with
   * 0 faces; faces without vertices. */
  memcpy(h, b, n);
  h[9] = 3;
  expect_corrupt(h, n, "v2 flags");
  memcpy(h, b, n);
  h[9] = 0;
  expect_corrupt(h, 10, "v2 polygons, no index count");
  const uint8_t tri_as_poly[] = {'W', 'F', 'M', 2, 1, 0, 3, 1, 0, 3, 0, 0, 0, 0};
  expect_corrupt(tri_as_poly, sizeof(tri_as_poly), "v2 triangles as polygons");
  const uint8_t poly0[] = {'W', 'F', 'M', 2, 1, 0, 3, 0, 0, 4, 0, 0, 0, 0};
  expect_corrupt(poly0, sizeof(poly0), "v2 polygons without faces");
  const uint8_t novert[] = {'W', 'F', 'M', 2, 1, 0, 0, 1, 1, 0, 0, 0, 0};
  expect_corrupt(novert, sizeof(novert), "v2 faces without vertices");
  /* Vertex-less scenes have no body: a byte after the headers is trailing. */
  const uint8_t empty_body[] = {'W', 'F', 'M', 2, 1, 0, 0, 0, 1, 0};
  expect_corrupt(empty_body, sizeof(empty_body), "v2 body without vertices");
  /* Counts the body cannot hold (at least 18 coded decisions per vertex,
   * at most 2048 per byte): rejected before anything is allocated. */
  const uint8_t big[20] = {'W', 'F', 'M', 2, 1, 0, 0x80, 0x80, 0x80, 0x02, 0, 1};
  expect_corrupt(big, sizeof(big), "v2 4M vertices in 20 bytes");
  const uint8_t faces[24] = {'W', 'F', 'M', 2, 1, 0, 3, 0x80, 0x80, 0x80, 0x04, 1};
  expect_corrupt(faces, sizeof(faces), "v2 8M faces in 24 bytes");
  const uint8_t many[12] = {'W', 'F', 'M', 2, 0xE8, 0x07};
  expect_corrupt(many, sizeof(many), "v2 1000 nodes in 12 bytes");
  const uint8_t toomany[8] = {'W', 'F', 'M', 2, 0x81, 0x08};
  expect_corrupt(toomany, sizeof(toomany), "v2 1025 nodes");
  /* Above the limits whatever the body. */
  const uint8_t over[12] = {'W', 'F', 'M', 2, 1, 0, 0x81, 0x80, 0x80, 0x02, 0, 1};
  expect_corrupt(over, sizeof(over), "v2 2^22+1 vertices");

  /* A body that decodes to the same values through other final bytes is
   * not the canonical one. */
  memcpy(h, b, n);
  h[n - 1] ^= 0x01;
  expect_corrupt(h, n, "v2 last byte changed");

  /* A large header over random bytes: the counts pass the byte check, the
   * body runs out; fails without crashing and within the declared counts. */
  size_t rn = 40000;
  uint8_t *r = malloc(rn);
  const uint8_t rhead[] = {'W', 'F', 'M', 2, 1, 0, 0x80, 0x80, 0x80, 0x02, 0, 1};
  memcpy(r, rhead, sizeof(rhead));
  uint64_t x = 0xDEADBEEFCAFEF00Du;
  for (size_t i = sizeof(rhead); i < rn; i++) {
    r[i] = (uint8_t)(wfrng_next(&x) >> 32);
  }
  expect_corrupt(r, rn, "v2 random body for 4M vertices");
  free(r);
}
static void test_container(void)
{
  WfScene *s = make_scene();
  size_t hs = wf_container_header_size(s);
  CHECK(hs == 17 + wf_scene_serialized_size(s));
  uint8_t *buf = malloc(hs + 64);
  size_t written = 0;
  CHECK(wf_container_write_header(s, 30.0, buf, hs - 1, &written) == WF_ERR_BUFFER_TOO_SMALL);
  CHECK(wf_container_write_header(s, NAN, buf, hs, &written) == WF_ERR_BAD_ARG);
  CHECK_OK(wf_container_write_header(s, 29.97, buf, hs, &written));
  CHECK(written == hs && memcmp(buf, "WFC1\x01", 5) == 0);
  /* Two records: 3 bytes and 1 byte. */
  uint8_t *r = buf + hs;
  const uint8_t rec[] = {3, 0, 0, 0, 0xAA, 0xBB, 0xCC, 1, 0, 0, 0, 0xDD};
  memcpy(r, rec, sizeof(rec));
  size_t total = hs + sizeof(rec);

  WfScene *p = NULL;
  double fps = 0;
  size_t used = 0;
  CHECK_OK(wf_container_read_header(buf, total, &p, &fps, &used));
  CHECK(p && scenes_equal(s, p));
  CHECK(fps == 29.97 && used == hs);
  wf_scene_free(p);

  const uint8_t *f;
  size_t fsize, rsize;
  CHECK_OK(wf_container_next_frame(buf + used, total - used, &f, &fsize, &rsize));
  CHECK(fsize == 3 && rsize == 7 && f[0] == 0xAA && f[2] == 0xCC);
  used += rsize;
  CHECK_OK(wf_container_next_frame(buf + used, total - used, &f, &fsize, &rsize));
  CHECK(fsize == 1 && rsize == 5 && f[0] == 0xDD);
  used += rsize;
  CHECK(used == total);
  for (size_t n = 0; n < 7; n++)
    CHECK(wf_container_next_frame(rec, n, &f, &fsize, &rsize) == WF_ERR_CORRUPT);
  const uint8_t zero[4] = {0};
  CHECK(wf_container_next_frame(zero, 4, &f, &fsize, &rsize) == WF_ERR_CORRUPT);

  /* Every truncated header fails. */
  int bad = 0;
  for (size_t n = 0; n < hs; n++) {
    p = (WfScene *)1;
    int rc = wf_container_read_header(buf, n, &p, &fps, &used);
    if (rc != WF_ERR_CORRUPT || p != NULL)
      bad++;
  }
  CHECK(bad == 0);
  buf[4] = 9;
  CHECK(wf_container_read_header(buf, total, &p, &fps, &used) == WF_ERR_VERSION);
  buf[4] = 1;
  buf[0] = 'X';
  CHECK(wf_container_read_header(buf, total, &p, &fps, &used) == WF_ERR_FORMAT);
  buf[0] = 'W';
  const double neg = -1.0;
  memcpy(buf + 5, &neg, 8);
  CHECK(wf_container_read_header(buf, total, &p, &fps, &used) == WF_ERR_CORRUPT && p == NULL);
  free(buf);
  wf_scene_free(s);
}

/* Random byte mutations of a valid model (fixed seed): the parser never
 * crashes, and whatever it accepts is the canonical serialisation of what it
 * parsed (v2: wf_scene_serialize's bytes; v1: the v1 writer's). */
static void mutate_and_parse(const uint8_t *orig, size_t size, int v1, uint64_t seed)
{
  uint8_t *buf = malloc(size), *again = malloc(size + 1);
  uint64_t x = seed;
  int accepted = 0, mismatched = 0;
  for (int it = 0; it < 3000; it++) {
    memcpy(buf, orig, size);
    int flips = 1 + it % 4;
    uint64_t r = 0;
    for (int k = 0; k < flips; k++) {
      r = wfrng_next(&x);
      /* Bias towards the headers, where counts live. */
      size_t at = (r >> 8) % (k == 0 && size > 160u ? 160u : size);
      buf[at] ^= (uint8_t)(1u << ((r >> 3) & 7u));
    }
    size_t n = size - ((r >> 40) % 3u == 0 ? (r >> 20) % 16u : 0u);
    WfScene *p = NULL;
    int rc = wf_scene_parse(buf, n, &p);
    if (rc == WF_OK) {
      accepted++;
      if (v1) {
        size_t m = write_v1(p, NULL);
        if (m != n || write_v1(p, again) != n || memcmp(again, buf, n))
          mismatched++;
      } else {
        size_t m = wf_scene_serialized_size(p), written = 0;
        if (m != n || wf_scene_serialize(p, again, size, &written) || memcmp(again, buf, n))
          mismatched++;
      }
      wf_scene_free(p);
    } else if (p != NULL || (rc != WF_ERR_CORRUPT && rc != WF_ERR_VERSION)) {
      mismatched++;
    }
  }
  CHECK_MSG(mismatched == 0, "v%d: %d of %d accepted mutations not canonical", v1 ? 1 : 2,
            mismatched, accepted);
  if (v1)
    CHECK(accepted > 0); /* flips inside float positions keep the model valid */
  free(buf);
  free(again);
}

static void test_mutations(void)
{
  WfScene *s = make_scene();
  size_t size = wf_scene_serialized_size(s), written;
  uint8_t *v2 = malloc(size);
  CHECK_OK(wf_scene_serialize(s, v2, size, &written));
  mutate_and_parse(v2, size, 0, 0x9E3779B97F4A7C15u);
  size_t n1 = write_v1(s, NULL);
  uint8_t *v1 = malloc(n1);
  write_v1(s, v1);
  mutate_and_parse(v1, n1, 1, 0x9E3779B97F4A7C15u);
  free(v1);
  free(v2);
  wf_scene_free(s);
}

/* Receiver limits: refused with WF_ERR_LIMIT at exactly one past each,
 * for both model versions; the rate and gap rules. */
static void test_limits(void)
{
  WfScene *s = make_scene();
  const uint32_t nv = s->num_vertices, ni = 6 + 7 + 3 * 298;
  size_t n2 = wf_scene_serialized_size(s), w = 0;
  uint8_t *buf = malloc(n2 + 16384);
  static uint8_t v1[65536];
  size_t n1 = write_v1(s, v1);
  CHECK_OK(wf_scene_serialize(s, buf, n2, &w));
  for (int ver = 0; ver < 2; ver++) {
    const uint8_t *m = ver ? v1 : buf;
    size_t size = ver ? n1 : n2;
    WfLimits l;
    WfScene *out = NULL;
    wf_limits_default(&l);
    CHECK_OK(wf_scene_parse_limited(m, size, &l, &out));
    CHECK(out && out->num_vertices == nv);
    wf_scene_free(out);
    l.max_vertices = nv;
    CHECK_OK(wf_scene_parse_limited(m, size, &l, &out));
    wf_scene_free(out);
    l.max_vertices = nv - 1;
    CHECK(wf_scene_parse_limited(m, size, &l, &out) == WF_ERR_LIMIT && !out);
    wf_limits_default(&l);
    l.max_face_indices = ni;
    CHECK_OK(wf_scene_parse_limited(m, size, &l, &out));
    wf_scene_free(out);
    l.max_face_indices = ni - 1;
    CHECK(wf_scene_parse_limited(m, size, &l, &out) == WF_ERR_LIMIT && !out);
    wf_limits_default(&l);
    l.max_model_bytes = (uint32_t)size;
    CHECK_OK(wf_scene_parse_limited(m, size, &l, &out));
    wf_scene_free(out);
    l.max_model_bytes = (uint32_t)size - 1;
    CHECK(wf_scene_parse_limited(m, size, &l, &out) == WF_ERR_LIMIT && !out);
    /* NULL limits: the format's only */
    CHECK_OK(wf_scene_parse_limited(m, size, NULL, &out));
    wf_scene_free(out);
  }
  /* a v2 header declaring 2^22 vertices in a few bytes: a limit, before
   * anything of that size is allocated or decoded */
  {
    uint8_t h[] = {'W', 'F', 'M', 2, 1, 0, 0x80, 0x80, 0x80, 0x02, 0, 1};
    WfLimits l;
    WfScene *out = NULL;
    wf_limits_default(&l);
    CHECK(wf_scene_parse_limited(h, sizeof(h), &l, &out) == WF_ERR_LIMIT);
  }
  WfLimits l;
  wf_limits_default(&l);
  CHECK(l.max_vertices == WF_LIMITS_DEFAULT_VERTICES && l.max_fps == 240);
  CHECK_OK(wf_limits_check_rate(&l, 240, 1));
  CHECK_OK(wf_limits_check_rate(&l, 240000, 1001));
  CHECK(wf_limits_check_rate(&l, 241, 1) == WF_ERR_LIMIT);
  CHECK(wf_limits_check_rate(&l, 0x7FFFFFFFu, 1) == WF_ERR_LIMIT);
  CHECK(wf_limits_check_rate(&l, 0, 1) == WF_ERR_BAD_ARG);
  CHECK_OK(wf_limits_check_rate(NULL, 0x7FFFFFFFu, 1));
  CHECK_OK(wf_limits_check_load(&l, 1u << 18, 16, 1));
  CHECK(wf_limits_check_load(&l, 1u << 18, 17, 1) == WF_ERR_LIMIT);
  CHECK_OK(wf_limits_check_load(&l, 17476, 240, 1));
  CHECK(wf_limits_check_load(&l, 17477, 240, 1) == WF_ERR_LIMIT);
  CHECK(wf_limits_check_load(&l, 10, 241, 1) == WF_ERR_LIMIT);
  CHECK_OK(wf_limits_check_load(NULL, 1u << 22, 0x7FFFFFFFu, 1));
  CHECK(wf_limits_gap_frames(&l, 30, 1) == 300);
  CHECK(wf_limits_gap_frames(&l, 240, 1) == 2400);
  CHECK(wf_limits_gap_frames(&l, 1, 3600) == 1);
  l.max_gap_ms = 0xFFFFFFFFu;
  CHECK(wf_limits_gap_frames(&l, 0x7FFFFFFFu, 1) ==
        (uint64_t)0xFFFFFFFFu * 0x7FFFFFFFu / 1000u);
  free(buf);
  wf_scene_free(s);
}

int main(void)
{
  test_crc();
  test_scene_basics();
  test_round_trip();
  test_v1();
  test_v2_exact();
  test_shared_meshes();
  test_hostile();
  test_hostile_v2();
  test_container();
  test_mutations();
  test_limits();
  return WFTEST_RESULT();
}
