/* Frame coding: round trips, quantiser error bound, frame types, levels,
 * concealment, truncation, hostile headers, random input, the frame bound. */
#include "wireframe.h"
#include "wftest.h"

#include <float.h>
#include <math.h>
#include <string.h>

static uint64_t rng_state;

/* Node 0 "grid": moves on all axes, some vertices rest in some frames.
 * Node 1 "static": never moves. Node 2 "arm": moves in x and y only.
 * Frame EMPTY_AT repeats the frame before it. */
#define NV0 60u
#define NV1 20u
#define NV2 30u
#define NV (NV0 + NV1 + NV2)
#define NF 40u
#define EMPTY_AT 10u

typedef struct Seq {
  WfScene *scene;
  float *frames; /* NF * 3 * NV */
} Seq;

static WfScene *make_scene(uint32_t seed)
{
  rng_state = seed;
  WfScene *s = wf_scene_new();
  float pos[3 * NV0];
  uint32_t tri[3 * 4];
  for (uint32_t v = 0; v < NV0; v++) {
    pos[3 * v] = (float)(v % 10);
    pos[3 * v + 1] = (float)(v / 10);
    pos[3 * v + 2] = 0.0f;
  }
  for (uint32_t f = 0; f < 4; f++) {
    tri[3 * f] = f;
    tri[3 * f + 1] = f + 1;
    tri[3 * f + 2] = f + 10;
  }
  CHECK_OK(wf_scene_add_node(s, "grid", NV0, pos, 4, NULL, tri));
  for (uint32_t v = 0; v < NV1; v++)
    for (unsigned i = 0; i < 3; i++)
      pos[3 * v + i] = (float)(wfrng_unit(&rng_state) * 2.0 - 1.0);
  CHECK_OK(wf_scene_add_node(s, "static", NV1, pos, 1, NULL, tri));
  for (uint32_t v = 0; v < NV2; v++) {
    pos[3 * v] = 20.0f + (float)wfrng_unit(&rng_state);
    pos[3 * v + 1] = (float)wfrng_unit(&rng_state);
    pos[3 * v + 2] = -3.0f + (float)v * 0.1f;
  }
  CHECK_OK(wf_scene_add_node(s, "arm", NV2, pos, 0, NULL, NULL));
  return s;
}

static Seq make_seq(uint32_t seed)
{
  Seq q;
  q.scene = make_scene(seed);
  q.frames = malloc(sizeof(float) * NF * 3 * NV);
  float ref[3 * NV];
  wf_scene_reference_frame(q.scene, ref);
  double phase[3 * NV], amp[3 * NV];
  for (uint32_t j = 0; j < 3 * NV; j++) {
    phase[j] = wfrng_unit(&rng_state) * 6.28;
    amp[j] = 0.05 + wfrng_unit(&rng_state);
  }
  for (uint32_t f = 0; f < NF; f++) {
    float *fr = q.frames + (size_t)f * 3 * NV;
    if (f == EMPTY_AT) {
      memcpy(fr, fr - 3 * NV, sizeof(float) * 3 * NV);
      continue;
    }
    for (uint32_t v = 0; v < NV; v++)
      for (unsigned i = 0; i < 3; i++) {
        uint32_t j = 3 * v + i;
        double d = amp[j] * sin(0.3 * f + phase[j]) + 0.01 * (wfrng_unit(&rng_state) - 0.5);
        int moves = 1;
        if (v >= NV0 && v < NV0 + NV1)
          moves = 0; /* static node */
        if (v >= NV0 + NV1 && i == 2)
          moves = 0; /* arm: no z motion */
        if (v < NV0 && (v + f) % 5 == 0 && f > 0)
          d = (fr - 3 * NV)[j] - ref[j]; /* rests: same as the frame before */
        fr[j] = moves ? ref[j] + (float)d : ref[j];
      }
  }
  return q;
}

static void free_seq(Seq *q)
{
  wf_scene_free(q->scene);
  free(q->frames);
}

static const float *frame_at(const Seq *q, uint32_t f)
{
  return q->frames + (size_t)f * 3 * NV;
}

/* The step the encoder must use in sequence mode (range includes 0). */
static void expected_steps(const Seq *q, uint32_t levels, float delta[9])
{
  float ref[3 * NV];
  wf_scene_reference_frame(q->scene, ref);
  for (uint32_t n = 0; n < 3; n++) {
    uint32_t first = wf_scene_node_offset(q->scene, n);
    uint32_t count = q->scene->nodes[n].num_vertices;
    for (unsigned i = 0; i < 3; i++) {
      float lo = 0, hi = 0;
      for (uint32_t f = 0; f < NF; f++)
        for (uint32_t v = first; v < first + count; v++) {
          float d = frame_at(q, f)[3 * v + i] - ref[3 * v + i];
          lo = d < lo ? d : lo;
          hi = d > hi ? d : hi;
        }
      delta[3 * n + i] = (float)(((double)hi - lo) / (double)(levels - 1));
    }
  }
}

static int node_of(uint32_t v)
{
  return v < NV0 ? 0 : v < NV0 + NV1 ? 1 : 2;
}

static WfEncoder *seq_encoder(const Seq *q, uint32_t levels, uint32_t key_int)
{
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.levels = levels;
  p.key_int = key_int;
  int st = -100;
  WfEncoder *enc = wf_encoder_new(q->scene, &p, &st);
  CHECK(enc && st == WF_OK);
  CHECK_OK(wf_encoder_set_sequence_ranges(enc, q->frames, NF));
  return enc;
}

/* Codes the whole sequence; checks decoder == encoder bit-exactly, the
 * error bound, info consistency and the frame types against key_int.
 * Stores the coded frames in frames/sizes when non-NULL. */
