/* Frame file sequences as Blender writes them (meshio): any start number,
 * a gap refused naming the missing file, other spellings of a number
 * ignored, and the first frame as the mesh (wf_anim_mesh_path). */
#include "wfmeshio.h"
#include "wftest.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static WfScene *quad_scene(void)
{
  WfScene *s = wf_scene_new();
  const float p[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  const uint32_t idx[4] = {0, 1, 2, 3}, starts[2] = {0, 4};
  CHECK_OK(wf_scene_add_node(s, "quad", 4, p, 1, starts, idx));
  return s;
}

int main(void)
{
  CHECK(wftest_make_dir("wfseq") == 0);
  WfScene *s = quad_scene();

  /* Blender: walk_000010.obj .. walk_000014.obj */
  char pattern[512];
  snprintf(pattern, sizeof(pattern), "%s", wftest_path("walk_%06d.obj"));
  WfObjSeqWriter *w = NULL;
  CHECK_OK(wf_objseq_writer_open(pattern, s, 10, &w));
  float f[12];
  for (int k = 0; k < 5; k++) {
    wf_scene_reference_frame(s, f);
    f[2] = (float)k; /* z of vertex 0 = frame number */
    CHECK_OK(wf_objseq_writer_write(w, f));
  }
  wf_objseq_writer_close(w);
  /* another spelling of a number and an unrelated file: ignored */
  FILE *junk = fopen(wftest_path("walk_7.obj"), "w");
  fputs("v 0 0 0\n", junk);
  fclose(junk);
  junk = fopen(wftest_path("walk_000003.txt"), "w");
  fclose(junk);

  WfAnim *a = NULL;
  CHECK_OK(wf_anim_open(pattern, s, &a));
  CHECK(wf_anim_num_frames(a) == 5);
  for (uint32_t k = 0; k < 5 && a; k++) {
    CHECK_OK(wf_anim_read(a, k, f));
    CHECK_MSG(f[2] == (float)k, "frame %u shows file %g", k, f[2]);
  }
  wf_anim_close(a);

  /* the mesh is the first frame */
  char *mesh = NULL;
  CHECK_OK(wf_anim_mesh_path(pattern, &mesh));
  CHECK_MSG(mesh && strstr(mesh, "walk_000010.obj"), "%s", mesh ? mesh : "(null)");
  WfScene *m = NULL;
  if (mesh)
    CHECK_OK(wf_mesh_read(mesh, &m));
  CHECK(m && m->num_vertices == 4 && m->nodes[0].num_faces == 1);
  wf_scene_free(m);
  free(mesh);
  CHECK(wf_anim_mesh_path(wftest_path("cache.pc2"), &mesh) == WF_ERR_UNSUPPORTED &&
        mesh == NULL);
  CHECK(strstr(wf_meshio_last_error(), "mesh") != NULL);

  /* a gap: refused, naming the missing file */
  CHECK(remove(wftest_path("walk_000012.obj")) == 0);
  CHECK(wf_anim_open(pattern, s, &a) == WF_MESHIO_ERR_FORMAT && a == NULL);
  CHECK_MSG(strstr(wf_meshio_last_error(), "walk_000012.obj is missing") != NULL, "%s",
            wf_meshio_last_error());
  CHECK(wf_anim_mesh_path(pattern, &mesh) == WF_MESHIO_ERR_FORMAT);

  /* nothing matches */
  CHECK(wf_anim_open(wftest_path("run_%04d.obj"), s, &a) == WF_MESHIO_ERR_IO);
  CHECK(strstr(wf_meshio_last_error(), "no frame file") != NULL);

  wf_scene_free(s);
  if (!wftest_failures)
    CHECK(wftest_remove_dir() == 0);
  return WFTEST_RESULT();
}
