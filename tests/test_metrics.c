/* Metrics on tiny hand-computed cases. */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <string.h>

#define NEAR(a, b) (fabs((a) - (b)) < 1e-9 * (1.0 + fabs(b)))

/* Node A: v0 (0,0,0), v1 (1,0,0); node B: v0 (0,0,0). */
static WfScene *make_scene(void)
{
  WfScene *s = wf_scene_new();
  const float a[6] = {0, 0, 0, 1, 0, 0};
  const float b[3] = {0, 0, 0};
  CHECK_OK(wf_scene_add_node(s, "A", 2, a, 0, NULL, NULL));
  CHECK_OK(wf_scene_add_node(s, "B", 1, b, 0, NULL, NULL));
  return s;
}

/*
 * frame 0: original A.v0 moves to (1,0,0); A.v1, B.v0 stay at the reference.
 *          decoded A.v0 = (1,0.5,0) (changed vertex, error 0.5 on y),
 *          A.v1 = (1,0,0.75) (unchanged vertex: counts for RMS/KG, not PSNR).
 *          PMSE_raw = mean over changed nodes {A} of mean over changed
 *          vertices {v0} of (0.5^2)/3 = 1/12. R = 1 -> PSNR = 10 log10 12.
 * frame 1: only B.v0 moves to (0,2,0) (A.v0 equals the previous original).
 *          decoded B.v0 = (0,2,0.25): PMSE_raw = 0.0625/3 = 1/48, R = 2 ->
 *          PSNR = 10 log10(4 * 48) = 10 log10 192.
 * frame 2: nothing moves: no PSNR. decoded A.v0 = (2.5,0,0): error 1.5.
 * Summary, R = 2: frame 0 becomes 10 log10 48, mean = 5 log10(48 * 192).
 * ||A-A'||^2 = 0.25 + 0.5625 + 0.0625 + 2.25 = 3.125.
 * ||A-E(A)||^2: frame 0 centroid (2/3,0,0): 1/9 + 1/9 + 4/9 = 6/9; frames 1
 * and 2 centroid (2/3,2/3,0): 5/9 + 5/9 + 20/9 = 30/9 each; total 66/9.
 * KG = 100 sqrt(3.125 / (66/9)); RMS = sqrt(3.125 / 27); max abs 1.5.
 */
static const float orig[3][9] = {
    {1, 0, 0, 1, 0, 0, 0, 0, 0},
    {1, 0, 0, 1, 0, 0, 0, 2, 0},
    {1, 0, 0, 1, 0, 0, 0, 2, 0},
};
static const float dec[3][9] = {
    {1, 0.5f, 0, 1, 0, 0.75f, 0, 0, 0},
    {1, 0, 0, 1, 0, 0, 0, 2, 0.25f},
    {2.5f, 0, 0, 1, 0, 0, 0, 2, 0},
};

static void check_summary(const WfMetrics *m)
{
  WfMetricsSummary s;
  wf_metrics_summary(m, &s);
  CHECK(s.frames == 3 && s.psnr_frames == 2);
  CHECK(s.peak == 2.0);
  CHECK_MSG(NEAR(s.mean_psnr_db, 5.0 * log10(48.0 * 192.0)), "mean %.12f", s.mean_psnr_db);
  CHECK(NEAR(s.mean_psnr_db, 19.822712330395685));
  CHECK_MSG(NEAR(s.kg_error, 100.0 * sqrt(3.125 * 9.0 / 66.0)), "kg %.12f", s.kg_error);
  CHECK(NEAR(s.kg_error, 65.27912098338669));
  CHECK(NEAR(s.rms_error, sqrt(3.125 / 27.0)));
  CHECK(s.max_abs_error == 1.5);
  CHECK(NEAR(wf_metrics_node_psnr(m, 0), 10.0 * log10(48.0)));
  CHECK(NEAR(wf_metrics_node_psnr(m, 1), 10.0 * log10(192.0)));
  CHECK(isnan(wf_metrics_node_psnr(m, 2))); /* out of range */
}