static void round_trip(uint32_t seed, uint32_t levels, uint32_t key_int)
{
  Seq q = make_seq(seed);
  WfEncoder *enc = seq_encoder(&q, levels, key_int);
  WfDecoder *dec = wf_decoder_new(q.scene, NULL);
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound);
  float out[3 * NV], ref[3 * NV];
  float delta[9];
  expected_steps(&q, levels, delta);
  wf_scene_reference_frame(q.scene, ref);
  for (uint32_t f = 0; f < NF; f++) {
    size_t n = 0;
    WfFrameInfo ei, di;
    CHECK_OK(wf_encoder_encode(enc, frame_at(&q, f), buf, bound, &n, &ei));
    CHECK(n <= bound && n == ei.bytes);
    int want_i = f == 0 || (key_int && f % key_int == 0);
    WfFrameType want = want_i ? WF_FRAME_I : f == EMPTY_AT ? WF_FRAME_EMPTY : WF_FRAME_P;
    /* With 2 levels the step is the whole range: small motions quantise to 0. */
    if (want == WF_FRAME_P && levels == 2 && ei.type == WF_FRAME_EMPTY)
      want = WF_FRAME_EMPTY;
    CHECK_MSG(ei.type == want, "seed %u levels %u key %u frame %u: type %d, want %d", seed,
              levels, key_int, f, ei.type, want);
    CHECK_MSG(ei.clipped == 0, "seed %u frame %u: %u clipped", seed, f, ei.clipped);
    CHECK(ei.frame_number == f);
    WfFrameType pt;
    uint32_t pn;
    CHECK_OK(wf_frame_peek(buf, n, &pt, &pn));
    CHECK(pt == ei.type && pn == f);
    int st = wf_decoder_decode(dec, buf, n, out, &di);
    CHECK_MSG(st == WF_OK, "seed %u levels %u frame %u: decode %d", seed, levels, f, st);
    CHECK_MSG(memcmp(out, wf_encoder_reconstruction(enc), sizeof(out)) == 0,
              "seed %u levels %u frame %u: decoder differs from encoder", seed, levels, f);
    CHECK(di.type == ei.type && di.frame_number == ei.frame_number &&
          di.nodes_coded == ei.nodes_coded && di.bytes == n &&
          di.header_bits == ei.header_bits);
    double sum = ei.header_bits;
    for (unsigned i = 0; i < 3; i++) {
      CHECK(di.samples[i] == ei.samples[i]);
      CHECK(di.mask_bits[i] == ei.mask_bits[i] && di.value_bits[i] == ei.value_bits[i]);
      sum += ei.mask_bits[i] + ei.value_bits[i];
    }
    if (ei.type == WF_FRAME_EMPTY) {
      CHECK(n == 6 && ei.samples[0] + ei.samples[1] + ei.samples[2] == 0);
    } else {
      /* the range coder's termination: 24..32 bits, plus rounding */
      CHECK_MSG(8.0 * n - sum >= 22.0 && 8.0 * n - sum <= 34.0,
                "frame %u: %zu bytes, %.1f bits attributed", f, n, sum);
    }
    CHECK(ei.samples[2] <= NV0); /* node 2 has no z, node 1 nothing */
    /* error bound, and the static node / axis stays exactly put */
    const float *orig = frame_at(&q, f);
    for (uint32_t v = 0; v < NV; v++)
      for (unsigned i = 0; i < 3; i++) {
        uint32_t j = 3 * v + i;
        float d = delta[3 * node_of(v) + i];
        double err = fabs((double)out[j] - orig[j]);
        double tol = 0.5 * d + ldexp(fabs(orig[j]) + 4.0 * d * levels, -22);
        CHECK_MSG(err <= tol, "seed %u levels %u frame %u sample %u: error %g > %g", seed,
                  levels, f, j, err, tol);
        if (node_of(v) == 1 || (node_of(v) == 2 && i == 2) || orig[j] == ref[j]) {
          if (ei.type == WF_FRAME_I || node_of(v) != 0)
            CHECK_MSG(out[j] == ref[j], "frame %u sample %u moved", f, j);
        }
      }
  }
  free(buf);
  wf_decoder_free(dec);
  wf_encoder_free(enc);
  free_seq(&q);
}

static void test_round_trips(void)
{
  const uint32_t levels[] = {2, 32, 256, 65536};
  for (unsigned l = 0; l < 4; l++)
    for (uint32_t seed = 1; seed <= 3; seed++) {
      round_trip(seed, levels[l], 0);
      round_trip(seed, levels[l], 8);
    }
  round_trip(7, 256, 1);
  round_trip(7, 256, 20);
}

static void test_force_key_and_levels(void)
{
  Seq q = make_seq(11);
  WfEncoder *enc = seq_encoder(&q, 256, 6);
  WfDecoder *dec = wf_decoder_new(q.scene, NULL);
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound);
  float out[3 * NV];
  const WfFrameType expect[14] = {WF_FRAME_I, WF_FRAME_P, WF_FRAME_P, WF_FRAME_I, /* forced */
                                  WF_FRAME_P, WF_FRAME_P, WF_FRAME_P, WF_FRAME_P,
                                  WF_FRAME_P, WF_FRAME_I, /* key_int 6 after 3 */
                                  WF_FRAME_P, WF_FRAME_P, WF_FRAME_I, WF_FRAME_P};
  uint32_t table_bytes_256 = 0;
  for (uint32_t f = 0; f < 14; f++) {
    if (f == 3)
      wf_encoder_force_key(enc);
    if (f == 10) {
      CHECK_OK(wf_encoder_set_levels(enc, 32)); /* at the next I-frame */
      CHECK_OK(wf_encoder_set_key_int(enc, 3)); /* at once: I at 12 */
    }
    size_t n;
    WfFrameInfo ei;
    CHECK_OK(wf_encoder_encode(enc, frame_at(&q, f + 20), buf, bound, &n, &ei));
    CHECK_MSG(ei.type == expect[f], "frame %u: type %d want %d", f, ei.type, expect[f]);
    if (f == 0)
      table_bytes_256 = buf[5];
    if (f == 9)
      CHECK(buf[5] == table_bytes_256); /* same table: same id */
    if (f == 12)
      CHECK(buf[5] == ((table_bytes_256 + 1) & 0xFF)); /* new levels: new id */
    if (f == 11) {
      /* still 256 levels: a P-frame with the old table id */
      CHECK(buf[5] == table_bytes_256);
    }
    CHECK_OK(wf_decoder_decode(dec, buf, n, out, NULL));
    CHECK(memcmp(out, wf_encoder_reconstruction(enc), sizeof(out)) == 0);
  }
  /* After the switch to 32 levels the error grows to the coarser step. */
  float d32[9];
  expected_steps(&q, 32, d32);
  double maxerr = 0;
  for (uint32_t j = 0; j < 3 * NV; j++) {
    double e = fabs((double)out[j] - frame_at(&q, 33)[j]);
    maxerr = e > maxerr ? e : maxerr;
    CHECK(e <= 0.5 * d32[3 * node_of(j / 3) + j % 3] * 1.0001 + 1e-6);
  }
  CHECK(maxerr > 0.0);
  /* reset: the next frame is I numbered 0 */
  wf_encoder_reset(enc);
  size_t n;
  WfFrameInfo ei;
  CHECK_OK(wf_encoder_encode(enc, frame_at(&q, 5), buf, bound, &n, &ei));
  CHECK(ei.type == WF_FRAME_I && ei.frame_number == 0);
  /* bad arguments */
  CHECK(wf_encoder_set_levels(enc, 1) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_levels(enc, 65537) == WF_ERR_BAD_ARG);
  float bad[3 * NV];
  memcpy(bad, frame_at(&q, 1), sizeof(bad));
  bad[7] = NAN;
  CHECK(wf_encoder_encode(enc, bad, buf, bound, &n, NULL) == WF_ERR_BAD_ARG);
  bad[7] = INFINITY;
  CHECK(wf_encoder_encode(enc, bad, buf, bound, &n, NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_sequence_ranges(enc, bad, 1) == WF_ERR_BAD_ARG);
  free(buf);
  wf_decoder_free(dec);
  wf_encoder_free(enc);
  free_seq(&q);
}

