/* The low-delay profile's second revision (FORMAT.md "Profile: low-delay":
 * previous motion, modes, revisions): the decoder's previous-motion state
 * follows the encoder's through EMPTY frames, step changes, I-frames, slices
 * and dry checks (every output equal to the encoder's reconstruction); a
 * decoder that starts at a later I-frame decodes it and what follows
 * exactly; a lost frame drifts but decodes, and the next I-frame is exact
 * again; tables of the first revision are WF_ERR_VERSION, other revision
 * nibbles WF_ERR_CORRUPT; the order-2 modes pay on smooth motion. */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <string.h>

#define NFRAMES 40u

typedef struct Stream {
  uint8_t *data;
  size_t size[NFRAMES], offset[NFRAMES], total;
  float *recon; /* the encoder's reconstruction of every frame */
  WfFrameType type[NFRAMES];
} Stream;

/* Frame k: the synthetic motion, with frames 10 and 11 repeating frame 9
 * (EMPTY) and, when sliced, a step change at frame 20 and a key at 27. */
static int encode(const WfScene *s, const float *frames, uint32_t slice_bytes, Stream *st)
{
  memset(st, 0, sizeof(*st));
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = WF_PROFILE_LOWDELAY;
  p.max_error = 2e-4f;
  p.key_int = 16;
  int rc;
  WfEncoder *enc = wf_encoder_new(s, &p, &rc);
  if (!enc)
    return rc;
  size_t nf = 3u * (size_t)s->num_vertices, bound = wf_encoder_frame_bound(enc);
  st->data = malloc(bound * NFRAMES);
  st->recon = malloc(nf * NFRAMES * sizeof(float));
  rc = st->data && st->recon ? WF_OK : WF_ERR_NOMEM;
  if (!rc && slice_bytes)
    rc = wf_encoder_set_max_slice_bytes(enc, slice_bytes);
  for (uint32_t k = 0; !rc && k < NFRAMES; k++) {
    const float *fr = frames + nf * (k == 10 || k == 11 ? 9u : k);
    if (k == 20)
      rc = wf_encoder_set_frame_max_error(enc, 1e-4f);
    if (k == 27)
      wf_encoder_force_key(enc);
    WfFrameInfo info;
    st->offset[k] = st->total;
    if (!rc)
      rc = wf_encoder_encode(enc, fr, st->data + st->total, bound, &st->size[k], &info);
    st->type[k] = info.type;
    st->total += st->size[k];
    memcpy(st->recon + nf * k, wf_encoder_reconstruction(enc), nf * sizeof(float));
  }
  wf_encoder_free(enc);
  return rc;
}

static void stream_free(Stream *st)
{
  free(st->data);
  free(st->recon);
}

/* Decodes frames [from, NFRAMES) with a fresh decoder (a dry check before
 * each when check); frame lost is dropped (NULL). Returns how many frames
 * were not equal to the encoder's reconstruction; *bad_status counts
 * decode errors. */
static unsigned decode_from(const WfScene *s, const Stream *st, uint32_t from, int check,
                            uint32_t lost, unsigned *bad_status, float *worst_drift)
{
  size_t nf = 3u * (size_t)s->num_vertices;
  float *out = malloc(nf * sizeof(float));
  WfDecoder *dec = wf_decoder_new(s, NULL);
  unsigned differ = 0;
  *bad_status = 0;
  *worst_drift = 0.0f;
  for (uint32_t k = from; out && dec && k < NFRAMES; k++) {
    const uint8_t *d = st->data + st->offset[k];
    int rc;
    if (k == lost) {
      rc = wf_decoder_decode(dec, NULL, 0, out, NULL);
    } else {
      if (check)
        CHECK(wf_decoder_check(dec, d, st->size[k]) == WF_OK);
      rc = wf_decoder_decode(dec, d, st->size[k], out, NULL);
    }
    if (rc)
      (*bad_status)++;
    const float *r = st->recon + nf * k;
    if (memcmp(out, r, nf * sizeof(float)))
      differ++;
    for (size_t j = 0; j < nf; j++) {
      CHECK(isfinite(out[j]));
      float e = fabsf(out[j] - r[j]);
      *worst_drift = e > *worst_drift ? e : *worst_drift;
    }
  }
  wf_decoder_free(dec);
  free(out);
  return differ;
}

static unsigned empty_frames;

