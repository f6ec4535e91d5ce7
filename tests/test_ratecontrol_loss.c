/* Rate control under loss and its buffer model (codec/ratecontrol.c,
 * FORMAT.md "Step change"): a lost step-change frame costs no more than
 * the frames until the next frame that carries the step (its repeats), not
 * the frames until the next I-frame; without repeats the next plain P-frame
 * names an unknown table and is reported as such (WF_ERR_NO_REFERENCE, on
 * which wfdec asks for a key unit). The repeats stay within their bound,
 * the bucket never overflows, the 1 s windows stay within about 10 % of
 * the target after the first second, a frame coded again leaves encoder and
 * decoder in step (bit-exact), unsliced and sliced. */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <string.h>

#define FPS 30.0
#define N 240u
/* The low-delay modes that weigh the previous motion carry the error of a
 * concealed frame into the following ones (FORMAT.md "Profile: low-delay",
 * "Loss"): over these 240 frames without an I-frame the error grew to at
 * most 3.6 times the drift the loss left (a profile without them: 1). */
#define DRIFT_GROWTH 4.0

typedef struct Stream {
  uint8_t *data;
  size_t size[N];
  size_t offset[N];
  WfFrameType type[N];
  int step[N];       /* a P-frame with a table (version 2) */
  uint32_t table[N]; /* table id */
  double bound[N];   /* the frame's error target */
  uint32_t changes, repeats;
} Stream;

/* Codes N frames of the talking head (a still spell, bursts) at kbit/s
 * with the given repeats; checks the bucket and the windows on the way. */
static void encode(const WfSynth *sy, double kbps, uint32_t repeats, uint32_t slice_bytes,
                   Stream *s)
{
  const WfScene *sc = wf_synth_scene(sy);
  const size_t nf = 3u * (size_t)sc->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = WF_PROFILE_LOWDELAY;
  WfEncoder *enc = wf_encoder_new(sc, &p, NULL);
  CHECK_OK(wf_encoder_set_max_slice_bytes(enc, slice_bytes));
  WfRateParams rp;
  wf_rate_params_default(&rp);
  CHECK(rp.table_repeats == WF_RATE_TABLE_REPEATS);
  rp.bitrate = 1000.0 * kbps;
  rp.fps = FPS;
  rp.table_repeats = repeats;
  WfRateControl *rc = wf_rate_new(enc, &rp, NULL);
  WfDecoder *dec = wf_decoder_new(sc, NULL);
  const size_t bound = wf_encoder_frame_bound(enc);
  s->data = malloc(bound * N);
  float *fr = malloc(nf * sizeof(float)), *out = malloc(nf * sizeof(float));
  size_t pos = 0;
  int since_change = -1; /* coded P-frames since the last step change */
  uint32_t prev_table = 0;
  s->changes = s->repeats = 0;
  for (uint32_t k = 0; k < N; k++) {
    wf_synth_frame(sy, k, fr);
    WfFrameInfo fi;
    CHECK_OK(wf_rate_encode(rc, fr, s->data + pos, bound, &s->size[k], &fi));
    CHECK_MSG(wf_rate_fullness(rc) <= 1.0, "frame %u: the bucket overflows (%.3f)", k,
              wf_rate_fullness(rc));
    const uint8_t *b = s->data + pos;
    s->offset[k] = pos;
    s->type[k] = fi.type;
    s->step[k] = fi.type == WF_FRAME_P && (b[0] >> 4) == 2;
    s->table[k] = b[5];
    s->bound[k] = wf_rate_error(rc);
    /* A repeat names the current table; a change a new one. */
    if (s->step[k] && s->table[k] == prev_table) {
      s->repeats++;
      CHECK_MSG(since_change >= 0 && since_change < (int)repeats,
                "frame %u: a repeat %d frames after the change (repeats %u)", k, since_change,
                repeats);
    } else if (s->step[k]) {
      s->changes++;
      since_change = -1;
    }
    if (fi.type == WF_FRAME_I)
      since_change = 1000;
    if (fi.type == WF_FRAME_P)
      since_change++;
    if (fi.type != WF_FRAME_EMPTY)
      prev_table = s->table[k];
    /* the decoder follows exactly, frames coded again or not */
    CHECK_OK(wf_decoder_decode(dec, b, s->size[k], out, NULL));
    CHECK_MSG(!memcmp(out, wf_encoder_reconstruction(enc), nf * sizeof(float)),
              "frame %u: decoder and encoder differ", k);
    pos += s->size[k];
  }
  /* the 1 s windows after the first second: the aim is 10 % (measured
   * 91.1-108.8 %); 12 leaves room for changes of the coder's sizes */
  double lo = 1e9, hi = 0;
  for (uint32_t k = (uint32_t)FPS; k + (uint32_t)FPS <= N; k++) {
    double bits = 0;
    for (uint32_t j = k; j < k + (uint32_t)FPS; j++)
      bits += 8.0 * (double)s->size[j];
    double pct = 100.0 * bits / (1000.0 * kbps);
    lo = pct < lo ? pct : lo;
    hi = pct > hi ? pct : hi;
  }
  printf("%.0f kbit/s, repeats %u, slices %u: windows %.1f .. %.1f %%, %u step changes, %u "
         "repeats, %llu frames coded again\n",
         kbps, repeats, slice_bytes, lo, hi, s->changes, s->repeats,
         (unsigned long long)wf_rate_recoded(rc));
  CHECK_MSG(lo >= 88.0 && hi <= 112.0, "windows %.1f .. %.1f %% of the target", lo, hi);
  CHECK(s->changes >= 10);
  CHECK(s->repeats <= repeats * s->changes);
  if (repeats)
    CHECK(s->repeats > 0);
  free(fr);
  free(out);
  wf_decoder_free(dec);
  wf_rate_free(rc);
  wf_encoder_free(enc);
}

