/* The WFC container's record index and seek rule (codec/container.c) on real
 * coded frames: unsliced and sliced, every profile (low-delay step changes too), every truncated prefix,
 * and decoding from the seek record equals decoding from the start. */
#include "wireframe.h"
#include "wftest.h"

#include <math.h>
#include <string.h>

#define FRAMES 23u
#define KEY_INT 5u

typedef struct Coded {
  uint8_t *file;
  size_t size, header;
  size_t offset[FRAMES];
  WfFrameType type[FRAMES];
} Coded;

static void put_u32(uint8_t *p, uint32_t v)
{
  for (unsigned i = 0; i < 4; i++)
    p[i] = (uint8_t)(v >> (8u * i));
}

/* Codes FRAMES frames of the talking head into an in-memory .wfc file. */
static void code_file(WfSynth *syn, WfProfile profile, uint32_t slice_bytes, Coded *c)
{
  const WfScene *scene = wf_synth_scene(syn);
  uint32_t nv = scene->num_vertices;
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.profile = profile;
  p.key_int = KEY_INT;
  p.range_mode = WF_RANGE_ADAPTIVE;
  WfEncoder *enc = wf_encoder_new(scene, &p, NULL);
  CHECK(enc != NULL);
  CHECK_OK(wf_encoder_set_max_slice_bytes(enc, slice_bytes));
  size_t bound = wf_encoder_frame_bound(enc);
  c->header = wf_container_header_size(scene);
  c->file = malloc(c->header + FRAMES * (bound + 4));
  size_t n = 0;
  CHECK_OK(wf_container_write_header(scene, 30.0, c->file, c->header, &n));
  c->size = n;
  float *frame = malloc(sizeof(float) * 3 * nv);
  for (uint32_t k = 0; k < FRAMES; k++) {
    wf_synth_frame(syn, k, frame);
    if (profile == WF_PROFILE_LOWDELAY && k % 5 == 3)
      /* P-frames that change the step (a frame version of their own) */
      CHECK_OK(wf_encoder_set_frame_max_error(enc, k % 10 == 3 ? 2e-3f : 1e-3f));
    WfFrameInfo info;
    size_t w = 0;
    CHECK_OK(wf_encoder_encode(enc, frame, c->file + c->size + 4, bound, &w, &info));
    put_u32(c->file + c->size, (uint32_t)w);
    c->offset[k] = c->size;
    c->type[k] = info.type;
    c->size += 4 + w;
  }
  free(frame);
  wf_encoder_free(enc);
}

/* Indexes the file reading only WF_CONTAINER_RECORD_PEEK bytes per record. */
static void check_index(const Coded *c, WfProfile profile)
{
  size_t pos = c->header, k = 0;
  while (pos < c->size && k < FRAMES) {
    size_t left = c->size - pos;
    size_t peek = left < WF_CONTAINER_RECORD_PEEK ? left : WF_CONTAINER_RECORD_PEEK;
    WfContainerRecord r;
    CHECK_OK(wf_container_record_info(c->file + pos, peek, left, &r));
    CHECK_MSG(pos == c->offset[k], "record %zu at %zu, expected %zu", k, pos, c->offset[k]);
    CHECK_MSG(r.type == c->type[k], "record %zu type %d, coded %d", k, r.type, c->type[k]);
    CHECK(r.profile == profile);
    /* Fewer bytes than needed: too small, never a wrong answer. */
    size_t need =
        4u + (r.frame_size < WF_SLICE_HEADER_SIZE ? r.frame_size : WF_SLICE_HEADER_SIZE);
    CHECK(need <= peek);
    for (size_t s = 0; s < need; s++) {
      WfContainerRecord q;
      int rc = wf_container_record_info(c->file + pos, s, left, &q);
      CHECK_MSG(rc == WF_ERR_BUFFER_TOO_SMALL, "record %zu prefix %zu: %d", k, s, rc);
    }
    /* The file cut inside the record: corrupt. */
    for (size_t l = 4; l < 4u + r.frame_size && l < 64; l++) {
      WfContainerRecord q;
      size_t s2 = l < peek ? l : peek;
      CHECK(wf_container_record_info(c->file + pos, s2, l, &q) == WF_ERR_CORRUPT);
    }
    pos += 4u + r.frame_size;
    k++;
  }
  CHECK(k == FRAMES && pos == c->size);
  for (uint32_t i = 0; i < FRAMES; i++)
    CHECK(c->type[i] == (i % KEY_INT == 0 ? WF_FRAME_I : c->type[i]));
}

