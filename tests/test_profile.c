/* The predictive profile (FORMAT.md "Profile: predictive"): same quantiser
 * and closed loop as the paper, so the same reconstructions bit for bit;
 * smaller frames; every truncated prefix, trailing byte and flipped byte
 * rejected or harmless; loss and concealment; hostile connectivity; slices.
 * The low-delay profile ("Profile: low-delay"): its error bound, exact
 * decoding, live max_error, and the same hostile, loss and slice tests. */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <string.h>

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;

/* A coded sequence: frames back to back, with sizes. */
typedef struct Coded {
  uint8_t *data;
  size_t *size, *offset;
  float *recon; /* the encoder's reconstruction of every frame */
  size_t total;
  uint32_t frames;
  uint32_t types[3];
} Coded;

static void coded_free(Coded *c)
{
  free(c->data);
  free(c->size);
  free(c->offset);
  free(c->recon);
  memset(c, 0, sizeof(*c));
}

/* Encodes frames with the given params (sequence ranges in SEQUENCE mode). */
static int encode_seq(const WfScene *scene, const float *frames, uint32_t nframes,
                      const WfEncoderParams *p, uint32_t slice_bytes, Coded *c)
{
  memset(c, 0, sizeof(*c));
  int st;
  WfEncoder *enc = wf_encoder_new(scene, p, &st);
  if (!enc)
    return st;
  if (p->range_mode == WF_RANGE_SEQUENCE &&
      (st = wf_encoder_set_sequence_ranges(enc, frames, nframes)))
    goto done;
#ifdef WF_SLICE_HEADER_SIZE
  if (slice_bytes && (st = wf_encoder_set_max_slice_bytes(enc, slice_bytes)))
    goto done;
#else
  if (slice_bytes) {
    st = WF_ERR_UNSUPPORTED;
    goto done;
  }
#endif
  size_t nf = 3u * (size_t)scene->num_vertices, bound = wf_encoder_frame_bound(enc);
  c->data = malloc(bound * nframes);
  c->size = calloc(nframes, sizeof(size_t));
  c->offset = calloc(nframes, sizeof(size_t));
  c->recon = malloc(nf * nframes * sizeof(float));
  if (!c->data || !c->size || !c->offset || !c->recon) {
    st = WF_ERR_NOMEM;
    goto done;
  }
  for (uint32_t k = 0; k < nframes; k++) {
    WfFrameInfo info;
    c->offset[k] = c->total;
    st =
        wf_encoder_encode(enc, frames + nf * k, c->data + c->total, bound, &c->size[k], &info);
    if (st)
      goto done;
    c->types[info.type]++;
    c->total += c->size[k];
    memcpy(c->recon + nf * k, wf_encoder_reconstruction(enc), nf * sizeof(float));
  }
  c->frames = nframes;
done:
  wf_encoder_free(enc);
  return st;
}

static const uint8_t *frame_data(const Coded *c, uint32_t k)
{
  return c->data + c->offset[k];
}

/* Decodes everything; 1 when every frame equals the encoder's loop. */
static int decodes_exactly(const WfScene *scene, const Coded *c)
{
  size_t nf = 3u * (size_t)scene->num_vertices;
  float *out = malloc(nf * sizeof(float));
  WfDecoder *dec = wf_decoder_new(scene, NULL);
  int ok = out && dec;
  for (uint32_t k = 0; ok && k < c->frames; k++) {
    int st = wf_decoder_decode(dec, frame_data(c, k), c->size[k], out, NULL);
    if (st || memcmp(out, c->recon + nf * k, nf * sizeof(float))) {
      fprintf(stderr, "frame %u: status %d or output differs\n", k, st);
      ok = 0;
    }
  }
  wf_decoder_free(dec);
  free(out);
  return ok;
}

