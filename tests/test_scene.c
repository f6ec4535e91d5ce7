/* Scene model serialisation, CRC-32 and the WFC container. */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <string.h>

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

static void test_round_trip(void)
{
  WfScene *s = make_scene();
  size_t size = wf_scene_serialized_size(s);
  uint8_t *buf = malloc(size + 1);
  size_t written = 0;
  CHECK(wf_scene_serialize(s, buf, size - 1, &written) == WF_ERR_BUFFER_TOO_SMALL);
  CHECK_OK(wf_scene_serialize(s, buf, size, &written));
  CHECK(written == size);
  /* header 4 + count 1; Skin: 1+4 +1 +48 +1+1 +6; UpperLip: 1+8 +1 +60 +1+1 +2 +7;
   * node2: 1+5 +2 +3600 +2+1 +298*3*2 */
  CHECK_MSG(size == 5 + 62 + 81 + 3611 + 1788, "size %zu", size);
  CHECK(memcmp(buf, "WFM\x01", 4) == 0);
  CHECK(wf_scene_checksum(s) == wf_crc32(0, buf, size));

  WfScene *p = NULL;
  CHECK_OK(wf_scene_parse(buf, size, &p));
  CHECK(p && scenes_equal(s, p));
  if (p) {
    uint8_t *again = malloc(size);
    CHECK_OK(wf_scene_serialize(p, again, size, &written));
    CHECK(written == size && memcmp(again, buf, size) == 0);
    CHECK(wf_scene_checksum(p) == wf_scene_checksum(s));
    free(again);
  }
  wf_scene_free(p);

  /* Every truncated prefix fails with WF_ERR_CORRUPT and *out NULL. */
  int bad = 0;
  for (size_t n = 0; n < size; n++) {
    WfScene *q = (WfScene *)1;
    int rc = wf_scene_parse(buf, n, &q);
    if (rc != WF_ERR_CORRUPT || q != NULL) {
      if (!bad)
        fprintf(stderr, "prefix %zu: rc %d\n", n, rc);
      bad++;
      if (rc == WF_OK)
        wf_scene_free(q);
    }
  }
  CHECK(bad == 0);

  /* Trailing byte. */
  buf[size] = 0;
  CHECK(wf_scene_parse(buf, size + 1, &p) == WF_ERR_CORRUPT && p == NULL);
  /* Unknown version. */
  buf[3] = 2;
  CHECK(wf_scene_parse(buf, size, &p) == WF_ERR_VERSION && p == NULL);
  buf[3] = 1;
  buf[0] = 'X';
  CHECK(wf_scene_parse(buf, size, &p) == WF_ERR_CORRUPT && p == NULL);
  free(buf);

  /* Empty scene round trip. */
  WfScene *e = wf_scene_new();
  uint8_t eb[8];
  CHECK_OK(wf_scene_serialize(e, eb, sizeof(eb), &written));
  CHECK(written == 5);
  CHECK_OK(wf_scene_parse(eb, written, &p));
  CHECK(p && p->num_nodes == 0);
  wf_scene_free(p);
  wf_scene_free(e);
  wf_scene_free(s);
}

/* One node "a", 3 vertices, one triangle: 49 bytes; offsets used below. */
static size_t small_model(uint8_t *buf)
{
  WfScene *s = wf_scene_new();
  const float p3[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t idx[3] = {0, 1, 2};
  CHECK_OK(wf_scene_add_node(s, "a", 3, p3, 1, NULL, idx));
  size_t n = 0;
  CHECK_OK(wf_scene_serialize(s, buf, 64, &n));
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
 * crashes, and whatever it accepts re-serialises to the same bytes. */
static void test_mutations(void)
{
  WfScene *s = make_scene();
  size_t size = wf_scene_serialized_size(s);
  uint8_t *orig = malloc(size), *buf = malloc(size), *again = malloc(size);
  size_t written;
  CHECK_OK(wf_scene_serialize(s, orig, size, &written));
  uint64_t x = 0x9E3779B97F4A7C15u;
  int accepted = 0, mismatched = 0;
  for (int it = 0; it < 3000; it++) {
    memcpy(buf, orig, size);
    int flips = 1 + it % 4;
    for (int k = 0; k < flips; k++) {
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
      /* Bias towards the headers, where counts live. */
      size_t at = (x >> 8) % (k == 0 ? 160u : size);
      buf[at] ^= (uint8_t)(1u << ((x >> 3) & 7u));
    }
    size_t n = size - ((x >> 40) % 3u == 0 ? (x >> 20) % 16u : 0u);
    WfScene *p = NULL;
    int rc = wf_scene_parse(buf, n, &p);
    if (rc == WF_OK) {
      accepted++;
      size_t m = wf_scene_serialized_size(p);
      if (m != n || wf_scene_serialize(p, again, size, &written) || memcmp(again, buf, n))
        mismatched++;
      wf_scene_free(p);
    } else if (p != NULL || (rc != WF_ERR_CORRUPT && rc != WF_ERR_VERSION)) {
      mismatched++;
    }
  }
  CHECK_MSG(mismatched == 0, "%d of %d accepted mutations not canonical", mismatched, accepted);
  CHECK(accepted > 0); /* flips inside float positions keep the model valid */
  free(orig);
  free(buf);
  free(again);
  wf_scene_free(s);
}

int main(void)
{
  test_crc();
  test_scene_basics();
  test_round_trip();
  test_hostile();
  test_container();
  test_mutations();
  return WFTEST_RESULT();
}