/* Seeking to frame t: decode from wf_container_seek_record; the first output
 * is an I-frame's, and frame t equals frame t of a straight decode. */
static void check_seek(const Coded *c, const WfScene *scene)
{
  uint32_t nv = scene->num_vertices;
  float *straight = malloc(sizeof(float) * 3 * nv * FRAMES);
  float *out = malloc(sizeof(float) * 3 * nv);
  WfDecoder *dec = wf_decoder_new(scene, NULL);
  for (uint32_t k = 0; k < FRAMES; k++) {
    const uint8_t *f;
    size_t fs;
    CHECK_OK(wf_container_next_frame(c->file + c->offset[k], c->size - c->offset[k], &f, &fs,
                                     NULL));
    CHECK_OK(wf_decoder_decode(dec, f, fs, straight + (size_t)3 * nv * k, NULL));
  }
  uint8_t keys[FRAMES];
  for (uint32_t k = 0; k < FRAMES; k++)
    keys[k] = c->type[k] == WF_FRAME_I;
  for (uint32_t t = 0; t < FRAMES + 3; t++) {
    size_t r = wf_container_seek_record(keys, FRAMES, t);
    uint32_t want = (t < FRAMES ? t : FRAMES - 1);
    CHECK(r <= want && keys[r]);
    for (size_t j = r + 1; j <= want; j++)
      CHECK(!keys[j]);
    wf_decoder_reset(dec);
    for (size_t k = r; k <= want; k++) {
      const uint8_t *f;
      size_t fs;
      WfFrameInfo info;
      CHECK_OK(wf_container_next_frame(c->file + c->offset[k], c->size - c->offset[k], &f, &fs,
                                       NULL));
      CHECK_OK(wf_decoder_decode(dec, f, fs, out, &info));
      if (k == r)
        CHECK(info.type == WF_FRAME_I);
    }
    CHECK_MSG(memcmp(out, straight + (size_t)3 * nv * want, sizeof(float) * 3 * nv) == 0,
              "seek to %u differs from a straight decode", t);
  }
  wf_decoder_free(dec);
  free(out);
  free(straight);
}