static float *synth_frames(WfPattern pattern, uint32_t size, uint32_t n, WfSynth **synth)
{
  *synth = wf_synth_new(pattern, size, 7, 30.0, NULL);
  if (!*synth)
    return NULL;
  const WfScene *s = wf_synth_scene(*synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  float *f = malloc(nf * n * sizeof(float));
  for (uint32_t k = 0; f && k < n; k++)
    wf_synth_frame(*synth, k, f + nf * k);
  return f;
}

/* Same reconstructions as the paper profile, smaller, exact decode; the
 * profile bits of the header say 1. */
static void test_against_paper(WfPattern pattern, uint32_t size, uint32_t nframes)
{
  WfSynth *synth;
  float *frames = synth_frames(pattern, size, nframes, &synth);
  CHECK(frames != NULL);
  if (!frames)
    return;
  const WfScene *s = wf_synth_scene(synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  static const uint32_t levels[] = {256, 64, 2, 65536};
  static const uint32_t key_ints[] = {0, 8};
  static const WfRangeMode modes[] = {WF_RANGE_SEQUENCE, WF_RANGE_FIXED, WF_RANGE_ADAPTIVE};
  for (unsigned li = 0; li < 4; li++)
    for (unsigned ki = 0; ki < 2; ki++)
      for (unsigned mi = 0; mi < 3; mi++) {
        WfEncoderParams p;
        wf_encoder_params_default(&p);
        p.levels = levels[li];
        p.key_int = key_ints[ki];
        p.range_mode = modes[mi];
        Coded paper, pred;
        CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &paper));
        p.profile = WF_PROFILE_PREDICTIVE;
        CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &pred));
        if (paper.frames == nframes && pred.frames == nframes) {
          CHECK_MSG(!memcmp(paper.recon, pred.recon, nf * nframes * sizeof(float)),
                    "pattern %d levels %u key %u mode %d: reconstructions differ", pattern,
                    levels[li], key_ints[ki], modes[mi]);
          CHECK(!memcmp(paper.types, pred.types, sizeof(paper.types)));
          CHECK(decodes_exactly(s, &pred));
          for (uint32_t k = 0; k < nframes; k++) {
            WfFrameType t;
            CHECK_OK(wf_frame_peek(frame_data(&pred, k), pred.size[k], &t, NULL));
            CHECK(((frame_data(&pred, k)[0] >> 2) & 3u) == 1u);
            CHECK(((frame_data(&paper, k)[0] >> 2) & 3u) == 0u);
          }
          /* At the levels people use, clearly smaller. */
          if (levels[li] == 256 || levels[li] == 64)
            CHECK_MSG(pred.total < paper.total * 9 / 10,
                      "pattern %d levels %u key %u: %zu vs paper %zu bytes", pattern,
                      levels[li], key_ints[ki], pred.total, paper.total);
        }
        coded_free(&paper);
        coded_free(&pred);
      }
  free(frames);
  wf_synth_free(synth);
}

/* The error bound, measured against the steps of the sequence ranges. */
static void test_error_bound(void)
{
  WfSynth *synth;
  const uint32_t nframes = 120, levels = 64;
  float *frames = synth_frames(WF_PATTERN_TALKING_HEAD, 0, nframes, &synth);
  CHECK(frames != NULL);
  if (!frames)
    return;
  const WfScene *s = wf_synth_scene(synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = WF_PROFILE_PREDICTIVE;
  p.levels = levels;
  Coded c;
  CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &c));
  float *ref = malloc(nf * sizeof(float));
  wf_scene_reference_frame(s, ref);
  double worst = 0.0;
  for (uint32_t n = 0; n < s->num_nodes; n++) {
    uint32_t first = wf_scene_node_offset(s, n), count = s->nodes[n].num_vertices;
    for (unsigned i = 0; i < 3; i++) {
      float lo = 0, hi = 0;
      for (uint32_t k = 0; k < nframes; k++)
        for (uint32_t v = first; v < first + count; v++) {
          float d = frames[nf * k + 3u * v + i] - ref[3u * v + i];
          lo = d < lo ? d : lo;
          hi = d > hi ? d : hi;
        }
      double delta = (float)(((double)hi - (double)lo) / (levels - 1u));
      if (!(delta > 0))
        continue;
      for (uint32_t k = 0; k < c.frames; k++)
        for (uint32_t v = first; v < first + count; v++) {
          size_t j = nf * k + 3u * v + i;
          double e = fabs((double)c.recon[j] - frames[j]) / (0.5 * delta);
          worst = e > worst ? e : worst;
        }
    }
  }
  CHECK_MSG(worst <= 1.0 + 1e-3, "max |err| = %.6f x delta/2", worst);
  free(ref);
  coded_free(&c);
  free(frames);
  wf_synth_free(synth);
}

