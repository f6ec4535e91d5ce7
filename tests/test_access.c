/* The access-unit layer (codec/access.c, wf_codec.h "access units"): one
 * peek for coded frames and segment-mode access units that agrees with the
 * peeks of each kind, a decoder handle whose output and WfFrameInfo are
 * those of the decoder it owns, the other kind refused both ways, every
 * truncated prefix refused, and the concealment modes of both kinds: a
 * segment stream's lost frame extrapolated from its last two outputs by the
 * frame decoder's rule. */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wf_sim.h"
#include "wftest.h"
#include "wireframe.h"

#define FRAMES 24u

/* Access units back to back. */
typedef struct Units {
  uint8_t *data;
  size_t size, cap;
  size_t off[FRAMES + 1];
  uint32_t n;
} Units;

static void units_add(Units *u, const uint8_t *p, size_t n)
{
  if (u->size + n > u->cap) {
    u->cap = (u->size + n) * 2;
    u->data = realloc(u->data, u->cap);
    if (!u->data)
      exit(1);
  }
  memcpy(u->data + u->size, p, n);
  u->off[u->n++] = u->size;
  u->size += n;
  u->off[u->n] = u->size;
}

static const uint8_t *unit_at(const Units *u, uint32_t i, size_t *n)
{
  *n = u->off[i + 1] - u->off[i];
  return u->data + u->off[i];
}

static void encode_frames(const WfScene *s, WfProfile profile, uint32_t slice, const float *f,
                          Units *u)
{
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = profile;
  p.key_int = 10;
  p.range_mode = WF_RANGE_ADAPTIVE;
  WfEncoder *enc = wf_encoder_new(s, &p, NULL);
  CHECK(enc != NULL);
  CHECK_OK(wf_encoder_set_max_slice_bytes(enc, slice));
  size_t bound = wf_encoder_frame_bound(enc), n = 0;
  uint8_t *buf = malloc(bound);
  const size_t n3 = 3u * (size_t)s->num_vertices;
  for (uint32_t k = 0; k < FRAMES; k++) {
    CHECK_OK(wf_encoder_encode(enc, f + k * n3, buf, bound, &n, NULL));
    units_add(u, buf, n);
  }
  free(buf);
  wf_encoder_free(enc);
}

static void encode_segment(const WfScene *s, const float *f, Units *u)
{
  WfSegmentParams p;
  wf_segment_params_default(&p);
  p.frames = 8;
  p.max_error = 0.001f;
  p.key_segments = 2;
  WfSegmentEncoder *enc = wf_segment_encoder_new(s, &p, NULL);
  CHECK(enc != NULL);
  const size_t n3 = 3u * (size_t)s->num_vertices;
  for (uint32_t k = 0; k <= FRAMES; k++) {
    if (k < FRAMES)
      CHECK_OK(wf_segment_encoder_push(enc, f + k * n3));
    else
      CHECK_OK(wf_segment_encoder_flush(enc));
    size_t need;
    while ((need = wf_segment_encoder_access_size(enc)) > 0) {
      uint8_t *buf = malloc(need);
      size_t n = 0;
      CHECK_OK(wf_segment_encoder_next_access(enc, buf, need, &n, NULL));
      units_add(u, buf, n);
      free(buf);
    }
  }
  CHECK(u->n == FRAMES);
  wf_segment_encoder_free(enc);
}

/* The peek agrees with each kind's own, and refuses every truncated prefix
 * (and, through the handle, the other kind). */
static void test_peek(const WfScene *s, const Units *u, WfProfile profile,
                      WfAccessDecoder *same, WfAccessDecoder *other)
{
  const uint32_t tag = wf_scene_checksum(s) & 0xffffu;
  for (uint32_t i = 0; i < u->n; i++) {
    size_t n;
    const uint8_t *p = unit_at(u, i, &n);
    WfAccessInfo ai;
    CHECK_OK(wf_access_peek(p, n, &ai));
    CHECK(ai.tag == tag);
    if (profile == WF_PROFILE_SEGMENT) {
      WfSegmentAccess au;
      CHECK_OK(wf_segment_access_peek(p, n, &au));
      CHECK(ai.profile == WF_PROFILE_SEGMENT && ai.number == au.number &&
            ai.type == (au.key ? WF_FRAME_I : WF_FRAME_P) && au.tag == tag);
    } else {
      WfFrameType t;
      uint32_t num;
      CHECK_OK(wf_frame_peek(p, n, &t, &num));
      CHECK(ai.profile == profile && ai.type == t && ai.number == num);
    }
    WfAccessInfo bi;
    CHECK_OK(wf_access_decoder_peek(same, p, n, &bi));
    CHECK(!memcmp(&ai, &bi, sizeof(ai)));
    CHECK(wf_access_decoder_peek(other, p, n, NULL) == WF_ERR_VERSION);
    for (size_t k = 0; k < n; k++) {
      /* a coded frame's peek reads its header (the decoder refuses the
       * rest, below), a segment access unit's walks every length */
      int own = profile == WF_PROFILE_SEGMENT ? wf_segment_access_peek(p, k, NULL)
                                              : wf_frame_peek(p, k, NULL, NULL);
      int st = wf_access_peek(p, k, NULL);
      CHECK_MSG(st == own, "unit %u, prefix %zu: %d, own peek %d", i, k, st, own);
      if (profile == WF_PROFILE_SEGMENT)
        CHECK_MSG(st != WF_OK, "unit %u, prefix %zu accepted", i, k);
    }
  }
  CHECK(wf_access_peek(NULL, 0, NULL) == WF_ERR_BAD_ARG);
}

