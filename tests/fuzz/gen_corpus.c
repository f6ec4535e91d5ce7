/* Writes the seed corpus of fuzz_decode into a directory:
 *   fuzz_gen_corpus tests/fuzz/corpus
 * Valid models and frame sequences of the fixed scene, encoder inputs, and
 * deterministic mutations of them (truncations, flipped bytes). */
#include "fuzz_scene.h"
#include "wireframe.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *out_dir;
static unsigned written_files;

static void write_seed(const char *name, const uint8_t *data, size_t size)
{
  char path[4096];
  snprintf(path, sizeof(path), "%s/%s", out_dir, name);
  FILE *f = fopen(path, "wb");
  if (!f || fwrite(data, 1, size, f) != size) {
    fprintf(stderr, "gen_corpus: cannot write %s\n", path);
    exit(1);
  }
  fclose(f);
  written_files++;
}

/* Frame k of a smooth motion of the fixed scene; node 1 rests on odd k. */
static void motion(const WfScene *s, uint32_t k, float amp, float *frame)
{
  wf_scene_reference_frame(s, frame);
  for (uint32_t v = 0; v < s->num_vertices; v++)
    for (unsigned i = 0; i < 3; i++) {
      if (v >= 12 && (k & 1))
        continue;
      frame[3 * v + i] += amp * sinf(0.4f * (float)k + 0.7f * (float)v + (float)i);
    }
}

static uint8_t seq[1 << 16];
/* The profile the frame sequences are coded with. */
static WfProfile gen_profile = WF_PROFILE_PAPER;

/* selector 1, then [u16 length][frame] records. lost_at: a 0-length record
 * instead of that frame (or none when >= frames). */
static size_t frame_sequence_sliced(const WfScene *s, uint32_t levels, uint32_t key_int,
                                    WfRangeMode mode, float amp, uint32_t frames,
                                    uint32_t lost_at, uint32_t max_slice);

static size_t frame_sequence(const WfScene *s, uint32_t levels, uint32_t key_int,
                             WfRangeMode mode, float amp, uint32_t frames, uint32_t lost_at)
{
  return frame_sequence_sliced(s, levels, key_int, mode, amp, frames, lost_at, 0);
}

/* As frame_sequence, the frames coded in slices of at most max_slice bytes
 * (0: unsliced). */
static size_t frame_sequence_sliced(const WfScene *s, uint32_t levels, uint32_t key_int,
                                    WfRangeMode mode, float amp, uint32_t frames,
                                    uint32_t lost_at, uint32_t max_slice)
{
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.levels = levels;
  p.key_int = key_int;
  p.range_mode = mode;
  p.range = mode == WF_RANGE_SEQUENCE ? 0.0f : 0.1f;
  p.profile = gen_profile;
  if (gen_profile == WF_PROFILE_LOWDELAY)
    p.max_error = 1.0f / (float)levels;
  WfEncoder *enc = wf_encoder_new(s, &p, NULL);
  float all[64][3 * 17];
  for (uint32_t k = 0; k < frames; k++)
    motion(s, k, amp, all[k]);
  if (mode == WF_RANGE_SEQUENCE)
    wf_encoder_set_sequence_ranges(enc, &all[0][0], frames);
  if (wf_encoder_set_max_slice_bytes(enc, max_slice) != WF_OK)
    exit(1);
  size_t pos = 0;
  seq[pos++] = 1;
  uint8_t buf[4096];
  for (uint32_t k = 0; k < frames; k++) {
    size_t n = 0;
    if (wf_encoder_encode(enc, all[k], buf, sizeof(buf), &n, NULL) != WF_OK)
      exit(1);
    if (k == lost_at)
      n = 0;
    seq[pos++] = (uint8_t)n;
    seq[pos++] = (uint8_t)(n >> 8);
    memcpy(seq + pos, buf, n);
    pos += n;
  }
  wf_encoder_free(enc);
  return pos;
}

/* selector 4, then [u16 length][access unit] records of the segment mode
 * (segments of seg frames, a key basis every key_segments). lost_at: a
 * 0-length record instead of that frame's access unit. */