static int decoders_equal(const WfScene *s, WfDecoder *a, WfDecoder *b, const uint8_t *next,
                          size_t size)
{
  /* Two decoders are in the same state when they decode the next frame alike. */
  size_t nf = 3u * (size_t)s->num_vertices;
  float *x = malloc(nf * sizeof(float)), *y = malloc(nf * sizeof(float));
  int sa = wf_decoder_decode(a, next, size, x, NULL),
      sb = wf_decoder_decode(b, next, size, y, NULL);
  int eq = sa == sb && (sa || !memcmp(x, y, nf * sizeof(float)));
  free(x);
  free(y);
  return eq;
}

/* Every truncated prefix and a trailing byte are WF_ERR_CORRUPT and leave the
 * state untouched; flipped bytes never crash and never corrupt the state on
 * error. */
static void test_hostile(WfProfile profile)
{
  WfSynth *synth;
  const uint32_t nframes = 12;
  float *frames = synth_frames(WF_PATTERN_CLOTH, 300, nframes, &synth);
  CHECK(frames != NULL);
  if (!frames)
    return;
  const WfScene *s = wf_synth_scene(synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = profile;
  Coded c;
  CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &c));
  float *out = malloc(nf * sizeof(float));
  uint8_t *buf = malloc(c.size[0] + c.size[1] + 16);
  WfDecoder *dec = wf_decoder_new(s, NULL), *clean = wf_decoder_new(s, NULL);
  for (uint32_t k = 0; k < 3 && k < c.frames; k++) {
    const uint8_t *fr = frame_data(&c, k);
    size_t size = c.size[k];
    for (size_t cut = 0; cut < size; cut++) {
      int st = wf_decoder_decode(dec, fr, cut, out, NULL);
      CHECK_MSG(st == WF_ERR_CORRUPT || (k > 0 && cut >= 6 && st == WF_ERR_NO_REFERENCE) ||
                    (cut == 6 && st == WF_ERR_CORRUPT),
                "frame %u cut at %zu: %d", k, cut, st);
      CHECK(st != WF_OK);
    }
    memcpy(buf, fr, size);
    buf[size] = 0;
    CHECK(wf_decoder_decode(dec, buf, size + 1, out, NULL) == WF_ERR_CORRUPT);
    /* Flipped bytes in the body. */
    for (unsigned t = 0; t < 200; t++) {
      memcpy(buf, fr, size);
      size_t at = 6 + wfrng_below(&rng_state, (uint32_t)(size - 6));
      buf[at] ^= (uint8_t)(1u << wfrng_below(&rng_state, 8));
      int st = wf_decoder_decode(dec, buf, size, out, NULL);
      if (st == WF_OK) {
        /* Accepted garbage: the state moved; resynchronise like a receiver. */
        wf_decoder_reset(dec);
        wf_decoder_reset(clean);
        for (uint32_t j = 0; j < k; j++) {
          CHECK_OK(wf_decoder_decode(dec, frame_data(&c, j), c.size[j], out, NULL));
          CHECK_OK(wf_decoder_decode(clean, frame_data(&c, j), c.size[j], out, NULL));
        }
      }
    }
    CHECK_OK(wf_decoder_decode(dec, fr, size, out, NULL));
    CHECK(!memcmp(out, c.recon + nf * k, nf * sizeof(float)));
    CHECK_OK(wf_decoder_decode(clean, fr, size, out, NULL));
  }
  if (c.frames > 3)
    CHECK(decoders_equal(s, dec, clean, frame_data(&c, 3), c.size[3]));
  wf_decoder_free(dec);
  wf_decoder_free(clean);
  free(buf);
  free(out);
  coded_free(&c);
  free(frames);
  wf_synth_free(synth);
}

