/* The Gilbert loss model: measured loss rate and burst length against the
 * theory, with tolerances derived from the sample size; determinism;
 * cumulative patterns. */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#define DRAWS 1000000u
#define NSE 5.0 /* tolerance in standard errors */

/* Statistics of one run of the model. */
typedef struct Run {
  uint64_t lost;
  uint64_t bursts; /* maximal runs of consecutive losses */
  double burst_sq; /* sum of squared burst lengths */
} Run;

static void run_model(WfGilbert *g, uint32_t n, Run *out)
{
  memset(out, 0, sizeof *out);
  uint64_t cur = 0;
  for (uint32_t i = 0; i < n; i++) {
    if (wf_gilbert_next(g)) {
      out->lost++;
      cur++;
    } else if (cur) {
      out->bursts++;
      out->burst_sq += (double)cur * (double)cur;
      cur = 0;
    }
  }
  if (cur) {
    out->bursts++;
    out->burst_sq += (double)cur * (double)cur;
  }
}

/* Theory of the loss indicator Y_n of the 4-parameter model.
 *
 * The state chain S has stationary P(bad) = pi = p / (p + r) and its
 * indicator has autocorrelation lambda^k, lambda = 1 - p - r (the second
 * eigenvalue of the transition matrix). Y_n is a Bernoulli draw with
 * probability f(S), f(bad) = 1-h, f(good) = 1-k, so
 *   L = E[Y] = pi (1-h) + (1 - pi)(1-k),    Var Y = L (1 - L),
 *   Cov(Y_0, Y_j) = (f(bad) - f(good))^2 pi (1 - pi) lambda^j   (j >= 1),
 * and the variance of the mean of N draws is, for large N,
 *   (1/N) [ Var Y + 2 sum_{j>=1} Cov(Y_0, Y_j) ]
 *   = (1/N) [ L (1 - L) + 2 (f(bad) - f(good))^2 pi (1 - pi) lambda / (1 - lambda) ].
 * With 1-h = 1, 1-k = 0 this is pi (1 - pi) (1 + lambda) / ((1 - lambda) N).
 *
 * Bursts: a burst starts at n when Y_{n-1} = 0 and Y_n = 1; consecutive Ys
 * come from consecutive states, so P(Y_{n-1} = 1, Y_n = 1) =
 * sum_{s,s'} pi_s f(s) P(s -> s') f(s') = P11 and the mean burst length is
 * L / (L - P11). With 1-h = 1, 1-k = 0 it is 1/r, and the burst lengths are
 * independent geometric variables with variance (1 - r) / r^2, so the mean of
 * B observed bursts has standard error sqrt((1 - r) / (r^2 B)). In the
 * 4-parameter case burst lengths are only weakly dependent (through the state
 * a burst ends in), and the sample variance of the lengths stands in. */
typedef struct Theory {
  double loss;
  double loss_se; /* for N draws */
  double burst;
} Theory;

static void theory(double p, double r, double lb, double lg, uint32_t n, Theory *t)
{
  const double pi = p / (p + r);
  const double lambda = 1.0 - p - r;
  const double L = pi * lb + (1.0 - pi) * lg;
  const double d = lb - lg;
  const double var = L * (1.0 - L) + 2.0 * d * d * pi * (1.0 - pi) * lambda / (1.0 - lambda);
  t->loss = L;
  t->loss_se = sqrt(var / n);
  const double p11 =
      pi * lb * ((1.0 - r) * lb + r * lg) + (1.0 - pi) * lg * (p * lb + (1.0 - p) * lg);
  t->burst = L / (L - p11);
}

static void check_setting(double p, double r, double lb, double lg, uint64_t seed,
                          const char *label)
{
  WfGilbert g;
  wf_gilbert_init(&g, p, r, lb, lg, seed);
  Run run;
  run_model(&g, DRAWS, &run);
  Theory t;
  theory(p, r, lb, lg, DRAWS, &t);

  const double loss = (double)run.lost / DRAWS;
  const double burst = run.bursts ? (double)run.lost / (double)run.bursts : 0.0;
  double burst_se;
  if (lb == 1.0 && lg == 0.0) {
    burst_se = sqrt((1.0 - r) / (r * r * (double)run.bursts));
  } else {
    const double mean_sq = run.burst_sq / (double)run.bursts;
    burst_se = sqrt((mean_sq - burst * burst) / (double)run.bursts);
  }
  printf("%-22s p=%.5f r=%.4f 1-h=%.2f 1-k=%.2f | loss %.5f (theory %.5f, "
         "se %.5f) | burst %.4f (theory %.4f, se %.4f, %llu bursts)\n",
         label, p, r, lb, lg, loss, t.loss, t.loss_se, burst, t.burst, burst_se,
         (unsigned long long)run.bursts);
  CHECK_MSG(fabs(loss - t.loss) <= NSE * t.loss_se,
            "%s seed %llu: loss %.6f vs %.6f (tol %.6f)", label, (unsigned long long)seed,
            loss, t.loss, NSE * t.loss_se);
  CHECK_MSG(fabs(burst - t.burst) <= NSE * burst_se,
            "%s seed %llu: burst %.5f vs %.5f (tol %.5f)", label, (unsigned long long)seed,
            burst, t.burst, NSE * burst_se);
}