static size_t segment_sequence(const WfScene *s, uint32_t seg, uint32_t components,
                               uint32_t key_segments, float max_error, float amp,
                               uint32_t frames, uint32_t lost_at)
{
  WfSegmentParams p;
  wf_segment_params_default(&p);
  p.frames = seg;
  p.max_components = components;
  p.key_segments = key_segments;
  p.max_error = max_error;
  WfSegmentEncoder *enc = wf_segment_encoder_new(s, &p, NULL);
  if (!enc)
    exit(1);
  float frame[3 * 17];
  size_t pos = 0;
  seq[pos++] = 4;
  uint8_t buf[8192];
  uint32_t k = 0;
  for (uint32_t f = 0; f <= frames; f++) {
    if (f < frames) {
      motion(s, f, amp, frame);
      if (wf_segment_encoder_push(enc, frame) != WF_OK)
        exit(1);
    } else if (wf_segment_encoder_flush(enc) != WF_OK) {
      exit(1);
    }
    while (wf_segment_encoder_access_size(enc) > 0) {
      size_t n = 0;
      if (wf_segment_encoder_next_access(enc, buf, sizeof(buf), &n, NULL) != WF_OK)
        exit(1);
      if (k++ == lost_at)
        n = 0;
      seq[pos++] = (uint8_t)n;
      seq[pos++] = (uint8_t)(n >> 8);
      memcpy(seq + pos, buf, n);
      pos += n;
    }
  }
  wf_segment_encoder_free(enc);
  return pos;
}

static void mutations(const char *stem, const uint8_t *data, size_t size, unsigned count)
{
  uint8_t *m = malloc(size);
  uint32_t x = 2463534242u;
  char name[128];
  for (unsigned i = 0; i < count; i++) {
    memcpy(m, data, size);
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    size_t at = 1 + x % (size - 1);
    size_t len = size;
    if (i % 3 == 0)
      len = at; /* truncated */
    else
      m[at] ^= (uint8_t)(1u << (x >> 29)); /* one bit flipped */
    snprintf(name, sizeof(name), "%s-mut%u", stem, i);
    write_seed(name, m, len);
  }
  free(m);
}