/* A lost frame: the decoder drifts (symbols still decode: contexts never
 * depend on the geometry), the next I-frame puts it back exactly. */
static void test_loss(WfProfile profile)
{
  WfSynth *synth;
  const uint32_t nframes = 40;
  float *frames = synth_frames(WF_PATTERN_TALKING_HEAD, 0, nframes, &synth);
  CHECK(frames != NULL);
  if (!frames)
    return;
  const WfScene *s = wf_synth_scene(synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = profile;
  p.key_int = 20;
  Coded c;
  CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &c));
  float *out = malloc(nf * sizeof(float));
  for (int mode = 0; mode < 2; mode++) {
    WfDecoder *dec = wf_decoder_new(s, NULL);
    for (uint32_t k = 0; k < c.frames; k++) {
      if (k == 5) {
        CHECK_OK(wf_decoder_lost(dec, (WfConcealment)mode, out));
        continue;
      }
      int st = wf_decoder_decode(dec, frame_data(&c, k), c.size[k], out, NULL);
      CHECK_MSG(st == WF_OK, "frame %u after a loss: %d", k, st);
      if (k >= 20)
        CHECK_MSG(!memcmp(out, c.recon + nf * k, nf * sizeof(float)),
                  "frame %u after the I-frame differs", k);
    }
    wf_decoder_free(dec);
  }
  free(out);
  coded_free(&c);
  free(frames);
  wf_synth_free(synth);
}

/* Connectivity a hostile model may carry: one vertex in every face,
 * repeated indices, a polygon node, isolated vertices. Large random jumps
 * at 65536 levels reach the largest symbols. */
static void test_connectivity_and_extremes(void)
{
  WfScene *s = wf_scene_new();
  enum {
    NV = 400
  };
  float pos[3 * NV];
  for (unsigned v = 0; v < NV; v++) {
    pos[3 * v] = (float)v;
    pos[3 * v + 1] = (float)(v % 7);
    pos[3 * v + 2] = (float)(v % 13);
  }
  uint32_t fan[3 * (NV - 2)];
  for (unsigned f = 0; f < NV - 2; f++) {
    fan[3 * f] = f + 1;
    fan[3 * f + 1] = 0;                     /* vertex 0 is in every face */
    fan[3 * f + 2] = f % 3 ? f + 2 : f + 1; /* some degenerate faces */
  }
  CHECK_OK(wf_scene_add_node(s, "fan", NV, pos, NV - 2, NULL, fan));
  uint32_t poly_start[3] = {0, 5, 9};
  uint32_t poly[9] = {0, 1, 2, 3, 4, 4, 5, 6, 5};
  CHECK_OK(wf_scene_add_node(s, "poly", 12, pos, 2, poly_start, poly));
  CHECK_OK(wf_scene_add_node(s, "loose", 5, pos, 0, NULL, NULL));
  size_t nf = 3u * (size_t)s->num_vertices;
  const uint32_t nframes = 10;
  float *frames = malloc(nf * nframes * sizeof(float));
  for (uint32_t k = 0; k < nframes; k++)
    for (size_t j = 0; j < nf; j++) {
      float r = (float)wfrng_below(&rng_state, 2001) / 1000.0f - 1.0f;
      frames[nf * k + j] = pos[j % (3 * NV)] + (k % 3 == 0 ? 0.0f : 100.0f * r);
    }
  static const uint32_t levels[] = {65536, 256, 3};
  for (unsigned li = 0; li < 3; li++) {
    WfEncoderParams p;
    wf_encoder_params_default(&p);
    p.levels = levels[li];
    p.key_int = 4;
    Coded paper, pred;
    CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &paper));
    p.profile = WF_PROFILE_PREDICTIVE;
    CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &pred));
    CHECK(pred.frames == nframes && paper.frames == nframes);
    if (pred.frames == nframes && paper.frames == nframes) {
      CHECK(!memcmp(paper.recon, pred.recon, nf * nframes * sizeof(float)));
      CHECK(decodes_exactly(s, &pred));
    }
    coded_free(&paper);
    coded_free(&pred);
  }
  free(frames);
  wf_scene_free(s);
}

