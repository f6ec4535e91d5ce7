/* The shared horse-gallop sequence through the mesh and PC2 readers; skips
 * (77) without WF_DATA_DIR. */
#include "wfmeshio.h"
#include "wftest.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

int main(void)
{
  const char *d = wftest_data_dir();
  char mesh[1024], anim[1024];
  struct stat st;
  if (!d)
    return 77;
  snprintf(mesh, sizeof(mesh), "%s/horse-gallop/mesh.obj", d);
  snprintf(anim, sizeof(anim), "%s/horse-gallop/anim.pc2", d);
  if (stat(mesh, &st) != 0 || stat(anim, &st) != 0) {
    fprintf(stderr, "no %s: skipped\n", mesh);
    return 77;
  }

  WfScene *s = NULL;
  CHECK_OK(wf_mesh_read(mesh, &s));
  if (!s)
    return WFTEST_RESULT();
  CHECK_MSG(s->num_vertices == 8431, "%u vertices", s->num_vertices);
  uint32_t faces = 0;
  for (uint32_t n = 0; n < s->num_nodes; n++)
    faces += s->nodes[n].num_faces;
  CHECK_MSG(faces == 16843, "%u faces", faces);

  /* OpenMesh keeps the file's vertex order on this OBJ. */
  WfScene *om = NULL;
  CHECK_OK(wf_mesh_read_openmesh(mesh, &om));
  float *a = malloc(3u * 8431u * sizeof(float)), *b = malloc(3u * 8431u * sizeof(float));
  if (om && a && b && om->num_vertices == s->num_vertices) {
    wf_scene_reference_frame(s, a);
    wf_scene_reference_frame(om, b);
    CHECK(memcmp(a, b, 3u * 8431u * sizeof(float)) == 0);
    CHECK(om->nodes[0].num_faces == faces);
  } else {
    CHECK_MSG(0, "OpenMesh read %u vertices", om ? om->num_vertices : 0);
  }
  wf_scene_free(om);

  WfAnim *an = NULL;
  CHECK_OK(wf_anim_open(anim, s, &an));
  CHECK(wf_anim_num_frames(an) == 48 && wf_anim_num_vertices(an) == 8431);
  if (an && a && b) {
    /* Frame 1 of the cache is the mesh's own pose (README: frame 1 included). */
    CHECK_OK(wf_anim_read(an, 0, b));
    double maxd = 0;
    for (size_t i = 0; i < 3u * 8431u; i++)
      maxd = fmax(maxd, fabs((double)a[i] - (double)b[i]));
    CHECK_MSG(maxd < 1e-3, "frame 0 differs from the mesh by %g", maxd);
    CHECK_OK(wf_anim_read(an, 47, b));
    CHECK(wf_anim_read(an, 48, b) == WF_ERR_BAD_ARG);
  }
  wf_anim_close(an);
  free(a);
  free(b);
  wf_scene_free(s);

  /* The other two sequences: counts of README.md. */
  static const struct {
    const char *name;
    uint32_t v, f, frames;
  } seq[] = {
      {"chickenCrossing", 3030, 5664, 400},
      {"pcow", 2904, 5804, 204},
  };
  for (size_t i = 0; i < 2; i++) {
    snprintf(mesh, sizeof(mesh), "%s/%s/mesh.obj", d, seq[i].name);
    snprintf(anim, sizeof(anim), "%s/%s/anim.pc2", d, seq[i].name);
    if (stat(mesh, &st) != 0)
      continue;
    s = NULL;
    an = NULL;
    CHECK_OK(wf_mesh_read(mesh, &s));
    if (!s)
      continue;
    faces = 0;
    for (uint32_t n = 0; n < s->num_nodes; n++)
      faces += s->nodes[n].num_faces;
    CHECK_MSG(s->num_vertices == seq[i].v && faces == seq[i].f, "%s: %u vertices %u faces",
              seq[i].name, s->num_vertices, faces);
    CHECK_OK(wf_anim_open(anim, s, &an));
    CHECK_MSG(wf_anim_num_frames(an) == seq[i].frames, "%s: %u frames", seq[i].name,
              wf_anim_num_frames(an));
    wf_anim_close(an);
    wf_scene_free(s);
  }
  return WFTEST_RESULT();
}
