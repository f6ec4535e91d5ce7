/* wf_metrics_changed_nodes: the nodes WfMetrics gives a PSNR, from the
 * originals alone. Checked against isnan(wf_metrics_node_psnr()) after
 * adding the same frames, on random scenes where some nodes never move,
 * some move only in one frame, and some only flip 0.0 to -0.0 (no change). */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static uint64_t rng_state;

static uint32_t rnd(void)
{
  return (uint32_t)(wfrng_next(&rng_state) >> 32);
}

static void one(uint64_t seed)
{
  rng_state = seed;
  const uint32_t nodes = 1 + rnd() % 6, frames = 1 + rnd() % 8;
  WfScene *s = wf_scene_new();
  for (uint32_t n = 0; n < nodes; n++) {
    uint32_t nv = rnd() % 5; /* a node may have no vertex */
    float p[12];
    for (uint32_t j = 0; j < 3 * nv; j++)
      p[j] = (rnd() % 3 == 0) ? 0.0f : (float)(rnd() % 100) / 10.0f;
    CHECK_OK(wf_scene_add_node(s, NULL, nv, nv ? p : NULL, 0, NULL, NULL));
  }
  const size_t stride = 3u * (size_t)s->num_vertices;
  float *f = malloc((stride ? stride : 1) * frames * sizeof(float));
  /* every frame starts as the reference; then per node a behaviour */
  for (uint32_t k = 0; k < frames; k++)
    wf_scene_reference_frame(s, f + k * stride);
  size_t first = 0;
  for (uint32_t n = 0; n < nodes; n++) {
    const uint32_t nv = s->nodes[n].num_vertices;
    const uint32_t kind = rnd() % 4, k0 = rnd() % frames;
    for (uint32_t k = 0; k < frames && nv; k++) {
      float *v = f + k * stride + first + 3u * (rnd() % nv);
      if (kind == 1 && k == k0) /* moves once (and stays there) */
        for (uint32_t kk = k; kk < frames; kk++)
          f[kk * stride + (size_t)(v - f - k * stride)] += 0.5f;
      else if (kind == 2 && v[0] == 0.0f) /* sign of zero only */
        v[0] = (k % 2) ? -0.0f : 0.0f;
      else if (kind == 3) /* jitters */
        v[rnd() % 3] += (float)(rnd() % 3);
    }
    first += 3u * (size_t)nv;
  }
  uint8_t moves[8];
  memset(moves, 0xee, sizeof(moves));
  int count = wf_metrics_changed_nodes(s, f, frames, moves);
  WfMetrics *m = wf_metrics_new(s, frames);
  float *dec = malloc((stride ? stride : 1) * sizeof(float));
  for (uint32_t k = 0; k < frames; k++) {
    for (size_t j = 0; j < stride; j++)
      dec[j] = f[k * stride + j] + 0.01f;
    CHECK_OK(wf_metrics_add(m, f + k * stride, dec, NULL));
  }
  int want = 0;
  for (uint32_t n = 0; n < nodes; n++) {
    int psnr = !isnan(wf_metrics_node_psnr(m, n));
    want += psnr;
    CHECK_MSG(moves[n] == psnr, "seed %llu node %u: moves %u, PSNR %d",
              (unsigned long long)seed, n, moves[n], psnr);
  }
  CHECK_MSG(count == want, "seed %llu: %d changed, want %d", (unsigned long long)seed, count,
            want);
  wf_metrics_free(m);
  free(dec);
  free(f);
  wf_scene_free(s);
}

int main(void)
{
  for (uint64_t seed = 1; seed <= 2000; seed++)
    one(seed);
  /* no frames: nothing changed; bad arguments */
  WfScene *s = wf_scene_new();
  const float p[3] = {1, 2, 3};
  CHECK_OK(wf_scene_add_node(s, "a", 1, p, 0, NULL, NULL));
  uint8_t moves[1] = {7};
  CHECK(wf_metrics_changed_nodes(s, NULL, 0, moves) == 0 && moves[0] == 0);
  CHECK(wf_metrics_changed_nodes(NULL, p, 1, moves) == WF_ERR_BAD_ARG);
  CHECK(wf_metrics_changed_nodes(s, p, 1, NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_metrics_changed_nodes(s, NULL, 1, moves) == WF_ERR_BAD_ARG);
  wf_scene_free(s);
  return WFTEST_RESULT();
}