static void test_state(WfPattern pattern, uint32_t size, uint32_t slice_bytes)
{
  WfSynth *synth = wf_synth_new(pattern, size, 3, 30.0, NULL);
  CHECK(synth != NULL);
  if (!synth)
    return;
  const WfScene *s = wf_synth_scene(synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  float *frames = malloc(nf * NFRAMES * sizeof(float));
  for (uint32_t k = 0; frames && k < NFRAMES; k++)
    wf_synth_frame(synth, k, frames + nf * k);
  Stream st;
  CHECK_OK(frames ? encode(s, frames, slice_bytes, &st) : WF_ERR_NOMEM);
  CHECK(st.type[0] == WF_FRAME_I && st.type[16] == WF_FRAME_I && st.type[27] == WF_FRAME_I);
  /* EMPTY, or a P-frame when the output's binary32 rounding put a sample
   * just past the bound */
  CHECK(st.type[10] != WF_FRAME_I && st.type[11] != WF_FRAME_I);
  empty_frames += (st.type[10] == WF_FRAME_EMPTY) + (st.type[11] == WF_FRAME_EMPTY);
  CHECK(st.type[12] == WF_FRAME_P && st.type[20] == WF_FRAME_P);
  CHECK((st.data[st.offset[20]] >> 4) == 2u); /* the step change (version 2) */
  CHECK((st.data[st.offset[21]] >> 4) == 1u);

  unsigned bad;
  float drift;
  /* The whole stream, with and without dry checks: exact. */
  CHECK_MSG(decode_from(s, &st, 0, 0, UINT32_MAX, &bad, &drift) == 0 && bad == 0,
            "pattern %d slices %u: not exact", (int)pattern, slice_bytes);
  CHECK_MSG(decode_from(s, &st, 0, 1, UINT32_MAX, &bad, &drift) == 0 && bad == 0,
            "pattern %d slices %u: a dry check changed the state", (int)pattern, slice_bytes);
  /* Starting at the I-frames 16 and 27 (no earlier output): exact. */
  CHECK(decode_from(s, &st, 16, 0, UINT32_MAX, &bad, &drift) == 0 && bad == 0);
  CHECK(decode_from(s, &st, 27, 0, UINT32_MAX, &bad, &drift) == 0 && bad == 0);
  /* Frame 5 lost: frames 5..15 drift (concealed, then predicted from it),
   * no error, finite; frames 16.. exact again. */
  unsigned differ = decode_from(s, &st, 0, 0, 5, &bad, &drift);
  CHECK(bad == 0);
  CHECK_MSG(differ <= 11, "lost frame: %u frames differ", differ);
  /* repeating frame 4 is not frame 5: then frame 5 at least differs */
  if (memcmp(st.recon + nf * 4, st.recon + nf * 5, nf * sizeof(float)))
    CHECK(differ >= 1);
  {
    /* the frames from the next I-frame on are exact */
    WfDecoder *dec = wf_decoder_new(s, NULL);
    float *out = malloc(nf * sizeof(float));
    for (uint32_t k = 0; dec && out && k < NFRAMES; k++) {
      const uint8_t *d = st.data + st.offset[k];
      CHECK_OK(k == 5 ? wf_decoder_decode(dec, NULL, 0, out, NULL)
                      : wf_decoder_decode(dec, d, st.size[k], out, NULL));
      if (k >= 16)
        CHECK(!memcmp(out, st.recon + nf * k, nf * sizeof(float)));
    }
    free(out);
    wf_decoder_free(dec);
  }
  stream_free(&st);
  free(frames);
  wf_synth_free(synth);
}

/* Byte 4 of an I-frame's table: 0..4 (first revision) is WF_ERR_VERSION,
 * another high nibble or k > 4 WF_ERR_CORRUPT; the P-frames that follow
 * have no reference. */
static void test_revision(void)
{
  WfSynth *synth = wf_synth_new(WF_PATTERN_CLOTH, 300, 3, 30.0, NULL);
  const WfScene *s = wf_synth_scene(synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  float *frames = malloc(nf * NFRAMES * sizeof(float));
  for (uint32_t k = 0; k < NFRAMES; k++)
    wf_synth_frame(synth, k, frames + nf * k);
  Stream st;
  CHECK_OK(encode(s, frames, 0, &st));
  uint8_t *i0 = malloc(st.size[0]);
  float *out = malloc(nf * sizeof(float));
  /* header 6 bytes, then the step (4) and byte 4 of the table */
  CHECK((st.data[10] & 0xF0u) == 0x10u && (st.data[10] & 0x0Fu) <= 4u);
  static const uint8_t patch[] = {0x00, 0x02, 0x04, 0x20, 0x15, 0x1F, 0xF2};
  for (unsigned t = 0; t < sizeof(patch); t++) {
    memcpy(i0, st.data, st.size[0]);
    i0[10] = patch[t];
    WfDecoder *dec = wf_decoder_new(s, NULL);
    int rc = wf_decoder_decode(dec, i0, st.size[0], out, NULL);
    CHECK_MSG(rc == (patch[t] <= 4 ? WF_ERR_VERSION : WF_ERR_CORRUPT), "byte %#x: %d",
              patch[t], rc);
    CHECK(wf_decoder_check(dec, i0, st.size[0]) == rc);
    CHECK(wf_decoder_decode(dec, st.data + st.offset[1], st.size[1], out, NULL) ==
          WF_ERR_NO_REFERENCE);
    /* the unpatched I-frame still decodes, exactly */
    CHECK_OK(wf_decoder_decode(dec, st.data, st.size[0], out, NULL));
    CHECK(!memcmp(out, st.recon, nf * sizeof(float)));
    wf_decoder_free(dec);
  }
  /* a step whose fine step (step / K) is below FLT_MIN: its inverse would
   * be infinite and map a zero sample to NaN (found by fuzz_decode) */
  const unsigned k = st.data[10] & 0x0Fu;
  const float tiny[] = {0x1p-149f, 0x1p-127f, ldexpf(0x1p-127f, (int)k)};
  for (unsigned t = 0; t < sizeof(tiny) / sizeof(tiny[0]); t++) {
    memcpy(i0, st.data, st.size[0]);
    uint32_t bits;
    memcpy(&bits, &tiny[t], 4);
    for (unsigned b = 0; b < 4; b++)
      i0[6 + b] = (uint8_t)(bits >> (8u * b)); /* the step, binary32 LE */
    WfDecoder *dec = wf_decoder_new(s, NULL);
    int rc = wf_decoder_decode(dec, i0, st.size[0], out, NULL);
    CHECK_MSG(rc == WF_ERR_CORRUPT, "step %g, k %u: %d", (double)tiny[t], k, rc);
    CHECK(wf_decoder_check(dec, i0, st.size[0]) == WF_ERR_CORRUPT);
    wf_decoder_free(dec);
  }
  free(out);
  free(i0);
  stream_free(&st);
  free(frames);
  wf_synth_free(synth);
}

/* Every vertex moving at its own constant velocity (random, about 20
 * steps a frame, so the neighbours' motion says nothing about it): the
 * mode choice takes the order-2 term, and the P-frames that can use the
 * previous motion cost far less than those that cannot (the first P-frame
 * after an I-frame, here with an I-frame every other frame). */
static void test_modes_pay(void)
{
  WfSynth *synth = wf_synth_new(WF_PATTERN_SPHERE, 2000, 3, 30.0, NULL);
  const WfScene *s = wf_synth_scene(synth);
  size_t nf = 3u * (size_t)s->num_vertices;
  float *frames = malloc(nf * 24 * sizeof(float));
  float *vel = malloc(nf * sizeof(float));
  wf_synth_frame(synth, 0, frames);
  uint64_t rng = 12345;
  for (size_t j = 0; j < nf; j++)
    vel[j] = (float)(wfrng_unit(&rng) - 0.5) * 8e-3f;
  for (uint32_t k = 1; k < 24; k++)
    for (size_t j = 0; j < nf; j++)
      frames[nf * k + j] = frames[j] + (float)k * vel[j];
  size_t bytes[2] = {0, 0};
  for (unsigned key = 0; key < 2; key++) {
    WfEncoderParams p;
    wf_encoder_params_default(&p);
    p.profile = WF_PROFILE_LOWDELAY;
    p.max_error = 1e-4f;
    p.key_int = key ? 2 : 0;
    WfEncoder *enc = wf_encoder_new(s, &p, NULL);
    WfDecoder *dec = wf_decoder_new(s, NULL);
    size_t bound = wf_encoder_frame_bound(enc);
    uint8_t *buf = malloc(bound);
    float *out = malloc(nf * sizeof(float));
    for (uint32_t k = 0; k < 24; k++) {
      size_t n;
      WfFrameInfo info;
      CHECK_OK(wf_encoder_encode(enc, frames + nf * k, buf, bound, &n, &info));
      CHECK_OK(wf_decoder_decode(dec, buf, n, out, NULL));
      CHECK(!memcmp(out, wf_encoder_reconstruction(enc), nf * sizeof(float)));
      if (k % 2 == 1 && k >= 3) {
        CHECK(info.type == WF_FRAME_P);
        bytes[key] += n;
      }
    }
    free(out);
    free(buf);
    wf_decoder_free(dec);
    wf_encoder_free(enc);
  }
  printf("odd P-frames 3..23: %zu bytes with the previous motion, %zu without\n", bytes[0],
         bytes[1]);
  CHECK(bytes[0] < bytes[1] / 2);
  free(vel);
  free(frames);
  wf_synth_free(synth);
}

int main(void)
{
  test_state(WF_PATTERN_TALKING_HEAD, 0, 0);
  test_state(WF_PATTERN_CLOTH, 600, 0);
  test_state(WF_PATTERN_SPHERE, 500, 0);
#ifdef WF_SLICE_HEADER_SIZE
  test_state(WF_PATTERN_CLOTH, 600, 400);
  test_state(WF_PATTERN_TALKING_HEAD, 0, 300);
#endif
  CHECK(empty_frames >= 4);
  test_revision();
  test_modes_pay();
  return WFTEST_RESULT();
}
