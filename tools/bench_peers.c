/*
 * bench_peers: the meshoptimizer peer of the peer benchmark
 * (tools/bench_rd.py; the common options and the JSON line in bench_peer.h),
 * measured on the same frames as `wfcodec bench`.
 *
 *   bench_peers --mesh mesh.obj --animation anim.pc2 --bits B [--runs N]
 *
 * Each frame is quantised on a B-bit grid per axis over the sequence's
 * bounding box, the first frame coded as is and every later one as the
 * difference from the previous quantised frame (wrapping 16-bit deltas, a
 * lossless temporal prediction), by meshopt_encodeVertexBuffer (8-byte
 * vertices: x, y, z, 0) and then zstd level 19. Bits per vertex per frame
 * with zstd ("bpvf") and without ("params": "bpvf_meshopt_only"), frames
 * only (the 24-byte bounding box not counted).
 */
#include <math.h>
#include <meshoptimizer.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zstd.h>

#include "bench_peer.h"

int main(int argc, char **argv)
{
  WfPeerInput in;
  int st = wf_peer_open(&in, argc, argv, "bench_peers", "--bits 2..16");
  if (st)
    return st;
  int ibits = atoi(wf_peer_option(argc, argv, "--bits", "12"));
  if (ibits < 2 || ibits > 16) {
    fprintf(stderr, "bench_peers: --bits 2..16\n");
    return 2;
  }
  const unsigned bits = (unsigned)ibits;
  const int runs = in.runs;
  const float *frames = in.seq.frames;
  const uint32_t nv = in.nv, nfr = in.nfr;
  const size_t nf = in.nf;
  float *out = malloc(nf * nfr * sizeof(float));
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
  const float *lo = in.lo, *hi = in.hi;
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
  for (int run = 0; run < runs; run++) {
    double t0 = wf_tool_cpu_seconds();
    for (uint32_t k = 0; k < nfr; k++) {
      size_t n = ZSTD_decompress(zdec, mbound, zframes[k], zsize[k]);
      if (ZSTD_isError(n) || meshopt_decodeVertexBuffer(dq, nv, 8, zdec, n) != 0)
        return 1;
      if (k > 0)
        for (size_t j = 0; j < 4u * (size_t)nv; j++)
          dq[j] = (uint16_t)(dq[j] + prev[j]);
      float *o = out + nf * k;
      for (uint32_t v = 0; v < nv; v++)
        for (unsigned i = 0; i < 3; i++)
          o[3u * v + i] = (float)((double)lo[i] + step[i] * dq[4u * v + i]);
      memcpy(prev, dq, 4u * (size_t)nv * sizeof(uint16_t));
    }
    dt[run] = wf_tool_cpu_seconds() - t0;
  }
  WfMetricsSummary sum;
  if (wf_peer_quality(&in, out, &sum))
    return 1;
  char params[96];
  snprintf(params, sizeof params, "\"bits\": %u, \"bpvf_meshopt_only\": %.4f", bits,
           8.0 * (double)mtotal / ((double)nv * nfr));
  wf_peer_print(&in, "meshopt+zstd19", params, (double)ztotal, &sum,
                wf_tool_median(et, (size_t)runs), wf_tool_median(dt, (size_t)runs));
  for (uint32_t k = 0; k < nfr; k++)
    free(zframes[k]);
  free(out);
  free(q);
  free(delta);
  free(dq);
  free(prev);
  free(menc);
  free(zenc);
  free(zdec);
  free(msize);
  free(zsize);
  free(zframes);
  free(et);
  free(dt);
  wf_peer_close(&in);
  return 0;
}
