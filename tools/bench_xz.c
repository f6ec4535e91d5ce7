/*
 * bench_xz: the whole-sequence grid baseline of the peer benchmark
 * (tools/bench_rd.py; the common options and the JSON line in bench_peer.h).
 *
 *   bench_xz --mesh mesh.obj --animation anim.pc2 --bits B [--order 1|2]
 *
 * Every coordinate is rounded to one grid for all axes and frames: step =
 * E / (2^B - 1), E the largest side of the sequence's bounding box. Frame 0
 * is coded as is, frame 1 as its difference from frame 0, later frames as
 * the residual of a temporal prediction from the decoded (= quantised)
 * frames: order 1 the previous frame, order 2 the linear extrapolation
 * 2 p[t-1] - p[t-2]. The residuals, zigzag-mapped, are laid out frame by
 * frame and axis by axis (all x, then all y, then all z of a frame) as three
 * byte planes over the whole sequence (low bytes of every residual, then the
 * middle bytes, then the high ones) and the lot is one xz stream (liblzma,
 * preset 9 extreme, CRC-32). The bytes counted are the xz stream plus a
 * 32-byte header (the box origin, the step, B, the order, the counts).
 */
#include <lzma.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_peer.h"

#define HEADER_BYTES 32u

static uint32_t zigzag(int32_t v)
{
  return v >= 0 ? (uint32_t)v << 1 : (((uint32_t)(-(v + 1))) << 1) | 1u;
}

static int32_t unzigzag(uint32_t u)
{
  return (u & 1u) ? -(int32_t)(u >> 1) - 1 : (int32_t)(u >> 1);
}

static int32_t predict(const int32_t *q, size_t nf, uint32_t k, size_t j, int order)
{
  if (k == 0)
    return 0;
  if (k == 1 || order == 1)
    return q[nf * (k - 1) + j];
  return 2 * q[nf * (k - 1) + j] - q[nf * (k - 2) + j];
}

int main(int argc, char **argv)
{
  WfPeerInput in;
  int st = wf_peer_open(&in, argc, argv, "bench_xz", "--bits 2..20 [--order 1|2]");
  if (st)
    return st;
  int bits = atoi(wf_peer_option(argc, argv, "--bits", "12"));
  int order = atoi(wf_peer_option(argc, argv, "--order", "2"));
  if (bits < 2 || bits > 20 || (order != 1 && order != 2)) {
    fprintf(stderr, "bench_xz: --bits 2..20, --order 1 or 2\n");
    return 2;
  }
  const uint32_t nfr = in.nfr;
  const size_t nf = in.nf, n = nf * nfr;
  const float *frames = in.seq.frames;
  const double levels = (double)((1u << bits) - 1u);
  const double step = in.extent > 0 ? in.extent / levels : 1.0;
  int32_t *q = malloc(n * sizeof *q), *dq = malloc(n * sizeof *dq);
  uint8_t *planes = malloc(3 * n), *dplanes = malloc(3 * n);
  size_t cap = lzma_stream_buffer_bound(3 * n);
  uint8_t *xz = malloc(cap);
  float *out = malloc(n * sizeof *out);
  double *et = calloc((size_t)in.runs, sizeof *et), *dt = calloc((size_t)in.runs, sizeof *dt);
  if (!q || !dq || !planes || !dplanes || !xz || !out || !et || !dt)
    return 1;
  size_t xz_size = 0;
  for (int run = 0; run < in.runs; run++) {
    double t0 = wf_tool_cpu_seconds();
    for (uint32_t k = 0; k < nfr; k++)
      for (size_t v = 0; v < in.nv; v++)
        for (unsigned i = 0; i < 3; i++) {
          /* axis-major inside the frame */
          double x = ((double)frames[nf * k + 3 * v + i] - in.lo[i]) / step;
          q[nf * k + i * (size_t)in.nv + v] = (int32_t)floor(x + 0.5);
        }
    for (uint32_t k = 0; k < nfr; k++)
      for (size_t j = 0; j < nf; j++) {
        size_t s = nf * k + j;
        uint32_t u = zigzag(q[s] - predict(q, nf, k, j, order));
        planes[s] = (uint8_t)u;
        planes[n + s] = (uint8_t)(u >> 8);
        planes[2 * n + s] = (uint8_t)(u >> 16);
      }
    xz_size = 0;
    if (lzma_easy_buffer_encode(9 | LZMA_PRESET_EXTREME, LZMA_CHECK_CRC32, NULL, planes, 3 * n,
                                xz, &xz_size, cap) != LZMA_OK) {
      fprintf(stderr, "bench_xz: lzma encoding failed\n");
      return 1;
    }
    et[run] = wf_tool_cpu_seconds() - t0;
  }
  for (int run = 0; run < in.runs; run++) {
    double t0 = wf_tool_cpu_seconds();
    uint64_t memlimit = UINT64_MAX;
    size_t in_pos = 0, out_pos = 0;
    if (lzma_stream_buffer_decode(&memlimit, 0, NULL, xz, &in_pos, xz_size, dplanes, &out_pos,
                                  3 * n) != LZMA_OK ||
        out_pos != 3 * n) {
      fprintf(stderr, "bench_xz: lzma decoding failed\n");
      return 1;
    }
    for (uint32_t k = 0; k < nfr; k++)
      for (size_t j = 0; j < nf; j++) {
        size_t s = nf * k + j;
        uint32_t u =
            dplanes[s] | (uint32_t)dplanes[n + s] << 8 | (uint32_t)dplanes[2 * n + s] << 16;
        dq[s] = unzigzag(u) + predict(dq, nf, k, j, order);
      }
    for (uint32_t k = 0; k < nfr; k++)
      for (size_t v = 0; v < in.nv; v++)
        for (unsigned i = 0; i < 3; i++)
          out[nf * k + 3 * v + i] =
              (float)(in.lo[i] + step * dq[nf * k + i * (size_t)in.nv + v]);
    dt[run] = wf_tool_cpu_seconds() - t0;
  }
  if (memcmp(q, dq, n * sizeof *q)) {
    fprintf(stderr, "bench_xz: the decoded grid differs from the encoded one\n");
    return 1;
  }
  WfMetricsSummary sum;
  if (wf_peer_quality(&in, out, &sum))
    return 1;
  char params[64];
  snprintf(params, sizeof params, "\"bits\": %d, \"order\": %d", bits, order);
  wf_peer_print(&in, "grid+xz", params, (double)(xz_size + HEADER_BYTES), &sum,
                wf_tool_median(et, (size_t)in.runs), wf_tool_median(dt, (size_t)in.runs));
  free(q);
  free(dq);
  free(planes);
  free(dplanes);
  free(xz);
  free(out);
  free(et);
  free(dt);
  wf_peer_close(&in);
  return 0;
}