/* One decoder takes paper and predictive frames alike (the profile is in
 * every header); reserved profiles are WF_ERR_VERSION. */
static void test_mixed_profiles(void)
{
  WfSynth *synth;
  const uint32_t nframes = 6;
  float *frames = synth_frames(WF_PATTERN_SPHERE, 500, nframes, &synth);
  CHECK(frames != NULL);
  if (!frames)
    return;
  const WfScene *s = wf_synth_scene(synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  Coded paper, pred;
  CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &paper));
  p.profile = WF_PROFILE_PREDICTIVE;
  CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &pred));
  WfDecoder *dec = wf_decoder_new(s, NULL);
  float *out = malloc(nf * sizeof(float));
  for (uint32_t k = 0; k < nframes; k++) {
    const Coded *c = k % 2 ? &paper : &pred;
    CHECK_OK(wf_decoder_decode(dec, frame_data(c, k), c->size[k], out, NULL));
    CHECK(!memcmp(out, c->recon + nf * k, nf * sizeof(float)));
  }
  uint8_t hdr[64];
  memcpy(hdr, frame_data(&pred, 0), pred.size[0] < 64 ? pred.size[0] : 64);
  for (unsigned prof = 3; prof < 4; prof++) { /* 2 is the low-delay profile */
    hdr[0] = (uint8_t)((hdr[0] & ~0x0Cu) | (prof << 2));
    CHECK(wf_frame_peek(hdr, 6, NULL, NULL) == WF_ERR_VERSION);
    CHECK(wf_decoder_decode(dec, hdr, pred.size[0] < 64 ? pred.size[0] : 64, out, NULL) ==
          WF_ERR_VERSION);
  }
  /* A low-delay I-frame, then a paper P-frame: the paper's table is gone
   * (and the other way round); each profile's own next I-frame decodes. */
  p.profile = WF_PROFILE_LOWDELAY;
  Coded ld;
  CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &ld));
  wf_decoder_reset(dec);
  CHECK_OK(wf_decoder_decode(dec, frame_data(&paper, 0), paper.size[0], out, NULL));
  CHECK_OK(wf_decoder_decode(dec, frame_data(&ld, 0), ld.size[0], out, NULL));
  CHECK(wf_decoder_decode(dec, frame_data(&paper, 1), paper.size[1], out, NULL) ==
        WF_ERR_NO_REFERENCE);
  CHECK_OK(wf_decoder_decode(dec, frame_data(&ld, 1), ld.size[1], out, NULL));
  CHECK(!memcmp(out, ld.recon + nf, nf * sizeof(float)));
  CHECK_OK(wf_decoder_decode(dec, frame_data(&pred, 0), pred.size[0], out, NULL));
  CHECK(wf_decoder_decode(dec, frame_data(&ld, 2), ld.size[2], out, NULL) ==
        WF_ERR_NO_REFERENCE);
  coded_free(&ld);
  wf_decoder_free(dec);
  free(out);
  coded_free(&paper);
  coded_free(&pred);
  free(frames);
  wf_synth_free(synth);
}