/* The handle's output and info are its decoder's, unit by unit. */
static void test_decode(const WfScene *s, const Units *u, WfProfile profile)
{
  const size_t n3 = 3u * (size_t)s->num_vertices;
  float *a = malloc(n3 * sizeof(float)), *b = malloc(n3 * sizeof(float));
  WfAccessDecoder *dec = wf_access_decoder_new(s, profile, NULL);
  WfDecoder *fd = profile == WF_PROFILE_SEGMENT ? NULL : wf_decoder_new(s, NULL);
  WfSegmentDecoder *sd =
      profile == WF_PROFILE_SEGMENT ? wf_segment_decoder_new(s, NULL) : NULL;
  CHECK(dec && (fd || sd));
  CHECK(wf_access_decoder_is_segment(dec) == (profile == WF_PROFILE_SEGMENT));
  for (uint32_t i = 0; i < u->n; i++) {
    size_t n;
    const uint8_t *p = unit_at(u, i, &n);
    WfFrameInfo ia, ib;
    /* every truncated prefix is refused (a sliced frame cut at a slice
     * boundary is a frame of fewer slices: only unsliced ones here) */
    if (profile == WF_PROFILE_SEGMENT || (p[0] & 3u) != 3u)
      for (size_t k = 0; k < n; k++)
        CHECK_MSG(wf_access_decoder_check(dec, p, k) != WF_OK, "unit %u, prefix %zu", i, k);
    CHECK_OK(wf_access_decoder_check(dec, p, n));
    CHECK_OK(wf_access_decoder_decode(dec, p, n, a, &ia));
    if (fd) {
      CHECK_OK(wf_decoder_decode(fd, p, n, b, &ib));
      CHECK(!memcmp(&ia, &ib, sizeof(ia)));
    } else {
      WfSegmentAccess au;
      WfSegmentUnit su;
      CHECK_OK(wf_segment_decoder_decode_access(sd, p, n, b, &au, &su));
      CHECK(ia.type == (au.key ? WF_FRAME_I : WF_FRAME_P) && ia.frame_number == au.number &&
            ia.bytes == n && ia.slices == 1 && ia.slices_received == 1 &&
            ia.vertices_concealed == 0 && !su.residual_missing);
    }
    CHECK_MSG(!memcmp(a, b, n3 * sizeof(float)), "unit %u decodes differently", i);
  }
  wf_access_decoder_free(dec);
  wf_decoder_free(fd);
  wf_segment_decoder_free(sd);
  free(a);
  free(b);
}

static double mean_abs(const float *a, const float *b, size_t n)
{
  double e = 0.0;
  for (size_t i = 0; i < n; i++)
    e += fabs((double)a[i] - (double)b[i]);
  return e / (double)n;
}

/* Frame units lost one by one in a segment stream: REPEAT gives the last
 * output, EXTRAPOLATE last + (last - the one before), computed here from
 * the outputs seen; both become the state the next loss starts from. A
 * first frame unit lost gives frames flagged as concealed in the info. */
