/* What the peer benchmarks share (bench_peer.h). */
#include "bench_peer.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *wf_peer_option(int argc, char **argv, const char *name, const char *dflt)
{
  for (int i = 1; i + 1 < argc; i++)
    if (!strcmp(argv[i], name))
      return argv[i + 1];
  return dflt;
}

int wf_peer_open(WfPeerInput *in, int argc, char **argv, const char *program,
                 const char *extra)
{
  memset(in, 0, sizeof *in);
  const char *mesh = wf_peer_option(argc, argv, "--mesh", NULL);
  in->animation = wf_peer_option(argc, argv, "--animation", NULL);
  long frames = atol(wf_peer_option(argc, argv, "--frames", "0"));
  in->runs = atoi(wf_peer_option(argc, argv, "--runs", "1"));
  if (!mesh || !in->animation || frames < 0 || frames > 1000000 || in->runs < 1 ||
      in->runs > 1000) {
    fprintf(stderr,
            "usage: %s --mesh FILE --animation FILE [--frames N] [--runs 1..1000] %s\n",
            program, extra);
    return 2;
  }
  WfSequenceSpec spec = {.mesh = mesh, .animation = in->animation, .frames = (uint32_t)frames};
  if (wf_sequence_load(&spec, &in->seq, NULL, NULL)) {
    fprintf(stderr, "%s: %s\n", program, wf_meshio_last_error());
    return 1;
  }
  in->nv = in->seq.scene->num_vertices;
  in->nfr = in->seq.num_frames;
  in->nf = 3u * (size_t)in->nv;
  if (in->nv == 0 || in->nfr == 0) {
    fprintf(stderr, "%s: no vertices or no frames\n", program);
    wf_sequence_clear(&in->seq);
    return 1;
  }
  const float *f = in->seq.frames;
  for (unsigned i = 0; i < 3; i++) {
    in->lo[i] = in->hi[i] = f[i];
    for (size_t j = i; j < in->nf * in->nfr; j += 3) {
      in->lo[i] = f[j] < in->lo[i] ? f[j] : in->lo[i];
      in->hi[i] = f[j] > in->hi[i] ? f[j] : in->hi[i];
    }
    double r = (double)in->hi[i] - (double)in->lo[i];
    in->extent = r > in->extent ? r : in->extent;
  }
  return 0;
}

void wf_peer_close(WfPeerInput *in)
{
  wf_sequence_clear(&in->seq);
}

int wf_peer_quality(const WfPeerInput *in, const float *decoded, WfMetricsSummary *out)
{
  WfMetrics *m = wf_metrics_new(in->seq.scene, in->nfr);
  if (!m)
    return WF_ERR_NOMEM;
  int st = 0;
  for (uint32_t k = 0; k < in->nfr && !st; k++)
    st = wf_metrics_add(m, in->seq.frames + in->nf * k, decoded + in->nf * k, NULL);
  wf_metrics_summary(m, out);
  wf_metrics_free(m);
  return st;
}

void wf_peer_print(const WfPeerInput *in, const char *peer, const char *params, double bytes,
                   const WfMetricsSummary *q, double enc_s, double dec_s)
{
  double samples = (double)in->nf * in->nfr;
  printf("{\"input\": ");
  wf_tool_json_string(stdout, in->animation);
  printf(", \"peer\": ");
  wf_tool_json_string(stdout, peer);
  printf(", \"params\": {%s}, \"frames\": %u, \"vertices\": %u, \"bytes\": %.0f, \"bpvf\": ",
         params, in->nfr, in->nv, bytes);
  wf_tool_json_number(stdout, 8.0 * bytes / ((double)in->nv * in->nfr), 4);
  printf(", \"kg_error\": ");
  wf_tool_json_number(stdout, q->kg_error, 6);
  printf(", \"psnr_db\": ");
  wf_tool_json_number(stdout, q->mean_psnr_db, 4);
  printf(", \"max_abs_error\": ");
  wf_tool_json_number(stdout, q->max_abs_error, 8);
  printf(", \"encode_msamples_per_s\": ");
  wf_tool_json_number(stdout, samples / enc_s / 1e6, 3);
  printf(", \"decode_msamples_per_s\": ");
  wf_tool_json_number(stdout, samples / dec_s / 1e6, 3);
  printf("}\n");
  fflush(stdout);
}
