/* Mesh and animation files: OBJ groups, OpenMesh formats, PC2, MDD, frame
 * patterns, writers. Files are written to a fresh temporary directory. */
#include "wfmeshio.h"
#include "wftest.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

static int msg_has(const char *needle)
{
  const char *m = wf_meshio_last_error();
  int ok = strstr(m, needle) != NULL;
  if (!ok)
    fprintf(stderr, "message \"%s\" lacks \"%s\"\n", m, needle);
  return ok;
}

static void test_obj_declaration_groups(void)
{
  /* Blender layout: each o block declares its vertices, then its faces. */
  wftest_write_text(wftest_path("decl.obj"), "# two objects\r\n"
                                             "mtllib x.mtl\n"
                                             "o Skin\n"
                                             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                             "vt 0 0\nvn 0 0 1\n"
                                             "f 1/1/1 2/1/1 3/1/1 4/1/1\n"
                                             "o Teeth\n"
                                             "v 5 5 5\nv 6 5 5\nv 5 6 5.5\n"
                                             "usemtl m\ns off\n"
                                             "f -3 -2//1 -1/1\n");
  WfScene *s = NULL;
  CHECK_OK(wf_mesh_read(wftest_path("decl.obj"), &s));
  CHECK(s && s->num_nodes == 2 && s->num_vertices == 7);
  if (s && s->num_nodes == 2) {
    CHECK(strcmp(s->nodes[0].name, "Skin") == 0 && strcmp(s->nodes[1].name, "Teeth") == 0);
    CHECK(s->nodes[0].num_vertices == 4 && s->nodes[0].num_faces == 1);
    CHECK(s->nodes[0].face_start[1] == 4 && s->nodes[0].face_index[3] == 3);
    CHECK(s->nodes[1].num_vertices == 3 && s->nodes[1].num_faces == 1);
    CHECK(s->nodes[1].face_index[0] == 0 && s->nodes[1].face_index[2] == 2);
    CHECK(s->nodes[1].positions[8] == 5.5f);
  }
  wf_scene_free(s);
}