static void test_segment_loss(const WfScene *s, const Units *u, const float *orig)
{
  const size_t n3 = 3u * (size_t)s->num_vertices;
  float *out = malloc(n3 * sizeof(float)), *prev = malloc(n3 * sizeof(float)),
        *last = malloc(n3 * sizeof(float)), *want = malloc(n3 * sizeof(float));
  double err[2] = {0.0, 0.0};
  for (int mode = 0; mode < 2; mode++) {
    WfAccessDecoder *dec = wf_access_decoder_new(s, WF_PROFILE_SEGMENT, NULL);
    /* before any frame: the reference, in either mode */
    CHECK_OK(wf_access_decoder_lost(dec, (WfConcealment)mode, out));
    wf_scene_reference_frame(s, want);
    CHECK(!memcmp(out, want, n3 * sizeof(float)));
    int outputs = 0;
    uint32_t losses = 0;
    for (uint32_t i = 0; i < u->n; i++) {
      size_t n;
      const uint8_t *p = unit_at(u, i, &n);
      WfFrameInfo info;
      /* frames 1, 5, 6 (two in a row), 9 (the second segment's second) */
      int lose = i == 1 || i == 5 || i == 6 || i == 9 || i == 13 || i == 14;
      if (lose) {
        CHECK_OK(wf_access_decoder_lost(dec, (WfConcealment)mode, out));
        for (size_t x = 0; x < n3; x++) {
          float m = last[x] - (outputs > 1 ? prev[x] : last[x]);
          float e = last[x] + m;
          want[x] = mode == WF_CONCEAL_REPEAT || !(fabsf(e) <= FLT_MAX) ? last[x] : e;
        }
        CHECK_MSG(!memcmp(out, want, n3 * sizeof(float)), "mode %d, unit %u concealed", mode,
                  i);
        err[mode] += mean_abs(out, orig + i * n3, n3);
        losses++;
      } else {
        CHECK_OK(wf_access_decoder_decode(dec, p, n, out, &info));
        CHECK(info.vertices_concealed == 0);
      }
      memcpy(prev, last, n3 * sizeof(float));
      memcpy(last, out, n3 * sizeof(float));
      outputs++;
    }
    CHECK(losses == 6);
    /* the concealment mode set applies to decode(NULL, 0) */
    CHECK_OK(wf_access_decoder_set_concealment(dec, (WfConcealment)mode));
    WfFrameInfo info;
    CHECK_OK(wf_access_decoder_decode(dec, NULL, 0, out, &info));
    CHECK(info.type == WF_FRAME_EMPTY && info.vertices_concealed == s->num_vertices);
    for (size_t x = 0; x < n3; x++)
      want[x] = mode == WF_CONCEAL_REPEAT ? last[x] : last[x] + (last[x] - prev[x]);
    CHECK(!memcmp(out, want, n3 * sizeof(float)));
    CHECK(wf_access_decoder_set_concealment(dec, (WfConcealment)2) == WF_ERR_BAD_ARG);
    CHECK(wf_access_decoder_lost(dec, (WfConcealment)2, out) == WF_ERR_BAD_ARG);

    /* after a reset: the reference, then no motion until two outputs */
    wf_access_decoder_reset(dec);
    CHECK_OK(wf_access_decoder_lost(dec, (WfConcealment)mode, out));
    wf_scene_reference_frame(s, want);
    CHECK(!memcmp(out, want, n3 * sizeof(float)));
    size_t n;
    const uint8_t *p = unit_at(u, 0, &n);
    CHECK_OK(wf_access_decoder_decode(dec, p, n, last, NULL));
    CHECK_OK(wf_access_decoder_lost(dec, (WfConcealment)mode, out));
    CHECK(!memcmp(out, last, n3 * sizeof(float)));

    /* the residual of the second segment's first frame damaged (an
     * unknown version): that frame does not decode, its basis does, and
     * the segment's other frames are the basis prediction alone, every
     * vertex counted concealed */
    wf_access_decoder_reset(dec);
    for (uint32_t i = 0; i < 16; i++) {
      p = unit_at(u, i, &n);
      uint8_t *copy = malloc(n);
      memcpy(copy, p, n);
      if (i == 8) {
        WfSegmentAccess au;
        CHECK_OK(wf_segment_access_peek(p, n, &au));
        CHECK(au.basis_size > 0);
        size_t at = au.basis_size + 6u;
        const unsigned k = copy[at++];
        for (unsigned j = 0; j < k; j++)
          while (copy[at++] & 0x80u)
            ;
        at += 4; /* the residual's length, then its header */
        copy[at] |= 0xF0u;
      }
      int st = wf_access_decoder_decode(dec, copy, n, out, &info);
      free(copy);
      if (i == 8) {
        CHECK(st == WF_ERR_VERSION);
        CHECK_OK(wf_access_decoder_lost(dec, (WfConcealment)mode, out));
      } else {
        CHECK_OK(st);
        CHECK(info.vertices_concealed == (i > 8 ? s->num_vertices : 0u));
      }
    }
    wf_access_decoder_free(dec);
  }
  printf("segment stream, 6 frame units lost: mean |error| repeat %.6f, "
         "extrapolate %.6f\n",
         err[0] / 6.0, err[1] / 6.0);
  /* the cloth's motion is smooth: continuing it beats standing still */
  CHECK(err[1] < err[0]);
  free(out);
  free(prev);
  free(last);
  free(want);
}

