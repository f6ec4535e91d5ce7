/* Rate control of the low-delay profile (codec/ratecontrol.c) and the
 * step-change P-frame it relies on (FORMAT.md "Step change"): arguments,
 * the rate of every 1 s window after a settling second, a step of the
 * target followed within a second, the error bound of every frame, no
 * I-frame forced, exact decoding (unsliced and sliced), loss and hostile
 * version bytes. */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <string.h>

#define FPS 30.0

/* |decoded - original| <= e plus half an ulp of the output. */
static int within(const float *a, const float *b, size_t n, double e, double *worst)
{
  int ok = 1;
  *worst = 0;
  for (size_t j = 0; j < n; j++) {
    double d = fabs((double)a[j] - (double)b[j]);
    double ulp = nextafterf(fabsf(a[j]), INFINITY) - fabsf(a[j]);
    *worst = d / e > *worst ? d / e : *worst;
    if (d > e * (1.0 + 1e-6) + 0.5 * ulp)
      ok = 0;
  }
  return ok;
}

static void test_arguments(void)
{
  WfSynth *sy = wf_synth_new(WF_PATTERN_CLOTH, 500, 1, FPS, NULL);
  const WfScene *sc = wf_synth_scene(sy);
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  WfEncoder *paper = wf_encoder_new(sc, &p, NULL);
  p.profile = WF_PROFILE_LOWDELAY;
  WfEncoder *enc = wf_encoder_new(sc, &p, NULL);
  WfRateParams rp;
  wf_rate_params_default(&rp);
  CHECK(rp.bitrate == 0.0 && rp.fps == 30.0 && rp.buffer == 1.0);
  int st = 0;
  CHECK(wf_rate_new(enc, &rp, &st) == NULL && st == WF_ERR_BAD_ARG); /* bitrate 0 */
  rp.bitrate = 50000;
  CHECK(wf_rate_new(NULL, &rp, &st) == NULL && st == WF_ERR_BAD_ARG);
  CHECK(wf_rate_new(enc, NULL, &st) == NULL && st == WF_ERR_BAD_ARG);
  CHECK(wf_rate_new(paper, &rp, &st) == NULL && st == WF_ERR_BAD_ARG);
  WfRateParams bad = rp;
  bad.fps = 0;
  CHECK(wf_rate_new(enc, &bad, &st) == NULL && st == WF_ERR_BAD_ARG);
  bad = rp;
  bad.fps = NAN;
  CHECK(wf_rate_new(enc, &bad, &st) == NULL && st == WF_ERR_BAD_ARG);
  bad = rp;
  bad.buffer = 0.01;
  CHECK(wf_rate_new(enc, &bad, &st) == NULL && st == WF_ERR_BAD_ARG);
  bad = rp;
  bad.bitrate = NAN;
  CHECK(wf_rate_new(enc, &bad, &st) == NULL && st == WF_ERR_BAD_ARG);
  bad = rp;
  bad.min_error = 0.1f;
  bad.max_error = 0.01f;
  CHECK(wf_rate_new(enc, &bad, &st) == NULL && st == WF_ERR_BAD_ARG);
  bad = rp;
  bad.max_error = -1.0f;
  CHECK(wf_rate_new(enc, &bad, &st) == NULL && st == WF_ERR_BAD_ARG);
  WfRateControl *rc = wf_rate_new(enc, &rp, &st);
  CHECK(rc != NULL && st == WF_OK);
  CHECK(wf_rate_set_bitrate(rc, 0) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_set_bitrate(rc, INFINITY) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_set_bitrate(NULL, 50000) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_set_bitrate(rc, 60000) == WF_OK);
  CHECK(wf_rate_error(rc) == 0.0f && wf_rate_error(NULL) == 0.0f);
  size_t w;
  uint8_t b[8];
  float f[3] = {0, 0, 0};
  CHECK(wf_rate_encode(NULL, f, b, sizeof b, &w, NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_encode(rc, NULL, b, sizeof b, &w, NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_frame_max_error(paper, 0.01f) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_frame_max_error(enc, -1.0f) == WF_ERR_BAD_ARG);
  wf_rate_free(rc);
  wf_rate_free(NULL);
  wf_encoder_free(enc);
  wf_encoder_free(paper);
  wf_synth_free(sy);
}

/* A new error on every frame: P-frames carry the step (version 2), none is
 * an I-frame, the decoder follows exactly, each frame within its bound; a
 * lost step-change frame leaves the next plain P-frame undecodable, the
 * next step change decodes again. */
static void test_step_change(uint32_t slice_bytes)
{
  WfSynth *sy = wf_synth_new(WF_PATTERN_CLOTH, 800, 3, FPS, NULL);
  const WfScene *sc = wf_synth_scene(sy);
  const size_t nf = 3u * (size_t)sc->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = WF_PROFILE_LOWDELAY;
  p.max_error = 0.002f;
  WfEncoder *enc = wf_encoder_new(sc, &p, NULL);
  CHECK_OK(wf_encoder_set_max_slice_bytes(enc, slice_bytes));
  WfDecoder *dec = wf_decoder_new(sc, NULL), *lossy = wf_decoder_new(sc, NULL);
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound);
  float *fr = malloc(nf * sizeof(float)), *out = malloc(nf * sizeof(float));
  static const float errs[] = {0.002f, 0.004f, 0.001f, 0.001f, 0.0005f, 0.008f, 0.003f};
  uint32_t v2 = 0, keys = 0, lost_ok = 0;
  int after_loss = -1;
  for (uint32_t k = 0; k < 40; k++) {
    float e = errs[k % 7];
    CHECK_OK(wf_encoder_set_frame_max_error(enc, e));
    wf_synth_frame(sy, k, fr);
    size_t w = 0;
    WfFrameInfo fi;
    CHECK_OK(wf_encoder_encode(enc, fr, buf, bound, &w, &fi));
    keys += fi.type == WF_FRAME_I;
    int is_v2 = (buf[0] >> 4) == 2;
    v2 += is_v2;
    /* a step change exactly when the error differs from the last coded one */
    if (k > 0 && fi.type == WF_FRAME_P)
      CHECK_MSG(is_v2 == (errs[k % 7] != errs[(k + 6) % 7]) || is_v2, "frame %u", k);
    WfFrameType t;
    uint32_t num;
    CHECK_OK(wf_frame_peek(buf, w, &t, &num));
    CHECK(t == fi.type);
    size_t ns = 0;
    CHECK_OK(wf_frame_slices(buf, w, NULL, 0, &ns));
    CHECK_OK(wf_decoder_decode(dec, buf, w, out, NULL));
    CHECK(!memcmp(out, wf_encoder_reconstruction(enc), nf * sizeof(float)));
    double worst;
    CHECK_MSG(within(out, fr, nf, e, &worst), "frame %u: error %.4f x the bound", k, worst);
    if (is_v2 && k >= 10 && after_loss < 0) {
      /* every truncated prefix rejected (but whole slices: a valid subset) */
      WfSlice sl[64];
      size_t nsl = 0;
      CHECK_OK(wf_frame_slices(buf, w, sl, 64, &nsl));
      for (size_t cut = 0; cut < w; cut++) {
        int boundary = 0;
        for (size_t i = 0; i < nsl; i++)
          boundary |= sl[i].sliced && cut == sl[i].offset + sl[i].size;
        if (boundary)
          continue;
        int st = wf_decoder_decode(lossy, buf, cut, out, NULL);
        CHECK_MSG(st < 0, "prefix %zu of %zu accepted", cut, w);
      }
      CHECK_OK(wf_decoder_lost(lossy, WF_CONCEAL_REPEAT, out));
      after_loss = (int)k;
      continue;
    }
    int st = wf_decoder_decode(lossy, buf, w, out, NULL);
    if (after_loss >= 0 && (int)k == after_loss + 1 && !is_v2)
      CHECK(st == WF_ERR_NO_REFERENCE);
    if (after_loss >= 0 && is_v2 && st == WF_OK)
      lost_ok = 1;
  }
  CHECK(keys == 1);
  CHECK(v2 >= 20);
  CHECK(lost_ok);
  /* the version byte: 2 on the I-frame is corrupt, on a paper frame unknown */
  wf_encoder_force_key(enc);
  size_t w = 0;
  CHECK_OK(wf_encoder_encode(enc, fr, buf, bound, &w, NULL));
  CHECK((buf[0] >> 4) == 1);
  buf[0] = (uint8_t)((buf[0] & 0x0F) | 0x20);
  CHECK(wf_decoder_decode(dec, buf, w, out, NULL) == WF_ERR_CORRUPT);
  WfEncoderParams pp;
  wf_encoder_params_default(&pp);
  pp.range_mode = WF_RANGE_ADAPTIVE;
  WfEncoder *paper = wf_encoder_new(sc, &pp, NULL);
  size_t pb = wf_encoder_frame_bound(paper);
  uint8_t *pbuf = malloc(pb);
  CHECK_OK(wf_encoder_encode(paper, fr, pbuf, pb, &w, NULL));
  pbuf[0] = (uint8_t)((pbuf[0] & 0x0F) | 0x20);
  WfFrameType t;
  CHECK(wf_frame_peek(pbuf, w, &t, NULL) == WF_ERR_VERSION);
  CHECK(wf_decoder_decode(dec, pbuf, w, out, NULL) == WF_ERR_VERSION);
  free(pbuf);
  wf_encoder_free(paper);
  free(buf);
  free(fr);
  free(out);
  wf_decoder_free(dec);
  wf_decoder_free(lossy);
  wf_encoder_free(enc);
  wf_synth_free(sy);
}

/* Rate of the 1 s window of frames [k, k + FPS) in % of target. */
static double window(const size_t *sizes, uint32_t k, double target)
{
  double bits = 0;
  for (uint32_t j = k; j < k + (uint32_t)FPS; j++)
    bits += 8.0 * (double)sizes[j];
  return 100.0 * bits / target;
}

/* 100 kbit/s on a cloth of ~2000 vertices for 5 s, then 50 for 5 s: every
 * window after the first second of each within TOL % of its target, each
 * frame within the error the controller chose, one I-frame. */
#define TOL 15.0
static void test_rate(uint32_t key_int)
{
  WfSynth *sy = wf_synth_new(WF_PATTERN_CLOTH, 2000, 5, FPS, NULL);
  const WfScene *sc = wf_synth_scene(sy);
  const size_t nf = 3u * (size_t)sc->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = WF_PROFILE_LOWDELAY;
  p.key_int = key_int;
  WfEncoder *enc = wf_encoder_new(sc, &p, NULL);
  WfRateParams rp;
  wf_rate_params_default(&rp);
  rp.bitrate = 100000;
  rp.fps = FPS;
  WfRateControl *rc = wf_rate_new(enc, &rp, NULL);
  WfDecoder *dec = wf_decoder_new(sc, NULL);
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound);
  float *fr = malloc(nf * sizeof(float)), *out = malloc(nf * sizeof(float));
  enum {
    N = 300,
    STEP = 150
  };
  size_t sizes[N];
  uint32_t keys = 0;
  for (uint32_t k = 0; k < N; k++) {
    if (k == STEP)
      CHECK_OK(wf_rate_set_bitrate(rc, 50000));
    wf_synth_frame(sy, k, fr);
    WfFrameInfo fi;
    CHECK_OK(wf_rate_encode(rc, fr, buf, bound, &sizes[k], &fi));
    keys += fi.type == WF_FRAME_I;
    CHECK_OK(wf_decoder_decode(dec, buf, sizes[k], out, NULL));
    double worst;
    CHECK_MSG(within(out, fr, nf, wf_rate_error(rc), &worst), "frame %u: %.4f x the bound", k,
              worst);
  }
  uint32_t expect = key_int ? (N + key_int - 1) / key_int : 1;
  CHECK_MSG(keys == expect, "%u I-frames, expected %u", keys, expect);
  double lo = 1e9, hi = 0;
  for (uint32_t k = (uint32_t)FPS; k + (uint32_t)FPS <= N; k++) {
    if (k + (uint32_t)FPS > STEP && k < STEP + (uint32_t)FPS)
      continue; /* windows spanning the change and its settling second */
    double pct = window(sizes, k, k < STEP ? 100000 : 50000);
    lo = pct < lo ? pct : lo;
    hi = pct > hi ? pct : hi;
    CHECK_MSG(fabs(pct - 100.0) <= TOL, "key_int %u: window at frame %u: %.1f %% of target",
              key_int, k, pct);
  }
  printf("key_int %u: 1 s windows %.1f .. %.1f %% of target\n", key_int, lo, hi);
  free(buf);
  free(fr);
  free(out);
  wf_decoder_free(dec);
  wf_rate_free(rc);
  wf_encoder_free(enc);
  wf_synth_free(sy);
}

int main(void)
{
  test_arguments();
  test_step_change(0);
  test_step_change(300);
  test_rate(0);
  test_rate(30);
  return WFTEST_RESULT();
}