#ifdef WF_SLICE_HEADER_SIZE
/* Slices: the same reconstructions as unsliced; each slice decoded alone
 * gives its vertices exactly (no neighbour is taken across a slice
 * boundary), the rest concealed. */
static void test_slices(WfProfile profile)
{
  WfSynth *synth;
  const uint32_t nframes = 8;
  float *frames = synth_frames(WF_PATTERN_CLOTH, 3000, nframes, &synth);
  CHECK(frames != NULL);
  if (!frames)
    return;
  const WfScene *s = wf_synth_scene(synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = profile;
  p.key_int = 4;
  Coded whole, sliced;
  CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &whole));
  CHECK_OK(encode_seq(s, frames, nframes, &p, 400, &sliced));
  CHECK(whole.frames == nframes && sliced.frames == nframes);
  if (whole.frames == nframes && sliced.frames == nframes) {
    /* Low-delay: the prediction stops at slice boundaries inside its closed
     * loop, so sliced reconstructions differ (both within the bound). */
    if (profile == WF_PROFILE_PREDICTIVE)
      CHECK(!memcmp(whole.recon, sliced.recon, nf * nframes * sizeof(float)));
    CHECK(decodes_exactly(s, &sliced));
    float *out = malloc(nf * sizeof(float));
    WfSlice sl[256];
    unsigned multi = 0;
    for (uint32_t k = 0; k < nframes; k++) {
      size_t n = 0;
      CHECK_OK(wf_frame_slices(frame_data(&sliced, k), sliced.size[k], sl, 256, &n));
      multi += n > 2;
      for (size_t j = 0; j < n; j++) {
        CHECK(sl[j].size <= 400);
        CHECK(((frame_data(&sliced, k)[sl[j].offset] >> 2) & 3u) == (unsigned)profile);
        /* A decoder that has every frame before k, then only slice j of k. */
        WfDecoder *dec = wf_decoder_new(s, NULL);
        for (uint32_t f = 0; f < k; f++)
          CHECK_OK(wf_decoder_decode(dec, frame_data(&sliced, f), sliced.size[f], out, NULL));
        WfFrameInfo info;
        int st = wf_decoder_decode(dec, frame_data(&sliced, k) + sl[j].offset, sl[j].size, out,
                                   &info);
        /* A P-frame slice is usable alone; an I-frame slice carries its table. */
        CHECK_MSG(st == WF_OK, "frame %u slice %zu: %d", k, j, st);
        if (st == WF_OK && sl[j].sliced) {
          size_t a = 3u * (size_t)sl[j].first_vertex, b = a + 3u * (size_t)sl[j].num_vertices;
          CHECK_MSG(!memcmp(out + a, sliced.recon + nf * k + a, (b - a) * sizeof(float)),
                    "frame %u slice %zu decoded alone differs", k, j);
          CHECK(info.vertices_concealed == s->num_vertices - sl[j].num_vertices);
        }
        wf_decoder_free(dec);
      }
    }
    CHECK_MSG(multi > 0, "no frame was cut into slices");
    free(out);
  }
  coded_free(&whole);
  coded_free(&sliced);
  free(frames);
  wf_synth_free(synth);
}
#endif

/* Low-delay: every sample within max_error of the original (plus half an
 * ulp of the output), the decoder equal to the encoder's loop, on every
 * pattern, at several errors and key intervals; auto max_error; clipping
 * counted when the grid cannot hold the coordinates. */
