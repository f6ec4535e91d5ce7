/* Rate control of the segment mode (codec/ratecontrol.c "segment mode",
 * docs/ratecontrol.md "Segment mode"): arguments, a segment coded again
 * leaves the encoder as if coded that way the first time, the rate of the
 * talking head follows the target (every segment and every 1 s window
 * after a settling one), every frame within its segment's error, and a
 * bitrate set while a segment is held applies to that segment. Sizes
 * only: nothing here depends on the machine's speed. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wireframe.h"
#include "wf_sim.h"
#include "wftest.h"

#define FPS 30.0
#define SEG 30u

/* |decoded - original| <= e plus the rounding of the output (the
 * prediction and the residual are summed in binary64, then rounded). */
static int within(const float *a, const float *b, size_t n, double e)
{
  for (size_t j = 0; j < n; j++) {
    double d = fabs((double)a[j] - (double)b[j]);
    double ulp = nextafterf(fabsf(a[j]), INFINITY) - fabsf(a[j]);
    if (d > e * (1.0 + 1e-6) + ulp)
      return 0;
  }
  return 1;
}

static void test_arguments(void)
{
  WfSynth *sy = wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 0, FPS, NULL);
  const WfScene *sc = wf_synth_scene(sy);
  WfSegmentParams sp;
  wf_segment_params_default(&sp);
  int st = 0;
  WfSegmentEncoder *seg = wf_segment_encoder_new(sc, &sp, &st);
  CHECK(seg != NULL);
  WfEncoderParams ep;
  wf_encoder_params_default(&ep);
  ep.profile = WF_PROFILE_LOWDELAY;
  WfEncoder *ld = wf_encoder_new(sc, &ep, NULL);

  /* the setter */
  const float auto_err = wf_segment_encoder_get_max_error(seg);
  CHECK(auto_err > 0.0f);
  CHECK(wf_segment_encoder_set_max_error(NULL, 0.01f) == WF_ERR_BAD_ARG);
  CHECK(wf_segment_encoder_set_max_error(seg, -1.0f) == WF_ERR_BAD_ARG);
  CHECK(wf_segment_encoder_set_max_error(seg, NAN) == WF_ERR_BAD_ARG);
  CHECK(wf_segment_encoder_set_max_error(seg, INFINITY) == WF_ERR_BAD_ARG);
  CHECK(wf_segment_encoder_get_max_error(seg) == auto_err);
  CHECK_OK(wf_segment_encoder_set_max_error(seg, 0.004f));
  CHECK(wf_segment_encoder_get_max_error(seg) == 0.004f);
  CHECK_OK(wf_segment_encoder_set_max_error(seg, 0.0f)); /* auto again */
  CHECK(wf_segment_encoder_get_max_error(seg) == auto_err);
  CHECK(wf_segment_encoder_get_max_error(NULL) == 0.0f);
  CHECK(wf_segment_encoder_pending_bytes(NULL) == 0);
  CHECK(wf_segment_encoder_pending_bytes(seg) == 0);
  /* nothing coded: nothing to code again */
  CHECK(wf_segment_encoder_recode(NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_segment_encoder_recode(seg) == WF_ERR_BAD_ARG);

  /* the controller */
  WfRateParams rp;
  wf_rate_params_default(&rp);
  CHECK(wf_rate_new_segment(seg, sc, &rp, &st) == NULL && st == WF_ERR_BAD_ARG); /* 0 */
  rp.bitrate = 10000;
  CHECK(wf_rate_new_segment(NULL, sc, &rp, &st) == NULL && st == WF_ERR_BAD_ARG);
  CHECK(wf_rate_new_segment(seg, NULL, &rp, &st) == NULL && st == WF_ERR_BAD_ARG);
  CHECK(wf_rate_new_segment(seg, sc, NULL, &st) == NULL && st == WF_ERR_BAD_ARG);
  WfRateParams bad = rp;
  bad.min_error = 0.1f;
  bad.max_error = 0.01f;
  CHECK(wf_rate_new_segment(seg, sc, &bad, &st) == NULL && st == WF_ERR_BAD_ARG);
  bad = rp;
  bad.fps = NAN;
  CHECK(wf_rate_new_segment(seg, sc, &bad, &st) == NULL && st == WF_ERR_BAD_ARG);
  WfRateControl *rc = wf_rate_new_segment(seg, sc, &rp, &st);
  WfRateControl *lrc = wf_rate_new(ld, &rp, NULL);
  CHECK(rc != NULL && st == WF_OK && lrc != NULL);
  const size_t n3 = 3u * (size_t)sc->num_vertices;
  float *f = malloc(n3 * sizeof(float));
  uint8_t b[64];
  size_t w = 0;
  wf_synth_frame(sy, 0, f);
  /* each kind refuses the other's calls */
  CHECK(wf_rate_encode(rc, f, b, sizeof b, &w, NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_push(lrc, f) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_flush(lrc) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_push(NULL, f) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_push(rc, NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_flush(NULL) == WF_ERR_BAD_ARG);
  CHECK_OK(wf_rate_flush(rc)); /* nothing held: nothing to do */
  /* a non-finite frame is refused and not held */
  f[5] = NAN;
  CHECK(wf_rate_push(rc, f) == WF_ERR_BAD_ARG);
  CHECK(wf_segment_encoder_held(seg) == 0);
  wf_synth_frame(sy, 0, f);
  CHECK_OK(wf_rate_push(rc, f));
  CHECK(wf_segment_encoder_held(seg) == 1);
  /* a short segment at the end: coded, its units pending; push refuses */
  CHECK_OK(wf_rate_flush(rc));
  CHECK(wf_segment_encoder_pending(seg) == 2);
  CHECK(wf_segment_encoder_pending_bytes(seg) ==
        wf_segment_encoder_access_size(seg)); /* one access unit */
  CHECK(wf_rate_push(rc, f) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_flush(rc) == WF_ERR_BAD_ARG);
  CHECK(wf_rate_error(rc) > 0.0f);
  /* once a unit is taken the segment cannot be coded again */
  CHECK_OK(wf_segment_encoder_recode(seg));
  CHECK(wf_segment_encoder_pending(seg) == 2);
  size_t n = 0;
  uint8_t *unit = malloc(wf_segment_encoder_next_size(seg));
  CHECK_OK(wf_segment_encoder_next(seg, unit, wf_segment_encoder_next_size(seg), &n, NULL));
  CHECK(wf_segment_encoder_recode(seg) == WF_ERR_BAD_ARG);
  free(unit);
  wf_rate_free(rc);
  wf_rate_free(lrc);
  wf_rate_free(NULL);
  free(f);
  wf_encoder_free(ld);
  wf_segment_encoder_free(seg);
  wf_synth_free(sy);
}

/* Codes frames [0, count) in segments at errors e[s] (s the segment), the
 * segment `again` first at e_first and then coded again at e[again], a key
 * basis asked for at segment key_at; decodes the access units into dec
 * (count frames). Returns the bytes of the units. */
static size_t code_errors(const WfScene *sc, const float *frames, uint32_t count,
                          const float *e, int again, float e_first, int key_at, float *dec)
{
  WfSegmentParams sp;
  wf_segment_params_default(&sp);
  sp.frames = SEG;
  sp.key_segments = 0;
  WfSegmentEncoder *enc = wf_segment_encoder_new(sc, &sp, NULL);
  WfSegmentDecoder *sd = wf_segment_decoder_new(sc, NULL);
  const size_t n3 = 3u * (size_t)sc->num_vertices;
  size_t cap = 0, used = 0;
  uint32_t frame = 0;
  uint8_t *au = NULL;
  if (!enc || !sd)
    return 0;
  for (uint32_t k = 0; k < count; k++) {
    const int s = (int)(k / SEG);
    if (k % SEG == 0 && s == key_at)
      wf_segment_encoder_force_key(enc);
    CHECK_OK(wf_segment_encoder_set_max_error(enc, s == again ? e_first : e[s]));
    CHECK_OK(wf_segment_encoder_push(enc, frames + k * n3));
    if (wf_segment_encoder_pending(enc) && s == again) {
      size_t first = wf_segment_encoder_pending_bytes(enc);
      CHECK_OK(wf_segment_encoder_set_max_error(enc, e[s]));
      CHECK_OK(wf_segment_encoder_recode(enc));
      CHECK(wf_segment_encoder_pending(enc) == SEG + 1u);
      CHECK(wf_segment_encoder_pending_bytes(enc) != first);
    }
    while (wf_segment_encoder_pending(enc) && frame < count) {
      size_t need = wf_segment_encoder_access_size(enc), n = 0;
      if (need > cap) {
        free(au);
        cap = need;
        au = malloc(cap);
      }
      CHECK_OK(wf_segment_encoder_next_access(enc, au, cap, &n, NULL));
      CHECK_OK(wf_segment_decoder_decode_access(sd, au, n, dec + frame * n3, NULL, NULL));
      used += n;
      frame++;
    }
  }
  CHECK(frame == count);
  free(au);
  wf_segment_decoder_free(sd);
  wf_segment_encoder_free(enc);
  return used;
}

/* Coding a segment again (its basis kept from the last one, or a key
 * basis requested in between) leaves the stream and the encoder exactly
 * as coding it that way the first time. */
static void test_recode_state(void)
{
  WfSynth *sy = wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 0, FPS, NULL);
  const WfScene *sc = wf_synth_scene(sy);
  const uint32_t count = 4 * SEG;
  const size_t n3 = 3u * (size_t)sc->num_vertices;
  float *frames = malloc(count * n3 * sizeof(float));
  for (uint32_t k = 0; k < count; k++)
    wf_synth_frame(sy, 200 + k, frames + k * n3);
  const float base = 1e-4f;
  const float e[4] = {base, 2.0f * base, base, 0.5f * base};
  float *da = malloc(count * n3 * sizeof(float)), *db = malloc(count * n3 * sizeof(float));
  for (int again = 0; again < 4; again++)
    for (int key_at = -1; key_at < 4; key_at += 2) {
      /* the same sizes and decoded frames (the bytes differ only in the
       * residual's table ids, which count the steps the encoder used) */
      size_t na = code_errors(sc, frames, count, e, -1, 0, key_at, da);
      size_t nb = code_errors(sc, frames, count, e, again, 4.0f * e[again], key_at, db);
      CHECK_MSG(na > 0 && na == nb && !memcmp(da, db, count * n3 * sizeof(float)),
                "segment %d coded again (key at %d): %zu bytes, first time %zu", again, key_at,
                nb, na);
    }
  free(da);
  free(db);
  free(frames);
  wf_synth_free(sy);
}

typedef struct Run {
  double seg_bits[64];   /* bits of segment s */
  double seg_target[64]; /* its budget when it was coded */
  uint32_t segments;
  double frame_bits[2048]; /* per frame: access units (a basis with its frame) */
  double frame_target[2048];
  uint32_t frames;
  int bound_ok;
} Run;

/* The talking head (frames from `start`) through the controller at
 * `kbps`, `to_kbps` from frame `change` on (set while that frame's
 * segment is held); decoded and checked against each segment's error. */
static void run_rate(uint32_t start, uint32_t count, double kbps, uint32_t change,
                     double to_kbps, Run *r)
{
  memset(r, 0, sizeof(*r));
  WfSynth *sy = wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 0, FPS, NULL);
  const WfScene *sc = wf_synth_scene(sy);
  WfSegmentParams sp;
  wf_segment_params_default(&sp);
  WfSegmentEncoder *enc = wf_segment_encoder_new(sc, &sp, NULL);
  WfSegmentDecoder *dec = wf_segment_decoder_new(sc, NULL);
  WfRateParams rp;
  wf_rate_params_default(&rp);
  rp.bitrate = 1000.0 * kbps;
  WfRateControl *rc = wf_rate_new_segment(enc, sc, &rp, NULL);
  const size_t n3 = 3u * (size_t)sc->num_vertices;
  float *frames = malloc((size_t)SEG * n3 * sizeof(float)), *out = malloc(n3 * sizeof(float));
  uint8_t *au = NULL;
  size_t cap = 0;
  double rate = rp.bitrate;
  uint32_t decoded = 0;
  r->bound_ok = 1;
  CHECK(enc && dec && rc && frames && out);
  for (uint32_t k = 0; k <= count && enc && dec && rc; k++) {
    if (k == change) {
      CHECK_OK(wf_rate_set_bitrate(rc, 1000.0 * to_kbps));
      rate = 1000.0 * to_kbps;
    }
    uint32_t held = wf_segment_encoder_held(enc);
    if (k < count) {
      wf_synth_frame(sy, start + k, frames + held * n3);
      CHECK_OK(wf_rate_push(rc, frames + held * n3));
      held++;
    } else {
      CHECK_OK(wf_rate_flush(rc));
    }
    if (!wf_segment_encoder_pending(enc))
      continue;
    CHECK(r->segments < 64);
    r->seg_bits[r->segments] = 8.0 * (double)wf_segment_encoder_pending_bytes(enc);
    r->seg_target[r->segments] = rate * held / FPS;
    r->segments++;
    const double err = wf_rate_error(rc);
    for (uint32_t t = 0; wf_segment_encoder_pending(enc); t++) {
      size_t need = wf_segment_encoder_access_size(enc), n = 0;
      if (need > cap) {
        free(au);
        cap = need;
        au = malloc(cap);
      }
      CHECK_OK(wf_segment_encoder_next_access(enc, au, cap, &n, NULL));
      CHECK_OK(wf_segment_decoder_decode_access(dec, au, n, out, NULL, NULL));
      if (!within(out, frames + t * n3, n3, err))
        r->bound_ok = 0;
      r->frame_bits[decoded] = 8.0 * (double)n;
      r->frame_target[decoded] = rate / FPS;
      decoded++;
    }
  }
  r->frames = decoded;
  CHECK(decoded == count);
  free(au);
  free(out);
  free(frames);
  wf_rate_free(rc);
  wf_segment_decoder_free(dec);
  wf_segment_encoder_free(enc);
  wf_synth_free(sy);
}

