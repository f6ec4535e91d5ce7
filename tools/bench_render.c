/* bench_render: frames per second of the wireframe rasteriser.
 *
 *   bench_render [mesh anim] [-s WxH] [-r runs] [-n frames] [-H] [-j]
 *
 * Loads a reference mesh and its animation (default: horse-gallop from the
 * shared data folder, $WF_DATA_DIR or the one next to the source tree), keeps
 * every frame in memory, then renders `frames` frames (cycling through the
 * animation, turning the camera by one degree per frame) `runs` times and
 * prints the median, min and max frames per second as a table, or as one
 * JSON object with -j; -H turns on hidden-line removal. Exits 77 when the default data is absent. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "toolutil.h"
#include "wfmeshio.h"
#include "wfraster.h"

#ifndef WF_DEFAULT_DATA_DIR
#define WF_DEFAULT_DATA_DIR "../shared/data"
#endif

static void usage(void)
{
  fprintf(stderr, "usage: bench_render [mesh anim] [-s WxH] [-r runs] "
                  "[-n frames] [-H] [-j]\n");
}

int main(int argc, char **argv)
{
  const char *mesh_path = NULL, *anim_path = NULL;
  char mesh_buf[4096], anim_buf[4096];
  int width = 640, height = 480, runs = 7, json = 0, hidden = 0;
  long frames_per_run = 480;
  int positional = 0;

  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "-s") && i + 1 < argc) {
      if (sscanf(argv[++i], "%dx%d", &width, &height) != 2) {
        usage();
        return 2;
      }
    } else if (!strcmp(argv[i], "-r") && i + 1 < argc) {
      runs = atoi(argv[++i]);
    } else if (!strcmp(argv[i], "-n") && i + 1 < argc) {
      frames_per_run = atol(argv[++i]);
    } else if (!strcmp(argv[i], "-H")) {
      hidden = 1;
    } else if (!strcmp(argv[i], "-j")) {
      json = 1;
    } else if (argv[i][0] == '-') {
      usage();
      return 2;
    } else if (positional == 0) {
      mesh_path = argv[i];
      positional++;
    } else if (positional == 1) {
      anim_path = argv[i];
      positional++;
    } else {
      usage();
      return 2;
    }
  }
  if (positional == 1 || runs < 1 || runs > 1000 || frames_per_run < 1) {
    usage();
    return 2;
  }
  if (!mesh_path) {
    const char *dir = getenv("WF_DATA_DIR");
    if (!dir || !*dir)
      dir = WF_DEFAULT_DATA_DIR;
    snprintf(mesh_buf, sizeof mesh_buf, "%s/horse-gallop/mesh.obj", dir);
    snprintf(anim_buf, sizeof anim_buf, "%s/horse-gallop/anim.pc2", dir);
    FILE *probe = fopen(mesh_buf, "rb");
    if (!probe) {
      fprintf(stderr, "bench_render: no default data at %s (%s); skipping\n", mesh_buf,
              strerror(errno));
      return 77;
    }
    fclose(probe);
    mesh_path = mesh_buf;
    anim_path = anim_buf;
  }

  WfSequenceSpec spec = {.mesh = mesh_path, .animation = anim_path};
  WfSequence seq;
  WfRaster *r = NULL;
  uint8_t *pixels = NULL;
  double *fps = NULL;
  int rc = 1, st;

  if ((st = wf_sequence_load(&spec, &seq, NULL, NULL)) != WF_OK) {
    fprintf(stderr, "bench_render: %s\n", wf_meshio_last_error());
    goto out;
  }
  const WfScene *scene = seq.scene;
  const float *frames = seq.frames;
  const uint32_t nframes = seq.num_frames;
  size_t floats = (size_t)scene->num_vertices * 3;
  if (nframes == 0) {
    fprintf(stderr, "bench_render: %s has no frames\n", anim_path);
    goto out;
  }
  pixels = malloc((size_t)width * height * 4);
  fps = malloc(sizeof(double) * (size_t)runs);
  if (!pixels || !fps) {
    fprintf(stderr, "bench_render: out of memory\n");
    goto out;
  }
  r = wf_raster_new(scene, width, height, &st);
  if (!r) {
    fprintf(stderr, "bench_render: %s\n", wf_strerror(st));
    goto out;
  }

  wf_raster_set_hidden_lines(r, hidden);

  /* Warm-up: one pass over the animation. */
  for (uint32_t k = 0; k < nframes; k++)
    wf_raster_draw(r, frames + floats * k, pixels, 4 * width, WF_RASTER_RGBA);

  size_t drawn = 0;
  for (int run = 0; run < runs; run++) {
    double t0 = wf_tool_wall_seconds();
    for (long f = 0; f < frames_per_run; f++) {
      wf_raster_set_camera(r, (double)(f % 360), 15.0, 1.0, 40.0);
      wf_raster_draw(r, frames + floats * (size_t)(f % nframes), pixels, 4 * width,
                     WF_RASTER_RGBA);
      drawn += wf_raster_drawn_edges(r);
    }
    double dt = wf_tool_wall_seconds() - t0;
    fps[run] = dt > 0 ? (double)frames_per_run / dt : 0.0;
  }
  double median = wf_tool_median(fps, (size_t)runs); /* sorts: fps[0] is the minimum */

  if (json) {
    printf("{\"mesh\": ");
    wf_tool_json_string(stdout, mesh_path);
    printf(", \"vertices\": %u, \"edges\": %zu, "
           "\"width\": %d, \"height\": %d, \"hidden_lines\": %d, \"runs\": %d, "
           "\"frames_per_run\": %ld, \"fps_median\": %.1f, \"fps_min\": %.1f, "
           "\"fps_max\": %.1f}\n",
           scene->num_vertices, wf_raster_num_edges(r), width, height, hidden, runs,
           frames_per_run, median, fps[0], fps[runs - 1]);
  } else {
    printf("mesh            %s\n", mesh_path);
    printf("vertices        %u\n", scene->num_vertices);
    printf("unique edges    %zu\n", wf_raster_num_edges(r));
    printf("frames          %u in the animation\n", nframes);
    printf("image           %dx%d RGBA%s\n", width, height,
           hidden ? ", hidden lines removed" : "");
    printf("runs            %d x %ld frames\n", runs, frames_per_run);
    printf("edges drawn     %.0f per frame\n",
           (double)drawn / ((double)runs * (double)frames_per_run));
    printf("fps median      %.1f\n", median);
    printf("fps min / max   %.1f / %.1f\n", fps[0], fps[runs - 1]);
  }
  rc = 0;

out:
  wf_raster_free(r);
  wf_sequence_clear(&seq);
  free(pixels);
  free(fps);
  return rc;
}