static void test_lowdelay_bound(void)
{
  static const WfPattern pats[] = {WF_PATTERN_TALKING_HEAD, WF_PATTERN_CLOTH,
                                   WF_PATTERN_SPHERE};
  static const uint32_t sizes[] = {0, 600, 400};
  static const float errors[] = {0.0f, 1e-2f, 1e-4f, 1e-6f};
  for (unsigned pi = 0; pi < 3; pi++) {
    WfSynth *synth;
    const uint32_t nframes = 16;
    float *frames = synth_frames(pats[pi], sizes[pi], nframes, &synth);
    CHECK(frames != NULL);
    if (!frames)
      continue;
    const WfScene *s = wf_synth_scene(synth);
    size_t nf = 3u * (size_t)s->num_vertices;
    size_t paper_bytes = 0;
    for (unsigned ei = 0; ei < 4; ei++)
      for (uint32_t key = 0; key <= 5; key += 5) {
        WfEncoderParams p;
        wf_encoder_params_default(&p);
        p.profile = WF_PROFILE_LOWDELAY;
        p.max_error = errors[ei];
        p.key_int = key;
        Coded c;
        CHECK_OK(encode_seq(s, frames, nframes, &p, 0, &c));
        if (c.frames != nframes) {
          coded_free(&c);
          continue;
        }
        CHECK(decodes_exactly(s, &c));
        double bound = errors[ei];
        if (bound == 0.0) {
          float lo[3], hi[3], ext = 0.0f;
          wf_scene_bounds(s, lo, hi);
          for (unsigned i = 0; i < 3; i++)
            ext = hi[i] - lo[i] > ext ? hi[i] - lo[i] : ext;
          bound = ext / 4096.0;
        }
        double worst = 0.0;
        for (size_t j = 0; j < nf * nframes; j++) {
          double e = fabs((double)c.recon[j] - frames[j]) - fabs((double)c.recon[j]) * 0x1p-24;
          worst = e / bound > worst ? e / bound : worst;
        }
        CHECK_MSG(worst <= 1.0 + 1e-6, "pattern %u error %g key %u: max |err| %.6f x bound",
                  pi, errors[ei], key, worst);
        for (uint32_t k = 0; k < nframes; k++)
          CHECK(((frame_data(&c, k)[0] >> 2) & 3u) == 2u);
        CHECK(c.types[WF_FRAME_I] == (key ? (nframes + key - 1u) / key : 1u));
        if (ei == 1 && key == 0) {
          WfEncoderParams q;
          wf_encoder_params_default(&q);
          q.levels = 1024;
          Coded paper;
          CHECK_OK(encode_seq(s, frames, nframes, &q, 0, &paper));
          paper_bytes = paper.total;
          coded_free(&paper);
          printf("pattern %u: low-delay %zu bytes at max error 1e-2, paper 1024 levels %zu\n",
                 pi, c.total, paper_bytes);
        }
        coded_free(&c);
      }
    free(frames);
    wf_synth_free(synth);
  }

  /* Coordinates the grid cannot hold at this error: clipped and counted. */
  WfScene *sc = wf_scene_new();
  float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  uint32_t tri[3] = {0, 1, 2};
  CHECK_OK(wf_scene_add_node(sc, "t", 3, pos, 1, NULL, tri));
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = WF_PROFILE_LOWDELAY;
  p.max_error = 1e-6f;
  WfEncoder *enc = wf_encoder_new(sc, &p, NULL);
  WfDecoder *dec = wf_decoder_new(sc, NULL);
  uint8_t buf[512];
  float far[9] = {1e6f, 0, 0, 1, -1e6f, 0, 0, 1, 0.5f}, out[9];
  size_t n = 0;
  WfFrameInfo info;
  CHECK_OK(wf_encoder_encode(enc, far, buf, sizeof(buf), &n, &info));
  CHECK(info.clipped == 2 && wf_encoder_clipped(enc) == 2);
  CHECK_OK(wf_decoder_decode(dec, buf, n, out, NULL));
  CHECK(!memcmp(out, wf_encoder_reconstruction(enc), sizeof(out)));
  CHECK(fabsf(out[8] - 0.5f) <= 1e-6f);
  wf_decoder_free(dec);
  wf_encoder_free(enc);
  wf_scene_free(sc);
}

/* Low-delay: wf_encoder_set_max_error takes effect at the next I-frame;
 * static frames are EMPTY; the parameters are checked. */