/* The lowest and highest rate of the 1 s windows that start at `from` or
 * later, in % of their frames' targets. */
static void windows(const Run *r, uint32_t from, double *lo, double *hi, double *mean)
{
  const uint32_t w = (uint32_t)FPS;
  double sum = 0;
  uint32_t n = 0;
  *lo = INFINITY;
  *hi = 0;
  for (uint32_t k = from; k + w <= r->frames; k++) {
    double bits = 0, target = 0;
    for (uint32_t j = k; j < k + w; j++) {
      bits += r->frame_bits[j];
      target += r->frame_target[j];
    }
    double pct = 100.0 * bits / target;
    *lo = fmin(*lo, pct);
    *hi = fmax(*hi, pct);
    sum += pct;
    n++;
  }
  *mean = n ? sum / n : 0;
}

static void test_rate_follows(void)
{
  /* 8 kbit/s, about half the rate of the automatic error */
  Run *r = calloc(1, sizeof(*r));
  run_rate(0, 600, 8.0, UINT32_MAX, 0, r);
  CHECK(r->bound_ok);
  double total = 0, target = 0, lo, hi, mean;
  for (uint32_t s = 1; s < r->segments; s++) {
    double pct = 100.0 * r->seg_bits[s] / r->seg_target[s];
    total += r->seg_bits[s];
    target += r->seg_target[s];
    /* measured 75.8-119.1 % over the 764 frames */
    CHECK_MSG(pct > 60.0 && pct < 140.0, "segment %u: %.1f %% of its budget", s, pct);
  }
  CHECK_MSG(fabs(100.0 * total / target - 100.0) < 5.0, "segments 1..: %.1f %% of the target",
            100.0 * total / target);
  /* a window across two segments also depends on how each spreads its
   * bits (the basis first): measured 64.7-134.7 % */
  windows(r, SEG, &lo, &hi, &mean);
  CHECK_MSG(lo > 50.0 && hi < 150.0 && fabs(mean - 100.0) < 6.0,
            "1 s windows: mean %.1f, %.1f-%.1f %%", mean, lo, hi);
  free(r);
}

