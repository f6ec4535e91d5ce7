/*
 * bench_setup: what a stream pays once, before its first frame.
 *
 *   bench_setup [--mesh mesh.obj] [--runs N]
 *
 * For a one-triangle model (the size of a small config packet), the
 * synthetic sphere of 8452 vertices and, with --mesh, the given mesh:
 * wf_scene_parse of the serialised model, wf_scene_checksum,
 * wf_encoder_new (default parameters) and wf_decoder_new, each the median
 * of N runs (default 15) in thread CPU time. One line per model.
 */
#include "toolutil.h"
#include "wfmeshio.h"
#include "wireframe.h"
#include "wf_sim.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Calls per timed run for the small model: a single call is below the
 * clock's resolution. */
#define SMALL_REPEAT 200u

static int bench(const char *label, const WfScene *scene, int runs)
{
  size_t size = wf_scene_serialized_size(scene), written = 0;
  uint8_t *model = size ? malloc(size) : NULL;
  double *t = calloc(4u * (size_t)runs, sizeof(double));
  int st = WF_ERR_NOMEM;
  if (!model || !t || (st = wf_scene_serialize(scene, model, size, &written)) != WF_OK)
    goto done;
  const unsigned repeat = scene->num_vertices < 100u ? SMALL_REPEAT : 1u;
  for (int r = 0; r < runs && st == WF_OK; r++) {
    double t0 = wf_tool_cpu_seconds();
    for (unsigned i = 0; i < repeat && st == WF_OK; i++) {
      WfScene *parsed = NULL;
      st = wf_scene_parse(model, written, &parsed);
      wf_scene_free(parsed);
    }
    double t1 = wf_tool_cpu_seconds();
    volatile uint32_t crc = 0;
    for (unsigned i = 0; i < repeat; i++)
      crc ^= wf_scene_checksum(scene);
    double t2 = wf_tool_cpu_seconds();
    for (unsigned i = 0; i < repeat && st == WF_OK; i++) {
      WfEncoder *enc = wf_encoder_new(scene, NULL, &st);
      wf_encoder_free(enc);
    }
    double t3 = wf_tool_cpu_seconds();
    for (unsigned i = 0; i < repeat && st == WF_OK; i++) {
      WfDecoder *dec = wf_decoder_new(scene, &st);
      wf_decoder_free(dec);
    }
    double t4 = wf_tool_cpu_seconds();
    t[r] = (t1 - t0) / repeat;
    t[runs + r] = (t2 - t1) / repeat;
    t[2 * runs + r] = (t3 - t2) / repeat;
    t[3 * runs + r] = (t4 - t3) / repeat;
  }
  if (st == WF_OK)
    printf("%-10s %7u vertices, model %7zu bytes: parse %.4f, checksum %.4f, "
           "encoder_new %.4f, decoder_new %.4f ms (median of %d, thread CPU)\n",
           label, scene->num_vertices, written, 1e3 * wf_tool_median(t, (size_t)runs),
           1e3 * wf_tool_median(t + runs, (size_t)runs),
           1e3 * wf_tool_median(t + 2 * runs, (size_t)runs),
           1e3 * wf_tool_median(t + 3 * runs, (size_t)runs), runs);
done:
  if (st != WF_OK)
    fprintf(stderr, "bench_setup: %s: %s\n", label, wf_strerror(st));
  free(t);
  free(model);
  return st;
}

int main(int argc, char **argv)
{
  const char *mesh = NULL;
  int runs = 15;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--mesh") && i + 1 < argc) {
      mesh = argv[++i];
    } else if (!strcmp(argv[i], "--runs") && i + 1 < argc) {
      runs = atoi(argv[++i]);
      if (runs < 1 || runs > 1000) {
        fprintf(stderr, "bench_setup: --runs takes 1..1000\n");
        return 2;
      }
    } else {
      fprintf(stderr, "usage: bench_setup [--mesh mesh.obj] [--runs N]\n");
      return 2;
    }
  }
  int failed = 0;

  WfScene *tri = wf_scene_new();
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t face[3] = {0, 1, 2};
  if (!tri || wf_scene_add_node(tri, "triangle", 3, pos, 1, NULL, face) != WF_OK)
    failed = 1;
  else
    failed |= bench("triangle", tri, runs) != WF_OK;
  wf_scene_free(tri);

  int st;
  WfSynth *sphere = wf_synth_new(WF_PATTERN_SPHERE, 8431, 1, 30.0, &st);
  if (!sphere)
    failed = 1;
  else
    failed |= bench("sphere", wf_synth_scene(sphere), runs) != WF_OK;
  wf_synth_free(sphere);

  if (mesh) {
    WfScene *scene = NULL;
    if (wf_mesh_read(mesh, &scene) != 0) {
      fprintf(stderr, "bench_setup: %s: %s\n", mesh, wf_meshio_last_error());
      failed = 1;
    } else {
      failed |= bench("mesh", scene, runs) != WF_OK;
    }
    wf_scene_free(scene);
  }
  return failed;
}