/* The frame decoder's concealment through the handle is wf_decoder_lost. */
static void test_frame_loss(const WfScene *s, const Units *u)
{
  const size_t n3 = 3u * (size_t)s->num_vertices;
  float *a = malloc(n3 * sizeof(float)), *b = malloc(n3 * sizeof(float));
  WfAccessDecoder *dec = wf_access_decoder_new(s, WF_PROFILE_LOWDELAY, NULL);
  WfDecoder *fd = wf_decoder_new(s, NULL);
  for (uint32_t i = 0; i < u->n; i++) {
    size_t n;
    const uint8_t *p = unit_at(u, i, &n);
    if (i % 5 == 3) {
      WfConcealment m = (i / 5) & 1 ? WF_CONCEAL_EXTRAPOLATE : WF_CONCEAL_REPEAT;
      CHECK_OK(wf_access_decoder_lost(dec, m, a));
      CHECK_OK(wf_decoder_lost(fd, m, b));
    } else {
      /* P-frames after a loss decode on the concealed state */
      CHECK(wf_access_decoder_decode(dec, p, n, a, NULL) ==
            wf_decoder_decode(fd, p, n, b, NULL));
    }
    CHECK_MSG(!memcmp(a, b, n3 * sizeof(float)), "frame %u", i);
  }
  wf_access_decoder_free(dec);
  wf_decoder_free(fd);
  free(a);
  free(b);
}

int main(void)
{
  int st;
  WfSynth *cloth = wf_synth_new(WF_PATTERN_CLOTH, 400, 3, 30.0, &st);
  if (!cloth) {
    fprintf(stderr, "synth: %s\n", wf_strerror(st));
    return 1;
  }
  const WfScene *s = wf_synth_scene(cloth);
  const size_t n3 = 3u * (size_t)s->num_vertices;
  float *f = malloc(FRAMES * n3 * sizeof(float));
  for (uint32_t k = 0; k < FRAMES; k++)
    wf_synth_frame(cloth, k, f + k * n3);

  WfAccessDecoder *frames = wf_access_decoder_new(s, WF_PROFILE_PAPER, NULL);
  WfAccessDecoder *segment = wf_access_decoder_new(s, WF_PROFILE_SEGMENT, NULL);
  CHECK(frames && segment);
  CHECK(wf_access_decoder_new(NULL, WF_PROFILE_PAPER, &st) == NULL && st == WF_ERR_BAD_ARG);
  CHECK(wf_access_decoder_new(s, (WfProfile)4, &st) == NULL && st == WF_ERR_BAD_ARG);
  wf_access_decoder_free(NULL);
  wf_access_decoder_reset(NULL);

  static const struct {
    WfProfile profile;
    uint32_t slice;
  } kinds[] = {{WF_PROFILE_PAPER, 0},      {WF_PROFILE_PAPER, 256},
               {WF_PROFILE_PREDICTIVE, 0}, {WF_PROFILE_LOWDELAY, 0},
               {WF_PROFILE_LOWDELAY, 256}, {WF_PROFILE_SEGMENT, 0}};
  for (size_t k = 0; k < sizeof(kinds) / sizeof(kinds[0]); k++) {
    Units u;
    memset(&u, 0, sizeof(u));
    if (kinds[k].profile == WF_PROFILE_SEGMENT)
      encode_segment(s, f, &u);
    else
      encode_frames(s, kinds[k].profile, kinds[k].slice, f, &u);
    const int seg = kinds[k].profile == WF_PROFILE_SEGMENT;
    test_peek(s, &u, kinds[k].profile, seg ? segment : frames, seg ? frames : segment);
    test_decode(s, &u, kinds[k].profile);
    /* the other kind's decoder refuses every unit, changing nothing */
    float *out = malloc(n3 * sizeof(float));
    for (uint32_t i = 0; i < u.n; i++) {
      size_t n;
      const uint8_t *p = unit_at(&u, i, &n);
      CHECK(wf_access_decoder_decode(seg ? frames : segment, p, n, out, NULL) ==
            WF_ERR_VERSION);
    }
    free(out);
    if (seg)
      test_segment_loss(s, &u, f);
    else if (kinds[k].profile == WF_PROFILE_LOWDELAY && kinds[k].slice == 0)
      test_frame_loss(s, &u);
    printf("profile %d, slices of %u: %u access units peeked and decoded\n", kinds[k].profile,
           kinds[k].slice, u.n);
    free(u.data);
  }
  wf_access_decoder_free(frames);
  wf_access_decoder_free(segment);
  free(f);
  wf_synth_free(cloth);
  if (wftest_failures)
    fprintf(stderr, "%d check(s) failed\n", wftest_failures);
  return wftest_failures ? 1 : 0;
}