static void test_obj_use_groups(void)
{
  /* All vertices first, then g blocks using contiguous ranges. */
  wftest_write_text(wftest_path("use.obj"), "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                            "v 2 0 0\nv 3 0 0\nv 3 1 0\n"
                                            "g left\nf 1 2 3\nf 1 3 4\n"
                                            "g right\nf 5//1 6//1 7//1\n");
  WfScene *s = NULL;
  CHECK_OK(wf_mesh_read(wftest_path("use.obj"), &s));
  CHECK(s && s->num_nodes == 2);
  if (s && s->num_nodes == 2) {
    CHECK(strcmp(s->nodes[0].name, "left") == 0 && s->nodes[0].num_vertices == 4);
    CHECK(s->nodes[0].num_faces == 2 && s->nodes[1].num_vertices == 3);
    CHECK(s->nodes[1].face_index[0] == 0 && s->nodes[1].face_index[2] == 2);
    CHECK(s->nodes[1].positions[0] == 2.0f);
  }
  wf_scene_free(s);

  /* Groups sharing a vertex fit no rule: one node named after the file. */
  wftest_write_text(wftest_path("shared.obj"), "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                               "g a\nf 1 2 3\ng b\nf 3 4 1\n");
  CHECK_OK(wf_mesh_read(wftest_path("shared.obj"), &s));
  CHECK(s && s->num_nodes == 1 && strcmp(s->nodes[0].name, "shared") == 0);
  CHECK(s && s->nodes[0].num_faces == 2 && s->nodes[0].face_index[4] == 3);
  wf_scene_free(s);

  /* One named group: the node takes its name. */
  wftest_write_text(wftest_path("one.obj"), "o Horse\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n");
  CHECK_OK(wf_mesh_read(wftest_path("one.obj"), &s));
  CHECK(s && s->num_nodes == 1 && strcmp(s->nodes[0].name, "Horse") == 0);
  wf_scene_free(s);
}

static void expect_fail(const char *path, int status, const char *needle)
{
  WfScene *s = (WfScene *)1;
  int rc = wf_mesh_read(path, &s);
  CHECK_MSG(rc == status && s == NULL, "%s: rc %d, want %d", path, rc, status);
  CHECK(msg_has(needle));
  if (rc == WF_OK)
    wf_scene_free(s);
}

static void test_obj_errors(void)
{
  wftest_write_text(wftest_path("two.obj"), "v 0 0 0\nv 1 0 0\nf 1 2\n");
  expect_fail(wftest_path("two.obj"), WF_MESHIO_ERR_FORMAT, "fewer than 3");
  wftest_write_text(wftest_path("range.obj"), "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 4\n");
  expect_fail(wftest_path("range.obj"), WF_MESHIO_ERR_FORMAT, "range.obj");
  wftest_write_text(wftest_path("neg.obj"), "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -1 -2 -4\n");
  expect_fail(wftest_path("neg.obj"), WF_MESHIO_ERR_FORMAT, "out of range");
  wftest_write_text(wftest_path("nan.obj"), "v 0 0 0\nv nan 0 0\nv 1 1 0\nf 1 2 3\n");
  expect_fail(wftest_path("nan.obj"), WF_MESHIO_ERR_FORMAT, "nan.obj:2");
  wftest_write_text(wftest_path("short.obj"), "v 0 0\n");
  expect_fail(wftest_path("short.obj"), WF_MESHIO_ERR_FORMAT, "short.obj:1");
  wftest_write_text(wftest_path("zero.obj"), "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n");
  expect_fail(wftest_path("zero.obj"), WF_MESHIO_ERR_FORMAT, "bad face");
  expect_fail(wftest_path("missing.obj"), WF_MESHIO_ERR_IO, "missing.obj");
  expect_fail(wftest_path("mesh.xyz"), WF_ERR_UNSUPPORTED, "unknown mesh format");
  wftest_write_text(wftest_path("bad.off"), "this is not an OFF file\n");
  expect_fail(wftest_path("bad.off"), WF_MESHIO_ERR_FORMAT, "bad.off");
}

static void test_openmesh_formats(void)
{
  wftest_write_text(wftest_path("quad.off"),
                    "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 2 0\n4 0 1 2 3\n3 3 2 4\n");
  WfScene *s = NULL;
  CHECK_OK(wf_mesh_read(wftest_path("quad.off"), &s));
  CHECK(s && s->num_nodes == 1 && s->num_vertices == 5 && s->nodes[0].num_faces == 2);
  if (s && s->num_vertices == 5) {
    CHECK(strcmp(s->nodes[0].name, "quad") == 0);
    CHECK(s->nodes[0].positions[13] == 2.0f);
    CHECK(s->nodes[0].face_start[1] == 4 && s->nodes[0].face_start[2] == 7);
  }
  wf_scene_free(s);

  wftest_write_text(
      wftest_path("tri.ply"),
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
      "end_header\n0 0 0\n1 0 0\n0 1 0\n0 0 3\n3 0 1 2\n3 0 2 3\n");
  CHECK_OK(wf_mesh_read(wftest_path("tri.ply"), &s));
  CHECK(s && s->num_vertices == 4 && s->nodes[0].num_faces == 2);
  if (s && s->num_vertices == 4)
    CHECK(s->nodes[0].positions[11] == 3.0f && s->nodes[0].face_index[5] == 3);
  wf_scene_free(s);

  /* OpenMesh on an OBJ agrees with the own reader (merged to one node). */
  WfScene *own = NULL, *om = NULL;
  CHECK_OK(wf_mesh_read(wftest_path("use.obj"), &own));
  CHECK_OK(wf_mesh_read_openmesh(wftest_path("use.obj"), &om));
  if (own && om) {
    CHECK(om->num_vertices == own->num_vertices && om->nodes[0].num_faces == 3);
    float a[21], b[21];
    wf_scene_reference_frame(own, a);
    wf_scene_reference_frame(om, b);
    CHECK(memcmp(a, b, sizeof(a)) == 0);
  }
  wf_scene_free(own);
  wf_scene_free(om);

  /* Several files, one node each, named after the files. */
  const char *paths[2] = {wftest_path("quad.off"), wftest_path("decl.obj")};
  CHECK_OK(wf_mesh_read_nodes(paths, 2, &s));
  CHECK(s && s->num_nodes == 2 && s->num_vertices == 12);
  if (s && s->num_nodes == 2) {
    CHECK(strcmp(s->nodes[0].name, "quad") == 0 && strcmp(s->nodes[1].name, "decl") == 0);
    CHECK(s->nodes[1].num_faces == 2 && s->nodes[1].face_index[5] == 5);
  }
  wf_scene_free(s);
  const char *bad[2] = {wftest_path("quad.off"), wftest_path("nope.off")};
  s = (WfScene *)1;
  CHECK(wf_mesh_read_nodes(bad, 2, &s) == WF_MESHIO_ERR_IO && s == NULL);
  CHECK(msg_has("nope.off"));
}

static void fill_frame(float *f, uint32_t nv, uint32_t k)
{
  for (uint32_t i = 0; i < 3 * nv; i++)
    f[i] = (float)i * 0.5f + (float)k * 0.125f - 1.0f / 3.0f;
}

static void test_pc2(void)
{
  WfScene *s = NULL;
  CHECK_OK(wf_mesh_read(wftest_path("decl.obj"), &s));
  if (!s)
    return;
  const uint32_t nv = s->num_vertices;
  float f[21], g[21];
  WfPc2Writer *w = NULL;
  CHECK_OK(wf_pc2_writer_open(wftest_path("a.pc2"), nv, &w));
  for (uint32_t k = 0; k < 3; k++) {
    fill_frame(f, nv, k);
    CHECK_OK(wf_pc2_writer_write(w, f));
  }
  CHECK_OK(wf_pc2_writer_close(w));
  CHECK(wf_pc2_writer_close(NULL) == WF_OK);

  WfAnim *a = NULL;
  CHECK_OK(wf_anim_open(wftest_path("a.pc2"), s, &a));
  CHECK(wf_anim_num_frames(a) == 3 && wf_anim_num_vertices(a) == nv && wf_anim_fps(a) == 0.0);
  for (uint32_t k = 3; k-- > 0;) { /* random access, backwards */
    fill_frame(f, nv, k);
    CHECK_OK(wf_anim_read(a, k, g));
    CHECK(memcmp(f, g, sizeof(f)) == 0);
  }
  CHECK(wf_anim_read(a, 3, g) == WF_ERR_BAD_ARG);
  wf_anim_close(a);
  wf_anim_close(NULL);

  /* Byte-level check of the header. */
  FILE *fp = fopen(wftest_path("a.pc2"), "rb");
  uint8_t h[32 + 21 * 4 * 3];
  CHECK(fp && fread(h, 1, sizeof(h), fp) == sizeof(h));
  if (fp)
    fclose(fp);
  CHECK(memcmp(h, "POINTCACHE2\0\1\0\0\0\7\0\0\0", 20) == 0 && h[28] == 3 && h[29] == 0);

  WfScene *other = NULL;
  CHECK_OK(wf_mesh_read(wftest_path("quad.off"), &other)); /* 5 vertices, not 7 */
  CHECK(wf_anim_open(wftest_path("a.pc2"), other, &a) == WF_ERR_MISMATCH && a == NULL);
  wf_scene_free(other);

  uint8_t bad[sizeof(h)];
  memcpy(bad, h, sizeof(h));
  bad[0] = 'X';
  wftest_write_bytes(wftest_path("magic.pc2"), bad, sizeof(bad));
  CHECK(wf_anim_open(wftest_path("magic.pc2"), s, &a) == WF_MESHIO_ERR_FORMAT &&
        msg_has("signature"));
  wftest_write_bytes(wftest_path("short.pc2"), h, sizeof(h) - 1);
  CHECK(wf_anim_open(wftest_path("short.pc2"), s, &a) == WF_MESHIO_ERR_FORMAT &&
        msg_has("truncated"));
  wftest_write_bytes(wftest_path("hdr.pc2"), h, 20);
  CHECK(wf_anim_open(wftest_path("hdr.pc2"), s, &a) == WF_MESHIO_ERR_FORMAT &&
        msg_has("hdr.pc2"));
  memcpy(bad, h, sizeof(h));
  bad[31] = 0x7F; /* 2^31 - ... samples, far beyond the file */
  wftest_write_bytes(wftest_path("huge.pc2"), bad, sizeof(bad));
  CHECK(wf_anim_open(wftest_path("huge.pc2"), s, &a) == WF_MESHIO_ERR_FORMAT);
  memcpy(bad, h, sizeof(h));
  const float nan = NAN;
  memcpy(bad + 32 + 4 * 22, &nan, 4); /* frame 1, vertex 0, y */
  wftest_write_bytes(wftest_path("nan.pc2"), bad, sizeof(bad));
  CHECK_OK(wf_anim_open(wftest_path("nan.pc2"), s, &a));
  CHECK(wf_anim_read(a, 0, g) == WF_OK);
  CHECK(wf_anim_read(a, 1, g) == WF_MESHIO_ERR_FORMAT && msg_has("not finite"));
  wf_anim_close(a);
  a = NULL;
  CHECK(wf_anim_open(wftest_path("none.pc2"), s, &a) == WF_MESHIO_ERR_IO && a == NULL);
  CHECK(wf_anim_open(wftest_path("x.abc"), s, &a) == WF_ERR_UNSUPPORTED);
  wf_scene_free(s);
}

static void put_be(uint8_t *p, uint32_t v)
{
  p[0] = (uint8_t)(v >> 24);
  p[1] = (uint8_t)(v >> 16);
  p[2] = (uint8_t)(v >> 8);
  p[3] = (uint8_t)v;
}

static void test_mdd(void)
{
  enum {
    NV = 7,
    NF = 3
  };
  uint8_t buf[8 + 4 * NF + NF * NV * 12];
  put_be(buf, NF);
  put_be(buf + 4, NV);
  for (uint32_t k = 0; k < NF; k++) {
    float t = (float)k / 30.0f;
    uint32_t u;
    memcpy(&u, &t, 4);
    put_be(buf + 8 + 4 * k, u);
  }
  float f[3 * NV];
  for (uint32_t k = 0; k < NF; k++) {
    fill_frame(f, NV, k);
    for (uint32_t i = 0; i < 3 * NV; i++) {
      uint32_t u;
      memcpy(&u, &f[i], 4);
      put_be(buf + 8 + 4 * NF + (k * 3 * NV + i) * 4, u);
    }
  }
  wftest_write_bytes(wftest_path("a.mdd"), buf, sizeof(buf));
  WfAnim *a = NULL;
  CHECK_OK(wf_anim_open(wftest_path("a.mdd"), NULL, &a));
  CHECK(wf_anim_num_frames(a) == NF && wf_anim_num_vertices(a) == NV);
  CHECK_MSG(wf_anim_fps(a) == 30.0, "fps %f", wf_anim_fps(a));
  float g[3 * NV];
  for (uint32_t k = 0; k < NF; k++) {
    fill_frame(f, NV, k);
    CHECK_OK(wf_anim_read(a, k, g));
    CHECK(memcmp(f, g, sizeof(f)) == 0);
  }
  wf_anim_close(a);
  wftest_write_bytes(wftest_path("short.mdd"), buf, sizeof(buf) - 4);
  CHECK(wf_anim_open(wftest_path("short.mdd"), NULL, &a) == WF_MESHIO_ERR_FORMAT &&
        msg_has("short.mdd"));
  wftest_write_bytes(wftest_path("long.mdd"), buf,
                     sizeof(buf)); /* fine, then one byte extra */
  FILE *fp = fopen(wftest_path("long.mdd"), "ab");
  if (fp) {
    fputc(0, fp);
    fclose(fp);
  }
  CHECK(wf_anim_open(wftest_path("long.mdd"), NULL, &a) == WF_MESHIO_ERR_FORMAT &&
        msg_has("after"));
  put_be(buf + 4, 0x7FFFFFFF);
  wftest_write_bytes(wftest_path("pts.mdd"), buf, sizeof(buf));
  CHECK(wf_anim_open(wftest_path("pts.mdd"), NULL, &a) == WF_MESHIO_ERR_FORMAT);
  put_be(buf + 4, NV);
  put_be(buf, 0x7FFFFFFF);
  wftest_write_bytes(wftest_path("frames.mdd"), buf, sizeof(buf));
  CHECK(wf_anim_open(wftest_path("frames.mdd"), NULL, &a) == WF_MESHIO_ERR_FORMAT);
  wftest_write_bytes(wftest_path("tiny.mdd"), buf, 5);
  CHECK(wf_anim_open(wftest_path("tiny.mdd"), NULL, &a) == WF_MESHIO_ERR_FORMAT && a == NULL);
}

static void test_obj_sequence(void)
{
  WfScene *s = NULL;
  CHECK_OK(wf_mesh_read(wftest_path("decl.obj"), &s));
  if (!s)
    return;
  const uint32_t nv = s->num_vertices;
  WfObjSeqWriter *w = NULL;
  CHECK_OK(wf_objseq_writer_open(wftest_path("seq_%03d.obj"), s, 1, &w));
  float f[21], g[21];
  for (uint32_t k = 0; k < 4; k++) {
    fill_frame(f, nv, k);
    CHECK_OK(wf_objseq_writer_write(w, f));
  }
  wf_objseq_writer_close(w);
  wf_objseq_writer_close(NULL);
  CHECK(access(wftest_path("seq_001.obj"), F_OK) == 0 &&
        access(wftest_path("seq_000.obj"), F_OK) != 0);

  /* A written frame reads back as the same node table. */
  WfScene *back = NULL;
  CHECK_OK(wf_mesh_read(wftest_path("seq_002.obj"), &back));
  CHECK(back && back->num_nodes == 2 && strcmp(back->nodes[1].name, "Teeth") == 0);
  if (back && back->num_nodes == 2) {
    CHECK(back->nodes[0].num_faces == 1 && back->nodes[0].face_start[1] == 4);
    CHECK(memcmp(back->nodes[1].face_index, s->nodes[1].face_index, 12) == 0);
    wf_scene_reference_frame(back, g);
    fill_frame(f, nv, 1);
    CHECK(memcmp(f, g, sizeof(f)) == 0);
  }
  wf_scene_free(back);

  WfAnim *a = NULL;
  CHECK_OK(wf_anim_open(wftest_path("seq_%03d.obj"), s, &a));
  CHECK(wf_anim_num_frames(a) == 4 && wf_anim_num_vertices(a) == nv);
  for (uint32_t k = 0; k < 4; k++) {
    fill_frame(f, nv, k);
    CHECK_OK(wf_anim_read(a, k, g));
    CHECK(memcmp(f, g, sizeof(f)) == 0);
  }
  wf_anim_close(a);

  WfScene *other = NULL;
  CHECK_OK(wf_mesh_read(wftest_path("quad.off"), &other)); /* 5 vertices, not 7 */
  CHECK(wf_anim_open(wftest_path("seq_%03d.obj"), other, &a) == WF_ERR_MISMATCH && a == NULL);
  wf_scene_free(other);
  CHECK(wf_anim_open(wftest_path("seq_%03d_%d.obj"), s, &a) == WF_ERR_BAD_ARG &&
        msg_has("one"));
  CHECK(wf_anim_open(wftest_path("seq_%s.obj"), s, &a) == WF_ERR_BAD_ARG);
  CHECK(wf_anim_open(wftest_path("nothing_%d.obj"), s, &a) == WF_MESHIO_ERR_IO &&
        msg_has("no frame file"));
  CHECK(wf_objseq_writer_open(wftest_path("x_%n.obj"), s, 0, &w) == WF_ERR_BAD_ARG &&
        w == NULL);

  /* A frame file that loses a vertex fails at read time. */
  wftest_write_text(wftest_path("seq_003.obj"), "v 0 0 0\n");
  CHECK_OK(wf_anim_open(wftest_path("seq_%03d.obj"), s, &a));
  CHECK(wf_anim_read(a, 2, g) == WF_MESHIO_ERR_FORMAT && msg_has("seq_003.obj"));
  CHECK_OK(wf_anim_read(a, 3, g));
  wf_anim_close(a);

  /* Per-frame OFF files through OpenMesh, numbered from 0, literal %%. */
  wftest_write_text(wftest_path("p%0.off"), "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  wftest_write_text(wftest_path("p%1.off"), "OFF\n3 1 0\n0 0 1\n1 0 1\n0 1 1\n3 0 1 2\n");
  CHECK_OK(wf_anim_open(wftest_path("p%%%d.off"), NULL, &a));
  CHECK(wf_anim_num_frames(a) == 2 && wf_anim_num_vertices(a) == 3);
  CHECK_OK(wf_anim_read(a, 1, g));
  CHECK(g[2] == 1.0f && g[3] == 1.0f && g[8] == 1.0f);
  wf_anim_close(a);
  wf_scene_free(s);
}

int main(void)
{
  if (wftest_make_dir("wfmeshio") != 0)
    return 1;
  test_obj_declaration_groups();
  test_obj_use_groups();
  test_obj_errors();
  test_openmesh_formats();
  test_pc2();
  test_mdd();
  test_obj_sequence();
  int rc = WFTEST_RESULT();
  if (rc == 0) {
    if (wftest_remove_dir() != 0)
      fprintf(stderr, "could not remove %s\n", wftest_dir());
  } else {
    fprintf(stderr, "files kept in %s\n", wftest_dir());
  }
  return rc;
}