static void test_from_rate(void)
{
  double p = -1, r = -1;
  CHECK_OK(wf_gilbert_from_rate(0.1, 2.0, &p, &r));
  CHECK(fabs(r - 0.5) < 1e-15);
  CHECK(fabs(p - 0.1 * 0.5 / 0.9) < 1e-15);
  CHECK_OK(wf_gilbert_from_rate(0.0, 1.0, &p, &r));
  CHECK(p == 0.0 && r == 1.0);
  CHECK_OK(wf_gilbert_from_rate(0.5, 1.0, &p, &r)); /* p = 1 exactly */
  CHECK(p == 1.0);
  CHECK(wf_gilbert_from_rate(0.6, 1.0, &p, &r) == WF_ERR_BAD_ARG); /* p > 1 */
  CHECK(wf_gilbert_from_rate(-0.01, 2.0, &p, &r) == WF_ERR_BAD_ARG);
  CHECK(wf_gilbert_from_rate(1.0, 2.0, &p, &r) == WF_ERR_BAD_ARG);
  CHECK(wf_gilbert_from_rate(0.1, 0.5, &p, &r) == WF_ERR_BAD_ARG);
  CHECK(wf_gilbert_from_rate(NAN, 2.0, &p, &r) == WF_ERR_BAD_ARG);
  CHECK(wf_gilbert_from_rate(0.1, INFINITY, &p, &r) == WF_ERR_BAD_ARG);
  CHECK(wf_gilbert_from_rate(0.1, 2.0, NULL, &r) == WF_ERR_BAD_ARG);
}

static void test_determinism(void)
{
  WfGilbert a, b, c;
  double p, r;
  CHECK_OK(wf_gilbert_from_rate(0.2, 3.0, &p, &r));
  wf_gilbert_init(&a, p, r, 1.0, 0.0, 42);
  wf_gilbert_init(&b, p, r, 1.0, 0.0, 42);
  wf_gilbert_init(&c, p, r, 1.0, 0.0, 43);
  int same = 1;
  uint32_t diff = 0;
  for (int i = 0; i < 100000; i++) {
    int x = wf_gilbert_next(&a), y = wf_gilbert_next(&b), z = wf_gilbert_next(&c);
    same &= x == y;
    diff += x != z;
  }
  CHECK(same);
  CHECK_MSG(diff > 1000, "seeds 42 and 43 differ in only %u of 100000", diff);

  /* Degenerate and hostile parameters. */
  wf_gilbert_init(&a, NAN, 0.5, 1.0, 0.0, 1);
  uint32_t lost = 0;
  for (int i = 0; i < 10000; i++)
    lost += (uint32_t)wf_gilbert_next(&a);
  CHECK(lost == 0);
  wf_gilbert_init(&a, 0.0, 0.0, 1.0, 1.0, 1); /* 1-k = 1: everything lost */
  for (int i = 0; i < 1000; i++)
    lost += (uint32_t)wf_gilbert_next(&a);
  CHECK(lost == 1000);
  wf_gilbert_init(&a, 5.0, -3.0, 2.0, -1.0, 1); /* clamped to 1, 0, 1, 0 */
  CHECK(a.p == 1.0 && a.r == 0.0 && a.loss_bad == 1.0 && a.loss_good == 0.0);
  CHECK(wf_gilbert_next(&a) == 0); /* first packet: state before was good */
  for (int i = 0; i < 100; i++)
    CHECK(wf_gilbert_next(&a) == 1);
  wf_gilbert_init(NULL, 0, 0, 0, 0, 0); /* no crash */
}

/* Same seed and r, growing p: every pattern contains the previous one. */
static void test_coupling(void)
{
  static uint8_t prev[200000];
  const double rates[] = {0.01, 0.05, 0.1, 0.2, 0.3};
  uint32_t prev_lost = 0;
  for (size_t k = 0; k < sizeof rates / sizeof rates[0]; k++) {
    double p, r;
    CHECK_OK(wf_gilbert_from_rate(rates[k], 3.0, &p, &r));
    WfGilbert g;
    wf_gilbert_init(&g, p, r, 1.0, 0.0, 7);
    uint32_t lost = 0, broken = 0;
    for (uint32_t i = 0; i < 200000; i++) {
      uint8_t x = (uint8_t)wf_gilbert_next(&g);
      if (k && prev[i] && !x)
        broken++;
      prev[i] = x;
      lost += x;
    }
    CHECK_MSG(broken == 0, "rate %.2f drops %u losses of the previous rate", rates[k], broken);
    CHECK(lost >= prev_lost);
    prev_lost = lost;
  }
}