static void test_hand_case(void)
{
  WfScene *scene = make_scene();
  WfMetrics *m = wf_metrics_new(scene, 3);
  CHECK(m != NULL);
  WfMetricsFrame f;
  CHECK_OK(wf_metrics_add(m, orig[0], dec[0], &f));
  CHECK(f.has_psnr && NEAR(f.pmse_raw, 1.0 / 12.0));
  CHECK_MSG(NEAR(f.psnr_db, 10.0 * log10(12.0)), "psnr %.12f", f.psnr_db);
  CHECK(f.max_abs_error == 0.75);
  CHECK_OK(wf_metrics_add(m, orig[1], dec[1], &f));
  CHECK(f.has_psnr && NEAR(f.pmse_raw, 1.0 / 48.0));
  CHECK(NEAR(f.psnr_db, 10.0 * log10(192.0)));
  CHECK(NEAR(f.psnr_db, 22.833012287035498));
  CHECK(f.max_abs_error == 0.25);
  CHECK_OK(wf_metrics_add(m, orig[2], dec[2], &f));
  CHECK(!f.has_psnr && f.max_abs_error == 1.5);
  CHECK(wf_metrics_add(m, orig[2], dec[2], NULL) == WF_ERR_BUFFER_TOO_SMALL);
  check_summary(m);

  /* Reset gives the same figures again. */
  wf_metrics_reset(m);
  WfMetricsSummary s;
  wf_metrics_summary(m, &s);
  CHECK(s.frames == 0 && s.psnr_frames == 0 && s.peak == 0 && s.kg_error == 0);
  CHECK(isnan(wf_metrics_node_psnr(m, 0)));
  for (int k = 0; k < 3; k++)
    CHECK_OK(wf_metrics_add(m, orig[k], dec[k], NULL));
  check_summary(m);

  /* Non-finite input is refused and changes nothing. */
  wf_metrics_reset(m);
  float bad[9];
  memcpy(bad, dec[0], sizeof(bad));
  bad[4] = NAN;
  CHECK(wf_metrics_add(m, orig[0], bad, NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_metrics_add(m, NULL, bad, NULL) == WF_ERR_BAD_ARG);
  wf_metrics_summary(m, &s);
  CHECK(s.frames == 0);
  wf_metrics_free(m);
  wf_scene_free(scene);
}

static void test_perfect(void)
{
  WfScene *scene = make_scene();
  WfMetrics *m = wf_metrics_new(scene, 2);
  WfMetricsFrame f;
  CHECK_OK(wf_metrics_add(m, orig[1], orig[1], &f));
  CHECK(f.has_psnr && f.psnr_db == WF_PSNR_MAX && f.pmse_raw == 0.0);
  WfMetricsSummary s;
  wf_metrics_summary(m, &s);
  CHECK(s.mean_psnr_db == WF_PSNR_MAX && s.kg_error == 0.0 && s.rms_error == 0.0);
  /* The reference itself as the first frame: nothing changed. */
  wf_metrics_reset(m);
  const float ref[9] = {0, 0, 0, 1, 0, 0, 0, 0, 0};
  CHECK_OK(wf_metrics_add(m, ref, ref, &f));
  CHECK(!f.has_psnr);
  wf_metrics_summary(m, &s);
  CHECK(s.psnr_frames == 0 && s.mean_psnr_db == 0.0);
  wf_metrics_free(m);
  wf_metrics_free(NULL);
  CHECK(wf_metrics_new(NULL, 4) == NULL);
  wf_scene_free(scene);
}

/* A node that never moved has no PSNR (NAN); a node whose errors exceed R
 * has a genuine negative one. A.v0 moves by 0.1 on x (R = 0.1) and decodes
 * 1 off on y: PMSE_raw = 1/3, PSNR = -10 log10((1/3) / 0.01) < 0. B stays. */
static void test_node_psnr_sign(void)
{
  WfScene *scene = make_scene();
  WfMetrics *m = wf_metrics_new(scene, 2);
  const float o[9] = {0.1f, 0, 0, 1, 0, 0, 0, 0, 0};
  const float d[9] = {0.1f, 1, 0, 1, 0, 0, 0, 0, 0};
  CHECK_OK(wf_metrics_add(m, o, d, NULL));
  CHECK_OK(wf_metrics_add(m, o, d, NULL)); /* nothing moves: not averaged */
  double r = (double)0.1f;
  double want = -10.0 * log10((1.0 / 3.0) / (r * r));
  double a = wf_metrics_node_psnr(m, 0);
  CHECK_MSG(!isnan(a) && a < 0 && NEAR(a, want), "node A %.12f, want %.12f", a, want);
  CHECK(isnan(wf_metrics_node_psnr(m, 1)));
  CHECK(isnan(wf_metrics_node_psnr(NULL, 0)));
  wf_metrics_free(m);
  wf_scene_free(scene);
}

int main(void)
{
  test_hand_case();
  test_perfect();
  test_node_psnr_sign();
  return WFTEST_RESULT();
}
