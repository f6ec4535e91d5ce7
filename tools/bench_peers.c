/*
 * bench_peers: the meshoptimizer peer for the rate-distortion and speed
 * tables (tools/bench_rd.py --peers), measured on the same frames as
 * `wfcodec bench`.
 *
 *   bench_peers --mesh mesh.obj --animation anim.pc2 --bits B [--runs N]
 *
 * Each frame is quantised on a B-bit grid per axis over the sequence's
 * bounding box, the first frame coded as is and every later one as the
 * difference from the previous quantised frame (wrapping 16-bit deltas, a
 * lossless temporal prediction), by meshopt_encodeVertexBuffer (8-byte
 * vertices: x, y, z, 0) and then zstd level 19. One JSON line: bits per
 * vertex per frame with and without zstd (frames only; the 24-byte
 * bounding box not counted), the KG error of the decoded frames
 * (wf_metrics), and encode/decode M samples/s (thread CPU time, median).
 */
#include <errno.h>
#include <math.h>
#include <meshoptimizer.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zstd.h>

#include "toolutil.h"
#include "wfmeshio.h"
#include "wireframe.h"

int main(int argc, char **argv)
{
  const char *mesh = NULL, *anim_path = NULL;
  unsigned bits = 12;
  int runs = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!strcmp(argv[i], "--mesh"))
      mesh = argv[i + 1];
    else if (!strcmp(argv[i], "--animation"))
      anim_path = argv[i + 1];
    else if (!strcmp(argv[i], "--bits"))
      bits = (unsigned)atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--runs"))
      runs = atoi(argv[i + 1]);
  }
  if (!mesh || !anim_path || bits < 2 || bits > 16 || runs < 1) {
    fprintf(stderr,
            "usage: bench_peers --mesh FILE --animation FILE --bits 2..16 [--runs N]\n");
    return 2;
  }
  WfSequenceSpec spec = {.mesh = mesh, .animation = anim_path};
  WfSequence seq;
  if (wf_sequence_load(&spec, &seq, NULL, NULL)) {
    fprintf(stderr, "bench_peers: %s\n", wf_meshio_last_error());
    return 1;
  }
  const WfScene *scene = seq.scene;
  const float *frames = seq.frames;
  const uint32_t nv = scene->num_vertices, nfr = seq.num_frames;
  const size_t nf = 3u * (size_t)nv;
  float *out = malloc(nf * sizeof(float));
  uint16_t *q = malloc(4u * (size_t)nv * nfr * sizeof(uint16_t));
  uint16_t *delta = malloc(4u * (size_t)nv * sizeof(uint16_t));
  uint16_t *dq = malloc(4u * (size_t)nv * sizeof(uint16_t)),
           *prev = malloc(4u * (size_t)nv * sizeof(uint16_t));
  size_t mbound = meshopt_encodeVertexBufferBound(nv, 8);
  size_t zbound = ZSTD_compressBound(mbound);
  uint8_t *menc = malloc(mbound * nfr), *zenc = malloc(zbound), *zdec = malloc(mbound);
  size_t *msize = calloc(nfr, sizeof(size_t)), *zsize = calloc(nfr, sizeof(size_t));
  uint8_t **zframes = calloc(nfr, sizeof(uint8_t *));
  double *et = calloc((size_t)runs, sizeof(double)),
         *dt = calloc((size_t)runs, sizeof(double));
  if (!out || !q || !delta || !dq || !prev || !menc || !zenc || !zdec || !msize || !zsize ||
      !zframes || !et || !dt)
    return 1;
  float lo[3], hi[3];
  for (unsigned i = 0; i < 3; i++) {
    lo[i] = hi[i] = frames[i];
    for (size_t j = i; j < nf * nfr; j += 3) {
      lo[i] = frames[j] < lo[i] ? frames[j] : lo[i];
      hi[i] = frames[j] > hi[i] ? frames[j] : hi[i];
    }
  }
  const double levels = (double)((1u << bits) - 1u);
  double scale[3], step[3];
  for (unsigned i = 0; i < 3; i++) {
    double r = (double)hi[i] - (double)lo[i];
    scale[i] = r > 0 ? levels / r : 0.0;
    step[i] = r > 0 ? r / levels : 0.0;
  }
  uint64_t mtotal = 0, ztotal = 0;
  for (int run = 0; run < runs; run++) {
    double t0 = wf_tool_cpu_seconds();
    mtotal = ztotal = 0;
    for (uint32_t k = 0; k < nfr; k++) {
      uint16_t *cur = q + 4u * (size_t)nv * k;
      const float *f = frames + nf * k;
      for (uint32_t v = 0; v < nv; v++) {
        for (unsigned i = 0; i < 3; i++)
          cur[4u * v + i] = (uint16_t)floor(((double)f[3u * v + i] - lo[i]) * scale[i] + 0.5);
        cur[4u * v + 3] = 0;
      }
      const uint16_t *src = cur;
      if (k > 0) {
        const uint16_t *p = cur - 4u * (size_t)nv;
        for (size_t j = 0; j < 4u * (size_t)nv; j++)
          delta[j] = (uint16_t)(cur[j] - p[j]);
        src = delta;
      }
      msize[k] = meshopt_encodeVertexBuffer(menc + mbound * k, mbound, src, nv, 8);
      size_t z = ZSTD_compress(zenc, zbound, menc + mbound * k, msize[k], 19);
      if (ZSTD_isError(z))
        return 1;
      if (run == 0) {
        zframes[k] = malloc(z);
        memcpy(zframes[k], zenc, z);
      }
      zsize[k] = z;
      mtotal += msize[k];
      ztotal += z;
    }
    et[run] = wf_tool_cpu_seconds() - t0;
  }
  WfMetrics *m = wf_metrics_new(scene, nfr);
  for (int run = 0; run < runs; run++) {
    double t0 = wf_tool_cpu_seconds();
    for (uint32_t k = 0; k < nfr; k++) {
      size_t n = ZSTD_decompress(zdec, mbound, zframes[k], zsize[k]);
      if (ZSTD_isError(n) || meshopt_decodeVertexBuffer(dq, nv, 8, zdec, n) != 0)
        return 1;
      if (k > 0)
        for (size_t j = 0; j < 4u * (size_t)nv; j++)
          dq[j] = (uint16_t)(dq[j] + prev[j]);
      for (uint32_t v = 0; v < nv; v++)
        for (unsigned i = 0; i < 3; i++)
          out[3u * v + i] = (float)((double)lo[i] + step[i] * dq[4u * v + i]);
      memcpy(prev, dq, 4u * (size_t)nv * sizeof(uint16_t));
      if (run == 0 && wf_metrics_add(m, frames + nf * k, out, NULL))
        return 1;
    }
    dt[run] = wf_tool_cpu_seconds() - t0;
  }
  WfMetricsSummary sum;
  wf_metrics_summary(m, &sum);
  double samples = (double)nf * nfr, vf = (double)nv * nfr;
  printf("{\"input\": ");
  wf_tool_json_string(stdout, anim_path);
  printf(", \"peer\": \"meshopt+zstd19\", \"bits\": %u, \"bpvf\": %.4f, "
         "\"bpvf_meshopt_only\": %.4f, \"kg_error\": %.6f, \"psnr_db\": %.4f, "
         "\"encode_msamples_per_s\": %.3f, \"decode_msamples_per_s\": %.3f}\n",
         bits, 8.0 * (double)ztotal / vf, 8.0 * (double)mtotal / vf, sum.kg_error,
         sum.mean_psnr_db, samples / wf_tool_median(et, (size_t)runs) / 1e6,
         samples / wf_tool_median(dt, (size_t)runs) / 1e6);
  for (uint32_t k = 0; k < nfr; k++)
    free(zframes[k]);
  wf_metrics_free(m);
  wf_sequence_clear(&seq);
  return 0;
}