static void test_lowdelay_live(void)
{
  WfSynth *synth;
  const uint32_t nframes = 12;
  float *frames = synth_frames(WF_PATTERN_CLOTH, 600, nframes, &synth);
  CHECK(frames != NULL);
  if (!frames)
    return;
  const WfScene *s = wf_synth_scene(synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = WF_PROFILE_LOWDELAY;
  p.max_error = 1e-3f;
  WfEncoder *enc = wf_encoder_new(s, &p, NULL);
  WfDecoder *dec = wf_decoder_new(s, NULL);
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound);
  float *out = malloc(nf * sizeof(float));
  size_t sizes[12];
  for (uint32_t k = 0; k < nframes; k++) {
    if (k == 6) {
      CHECK_OK(wf_encoder_set_max_error(enc, 1e-4f));
      wf_encoder_force_key(enc);
    }
    WfFrameInfo info;
    /* Frames 3 and 4 repeat frame 2: EMPTY. */
    const float *fr = frames + nf * (k == 3 || k == 4 ? 2u : k);
    CHECK_OK(wf_encoder_encode(enc, fr, buf, bound, &sizes[k], &info));
    CHECK(info.type == (k == 0 || k == 6   ? WF_FRAME_I
                        : k == 3 || k == 4 ? WF_FRAME_EMPTY
                                           : WF_FRAME_P));
    CHECK_OK(wf_decoder_decode(dec, buf, sizes[k], out, NULL));
    CHECK(!memcmp(out, wf_encoder_reconstruction(enc), nf * sizeof(float)));
    double e = k < 6 ? 1e-3 : 1e-4, worst = 0.0;
    for (size_t j = 0; j < nf; j++) {
      double d = fabs((double)out[j] - fr[j]) - fabs((double)out[j]) * 0x1p-24;
      worst = d > worst ? d : worst;
    }
    CHECK_MSG(worst <= e * (1.0 + 1e-6), "frame %u: %g > %g", k, worst, e);
  }
  CHECK(sizes[3] == 6 && sizes[4] == 6);
  CHECK(sizes[7] > sizes[1]); /* the finer error costs more */
  CHECK(wf_encoder_set_max_error(enc, -1.0f) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_max_error(enc, 1e31f) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_max_error(enc, NAN) == WF_ERR_BAD_ARG);
  CHECK(wf_encoder_set_max_error(NULL, 1.0f) == WF_ERR_BAD_ARG);
  wf_encoder_free(enc);
  p.max_error = -1.0f;
  CHECK(wf_encoder_new(s, &p, NULL) == NULL);
  p.profile = WF_PROFILE_PAPER;
  p.max_error = 0.0f;
  enc = wf_encoder_new(s, &p, NULL);
  CHECK(wf_encoder_set_max_error(enc, 1.0f) == WF_ERR_BAD_ARG); /* not low-delay */
  wf_encoder_free(enc);
  wf_decoder_free(dec);
  free(buf);
  free(out);
  free(frames);
  wf_synth_free(synth);
}

int main(void)
{
  test_against_paper(WF_PATTERN_TALKING_HEAD, 0, 60);
  test_against_paper(WF_PATTERN_CLOTH, 600, 20);
  test_error_bound();
  test_hostile(WF_PROFILE_PREDICTIVE);
  test_hostile(WF_PROFILE_LOWDELAY);
  test_loss(WF_PROFILE_PREDICTIVE);
  test_loss(WF_PROFILE_LOWDELAY);
  test_lowdelay_bound();
  test_lowdelay_live();
  test_connectivity_and_extremes();
  test_mixed_profiles();
#ifdef WF_SLICE_HEADER_SIZE
  test_slices(WF_PROFILE_PREDICTIVE);
  test_slices(WF_PROFILE_LOWDELAY);
#endif
  return WFTEST_RESULT();
}
