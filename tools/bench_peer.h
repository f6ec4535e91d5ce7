/*
 * What the peer benchmarks share (bench_peers, bench_xz, bench_draco,
 * bench_pca; tools/bench_rd.py runs them): the input options, the sequence,
 * its bounding box, the Karni-Gotsman error of the decoded frames through
 * the project's wf_metrics, and one JSON line per operating point.
 *
 * Every program takes --mesh FILE --animation FILE [--frames N] [--runs N]
 * plus its own "--name value" options, and prints lines of
 *
 *   {"input": ..., "peer": ..., "params": {...}, "frames": F, "vertices": V,
 *    "bytes": B, "bpvf": ..., "kg_error": ..., "psnr_db": ...,
 *    "max_abs_error": ..., "encode_msamples_per_s": ...,
 *    "decode_msamples_per_s": ...}
 *
 * bpvf = 8 * bytes / (V * F), the model (connectivity, reference frame)
 * excluded; speeds are samples (3 * V * F) per second of thread CPU time,
 * the median of --runs runs.
 */
#ifndef WF_TOOLS_BENCH_PEER_H
#define WF_TOOLS_BENCH_PEER_H

#include <stddef.h>
#include <stdint.h>

#include "wfmeshio.h"
#include "wireframe.h"

#ifdef __cplusplus
extern "C" {
#endif

#include "toolutil.h" /* a C header without its own extern "C" */

typedef struct WfPeerInput {
  const char *animation;
  int runs;
  WfSequence seq;
  uint32_t nv;  /* vertices */
  uint32_t nfr; /* frames */
  size_t nf;    /* floats per frame, 3 * nv */
  float lo[3];  /* bounding box of every frame */
  float hi[3];
  double extent; /* largest side of that box */
} WfPeerInput;

/* Parses --mesh, --animation, --frames and --runs and loads the sequence.
 * Returns 0, or prints the usage (with the program's own options, extra)
 * or the error on stderr and returns the exit status (2 usage, 1 else). */
int wf_peer_open(WfPeerInput *in, int argc, char **argv, const char *program,
                 const char *extra);
void wf_peer_close(WfPeerInput *in);

/* The value after "--name" on the command line, or dflt. */
const char *wf_peer_option(int argc, char **argv, const char *name, const char *dflt);

/* Quality of nfr decoded frames (nf floats each, in frame order) against the
 * sequence, with wf_metrics. Returns 0 or a WfStatus. */
int wf_peer_quality(const WfPeerInput *in, const float *decoded, WfMetricsSummary *out);

/* Prints the JSON line above; params is the body of the "params" object
 * (for example "\"bits\": 12"). enc_s and dec_s are medians in seconds. */
void wf_peer_print(const WfPeerInput *in, const char *peer, const char *params, double bytes,
                   const WfMetricsSummary *q, double enc_s, double dec_s);

#ifdef __cplusplus
}
#endif

#endif