/* Decodes the stream with frame lost dropped. Returns the frames after it
 * that did not decode; every frame from the first decoded one on must
 * decode, within its bound plus the drift the loss left. */
static uint32_t decode_losing(const WfSynth *sy, const Stream *s, uint32_t lost)
{
  const WfScene *sc = wf_synth_scene(sy);
  const size_t nf = 3u * (size_t)sc->num_vertices;
  WfDecoder *dec = wf_decoder_new(sc, NULL), *ref = wf_decoder_new(sc, NULL);
  float *out = malloc(nf * sizeof(float)), *good = malloc(nf * sizeof(float));
  float *fr = malloc(nf * sizeof(float));
  uint32_t failed = 0;
  int recovered = 0, regrid = 0;
  double drift = 0;
  for (uint32_t k = 0; k < N; k++) {
    const uint8_t *b = s->data + s->offset[k];
    CHECK_OK(wf_decoder_decode(ref, b, s->size[k], good, NULL));
    int st;
    if (k == lost) {
      st = wf_decoder_lost(dec, WF_CONCEAL_EXTRAPOLATE, out);
      CHECK_OK(st);
    } else {
      st = wf_decoder_decode(dec, b, s->size[k], out, NULL);
      if (st) {
        CHECK_MSG(st == WF_ERR_NO_REFERENCE, "frame %u after losing %u: %s", k, lost,
                  wf_strerror(st));
        CHECK_MSG(!recovered, "frame %u after losing %u: undecodable after recovery", k, lost);
        failed++;
        CHECK_OK(wf_decoder_lost(dec, WF_CONCEAL_EXTRAPOLATE, out));
      } else if (k > lost) {
        recovered = 1;
      }
    }
    /* the loss leaves a drift (the base differs); a step change regrids it
     * by at most one step */
    if (k == lost || (st && k > lost)) {
      regrid = 1;
      for (size_t j = 0; j < nf; j++) {
        double d = fabs((double)out[j] - (double)good[j]);
        drift = d > drift ? d : drift;
      }
    } else if (k > lost && recovered) {
      if (s->step[k] || (regrid && s->type[k] == WF_FRAME_P))
        drift += 2.0 * s->bound[k];
      regrid = regrid && s->type[k] != WF_FRAME_P;
      wf_synth_frame(sy, k, fr);
      double worst = 0;
      for (size_t j = 0; j < nf; j++) {
        double d = fabs((double)out[j] - (double)good[j]);
        worst = d > worst ? d : worst;
      }
      CHECK_MSG(worst <= DRIFT_GROWTH * drift + 1e-6, "frame %u: off by %g, drift %g", k,
                worst, drift);
    }
  }
  free(out);
  free(good);
  free(fr);
  wf_decoder_free(dec);
  wf_decoder_free(ref);
  return failed;
}

/* Every step change of the stream lost in turn. */
static void test_loss(uint32_t slice_bytes)
{
  WfSynth *sy = wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 0, FPS, NULL);
  Stream s, plain;
  encode(sy, 30.0, WF_RATE_TABLE_REPEATS, slice_bytes, &s);
  uint32_t tried = 0, worst = 0;
  for (uint32_t k = 1; k < N && tried < 24; k++) {
    if (!s.step[k] || s.table[k] == s.table[k - 1])
      continue;
    tried++;
    /* what can fail: the EMPTY frames before the next frame that carries
     * the step (they name its table), nothing else */
    uint32_t allowed = 0;
    for (uint32_t j = k + 1; j < N && s.type[j] == WF_FRAME_EMPTY; j++)
      allowed++;
    uint32_t failed = decode_losing(sy, &s, k);
    CHECK_MSG(failed <= allowed,
              "step change at frame %u lost: %u frames undecodable (%u "
              "EMPTY frames before the next step)",
              k, failed, allowed);
    worst = failed > worst ? failed : worst;
  }
  CHECK(tried >= 10);
  printf("repeats %u: %u step changes lost one at a time, at most %u frames undecodable\n",
         WF_RATE_TABLE_REPEATS, tried, worst);

  /* Without repeats: the loss of a step change followed by a plain P-frame
   * leaves it undecodable (reported as no reference). */
  encode(sy, 30.0, 0, slice_bytes, &plain);
  CHECK(plain.repeats == 0);
  uint32_t hurt = 0, lost_max = 0;
  tried = 0;
  for (uint32_t k = 1; k < N && tried < 24; k++) {
    if (!plain.step[k])
      continue;
    tried++;
    uint32_t failed = decode_losing(sy, &plain, k);
    hurt += failed > 0;
    lost_max = failed > lost_max ? failed : lost_max;
  }
  printf("repeats 0: %u step changes lost one at a time, %u cost frames, up to %u\n", tried,
         hurt, lost_max);
  CHECK(hurt > 0);
  free(s.data);
  free(plain.data);
  wf_synth_free(sy);
}

int main(void)
{
  test_loss(0);
  test_loss(200);
  return WFTEST_RESULT();
}