static void test_rules(void)
{
  const uint8_t keys[] = {1, 0, 0, 1, 0};
  CHECK(wf_container_seek_record(keys, 5, 0) == 0);
  CHECK(wf_container_seek_record(keys, 5, 2) == 0);
  CHECK(wf_container_seek_record(keys, 5, 3) == 3);
  CHECK(wf_container_seek_record(keys, 5, 4) == 3);
  CHECK(wf_container_seek_record(keys, 5, 99) == 3);
  CHECK(wf_container_seek_record(keys + 1, 4, 1) == 4); /* none before */
  CHECK(wf_container_seek_record(NULL, 0, 0) == 0);

  /* Hostile records. */
  WfContainerRecord r;
  uint8_t rec[32] = {0};
  CHECK(wf_container_record_info(rec, 4, 4, &r) == WF_ERR_CORRUPT); /* length 0 */
  put_u32(rec, 100);
  CHECK(wf_container_record_info(rec, 23, 30, &r) == WF_ERR_CORRUPT); /* beyond the file */
  put_u32(rec, 5);
  rec[4] = 0x10;
  CHECK(wf_container_record_info(rec, 9, 9, &r) == WF_ERR_CORRUPT); /* < 6 bytes */
  put_u32(rec, 6);
  rec[4] = 0x20; /* version 2 */
  CHECK(wf_container_record_info(rec, 10, 10, &r) == WF_ERR_VERSION);
  rec[4] = 0x1c; /* profile 3 */
  CHECK(wf_container_record_info(rec, 10, 10, &r) == WF_ERR_VERSION);
  rec[4] = 0x18; /* low-delay I-frame */
  CHECK_OK(wf_container_record_info(rec, 10, 10, &r));
  CHECK(r.profile == WF_PROFILE_LOWDELAY && r.type == WF_FRAME_I);
  rec[4] = 0x29; /* low-delay step change on a P-frame */
  CHECK_OK(wf_container_record_info(rec, 10, 10, &r));
  CHECK(r.type == WF_FRAME_P);
  rec[4] = 0x28; /* a step change on an I-frame */
  CHECK(wf_container_record_info(rec, 10, 10, &r) == WF_ERR_CORRUPT);
  rec[4] = 0x13; /* a slice shorter than its header */
  CHECK(wf_container_record_info(rec, 10, 10, &r) == WF_ERR_CORRUPT);
  put_u32(rec, 19);
  rec[10] = 2; /* slice of frame type 2 */
  CHECK(wf_container_record_info(rec, 23, 23, &r) == WF_ERR_CORRUPT);
  rec[10] = 1;
  CHECK_OK(wf_container_record_info(rec, 23, 23, &r));
  CHECK(r.type == WF_FRAME_P && r.frame_size == 19);
  CHECK(wf_container_record_info(rec, 24, 23, &r) == WF_ERR_BAD_ARG);
  CHECK(wf_container_record_info(rec, 2, 2, &r) == WF_ERR_CORRUPT);
}

/* The header's size from its fixed part alone, as a demuxer reading a
 * stream needs it, and every fixed part that is not a .wfc header. */
static void check_peek(const Coded *c)
{
  uint64_t header = 0;
  CHECK_OK(wf_container_peek_header(c->file, WF_CONTAINER_FIXED_HEADER, &header));
  CHECK_MSG(header == c->header, "peeked header %llu, written %zu", (unsigned long long)header,
            c->header);
  for (size_t s = 0; s < WF_CONTAINER_FIXED_HEADER; s++) {
    int rc = wf_container_peek_header(c->file, s, &header);
    CHECK_MSG(rc == WF_ERR_CORRUPT, "prefix %zu: %d", s, rc);
  }
  uint8_t fixed[WF_CONTAINER_FIXED_HEADER];
  memcpy(fixed, c->file, sizeof fixed);
  fixed[0] = 'X';
  CHECK(wf_container_peek_header(fixed, sizeof fixed, &header) == WF_ERR_FORMAT);
  memcpy(fixed, c->file, sizeof fixed);
  fixed[4]++;
  CHECK(wf_container_peek_header(fixed, sizeof fixed, &header) == WF_ERR_VERSION);
  CHECK(wf_container_peek_header(NULL, 0, &header) == WF_ERR_BAD_ARG);
}

int main(void)
{
  test_rules();
  WfSynth *syn = wf_synth_new(WF_PATTERN_TALKING_HEAD, 0, 1, 30.0, NULL);
  CHECK(syn != NULL);
  const WfProfile profiles[] = {WF_PROFILE_PAPER, WF_PROFILE_PREDICTIVE, WF_PROFILE_LOWDELAY};
  const uint32_t slices[] = {0, 400};
  for (int pi = 0; pi < 3; pi++)
    for (int si = 0; si < 2; si++) {
      Coded c;
      code_file(syn, profiles[pi], slices[si], &c);
      check_index(&c, profiles[pi]);
      check_peek(&c);
      check_seek(&c, wf_synth_scene(syn));
      free(c.file);
    }
  wf_synth_free(syn);
  return WFTEST_RESULT();
}