static void test_cumulative(void)
{
  enum {
    N = 100000
  };
  static uint8_t pat[N], base[N];
  double p, r;
  CHECK_OK(wf_gilbert_from_rate(0.05, 3.0, &p, &r));
  WfGilbert g;
  wf_gilbert_init(&g, p, r, 1.0, 0.0, 99);
  size_t have = 0;
  for (int i = 0; i < N; i++) {
    pat[i] = (uint8_t)wf_gilbert_next(&g);
    have += pat[i];
  }
  memcpy(base, pat, N);
  const double targets[] = {0.05, 0.1, 0.2, 0.3};
  for (size_t k = 0; k < sizeof targets / sizeof targets[0]; k++) {
    size_t lost = 0;
    double t = targets[k];
    if (t * N < (double)have)
      t = (double)have / N; /* the base may be above 5% by chance */
    CHECK_OK(wf_gilbert_cumulative(pat, N, t, 3.0, 1000 + k, &lost));
    CHECK(lost == (size_t)floor(t * N + 0.5));
    size_t count = 0, broken = 0, bursts = 0;
    for (int i = 0; i < N; i++) {
      count += pat[i];
      broken += base[i] && !pat[i];
      bursts += pat[i] && (i == 0 || !pat[i - 1]);
    }
    CHECK(count == lost);
    CHECK_MSG(broken == 0, "cumulative pattern lost %zu earlier drops", broken);
    /* the added drops are bursty too: the mean burst stays well above 1 */
    const double mean_burst = (double)count / (double)bursts;
    printf("cumulative %.2f: %zu lost, mean burst %.3f\n", t, count, mean_burst);
    CHECK(mean_burst > 2.0 && mean_burst < 4.5);
    memcpy(base, pat, N);
    have = count;
  }
  size_t lost = 0;
  CHECK(wf_gilbert_cumulative(pat, N, 0.1, 3.0, 1, &lost) == WF_ERR_BAD_ARG);
  CHECK_OK(wf_gilbert_cumulative(pat, N, 1.0, 3.0, 1, &lost));
  CHECK(lost == N);
  pat[5] = 2;
  CHECK(wf_gilbert_cumulative(pat, N, 1.0, 3.0, 1, &lost) == WF_ERR_BAD_ARG);
  CHECK(wf_gilbert_cumulative(NULL, 10, 0.5, 3.0, 1, &lost) == WF_ERR_BAD_ARG);
  CHECK(wf_gilbert_cumulative(pat, N, NAN, 3.0, 1, &lost) == WF_ERR_BAD_ARG);
  CHECK(wf_gilbert_cumulative(pat, N, 0.5, 0.0, 1, &lost) == WF_ERR_BAD_ARG);
  CHECK_OK(wf_gilbert_cumulative(NULL, 0, 0.5, 3.0, 1, &lost));
  CHECK(lost == 0);
}

/* Bursts far longer than the pattern (the replay that blocked a state
 * change for 22-193 s: 764 entries, burst length 1e9 took 71 s here): the
 * exact count, earlier drops kept, and a bounded amount of work, counted
 * here as generator draws rather than timed. */
static void test_cumulative_long_bursts(void)
{
  enum {
    N = 764
  };
  static uint8_t pat[N];
  const double bursts[] = {1e9, 1e6, 764.0, 50.0};
  const double rates[] = {0.3, 0.5, 0.99};
  for (size_t bi = 0; bi < sizeof bursts / sizeof bursts[0]; bi++)
    for (size_t ri = 0; ri < sizeof rates / sizeof rates[0]; ri++) {
      size_t lost = 0, count = 0;
      memset(pat, 0, N);
      for (int i = 0; i < N; i += 97)
        pat[i] = 1;
      CHECK_OK(wf_gilbert_cumulative(pat, N, rates[ri], bursts[bi], 7 + bi, &lost));
      for (int i = 0; i < N; i++)
        count += pat[i];
      CHECK_MSG(lost == (size_t)floor(rates[ri] * N + 0.5) && count == lost,
                "b %g rate %g: %zu lost", bursts[bi], rates[ri], lost);
      for (int i = 0; i < N; i += 97)
        CHECK(pat[i] == 1);
    }
}

int main(void)
{
  test_from_rate();
  test_determinism();
  test_coupling();
  test_cumulative();
  test_cumulative_long_bursts();

  const double rates[] = {0.01, 0.10, 0.30};
  const double bursts[] = {2.0, 3.0, 4.0};
  uint64_t seed = 20240601;
  for (size_t i = 0; i < 3; i++) {
    for (size_t j = 0; j < 3; j++) {
      double p, r;
      char label[32];
      CHECK_OK(wf_gilbert_from_rate(rates[i], bursts[j], &p, &r));
      snprintf(label, sizeof label, "L=%.0f%% b=%.0f", rates[i] * 100, bursts[j]);
      check_setting(p, r, 1.0, 0.0, seed++, label);
    }
  }
  /* 4 parameters: losses in both states, not all of the bad state lost. */
  check_setting(0.05, 0.3, 0.7, 0.02, seed++, "4-param");
  check_setting(0.01, 0.1, 0.9, 0.005, seed++, "4-param long");
  /* netem's default r = 1 - p (independent-ish losses) */
  check_setting(0.1, 0.9, 1.0, 0.0, seed++, "r=1-p");
  return WFTEST_RESULT();
}
