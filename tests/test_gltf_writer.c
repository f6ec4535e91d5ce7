/* glTF 2.0 out (meshio/gltf_writer.c), read back through the project's own
 * glTF reader (meshio/assimp_io.cpp): a scene of three nodes (a quad, two
 * triangles, a name with a quote and a space) animated over 12 frames at
 * 25 fps is written as .gltf (+ .bin, in a folder with a space) and as .glb;
 * the read-back scene has the same node names and vertex counts, the reference
 * positions exactly, the frame count and rate, and every frame within float
 * rounding (the largest error is printed). Then the refusals: the 4 GiB limit
 * (lowered here, so nothing large is written) at open and at the frame that
 * crosses it, a name that is not .gltf/.glb, and an empty stream (the mesh
 * alone, read back as its rest pose). */
#include "meshio_private.h"
#include "wftest.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define FRAMES 12
#define FPS 25.0

static WfScene *make_scene(void)
{
  WfScene *s = wf_scene_new();
  const float quad[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  const uint32_t quad_start[] = {0, 4}, quad_idx[] = {0, 1, 2, 3};
  const float two[] = {2, 0, 0, 3, 0, 0, 3, 1, 0.5f, 2, 1, -0.5f, 2.5f, 2, 0};
  const uint32_t two_idx[] = {0, 1, 2, 0, 2, 3, 3, 2, 4};
  const float tri[] = {-1, -1, 1, -2, -1, 1, -1.5f, -2, 1};
  const uint32_t tri_idx[] = {0, 1, 2};
  CHECK_OK(wf_scene_add_node(s, "quad", 4, quad, 1, quad_start, quad_idx));
  CHECK_OK(wf_scene_add_node(s, "two", 5, two, 3, NULL, two_idx));
  CHECK_OK(wf_scene_add_node(s, "say \"hi\" there", 3, tri, 1, NULL, tri_idx));
  return s;
}

static void make_frame(const WfScene *s, uint32_t k, float *f)
{
  wf_scene_reference_frame(s, f);
  for (uint32_t i = 0; i < 3 * s->num_vertices; i++)
    f[i] += 0.37f * sinf(0.7f * (float)k + 1.3f * (float)i) + 0.01f * (float)k;
}

static int write_anim(const char *path, const WfScene *s, uint32_t frames)
{
  WfGltfWriter *w = NULL;
  float f[3 * 12];
  int rc = wf_gltf_writer_open(path, s, FPS, &w);
  for (uint32_t k = 0; !rc && k < frames; k++) {
    make_frame(s, k, f);
    rc = wf_gltf_writer_write(w, f);
  }
  int cs = wf_gltf_writer_close(w);
  return rc ? rc : cs;
}

static void check_read_back(const char *path, const WfScene *s, double *max_err)
{
  WfScene *r = NULL;
  CHECK_MSG(wf_mesh_read(path, &r) == WF_OK, "%s", wf_meshio_last_error());
  if (!r)
    return;
  CHECK(r->num_nodes == s->num_nodes && r->num_vertices == s->num_vertices);
  for (uint32_t n = 0; n < r->num_nodes && n < s->num_nodes; n++) {
    CHECK_MSG(!strcmp(r->nodes[n].name, s->nodes[n].name), "%s vs %s", r->nodes[n].name,
              s->nodes[n].name);
    CHECK(r->nodes[n].num_vertices == s->nodes[n].num_vertices);
  }
  float a[3 * 12], b[3 * 12];
  wf_scene_reference_frame(s, a);
  wf_scene_reference_frame(r, b);
  CHECK_MSG(!memcmp(a, b, 12u * s->num_vertices), "%s: reference positions differ", path);
  WfAnim *an = NULL;
  CHECK_OK(wf_anim_open(path, r, &an));
  if (an) {
    CHECK_MSG(wf_anim_num_frames(an) == FRAMES, "%s: %u frames", path, wf_anim_num_frames(an));
    CHECK_MSG(wf_anim_fps(an) == FPS, "%s: %g fps", path, wf_anim_fps(an));
    for (uint32_t k = 0; k < wf_anim_num_frames(an) && k < FRAMES; k++) {
      make_frame(s, k, a);
      CHECK_OK(wf_anim_read(an, k, b));
      for (uint32_t i = 0; i < 3 * s->num_vertices; i++) {
        double e = fabs((double)a[i] - b[i]);
        if (e > *max_err)
          *max_err = e;
        /* reference + (frame - reference) in float: a few ulps of the values */
        CHECK_MSG(e <= 4e-7 * (fabs(a[i]) + 4.0), "%s frame %u value %u: %.9g vs %.9g", path,
                  k, i, a[i], b[i]);
      }
    }
    wf_anim_close(an);
  }
  wf_scene_free(r);
}

int main(void)
{
  const char *t = getenv("TMPDIR");
  char dir[512], gltf[600], bin[600], glb[600], other[600];
  snprintf(dir, sizeof(dir), "%s/wf gltf out %d", t && *t ? t : "/tmp", (int)getpid());
  if (mkdir(dir, 0700)) {
    perror(dir);
    return 1;
  }
  snprintf(gltf, sizeof(gltf), "%s/anim #1.gltf", dir);
  snprintf(bin, sizeof(bin), "%s/anim__1.bin", dir);
  snprintf(glb, sizeof(glb), "%s/anim.GLB", dir);
  snprintf(other, sizeof(other), "%s/anim.usd", dir);
  WfScene *s = make_scene();
  double err_gltf = 0, err_glb = 0;

  CHECK_OK(write_anim(gltf, s, FRAMES));
  CHECK_MSG(access(bin, R_OK) == 0, "no %s", bin);
  check_read_back(gltf, s, &err_gltf);
  CHECK_OK(write_anim(glb, s, FRAMES));
  check_read_back(glb, s, &err_glb);
  printf("glTF out, read back: max position error %.3g (.gltf), %.3g (.glb) over %d frames\n",
         err_gltf, err_glb, FRAMES);

  /* the size limit: the model alone, then the frame that crosses it */
  uint64_t saved = wfio_gltf_max_bytes;
  WfGltfWriter *w = NULL;
  wfio_gltf_max_bytes = 1000;
  CHECK(wf_gltf_writer_open(glb, s, FPS, &w) == WF_MESHIO_ERR_FORMAT && !w);
  CHECK(strstr(wf_meshio_last_error(), "too large") != NULL);
  wfio_gltf_max_bytes = 20000;
  CHECK_OK(wf_gltf_writer_open(glb, s, FPS, &w));
  float f[3 * 12];
  int rc = WF_OK;
  uint32_t k = 0;
  for (; k < 100 && rc == WF_OK; k++) {
    make_frame(s, k, f);
    rc = wf_gltf_writer_write(w, f);
  }
  CHECK_MSG(rc == WF_MESHIO_ERR_FORMAT && k > 1 && k < 100, "rc %d after %u frames", rc, k);
  CHECK(strstr(wf_meshio_last_error(), "larger than glTF allows") != NULL);
  CHECK_OK(wf_gltf_writer_close(w)); /* the frames before the refused one */
  struct stat st;
  CHECK(stat(glb, &st) == 0 && (uint64_t)st.st_size <= 20000);
  WfAnim *an = NULL;
  CHECK_OK(wf_anim_open(glb, NULL, &an));
  CHECK(an && wf_anim_num_frames(an) == k - 1);
  wf_anim_close(an);
  wfio_gltf_max_bytes = saved;

  /* not a glTF name; no frames at all */
  w = NULL;
  CHECK(wf_gltf_writer_open(other, s, FPS, &w) == WF_ERR_UNSUPPORTED && !w);
  CHECK(access(other, F_OK) != 0);
  CHECK_OK(write_anim(glb, s, 0));
  WfScene *r = NULL;
  CHECK_OK(wf_mesh_read(glb, &r));
  CHECK(r && r->num_vertices == s->num_vertices);
  wf_scene_free(r);
  an = NULL;
  CHECK_OK(wf_anim_open(glb, NULL, &an));
  CHECK(an && wf_anim_num_frames(an) == 1);
  wf_anim_close(an);

  unlink(gltf);
  unlink(bin);
  unlink(glb);
  rmdir(dir);
  wf_scene_free(s);
  return WFTEST_RESULT();
}
