/* Hostile mesh files: the loaders refuse what they cannot represent (an
 * unparsed or non-finite coordinate, a face index out of range, a face of
 * fewer than 3 vertices, a face OpenMesh would drop or split) with the file,
 * the line where the format has lines, and the reason. Before: an OFF
 * coordinate "abc" loaded uninitialised stack bytes (OpenMesh leaves them),
 * OFF/PLY faces with bad indices were dropped with exit 0, and an OBJ line
 * "f" was ignored while "f " was refused. The files are written here. */
#include "wfmeshio.h"
#include "wftest.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct Case {
  const char *name; /* file name (its extension picks the reader) */
  const char *text;
  const char *needle; /* the message must name the file, line and reason */
} Case;

#define TRI_PLY_HEAD                                            \
  "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n" \
  "property float y\nproperty float z\nelement face 1\n"        \
  "property list uchar int vertex_indices\nend_header\n"

static const Case refused[] = {
    /* OFF */
    {"word.off", "OFF\n3 1 0\n0 0 0\n1 abc 0\n0 1 0\n3 0 1 2\n",
     ":4: vertex coordinate \"abc\""},
    {"suffix.off", "OFF\n3 1 0\n0 0 0\n1 2x 0\n0 1 0\n3 0 1 2\n",
     ":4: vertex coordinate \"2x\""},
    {"nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n",
     ":4: vertex coordinate \"nan\""},
    {"inf.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 inf 0\n3 0 1 2\n",
     ":5: vertex coordinate \"inf\""},
    {"huge.off", "OFF\n3 1 0\n0 0 0\n1e300 0 0\n0 1 0\n3 0 1 2\n", ":4: vertex coordinate"},
    {"short.off", "OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", ":4: a vertex needs 3"},
    {"index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
     ":6: face index 7 out of range"},
    {"negindex.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", ":6: face index -1"},
    {"twoface.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", ":6: face with 2 vertices"},
    {"emptyface.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n0\n", ":6: face with 0 vertices"},
    {"listshort.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n",
     ":6: face of 4 vertices lists 3"},
    {"truncated.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n", "3 vertices declared, 2 found"},
    {"counts.off", "OFF\nthree 1 0\n", ":2: bad vertex and face counts"},
    /* what OpenMesh reads uninitialised counts from (and reserves by them):
   * comments, counts on the OFF line; refused before it reads them */
    {"comment.off", "OFF\n# c\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", ":3: comments are not"},
    {"comment2.off", "OFF\n3 1 0\n0 0 0 # x\n1 0 0\n0 1 0\n3 0 1 2\n", ":3: comments are not"},
    {"inline.off", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", ":1: counts on the OFF line"},
    /* a repeated vertex: OpenMesh drops the face */
    {"repeat.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 1\n", "1 faces declared, 0 loaded"},
    /* PLY */
    {"word.ply", TRI_PLY_HEAD "0 0 0\n1 zz 0\n0 1 0\n3 0 1 2\n",
     ":11: vertex coordinate \"zz\""},
    {"nan.ply", TRI_PLY_HEAD "0 0 0\n1 0 0\n0 1 nan\n3 0 1 2\n",
     ":12: vertex coordinate \"nan\""},
    {"index.ply", TRI_PLY_HEAD "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
     ":13: face index 3 out of range"},
    {"twoface.ply", TRI_PLY_HEAD "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", ":13: face with 2 vertices"},
    {"truncated.ply", TRI_PLY_HEAD "0 0 0\n1 0 0\n", "3 vertex elements declared, 2 found"},
    /* broken PLY headers that made OpenMesh loop for ever, growing (found by
   * tools/wfcampaign, seeds 1136 and 1206) */
    {"noheader.ply", "ply\nformat ascii 1.0\nelement", ":3: bad PLY header line \"element\""},
    {"noformat.ply", "ply\nformat ascii ", ":2: bad PLY header line \"format\""},
    {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n",
     "the PLY header has no end_header"},
    {"badprop.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float\nend_header\n",
     ":4: bad PLY header line \"property\""},
    /* STL */
    {"word.stl",
     "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
     "vertex 0 one 0\nendloop\nendfacet\nendsolid t\n",
     ":6: vertex coordinate \"one\""},
    {"degenerate.stl",
     "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
     "vertex 1 0 0\nendloop\nendfacet\nendsolid t\n",
     "1 faces declared, 0 loaded"},
    /* OBJ (own reader) */
    {"f.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf\n", ":5: face with fewer than 3"},
    {"fspace.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf \n", ":5: face with fewer than 3"},
    {"fcr.obj", "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\nf\r\n",
     ":5: face with fewer than 3"},
    {"word.obj", "v 0 0 0\nv 1 abc 0\nv 0 1 0\nf 1 2 3\n", ":2: bad or non-finite vertex"},
    {"suffix.obj", "v 0 0 0\nv 1 0 0x\nv 0 1 0\nf 1 2 3\n", ":2: bad or non-finite vertex"},
    {"nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", ":2: bad or non-finite vertex"},
    {"index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
     "face index 4 beyond the 3 vertices"},
    {"zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", ":4: bad face vertex index"},
};

/* Files that stay valid (the checks must not refuse what loads right). */
static const Case accepted[] = {
    {"ok.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n", NULL},
    {"okcolor.off",
     "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n"
     "3 0 1 2 9 9 9\n",
     NULL},
    {"ok.ply", TRI_PLY_HEAD "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", NULL},
    {"ok.stl",
     "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
     "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n",
     NULL},
    {"ok.obj", "v 0 0 0 # c\nv 1 0 0 1.0\nv 0 1 0\nf 1 2 3\n", NULL},
};

static void test_refused(void)
{
  for (size_t i = 0; i < sizeof refused / sizeof refused[0]; i++) {
    const Case *c = &refused[i];
    const char *path = wftest_path(c->name);
    WfScene *s = (WfScene *)1;
    wftest_write_text(path, c->text);
    int rc = wf_mesh_read(path, &s);
    const char *msg = wf_meshio_last_error();
    CHECK_MSG(rc == WF_MESHIO_ERR_FORMAT && s == NULL, "%s: rc %d", c->name, rc);
    if (rc == WF_OK)
      wf_scene_free(s);
    CHECK_MSG(strstr(msg, c->name) != NULL, "%s: message \"%s\" lacks the file", c->name, msg);
    CHECK_MSG(strstr(msg, c->needle) != NULL, "%s: message \"%s\" lacks \"%s\"", c->name, msg,
              c->needle);
  }
}

static void test_accepted(void)
{
  for (size_t i = 0; i < sizeof accepted / sizeof accepted[0]; i++) {
    const Case *c = &accepted[i];
    const char *path = wftest_path(c->name);
    WfScene *s = NULL;
    wftest_write_text(path, c->text);
    int rc = wf_mesh_read(path, &s);
    CHECK_MSG(rc == WF_OK && s != NULL, "%s: rc %d: %s", c->name, rc, wf_meshio_last_error());
    if (s) {
      CHECK_MSG(s->num_vertices >= 3, "%s: %u vertices", c->name, s->num_vertices);
      float mn[3], mx[3];
      wf_scene_bounds(s, mn, mx);
      CHECK_MSG(mn[0] == 0.0f && mx[0] == 1.0f && mx[1] == 1.0f, "%s: bounds", c->name);
      wf_scene_free(s);
    }
  }
}

/* Frames read from mesh files go through the same checks. */
static void test_frame_files(void)
{
  WfScene *s = NULL;
  wftest_write_text(wftest_path("base.off"), "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  CHECK_OK(wf_mesh_read(wftest_path("base.off"), &s));
  wftest_write_text(wftest_path("seq0.off"), "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  wftest_write_text(wftest_path("seq1.off"), "OFF\n3 1 0\n0 0 0\n1 0 0\n0 x 0\n3 0 1 2\n");
  WfAnim *a = NULL;
  int rc = wf_anim_open(wftest_path("seq%d.off"), s, &a);
  if (rc == WF_OK) {
    float frame[9];
    CHECK_OK(wf_anim_read(a, 0, frame));
    rc = wf_anim_read(a, 1, frame);
    wf_anim_close(a);
  }
  CHECK_MSG(rc == WF_MESHIO_ERR_FORMAT && strstr(wf_meshio_last_error(), "seq1.off:5:"),
            "rc %d: %s", rc, wf_meshio_last_error());
  wf_scene_free(s);
}

int main(void)
{
  if (wftest_make_dir("wfmeshio-hostile") != 0)
    return 1;
  test_refused();
  test_accepted();
  test_frame_files();
  int rc = WFTEST_RESULT();
  if (rc == 0) {
    if (wftest_remove_dir() != 0)
      fprintf(stderr, "could not remove %s\n", wftest_dir());
  }
  return rc;
}