int main(int argc, char **argv)
{
  if (argc != 2) {
    fprintf(stderr, "usage: fuzz_gen_corpus DIR\n");
    return 2;
  }
  out_dir = argv[1];
  WfScene *s = fuzz_scene_new();
  if (!s)
    return 1;

  /* models */
  uint8_t model[1024];
  size_t n = wf_scene_serialized_size(s), w = 0;
  if (n + 1 > sizeof(model))
    return 1;
  model[0] = 0;
  wf_scene_serialize(s, model + 1, n, &w);
  write_seed("model-fixed", model, n + 1);
  mutations("model-fixed", model, n + 1, 6);
  WfScene *one = wf_scene_new();
  float pt[3] = {1.0f, 2.0f, 3.0f};
  wf_scene_add_node(one, NULL, 1, pt, 0, NULL, NULL);
  n = wf_scene_serialized_size(one);
  wf_scene_serialize(one, model + 1, n, &w);
  write_seed("model-point", model, n + 1);
  wf_scene_free(one);

  /* frame sequences */
  size_t len = frame_sequence(s, 256, 0, WF_RANGE_SEQUENCE, 0.5f, 8, 99);
  write_seed("frames-256", seq, len);
  mutations("frames-256", seq, len, 9);
  len = frame_sequence(s, 65536, 3, WF_RANGE_SEQUENCE, 2.0f, 8, 99);
  write_seed("frames-65536-key3", seq, len);
  mutations("frames-65536-key3", seq, len, 3);
  len = frame_sequence(s, 2, 0, WF_RANGE_SEQUENCE, 0.3f, 6, 99);
  write_seed("frames-2", seq, len);
  len = frame_sequence(s, 32, 0, WF_RANGE_ADAPTIVE, 1.0f, 10, 4);
  write_seed("frames-adaptive-lost", seq, len);
  mutations("frames-adaptive-lost", seq, len, 3);
  len = frame_sequence(s, 256, 2, WF_RANGE_FIXED, 0.05f, 7, 3);
  write_seed("frames-fixed-lost", seq, len);

  /* sliced frames: 2..5 slices per frame at 65536 levels */
  len = frame_sequence_sliced(s, 65536, 4, WF_RANGE_SEQUENCE, 2.0f, 8, 99, 128);
  write_seed("frames-sliced-128", seq, len);
  mutations("frames-sliced-128", seq, len, 9);
  len = frame_sequence_sliced(s, 4096, 0, WF_RANGE_ADAPTIVE, 1.0f, 8, 5, 160);
  write_seed("frames-sliced-adaptive-lost", seq, len);
  mutations("frames-sliced-adaptive-lost", seq, len, 3);

  /* the same kinds of sequences in the predictive profile */
  gen_profile = WF_PROFILE_PREDICTIVE;
  len = frame_sequence(s, 256, 0, WF_RANGE_SEQUENCE, 0.5f, 8, 99);
  write_seed("frames-predictive-256", seq, len);
  mutations("frames-predictive-256", seq, len, 4);
  len = frame_sequence(s, 65536, 3, WF_RANGE_SEQUENCE, 2.0f, 8, 5);
  write_seed("frames-predictive-65536-key3-lost", seq, len);
  len = frame_sequence_sliced(s, 4096, 4, WF_RANGE_ADAPTIVE, 1.0f, 8, 99, 128);
  write_seed("frames-predictive-sliced", seq, len);
  /* and in the low-delay profile (max_error 1 / levels) */
  gen_profile = WF_PROFILE_LOWDELAY;
  len = frame_sequence(s, 256, 0, WF_RANGE_SEQUENCE, 0.5f, 8, 99);
  write_seed("frames-lowdelay-256", seq, len);
  mutations("frames-lowdelay-256", seq, len, 4);
  len = frame_sequence(s, 65536, 3, WF_RANGE_SEQUENCE, 2.0f, 8, 5);
  write_seed("frames-lowdelay-65536-key3-lost", seq, len);
  len = frame_sequence_sliced(s, 4096, 4, WF_RANGE_ADAPTIVE, 1.0f, 8, 99, 128);
  write_seed("frames-lowdelay-sliced", seq, len);
  mutations("frames-lowdelay-sliced", seq, len, 3);
  gen_profile = WF_PROFILE_PAPER;

  /* segment-mode access units (selector 4) */
  len = segment_sequence(s, 4, 4, 2, 1.0f / 256.0f, 0.5f, 12, 99);
  write_seed("segment-4", seq, len);
  mutations("segment-4", seq, len, 6);
  len = segment_sequence(s, 4, 4, 1, 1.0f / 1024.0f, 2.0f, 12, 5);
  write_seed("segment-4-key1-lost", seq, len);
  len = segment_sequence(s, 5, 2, 3, 1.0f / 64.0f, 1.0f, 16, 5);
  write_seed("segment-5-delta-lost", seq, len);
  mutations("segment-5-delta-lost", seq, len, 3);

  /* encoder inputs: selector 2, params, frames of floats */
  float fr[4][3 * 17];
  for (uint32_t k = 0; k < 4; k++)
    motion(s, k, 0.2f + k, fr[k]);
  uint8_t enc_in[3 + sizeof(fr)];
  const uint8_t params[6][2] = {{4, 0}, {7 | (1 << 3), 2}, {0 | (2 << 3) | (3 << 5), 1},
                                {2, 4}, {3, 0x80},         {1, 0x82}};
  for (unsigned i = 0; i < 6; i++) {
    enc_in[0] = 2;
    enc_in[1] = params[i][0];
    enc_in[2] = params[i][1];
    memcpy(enc_in + 3, fr, sizeof(fr));
    char name[64];
    snprintf(name, sizeof(name), "encode-%u", i);
    write_seed(name, enc_in, sizeof(enc_in));
  }
  /* sliced encoder inputs: selector 3, params, slice limit, loss pattern */
  uint8_t sl_in[5 + sizeof(fr)];
  const uint8_t sparams[6][4] = {{3, 0, 0, 0x22},
                                 {2 | (1 << 2), 2, 4, 0x01},
                                 {1 | (2 << 2), 1, 0, 0x90},
                                 {3 | (1 << 2), 4, 1, 0xFF},
                                 {3, 0x82, 0, 0x22},
                                 {2, 0x84, 1, 0x90}};
  for (unsigned i = 0; i < 6; i++) {
    sl_in[0] = 3;
    memcpy(sl_in + 1, sparams[i], 4);
    memcpy(sl_in + 5, fr, sizeof(fr));
    char name[64];
    snprintf(name, sizeof(name), "slices-%u", i);
    write_seed(name, sl_in, sizeof(sl_in));
  }
  wf_scene_free(s);
  printf("wrote %u seeds to %s\n", written_files, out_dir);
  return 0;
}