static void test_params(void)
{
  Seq q = make_seq(3);
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  CHECK(p.levels == 256 && p.key_int == 0 && p.range_mode == WF_RANGE_SEQUENCE &&
        p.profile == WF_PROFILE_PAPER);
  int st = 0;
  p.levels = 1;
  CHECK(!wf_encoder_new(q.scene, &p, &st) && st == WF_ERR_BAD_ARG);
  p.levels = 256;
  p.profile = (WfProfile)7;
  CHECK(!wf_encoder_new(q.scene, &p, &st) && st == WF_ERR_BAD_ARG);
  p.profile = WF_PROFILE_PAPER;
  p.range_mode = (WfRangeMode)9;
  CHECK(!wf_encoder_new(q.scene, &p, &st) && st == WF_ERR_BAD_ARG);
  CHECK(!wf_encoder_new(NULL, NULL, &st) && st == WF_ERR_BAD_ARG);
  CHECK(!wf_decoder_new(NULL, &st) && st == WF_ERR_BAD_ARG);
  wf_encoder_free(NULL);
  wf_decoder_free(NULL);
  /* sequence mode without ranges */
  WfEncoder *enc = wf_encoder_new(q.scene, NULL, &st);
  CHECK(enc && st == WF_OK);
  uint8_t buf[8192];
  size_t n;
  CHECK(wf_encoder_encode(enc, frame_at(&q, 1), buf, sizeof(buf), &n, NULL) ==
        WF_ERR_NO_REFERENCE);
  CHECK_OK(wf_encoder_set_sequence_ranges(enc, q.frames, NF));
  /* output too small: fails, state untouched (same bytes next time) */
  CHECK(wf_encoder_encode(enc, frame_at(&q, 1), buf, 5, &n, NULL) == WF_ERR_BUFFER_TOO_SMALL);
  CHECK(wf_encoder_encode(enc, frame_at(&q, 1), buf, 40, &n, NULL) == WF_ERR_BUFFER_TOO_SMALL);
  uint8_t first[8192];
  size_t first_n;
  CHECK_OK(wf_encoder_encode(enc, frame_at(&q, 1), first, sizeof(first), &first_n, NULL));
  CHECK(wf_encoder_encode(enc, frame_at(&q, 2), buf, first_n / 2, &n, NULL) ==
        WF_ERR_BUFFER_TOO_SMALL);
  WfFrameInfo ei;
  CHECK_OK(wf_encoder_encode(enc, frame_at(&q, 2), buf, sizeof(buf), &n, &ei));
  CHECK(ei.type == WF_FRAME_P && ei.frame_number == 1);
  WfEncoder *twin = wf_encoder_new(q.scene, NULL, NULL);
  CHECK_OK(wf_encoder_set_sequence_ranges(twin, q.frames, NF));
  uint8_t tb[8192];
  size_t tn;
  CHECK_OK(wf_encoder_encode(twin, frame_at(&q, 1), tb, sizeof(tb), &tn, NULL));
  CHECK(tn == first_n && memcmp(tb, first, tn) == 0);
  CHECK_OK(wf_encoder_encode(twin, frame_at(&q, 2), tb, sizeof(tb), &tn, NULL));
  CHECK(tn == n && memcmp(tb, buf, n) == 0);
  wf_encoder_free(twin);
  wf_encoder_free(enc);
  for (int s = 1; s >= WF_ERR_UNSUPPORTED - 1; s--)
    CHECK(wf_strerror(s) != NULL && wf_strerror(s)[0] != '\0');
  CHECK(strcmp(wf_strerror(WF_ERR_CORRUPT), wf_strerror(WF_ERR_VERSION)) != 0);
  free_seq(&q);
}

/* Decoder A gets every frame; B loses frame LOST. */
static void test_concealment(WfConcealment mode)
{
  Seq q = make_seq(21);
  WfEncoder *enc = seq_encoder(&q, 256, 16);
  WfDecoder *a = wf_decoder_new(q.scene, NULL);
  WfDecoder *b = wf_decoder_new(q.scene, NULL);
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound);
  float oa[3 * NV], ob[3 * NV], hist[3][3 * NV], conc[3 * NV], ref[3 * NV];
  wf_scene_reference_frame(q.scene, ref);
  CHECK_OK(wf_decoder_lost(b, mode, ob)); /* before any frame: the reference */
  CHECK(memcmp(ob, ref, sizeof(ob)) == 0);
  const uint32_t lost = 5;
  for (uint32_t f = 0; f < 17; f++) {
    size_t n;
    CHECK_OK(wf_encoder_encode(enc, frame_at(&q, f), buf, bound, &n, NULL));
    CHECK_OK(wf_decoder_decode(a, buf, n, oa, NULL));
    memcpy(hist[f % 3], oa, sizeof(oa));
    if (f == lost) {
      CHECK_OK(wf_decoder_lost(b, mode, ob));
      const float *l1 = hist[(f + 2) % 3], *l2 = hist[(f + 1) % 3];
      for (uint32_t j = 0; j < 3 * NV; j++) {
        float want = l1[j];
        if (mode == WF_CONCEAL_EXTRAPOLATE) {
          float m = l1[j] - l2[j];
          want = l1[j] + m;
        }
        CHECK_MSG(ob[j] == want, "mode %d sample %u: concealed %g want %g", mode, j, ob[j],
                  want);
      }
      memcpy(conc, ob, sizeof(ob));
      continue;
    }
    CHECK_OK(wf_decoder_decode(b, buf, n, ob, NULL));
    if (f < lost || f >= 16) {
      CHECK_MSG(memcmp(oa, ob, sizeof(oa)) == 0, "mode %d frame %u differs", mode, f);
    } else if (f == lost + 1) {
      /* The P-frame applies to the concealed state: the same step as A. */
      const float *pa = hist[(f + 2) % 3];
      int some_differ = 0;
      for (uint32_t j = 0; j < 3 * NV; j++) {
        double step_a = (double)oa[j] - pa[j], step_b = (double)ob[j] - conc[j];
        double tol = ldexp(fabs(oa[j]) + fabs(ob[j]) + 1.0, -21);
        CHECK_MSG(fabs(step_a - step_b) <= tol, "mode %d sample %u: step %g vs %g", mode, j,
                  step_a, step_b);
        if (step_a == 0.0)
          CHECK(ob[j] == conc[j]);
        some_differ |= oa[j] != ob[j];
      }
      CHECK(some_differ); /* drift until the next I-frame */
    }
  }
  /* frame 16 is an I-frame: B recovered exactly (checked above) */
  /* an EMPTY frame repeats; a later loss after it repeats too */
  free(buf);
  wf_decoder_free(a);
  wf_decoder_free(b);
  wf_encoder_free(enc);
  free_seq(&q);
}

/* Decoding fails with status want; the state and out are untouched. */
static void expect_reject(WfDecoder *dec, const uint8_t *data, size_t size, int want,
                          const char *what)
{
  float out[3 * NV];
  memset(out, 0x5A, sizeof(out));
  int st = wf_decoder_decode(dec, data, size, out, NULL);
  CHECK_MSG(st == want, "%s: status %d, want %d", what, st, want);
  for (size_t j = 0; j < sizeof(out); j++)
    if (((uint8_t *)out)[j] != 0x5A) {
      CHECK_MSG(0, "%s: out written", what);
      break;
    }
}

