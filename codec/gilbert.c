/* The 2-state Gilbert(-Elliott) packet-loss model with Linux netem
 * "loss gemodel p r 1-h 1-k" semantics, driven by xoshiro256**. */
#include "wireframe.h"
#include "wf_random.h"

#include <math.h>

/* Probabilities are clamped rather than rejected: init has no status to
 * return, and a NaN must not turn into "always lose". */
static double clamp01(double x)
{
  if (!(x > 0.0))
    return 0.0; /* also NaN */
  return x < 1.0 ? x : 1.0;
}

void wf_gilbert_init(WfGilbert *g, double p, double r, double loss_bad, double loss_good,
                     uint64_t seed)
{
  if (!g)
    return;
  g->p = clamp01(p);
  g->r = clamp01(r);
  g->loss_bad = clamp01(loss_bad);
  g->loss_good = clamp01(loss_good);
  wf_xoshiro_seed(g->rng, seed);
  g->bad = 0;
}

int wf_gilbert_from_rate(double loss_rate, double burst_length, double *p, double *r)
{
  if (!p || !r || !isfinite(loss_rate) || !isfinite(burst_length) || loss_rate < 0.0 ||
      loss_rate >= 1.0 || burst_length < 1.0)
    return WF_ERR_BAD_ARG;
  const double rr = 1.0 / burst_length;
  const double pp = loss_rate * rr / (1.0 - loss_rate);
  /* p is a probability: L <= b / (1 + b) */
  if (pp > 1.0)
    return WF_ERR_BAD_ARG;
  *p = pp;
  *r = rr;
  return WF_OK;
}

int wf_gilbert_next(WfGilbert *g)
{
  /* Transition first. One uniform per step whatever the state, compared
   * against p from the bottom and against r from the top: with the same seed
   * and r, the bad states for a larger p are a superset of those for a
   * smaller p whenever p + r <= 1 (monotone coupling), which is what makes
   * the paper's cumulative patterns fall out of a common seed. */
  const double u = wf_xoshiro_unit(g->rng);
  const double v = wf_xoshiro_unit(g->rng);
  const int was_bad = g->bad;
  if (was_bad) {
    if (u >= 1.0 - g->r)
      g->bad = 0;
  } else {
    if (u < g->p)
      g->bad = 1;
  }
  /* Then the loss, with the probability of the state before the transition. */
  return v < (was_bad ? g->loss_bad : g->loss_good);
}

/* Gilbert passes over the pattern before the rest is placed directly. */
#define CUMULATIVE_PASSES 64u

int wf_gilbert_cumulative(uint8_t *pattern, size_t n, double target_rate, double burst_length,
                          uint64_t seed, size_t *lost)
{
  if ((!pattern && n) || !isfinite(target_rate) || target_rate < 0.0 || target_rate > 1.0 ||
      !isfinite(burst_length) || burst_length < 1.0)
    return WF_ERR_BAD_ARG;
  size_t have = 0;
  for (size_t i = 0; i < n; i++) {
    if (pattern[i] > 1)
      return WF_ERR_BAD_ARG;
    have += pattern[i];
  }
  double want_d = floor(target_rate * (double)n + 0.5);
  size_t want = want_d >= (double)n ? n : (size_t)want_d;
  if (want < have) {
    if (lost)
      *lost = have;
    return WF_ERR_BAD_ARG; /* a cumulative pattern never loses drops */
  }
  if (want == n) {
    for (size_t i = 0; i < n; i++)
      pattern[i] = 1;
    have = n;
  }

  WfGilbert g;
  wf_gilbert_init(&g, 0.0, 0.0, 1.0, 0.0, seed);
  /* A burst longer than the pattern is the whole pattern; bounding b by n
   * keeps p = q / (b (1 - q)) from vanishing, and a bounded number of passes
   * keeps the time bounded whatever b is (a chain that rarely enters its
   * bad state could need millions of passes). */
  const double b = burst_length < (double)n ? burst_length : (double)(n ? n : 1);
  unsigned passes = 0;
  /* Passes of an independent Gilbert chain over the whole pattern, each
   * adding the losses of its own that fall on kept packets. The rate q of a
   * pass is chosen so that the union of the current pattern and an
   * independent pattern of rate q has the target rate on average:
   * 1 - (1 - cur)(1 - q) = target. The pass stops at exactly the target. */
  while (have < want && passes++ < CUMULATIVE_PASSES) {
    const double cur = (double)have / (double)n;
    double q = 1.0 - (1.0 - target_rate) / (1.0 - cur);
    const double q_min = 1.0 / (double)n;
    if (q < q_min)
      q = q_min;
    /* keep p a probability for this pass (q <= b / (1 + b) < 1) */
    if (q > b / (1.0 + b))
      q = b / (1.0 + b);
    double p, r;
    if (wf_gilbert_from_rate(q, b, &p, &r) != WF_OK)
      return WF_ERR_BAD_ARG;
    g.p = p;
    g.r = r;
    for (size_t i = 0; i < n && have < want; i++) {
      if (wf_gilbert_next(&g) && !pattern[i]) {
        pattern[i] = 1;
        have++;
      }
    }
  }
  /* What the passes left: bursts of geometric length (mean b) at uniform
   * positions, each starting on a kept packet; at most want - have bursts,
   * each found in expected n / (n - have) steps. */
  while (have < want) {
    size_t i = (size_t)(wf_xoshiro_unit(g.rng) * (double)n);
    if (i >= n)
      i = n - 1;
    while (pattern[i])
      i = i + 1 < n ? i + 1 : 0; /* a kept packet exists: have < want <= n */
    const double u = wf_xoshiro_unit(g.rng);
    double len = b > 1.0 ? 1.0 + floor(log1p(-u) / log1p(-1.0 / b)) : 1.0;
    for (; i < n && len >= 1.0 && have < want; i++, len -= 1.0) {
      if (!pattern[i]) {
        pattern[i] = 1;
        have++;
      }
    }
  }
  if (lost)
    *lost = have;
  return WF_OK;
}