/* A bitrate set while a segment is held applies to that segment: the
 * segment coded right after it is sized to the new budget. */
static void test_change_next_segment(void)
{
  static const double rates[][2] = {{12.0, 6.0}, {6.0, 12.0}};
  for (int c = 0; c < 2; c++) {
    Run *r = calloc(1, sizeof(*r));
    const uint32_t change = 8 * SEG + 11; /* frame 11 of the ninth segment */
    run_rate(0, 16 * SEG, rates[c][0], change, rates[c][1], r);
    CHECK(r->bound_ok);
    const double before = r->seg_bits[7] / (rates[c][0] * 1000.0),
                 after = r->seg_bits[8] / (rates[c][1] * 1000.0);
    CHECK_MSG(before > 0.75 && before < 1.25, "%g -> %g kbit/s: segment 7 at %.1f %% of %g",
              rates[c][0], rates[c][1], 100.0 * before, rates[c][0]);
    CHECK_MSG(after > 0.7 && after < 1.3, "%g -> %g kbit/s: segment 8 at %.1f %% of %g",
              rates[c][0], rates[c][1], 100.0 * after, rates[c][1]);
    /* and the segments after it, together */
    double bits = 0, target = 0;
    for (uint32_t s = 9; s < 16; s++) {
      bits += r->seg_bits[s];
      target += r->seg_target[s];
    }
    CHECK_MSG(fabs(100.0 * bits / target - 100.0) < 10.0,
              "%g -> %g kbit/s: segments 9..15 at %.1f %%", rates[c][0], rates[c][1],
              100.0 * bits / target);
    CHECK(r->segments == 16);
    free(r);
  }
}

int main(void)
{
  test_arguments();
  test_recode_state();
  test_rate_follows();
  test_change_next_segment();
  if (wftest_failures)
    fprintf(stderr, "%d failures\n", wftest_failures);
  return wftest_failures ? 1 : 0;
}