static void test_truncation_and_hostile(void)
{
  Seq q = make_seq(5);
  WfEncoder *enc = seq_encoder(&q, 256, 0);
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *fi = malloc(bound), *fp = malloc(bound), *fp2 = malloc(bound),
          *tmp = malloc(bound + 8);
  size_t ni, np, np2, ne;
  uint8_t fe[16];
  CHECK_OK(wf_encoder_encode(enc, frame_at(&q, EMPTY_AT - 2), fi, bound, &ni, NULL));
  CHECK_OK(wf_encoder_encode(enc, frame_at(&q, EMPTY_AT - 1), fp, bound, &np, NULL));
  CHECK_OK(wf_encoder_encode(enc, frame_at(&q, EMPTY_AT), fe, sizeof(fe), &ne, NULL));
  CHECK(ne == 6);
  CHECK_OK(wf_encoder_encode(enc, frame_at(&q, EMPTY_AT + 1), fp2, bound, &np2, NULL));
  float good[4][3 * NV];
  {
    WfDecoder *r = wf_decoder_new(q.scene, NULL);
    CHECK_OK(wf_decoder_decode(r, fi, ni, good[0], NULL));
    CHECK_OK(wf_decoder_decode(r, fp, np, good[1], NULL));
    CHECK_OK(wf_decoder_decode(r, fe, ne, good[2], NULL));
    CHECK_OK(wf_decoder_decode(r, fp2, np2, good[3], NULL));
    CHECK(memcmp(good[3], wf_encoder_reconstruction(enc), sizeof(good[3])) == 0);
    wf_decoder_free(r);
  }
  WfDecoder *dec = wf_decoder_new(q.scene, NULL);
  float out[3 * NV];
  /* before any I-frame: P and EMPTY have no reference */
  expect_reject(dec, fp, np, WF_ERR_NO_REFERENCE, "P before I");
  expect_reject(dec, fe, ne, WF_ERR_NO_REFERENCE, "EMPTY before I");
  /* every prefix of the I-frame */
  char what[64];
  for (size_t len = 0; len < ni; len++) {
    snprintf(what, sizeof(what), "I prefix %zu/%zu", len, ni);
    expect_reject(dec, fi, len, WF_ERR_CORRUPT, what);
  }
  memcpy(tmp, fi, ni);
  tmp[ni] = 0;
  expect_reject(dec, tmp, ni + 1, WF_ERR_CORRUPT, "I + trailing byte");
  CHECK_OK(wf_decoder_decode(dec, fi, ni, out, NULL));
  CHECK(memcmp(out, good[0], sizeof(out)) == 0);
  for (size_t len = 0; len < np; len++) {
    snprintf(what, sizeof(what), "P prefix %zu/%zu", len, np);
    expect_reject(dec, fp, len, WF_ERR_CORRUPT, what);
  }
  memcpy(tmp, fp, np);
  tmp[np] = 0xFF;
  expect_reject(dec, tmp, np + 1, WF_ERR_CORRUPT, "P + trailing byte");
  for (size_t len = 0; len < ne; len++)
    expect_reject(dec, fe, len, WF_ERR_CORRUPT, "EMPTY prefix");
  memcpy(tmp, fe, ne);
  expect_reject(dec, tmp, ne + 1, WF_ERR_CORRUPT, "EMPTY + trailing byte");
  CHECK_OK(wf_decoder_decode(dec, fp, np, out, NULL));
  CHECK(memcmp(out, good[1], sizeof(out)) == 0);

  /* hostile headers */
  memcpy(tmp, fp2, np2);
  tmp[0] = (uint8_t)((2u << 4) | (tmp[0] & 0x0F));
  expect_reject(dec, tmp, np2, WF_ERR_VERSION, "version 2");
  CHECK(wf_frame_peek(tmp, np2, NULL, NULL) == WF_ERR_VERSION);
  tmp[0] = 0x00 | (fp2[0] & 0x0F);
  expect_reject(dec, tmp, np2, WF_ERR_VERSION, "version 0");
  tmp[0] = fp2[0] | 0x0C; /* profile 3: reserved (1 predictive, 2 low-delay) */
  expect_reject(dec, tmp, np2, WF_ERR_VERSION, "profile 3");
  tmp[0] = (uint8_t)((fp2[0] & 0xF0) | 3u);
  expect_reject(dec, tmp, np2, WF_ERR_CORRUPT, "frame type 3");
  CHECK(wf_frame_peek(tmp, np2, NULL, NULL) == WF_ERR_CORRUPT);
  memcpy(tmp, fp2, np2);
  tmp[3] ^= 0x01;
  expect_reject(dec, tmp, np2, WF_ERR_MISMATCH, "model checksum");
  memcpy(tmp, fp2, np2);
  tmp[5] ^= 0x40;
  expect_reject(dec, tmp, np2, WF_ERR_NO_REFERENCE, "table id");
  memcpy(tmp, fe, ne);
  tmp[5] ^= 0x01;
  expect_reject(dec, tmp, ne, WF_ERR_NO_REFERENCE, "EMPTY table id");
  /* an EMPTY frame relabelled P, a P relabelled EMPTY */
  memcpy(tmp, fp2, np2);
  tmp[0] = (uint8_t)((tmp[0] & 0xFC) | WF_FRAME_EMPTY);
  expect_reject(dec, tmp, np2, WF_ERR_CORRUPT, "EMPTY with a body");
  /* the I-frame's table: node 0 flags at byte 6, delta at 7..10 */
  CHECK(fi[6] == 7);
  const uint8_t bad_delta[][4] = {{0, 0, 0x80, 0x7F}, /* +inf */
                                  {0, 0, 0xC0, 0x7F}, /* NaN */
                                  {0, 0, 0x80, 0xBF}, /* -1 */
                                  {0, 0, 0, 0}};      /* 0 */
  for (unsigned k = 0; k < 4; k++) {
    memcpy(tmp, fi, ni);
    memcpy(tmp + 7, bad_delta[k], 4);
    expect_reject(dec, tmp, ni, WF_ERR_CORRUPT, "bad delta");
  }
  memcpy(tmp, fi, ni);
  tmp[6] = 0x0F;
  expect_reject(dec, tmp, ni, WF_ERR_CORRUPT, "axis flags");
  /* huge qlo: a 3-byte varint beyond the span limit; an overlong one */
  memcpy(tmp, fi, 11);
  tmp[11] = 0xFF;
  tmp[12] = 0xFF;
  tmp[13] = 0x7F;
  memcpy(tmp + 14, fi + 11, ni - 11);
  expect_reject(dec, tmp, ni + 3, WF_ERR_CORRUPT, "huge qlo");
  tmp[11] = 0xFF;
  tmp[12] = 0xFF;
  tmp[13] = 0xFF;
  expect_reject(dec, tmp, ni + 3, WF_ERR_CORRUPT, "4-byte varint");
  /* a different scene: mismatch */
  WfScene *other = make_scene(99);
  float pt[3] = {1, 2, 3};
  CHECK_OK(wf_scene_add_node(other, "extra", 1, pt, 0, NULL, NULL));
  WfDecoder *od = wf_decoder_new(other, NULL);
  float oout[3 * (NV + 1)];
  CHECK(wf_decoder_decode(od, fi, ni, oout, NULL) == WF_ERR_MISMATCH);
  wf_decoder_free(od);
  wf_scene_free(other);

  /* after all that, the state is the one of frame P: P2 after EMPTY decodes */
  CHECK_OK(wf_decoder_decode(dec, fe, ne, out, NULL));
  CHECK(memcmp(out, good[2], sizeof(out)) == 0);
  CHECK_OK(wf_decoder_decode(dec, fp2, np2, out, NULL));
  CHECK(memcmp(out, good[3], sizeof(out)) == 0);
  /* reset: waits for an I-frame again */
  wf_decoder_reset(dec);
  expect_reject(dec, fp2, np2, WF_ERR_NO_REFERENCE, "P after reset");

  /* random bytes, with and without a valid header, never crash; a failed
   * decode leaves out alone */
  rng_state = 12345;
  CHECK_OK(wf_decoder_decode(dec, fi, ni, out, NULL));
  for (unsigned k = 0; k < 3000; k++) {
    size_t len = (size_t)(wfrng_next(&rng_state) % (ni + 16));
    for (size_t j = 0; j < len; j++)
      tmp[j] = (uint8_t)wfrng_next(&rng_state);
    if (k % 3 && len >= 6)
      memcpy(tmp, k % 2 ? fi : fp2, 6);
    if (k % 5 == 0 && len > 12)
      memcpy(tmp, fi, len / 2); /* a valid start, then garbage */
    float o[3 * NV];
    memset(o, 0x5A, sizeof(o));
    int st = wf_decoder_decode(dec, tmp, len, o, NULL);
    if (st != WF_OK)
      CHECK(((uint8_t *)o)[0] == 0x5A && ((uint8_t *)o)[sizeof(o) - 1] == 0x5A);
    else
      for (uint32_t j = 0; j < 3 * NV; j++)
        CHECK(isfinite(o[j]));
  }
  CHECK(wf_frame_peek(NULL, 0, NULL, NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_frame_peek(fi, 5, NULL, NULL) == WF_ERR_CORRUPT);
  free(fi);
  free(fp);
  free(fp2);
  free(tmp);
  wf_decoder_free(dec);
  wf_encoder_free(enc);
  free_seq(&q);
}

/* Random frames far outside the ranges at 65536 levels: never more than the
 * bound, and the bound always suffices. Also ADAPTIVE and FIXED modes. */
static void test_bound_and_live_modes(void)
{
  Seq q = make_seq(8);
  const WfRangeMode modes[3] = {WF_RANGE_FIXED, WF_RANGE_ADAPTIVE, WF_RANGE_SEQUENCE};
  float fr[3 * NV], out[3 * NV], ref[3 * NV];
  wf_scene_reference_frame(q.scene, ref);
  for (unsigned mi = 0; mi < 3; mi++) {
    WfEncoderParams p;
    wf_encoder_params_default(&p);
    p.levels = 65536;
    p.range_mode = modes[mi];
    p.range = mi == 0 ? 0.001f : 0.0f;
    WfEncoder *enc = wf_encoder_new(q.scene, &p, NULL);
    if (mi == 2)
      CHECK_OK(wf_encoder_set_sequence_ranges(enc, q.frames, NF));
    WfDecoder *dec = wf_decoder_new(q.scene, NULL);
    size_t bound = wf_encoder_frame_bound(enc);
    uint8_t *buf = malloc(bound);
    size_t maxn = 0;
    uint32_t clipped_total = 0, recoded_total = 0;
    rng_state = 77 + mi;
    for (uint32_t f = 0; f < 60; f++) {
      for (uint32_t j = 0; j < 3 * NV; j++) {
        double u = wfrng_unit(&rng_state);
        fr[j] = ref[j] + (float)((u - 0.5) * (f % 2 ? 1e4 : 1e-2) * (1 + j % 7));
        if (f % 10 == 3)
          fr[j] = (float)((u - 0.5) * 1e30);
      }
      size_t n = 0;
      WfFrameInfo ei;
      CHECK_OK(wf_encoder_encode(enc, fr, buf, bound, &n, &ei));
      CHECK_MSG(n <= bound, "mode %u frame %u: %zu > bound %zu", mi, f, n, bound);
      maxn = n > maxn ? n : maxn;
      clipped_total += ei.clipped;
      recoded_total += ei.recoded;
      CHECK_OK(wf_decoder_decode(dec, buf, n, out, NULL));
      CHECK(memcmp(out, wf_encoder_reconstruction(enc), sizeof(out)) == 0);
    }
    if (modes[mi] == WF_RANGE_ADAPTIVE) /* widens and codes again instead */
      CHECK(clipped_total == 0 && recoded_total > 0);
    else
      CHECK(clipped_total > 0);
    printf("mode %u: largest frame %zu bytes, bound %zu\n", mi, maxn, bound);
    free(buf);
    wf_decoder_free(dec);
    wf_encoder_free(enc);
  }

  free_seq(&q);
}

static void slices_on(const WfScene *scene, const float *frames, uint32_t nframes,
                      uint32_t max, uint32_t key_int, const char *name);

/* Real data, when present: horse-gallop at 256 levels, every frame through
 * the decoder, bit-exact and within half a step. Skipped (not failed)
 * without WF_DATA_DIR; the synthetic tests above always run. */
static void test_horse(void)
{
  const char *dir = wftest_data_dir();
  char path[4096];
  if (!dir) {
    printf("horse-gallop: skipped (WF_DATA_DIR unset)\n");
    return;
  }
  snprintf(path, sizeof(path), "%s/horse-gallop/anim.pc2", dir);
  FILE *f = fopen(path, "rb");
  if (!f) {
    printf("horse-gallop: skipped (%s absent)\n", path);
    return;
  }
  uint8_t h[32];
  CHECK(fread(h, 1, 32, f) == 32 && memcmp(h, "POINTCACHE2", 12) == 0);
  uint32_t np =
      (uint32_t)h[16] | (uint32_t)h[17] << 8 | (uint32_t)h[18] << 16 | (uint32_t)h[19] << 24;
  uint32_t ns =
      (uint32_t)h[28] | (uint32_t)h[29] << 8 | (uint32_t)h[30] << 16 | (uint32_t)h[31] << 24;
  CHECK(np == 8431 && ns == 48);
  size_t nf = 3u * (size_t)np;
  float *frames = malloc(sizeof(float) * nf * ns);
  CHECK(fread(frames, sizeof(float), nf * ns, f) == nf * ns);
  fclose(f);
  WfScene *scene = wf_scene_new();
  CHECK_OK(wf_scene_add_node(scene, "horse", np, frames, 0, NULL, NULL));
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (size_t j = 0; j < nf * ns; j++) {
    float d = frames[j] - frames[j % nf];
    lo[j % 3] = d < lo[j % 3] ? d : lo[j % 3];
    hi[j % 3] = d > hi[j % 3] ? d : hi[j % 3];
  }
  for (uint32_t key = 0; key <= 8; key += 8) {
    WfEncoderParams p;
    wf_encoder_params_default(&p);
    p.key_int = key;
    WfEncoder *enc = wf_encoder_new(scene, &p, NULL);
    WfDecoder *dec = wf_decoder_new(scene, NULL);
    CHECK_OK(wf_encoder_set_sequence_ranges(enc, frames, ns));
    size_t bound = wf_encoder_frame_bound(enc);
    uint8_t *buf = malloc(bound);
    float *out = malloc(sizeof(float) * nf);
    double bits[3] = {0, 0, 0}, coded[3] = {0, 0, 0};
    for (uint32_t k = 0; k < ns; k++) {
      size_t n;
      WfFrameInfo ei;
      CHECK_OK(wf_encoder_encode(enc, frames + nf * k, buf, bound, &n, &ei));
      CHECK(ei.clipped == 0);
      CHECK_OK(wf_decoder_decode(dec, buf, n, out, NULL));
      CHECK(memcmp(out, wf_encoder_reconstruction(enc), sizeof(float) * nf) == 0);
      for (size_t j = 0; j < nf; j++) {
        float delta = (float)(((double)hi[j % 3] - lo[j % 3]) / 255.0);
        double err = fabs((double)out[j] - frames[nf * k + j]);
        if (err > 0.5 * delta + ldexp(fabs(frames[nf * k + j]) + 2.0 * 255.0 * delta, -22)) {
          CHECK_MSG(0, "horse frame %u sample %zu: error %g, step %g", k, j, err, delta);
          break;
        }
      }
      for (unsigned i = 0; i < 3; i++) {
        bits[i] += ei.mask_bits[i] + ei.value_bits[i];
        coded[i] += ei.samples[i];
      }
    }
    printf("horse-gallop 256 levels key_int %u: bits per coded sample %.2f %.2f %.2f\n", key,
           bits[0] / coded[0], bits[1] / coded[1], bits[2] / coded[2]);
    for (unsigned i = 0; i < 3; i++)
      CHECK(bits[i] / coded[i] > 1.0 && bits[i] / coded[i] < 8.0);
    free(buf);
    free(out);
    wf_encoder_free(enc);
    wf_decoder_free(dec);
  }
  /* Slices on the real horse: every slice within max, exact round trip,
   * a dropped slice concealed (first 12 frames, an I-frame every 6). */
  for (unsigned mi = 0; mi < 3; mi++) {
    const uint32_t maxes[3] = {200, 500, 1400};
    slices_on(scene, frames, 12, maxes[mi], 6, "horse-gallop");
  }
  wf_scene_free(scene);
  free(frames);
}

/* Steps of an unsliced I-frame's quantiser table (FORMAT.md "Quantiser
 * table"), per node and axis, 0 for an axis that is not animated. */
static void parse_table_steps(const uint8_t *f, size_t n, uint32_t nodes, float *delta)
{
  size_t pos = 6;
  for (uint32_t k = 0; k < nodes; k++) {
    CHECK(pos < n);
    unsigned anim = f[pos++];
    for (unsigned i = 0; i < 3; i++) {
      delta[3 * k + i] = 0.0f;
      if (!(anim & (1u << i)))
        continue;
      memcpy(&delta[3 * k + i], f + pos, 4);
      pos += 4;
      for (unsigned v = 0; v < 2; v++)
        while (f[pos++] & 0x80u)
          ;
    }
  }
}

/* ADAPTIVE on a motion that grows over time (amplitude x1.12 per frame,
 * jumps at frames 20 and 41): no frame clips, every sample is within half a
 * step of the table in use, the ranges widen with I-frames coded in place
 * of the frame that needed them, and the decoder follows bit-exactly. Also
 * with slices: same reconstruction as without. */
static void test_adaptive_growing(void)
{
  WfScene *scene = make_scene(31);
  float ref[3 * NV], fr[3 * NV], out[3 * NV], delta[9];
  wf_scene_reference_frame(scene, ref);
  for (unsigned variant = 0; variant < 3; variant++) {
    WfEncoderParams p;
    wf_encoder_params_default(&p);
    p.range_mode = WF_RANGE_ADAPTIVE;
    p.key_int = variant == 1 ? 7 : 0;
    p.levels = variant == 1 ? 64 : 256;
    WfEncoder *enc = wf_encoder_new(scene, &p, NULL);
    WfEncoder *plain = wf_encoder_new(scene, &p, NULL);
    if (variant == 2)
      CHECK_OK(wf_encoder_set_max_slice_bytes(enc, 200));
    WfDecoder *dec = wf_decoder_new(scene, NULL);
    size_t bound = wf_encoder_frame_bound(enc);
    uint8_t *buf = malloc(bound), *pbuf = malloc(wf_encoder_frame_bound(plain));
    uint32_t recoded = 0, ikeys = 0;
    double worst = 0.0;
    for (uint32_t f = 0; f < 60; f++) {
      double amp = 0.002 * pow(1.12, f) * (f >= 20 ? 2.0 : 1.0) * (f >= 41 ? 3.0 : 1.0);
      for (uint32_t j = 0; j < 3 * NV; j++) {
        uint32_t v = j / 3;
        if (v >= NV0 && v < NV0 + NV1) {
          fr[j] = ref[j];
          continue;
        }
        fr[j] = ref[j] + (float)(amp * sin(0.3 * f + 0.11 * j) * (1.0 + (j % 5)));
      }
      size_t n, pn;
      WfFrameInfo ei, pi;
      CHECK_OK(wf_encoder_encode(enc, fr, buf, bound, &n, &ei));
      CHECK_OK(wf_encoder_encode(plain, fr, pbuf, wf_encoder_frame_bound(plain), &pn, &pi));
      CHECK_MSG(ei.clipped == 0, "variant %u frame %u: %u clipped", variant, f, ei.clipped);
      CHECK(ei.type == pi.type && ei.recoded == pi.recoded);
      recoded += ei.recoded;
      ikeys += ei.type == WF_FRAME_I;
      if (ei.recoded)
        CHECK(ei.type == WF_FRAME_I);
      if (pi.type == WF_FRAME_I)
        parse_table_steps(pbuf, pn, 3, delta);
      CHECK_OK(wf_decoder_decode(dec, buf, n, out, NULL));
      CHECK(memcmp(out, wf_encoder_reconstruction(enc), sizeof(out)) == 0);
      CHECK(memcmp(out, wf_encoder_reconstruction(plain), sizeof(out)) == 0);
      for (uint32_t j = 0; j < 3 * NV; j++) {
        float d = delta[3 * node_of(j / 3) + j % 3];
        double err = fabs((double)out[j] - fr[j]);
        double tol = 0.5 * d + ldexp(fabs(fr[j]) + 1.0, -22);
        if (d > 0.0f && err / d > worst)
          worst = err / d;
        if (d == 0.0f)
          CHECK(out[j] == fr[j]);
        else if (err > tol) {
          CHECK_MSG(0, "variant %u frame %u sample %u: error %g > step/2 %g", variant, f, j,
                    err, 0.5 * d);
          break;
        }
      }
    }
    printf("adaptive growing variant %u: %u I-frames, %u recoded, worst error %.4f steps\n",
           variant, ikeys, recoded, worst);
    CHECK(recoded >= 1 && recoded < 30);
    free(buf);
    free(pbuf);
    wf_decoder_free(dec);
    wf_encoder_free(enc);
    wf_encoder_free(plain);
  }
  wf_scene_free(scene);
}

/* Splits a coded frame; checks sizes, order and coverage. */
static size_t split(const uint8_t *buf, size_t n, const WfScene *scene, uint32_t max,
                    WfSlice *sl, size_t cap)
{
  size_t ns = 0;
  CHECK_OK(wf_frame_slices(buf, n, sl, cap, &ns));
  uint32_t next = 0;
  size_t total = 0;
  for (size_t k = 0; k < ns; k++) {
    if (!sl[k].sliced) {
      CHECK(ns == 1 && sl[k].type == WF_FRAME_EMPTY && n == 6);
      return ns;
    }
    CHECK_MSG(sl[k].size <= max, "slice %zu: %zu > %u bytes", k, sl[k].size, max);
    CHECK(sl[k].index == k && sl[k].count == ns && sl[k].first_vertex == next);
    CHECK(sl[k].offset == total);
    next += sl[k].num_vertices;
    total += sl[k].size;
  }
  CHECK(next == scene->num_vertices && total == n);
  return ns;
}

/* Slices on a cloth or sphere the size of horse-gallop (and on the node
 * scene): every slice within max bytes, the reconstruction identical to an
 * unsliced encoder's and the decoder's; one slice dropped: the other ranges
 * exact, the dropped range concealed; every truncation either a valid
 * subset (at slice boundaries) or rejected with the state untouched;
 * mixed, repeated or reordered slices rejected. */
#define MAX_TEST_SLICES 4096
static WfSlice slice_buf[MAX_TEST_SLICES];

static void slices_on(const WfScene *scene, const float *frames, uint32_t nframes,
                      uint32_t max, uint32_t key_int, const char *name)
{
  const size_t nf = 3u * (size_t)scene->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.key_int = key_int;
  WfEncoder *enc = wf_encoder_new(scene, &p, NULL), *plain = wf_encoder_new(scene, &p, NULL);
  CHECK_OK(wf_encoder_set_sequence_ranges(enc, frames, nframes));
  CHECK_OK(wf_encoder_set_sequence_ranges(plain, frames, nframes));
  size_t pbound = wf_encoder_frame_bound(plain);
  CHECK_OK(wf_encoder_set_max_slice_bytes(enc, max));
  size_t bound = wf_encoder_frame_bound(enc);
  CHECK(bound >= pbound);
  WfDecoder *all = wf_decoder_new(scene, NULL), *drop = wf_decoder_new(scene, NULL);
  uint8_t *buf = malloc(bound), *pbuf = malloc(pbound), *part = malloc(bound);
  float *out = malloc(nf * sizeof(float)), *dout = malloc(nf * sizeof(float));
  float *before = malloc(nf * sizeof(float)), *dlast = malloc(nf * sizeof(float));
  size_t bytes = 0, pbytes = 0, slices = 0, coded = 0;
  int dropped_once = 0;
  for (uint32_t f = 0; f < nframes; f++) {
    size_t n, pn;
    WfFrameInfo ei, di;
    CHECK_OK(wf_encoder_encode(enc, frames + nf * f, buf, bound, &n, &ei));
    CHECK_OK(wf_encoder_encode(plain, frames + nf * f, pbuf, pbound, &pn, NULL));
    CHECK(n <= bound);
    size_t ns = split(buf, n, scene, max, slice_buf, MAX_TEST_SLICES);
    CHECK(ei.slices == ns && ei.bytes == n);
    bytes += n;
    pbytes += pn;
    if (ei.type != WF_FRAME_EMPTY) {
      slices += ns;
      coded++;
    }
    CHECK(memcmp(wf_encoder_reconstruction(enc), wf_encoder_reconstruction(plain),
                 nf * sizeof(float)) == 0);
    CHECK_OK(wf_decoder_decode(all, buf, n, out, &di));
    CHECK(di.slices == ns && di.slices_received == ns && di.vertices_concealed == 0);
    CHECK(memcmp(out, wf_encoder_reconstruction(enc), nf * sizeof(float)) == 0);

    /* Decoder "drop" loses slice 1 of the first P-frame with >= 3 slices. */
    if (!dropped_once && ei.type == WF_FRAME_P && ns >= 3) {
      dropped_once = 1;
      size_t m = 0;
      for (size_t k = 0; k < ns; k++)
        if (k != 1) {
          memcpy(part + m, buf + slice_buf[k].offset, slice_buf[k].size);
          m += slice_buf[k].size;
        }
      memcpy(before, dlast, nf * sizeof(float)); /* drop's last output */
      CHECK_OK(wf_decoder_decode(drop, part, m, dout, &di));
      memcpy(dlast, dout, nf * sizeof(float));
      CHECK(di.slices == ns && di.slices_received == ns - 1 &&
            di.vertices_concealed == slice_buf[1].num_vertices);
      uint32_t a = slice_buf[1].first_vertex, b = a + slice_buf[1].num_vertices;
      CHECK(memcmp(dout, out, 3u * a * sizeof(float)) == 0);
      CHECK(memcmp(dout + 3u * b, out + 3u * b, (nf - 3u * b) * sizeof(float)) == 0);
      CHECK(memcmp(dout + 3u * a, before + 3u * a, 3u * (b - a) * sizeof(float)) == 0);
      CHECK(memcmp(dout + 3u * a, out + 3u * a, 3u * (b - a) * sizeof(float)) != 0);

      /* Hostile: a slice twice, two swapped, a slice of another frame. */
      size_t s0 = slice_buf[0].size, s2 = slice_buf[2].size;
      memcpy(part, buf, s0);
      memcpy(part + s0, buf, s0);
      CHECK(wf_decoder_decode(drop, part, 2 * s0, dout, NULL) == WF_ERR_CORRUPT);
      memcpy(part, buf + slice_buf[2].offset, s2);
      memcpy(part + s2, buf, s0);
      CHECK(wf_decoder_decode(drop, part, s2 + s0, dout, NULL) == WF_ERR_CORRUPT);
      memcpy(part, buf, s0);
      memcpy(part + s0, pbuf, pn); /* an unsliced frame after a slice */
      CHECK(wf_decoder_decode(drop, part, s0 + pn, dout, NULL) == WF_ERR_CORRUPT);
      memcpy(part, buf, n);
      part[slice_buf[2].offset + 1] ^= 1u; /* another frame number */
      CHECK(wf_decoder_decode(drop, part, n, dout, NULL) == WF_ERR_CORRUPT);
      CHECK(memcmp(dout, dlast, nf * sizeof(float)) == 0); /* untouched */
    } else {
      CHECK_OK(wf_decoder_decode(drop, buf, n, dout, NULL));
      memcpy(dlast, dout, nf * sizeof(float));
      if (!dropped_once || ei.type == WF_FRAME_I)
        CHECK(memcmp(dout, out, nf * sizeof(float)) == 0);
    }

    /* Truncations of the first frame (an I-frame) on a fresh decoder. */
    if (f == 0) {
      WfDecoder *t = wf_decoder_new(scene, NULL);
      size_t k = 0, step = n > 3000 ? 7 : 1;
      for (size_t len = 0; len < n; len += step) {
        while (k < ns && slice_buf[k].offset + slice_buf[k].size <= len)
          k++;
        int boundary = len > 0 && (k == ns || slice_buf[k].offset == len);
        memset(dout, 0x55, nf * sizeof(float));
        memcpy(before, dout, nf * sizeof(float));
        int st = wf_decoder_decode(t, buf, len, dout, &di);
        if (boundary) {
          CHECK_MSG(st == WF_OK, "%s: prefix %zu at a slice boundary: %d", name, len, st);
          wf_decoder_reset(t);
        } else {
          CHECK_MSG(st == WF_ERR_CORRUPT, "%s: prefix %zu of %zu: %d", name, len, n, st);
          CHECK(memcmp(dout, before, nf * sizeof(float)) == 0);
        }
      }
      wf_decoder_free(t);
    }
  }
  CHECK(dropped_once);
  printf("%s, %u vertices, max %u: %.1f slices per coded frame, %zu bytes vs %zu unsliced "
         "(+%.2f%%)\n",
         name, scene->num_vertices, max, (double)slices / (double)coded, bytes, pbytes,
         100.0 * ((double)bytes / (double)pbytes - 1.0));
  free(buf);
  free(pbuf);
  free(part);
  free(out);
  free(dout);
  free(before);
  free(dlast);
  wf_decoder_free(all);
  wf_decoder_free(drop);
  wf_encoder_free(enc);
  wf_encoder_free(plain);
}

static void test_slices(void)
{
  const uint32_t maxes[3] = {200, 500, 1400};
  const WfPattern pats[2] = {WF_PATTERN_CLOTH, WF_PATTERN_SPHERE};
  for (unsigned pi = 0; pi < 2; pi++) {
    WfSynth *syn = wf_synth_new(pats[pi], 8431, 3, 30.0, NULL);
    const WfScene *scene = wf_synth_scene(syn);
    const uint32_t nfr = 6;
    const size_t nf = 3u * (size_t)scene->num_vertices;
    float *frames = malloc(nf * nfr * sizeof(float));
    for (uint32_t k = 0; k < nfr; k++)
      wf_synth_frame(syn, k + 10, frames + nf * k);
    for (unsigned mi = 0; mi < 3; mi++)
      slices_on(scene, frames, nfr, maxes[mi], 4, pi ? "sphere" : "cloth");
    free(frames);
    wf_synth_free(syn);
  }
  /* The three-node scene at the smallest slices: nodes whole or split. */
  Seq q = make_seq(12);
  slices_on(q.scene, q.frames, NF, WF_SLICE_BYTES_MIN, 9, "nodes");
  free_seq(&q);
}

/* Slice API: bad settings, bounds, an unsliced frame as one slice, EMPTY
 * frames unsliced, zero slices = lost, the I-frame slice of a node lost:
 * its P-frame slices stay concealed until the next I-frame. */
static void test_slice_api(void)
{
  Seq q = make_seq(5);
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.key_int = 12;
  WfEncoder *enc = wf_encoder_new(q.scene, &p, NULL);
  CHECK_OK(wf_encoder_set_sequence_ranges(enc, q.frames, NF));
  size_t b0 = wf_encoder_frame_bound(enc);
  CHECK(wf_encoder_set_max_slice_bytes(enc, WF_SLICE_BYTES_MIN - 1) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_max_slice_bytes(enc, WF_SLICE_BYTES_MAX + 1) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_max_slice_bytes(NULL, 500) == WF_ERR_BAD_ARG);
  CHECK_OK(wf_encoder_set_max_slice_bytes(enc, 0));
  CHECK(wf_encoder_frame_bound(enc) == b0);
  CHECK_OK(wf_encoder_set_max_slice_bytes(enc, WF_SLICE_BYTES_MIN));
  CHECK(wf_encoder_frame_bound(enc) > b0);
  WfDecoder *dec = wf_decoder_new(q.scene, NULL), *ref = wf_decoder_new(q.scene, NULL);
  CHECK(wf_decoder_set_concealment(dec, (WfConcealment)7) == WF_ERR_BAD_ARG);
  CHECK_OK(wf_decoder_set_concealment(dec, WF_CONCEAL_EXTRAPOLATE));
  CHECK_OK(wf_decoder_set_concealment(dec, WF_CONCEAL_REPEAT));
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound), *part = malloc(bound);
  float out[3 * NV], rout[3 * NV], last[3 * NV];
  WfSlice sl[64];
  size_t ns = 0;
  CHECK(wf_frame_slices(NULL, 5, sl, 64, &ns) == WF_ERR_BAD_ARG);
  uint32_t lost_first = 0, lost_end = 0, concealed_p = 0;
  for (uint32_t f = 0; f < NF; f++) {
    size_t n;
    WfFrameInfo ei, di;
    CHECK_OK(wf_encoder_encode(enc, frame_at(&q, f), buf, bound, &n, &ei));
    CHECK_OK(wf_frame_slices(buf, n, sl, 64, &ns));
    CHECK(ns >= 1);
    if (ns > 1) {
      size_t cnt = 0;
      CHECK(wf_frame_slices(buf, n, sl, 1, &cnt) == WF_ERR_BUFFER_TOO_SMALL && cnt == ns);
      CHECK(wf_frame_slices(buf, n, NULL, 0, &cnt) == WF_OK && cnt == ns);
    }
    WfFrameType t;
    uint32_t num;
    CHECK_OK(wf_frame_peek(buf, n, &t, &num));
    CHECK(t == ei.type && num == f);
    if (f == EMPTY_AT) {
      CHECK(ei.type == WF_FRAME_EMPTY && n == 6 && ns == 1 && !sl[0].sliced);
    }
    CHECK_OK(wf_decoder_decode(ref, buf, n, rout, NULL));
    if (f == 0) {
      /* lose the I-frame slice that covers the first vertices of node 2 */
      CHECK(ns >= 3);
      size_t k = 0;
      while (k < ns && sl[k].first_vertex + sl[k].num_vertices <= NV0 + NV1)
        k++;
      CHECK(k < ns && sl[k].first_vertex <= NV0 + NV1);
      lost_first = sl[k].first_vertex;
      lost_end = lost_first + sl[k].num_vertices;
      size_t m = 0;
      for (size_t j = 0; j < ns; j++)
        if (j != k) {
          memcpy(part + m, buf + sl[j].offset, sl[j].size);
          m += sl[j].size;
        }
      CHECK_OK(wf_decoder_decode(dec, part, m, out, &di));
      CHECK(di.vertices_concealed == sl[k].num_vertices);
      /* before any state the lost range is the reference */
      for (uint32_t j = 3 * lost_first; j < 3 * lost_end; j++)
        CHECK(out[j] == q.scene->nodes[2].positions[j - 3 * (NV0 + NV1)]);
    } else if (f == 1) {
      /* zero slices: a lost frame with the decoder's concealment */
      memcpy(last, out, sizeof(out));
      CHECK_OK(wf_decoder_decode(dec, NULL, 0, out, &di));
      CHECK(di.slices == 0 && di.vertices_concealed == NV);
      CHECK(memcmp(out, last, sizeof(out)) == 0);
    } else {
      int st = wf_decoder_decode(dec, buf, n, out, &di);
      if (ei.type == WF_FRAME_P && f < 12) {
        /* node 2's table is unknown: its slices stay concealed */
        CHECK_OK(st);
        if (di.vertices_concealed > 0)
          concealed_p++;
      } else {
        CHECK_OK(st);
      }
      if (f >= 12) /* the I-frame at 12 restored everything */
        CHECK(memcmp(out, rout, sizeof(out)) == 0);
    }
  }
  CHECK(concealed_p > 0);
  CHECK(lost_end > lost_first);
  free(buf);
  free(part);
  wf_decoder_free(dec);
  wf_decoder_free(ref);
  wf_encoder_free(enc);
  free_seq(&q);
}

/* FIXED mode with its automatic range (a quarter of each node's extent) and
 * a motion of 60 % of the extent: the samples of the I-frames clip, and it is counted per
 * frame and in total (wf_encoder_clipped), never silent; ADAPTIVE codes the
 * same frames without clipping. */
static void test_fixed_clipping(void)
{
  Seq q = make_seq(11);
  float fr[3 * NV], out[3 * NV], ref[3 * NV];
  wf_scene_reference_frame(q.scene, ref);
  for (unsigned adaptive = 0; adaptive < 2; adaptive++) {
    WfEncoderParams p;
    wf_encoder_params_default(&p);
    p.range_mode = adaptive ? WF_RANGE_ADAPTIVE : WF_RANGE_FIXED;
    p.key_int = 3; /* I-frames code the whole displacement */
    WfEncoder *enc = wf_encoder_new(q.scene, &p, NULL);
    WfDecoder *dec = wf_decoder_new(q.scene, NULL);
    CHECK(wf_encoder_clipped(enc) == 0);
    size_t bound = wf_encoder_frame_bound(enc);
    uint8_t *buf = malloc(bound);
    uint64_t sum = 0;
    double worst = 0.0;
    for (uint32_t f = 0; f < 12; f++) {
      /* The grid node (extent 9 x 1) slides along x by up to 5.4 units. */
      for (uint32_t j = 0; j < 3 * NV; j++)
        fr[j] = ref[j] + (j % 3 == 0 && j < 3 * NV0 ? 0.6f * 9.0f * (float)f / 11.0f : 0.0f);
      size_t n = 0;
      WfFrameInfo ei;
      CHECK_OK(wf_encoder_encode(enc, fr, buf, bound, &n, &ei));
      sum += ei.clipped;
      CHECK_OK(wf_decoder_decode(dec, buf, n, out, NULL));
      for (uint32_t j = 0; j < 3 * NV; j++)
        worst = fabs(out[j] - fr[j]) > worst ? fabs(out[j] - fr[j]) : worst;
    }
    CHECK(wf_encoder_clipped(enc) == sum);
    if (adaptive) {
      CHECK_MSG(sum == 0, "adaptive clipped %llu", (unsigned long long)sum);
      CHECK(worst < 0.1);
    } else {
      /* The I-frames at 2.9 and 4.4 units of motion (range 2.25) clip every
       * x sample of the grid. */
      CHECK_MSG(sum >= 2u * NV0, "fixed clipped only %llu", (unsigned long long)sum);
      CHECK(worst > 1.0);
    }
    free(buf);
    wf_decoder_free(dec);
    wf_encoder_free(enc);
  }
  CHECK(wf_encoder_clipped(NULL) == 0);
  free_seq(&q);
}

int main(void)
{
  test_params();
  test_round_trips();
  test_force_key_and_levels();
  test_concealment(WF_CONCEAL_REPEAT);
  test_concealment(WF_CONCEAL_EXTRAPOLATE);
  test_truncation_and_hostile();
  test_bound_and_live_modes();
  test_fixed_clipping();
  test_adaptive_growing();
  test_slices();
  test_slice_api();
  test_horse();
  return WFTEST_RESULT();
}
