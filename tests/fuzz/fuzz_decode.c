/*
 * Fuzz target for everything that reads untrusted bytes in the core.
 * The first byte selects:
 *   0: the rest is a model for wf_scene_parse; a parsed model must serialise
 *      and parse again.
 *   1: the rest is a sequence of frames, each a u16 little-endian length and
 *      the frame, decoded in turn against the fixed scene of fuzz_scene.h; a
 *      length of 0 is a lost frame (concealment alternates between modes).
 *   2: encoder round trip: byte 1 picks levels and range mode, byte 2 the
 *      key interval; the rest are frames of floats for the fixed scene. The
 *      decoder must reproduce the encoder's reconstruction bit-exactly and
 *      every frame must fit wf_encoder_frame_bound().
 * Invariant violations abort(), which libFuzzer reports.
 */
#include "fuzz_scene.h"
#include "wireframe.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fuzz_model(const uint8_t *data, size_t size)
{
  WfScene *scene = NULL;
  if (wf_scene_parse(data, size, &scene) != WF_OK) {
    if (scene)
      abort();
    return;
  }
  size_t n = wf_scene_serialized_size(scene);
  uint8_t *buf = malloc(n ? n : 1);
  size_t written = 0;
  WfScene *again = NULL;
  if (!buf || wf_scene_serialize(scene, buf, n, &written) != WF_OK || written != n ||
      wf_scene_parse(buf, n, &again) != WF_OK ||
      again->num_vertices != scene->num_vertices || again->num_nodes != scene->num_nodes ||
      wf_scene_checksum(again) != wf_scene_checksum(scene))
    abort();
  /* A decoder for a parsed model must be creatable and take a lost frame. */
  if (scene->num_vertices <= 4096) {
    WfDecoder *dec = wf_decoder_new(scene, NULL);
    float *out = malloc(sizeof(float) * (3u * scene->num_vertices + 1u));
    if (dec && out && wf_decoder_lost(dec, WF_CONCEAL_EXTRAPOLATE, out) != WF_OK)
      abort();
    free(out);
    wf_decoder_free(dec);
  }
  wf_scene_free(again);
  wf_scene_free(scene);
  free(buf);
}

static void fuzz_frames(const WfScene *scene, const uint8_t *data, size_t size)
{
  WfDecoder *dec = wf_decoder_new(scene, NULL);
  float out[3 * 17], before[3 * 17];
  if (!dec || scene->num_vertices != 17)
    abort();
  unsigned losses = 0;
  while (size >= 2) {
    size_t len = (size_t)data[0] | ((size_t)data[1] << 8);
    data += 2;
    size -= 2;
    if (len > size)
      len = size;
    if (len == 0) {
      if (wf_decoder_lost(dec, (losses++ & 1) ? WF_CONCEAL_EXTRAPOLATE : WF_CONCEAL_REPEAT,
                          out) != WF_OK)
        abort();
      continue;
    }
    WfFrameType type;
    uint32_t number;
    int peek = wf_frame_peek(data, len, &type, &number);
    memset(out, 0x7F, sizeof(out));
    memcpy(before, out, sizeof(out));
    WfFrameInfo info;
    int st = wf_decoder_decode(dec, data, len, out, &info);
    if (st == WF_OK) {
      if (peek != WF_OK || info.type != type || info.frame_number != number ||
          info.bytes != len)
        abort();
      for (unsigned j = 0; j < 3 * 17; j++)
        if (!isfinite(out[j]))
          abort();
    } else if (memcmp(out, before, sizeof(out)) != 0) {
      abort(); /* a failed decode must leave out alone */
    }
    data += len;
    size -= len;
  }
  wf_decoder_free(dec);
}

static void fuzz_encode(const WfScene *scene, const uint8_t *data, size_t size)
{
  if (size < 2)
    return;
  static const uint32_t levels[8] = {2, 3, 32, 255, 256, 1000, 65535, 65536};
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.levels = levels[data[0] & 7];
  p.range_mode = (WfRangeMode)((data[0] >> 3) % 3);
  p.range = (data[0] >> 5) == 0 ? 0.0f : 0.01f * (float)(1u << (data[0] >> 5));
  p.key_int = data[1] % 5;
  data += 2;
  size -= 2;
  const size_t nf = 3u * scene->num_vertices;
  const size_t frame_bytes = nf * sizeof(float);
  uint32_t nframes = (uint32_t)(size / frame_bytes);
  if (nframes == 0 || nframes > 64)
    return;
  float *frames = malloc(frame_bytes * nframes);
  if (!frames)
    abort();
  memcpy(frames, data, frame_bytes * nframes);
  WfEncoder *enc = wf_encoder_new(scene, &p, NULL);
  WfDecoder *dec = wf_decoder_new(scene, NULL);
  if (!enc || !dec)
    abort();
  int st = WF_OK;
  if (p.range_mode == WF_RANGE_SEQUENCE)
    st = wf_encoder_set_sequence_ranges(enc, frames, nframes);
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound);
  float out[3 * 17];
  for (uint32_t f = 0; f < nframes && st == WF_OK; f++) {
    size_t n = 0;
    if (f == 3)
      wf_encoder_force_key(enc);
    st = wf_encoder_encode(enc, frames + nf * f, buf, bound, &n, NULL);
    if (st == WF_ERR_BAD_ARG)
      break; /* non-finite input */
    if (st != WF_OK || n > bound)
      abort();
    if (wf_decoder_decode(dec, buf, n, out, NULL) != WF_OK ||
        memcmp(out, wf_encoder_reconstruction(enc), sizeof(out)) != 0)
      abort();
  }
  free(buf);
  free(frames);
  wf_encoder_free(enc);
  wf_decoder_free(dec);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  static WfScene *scene;
  if (!scene)
    scene = fuzz_scene_new(); /* fixed for the whole run */
  if (!scene)
    abort();
  if (size < 1)
    return 0;
  switch (data[0] % 3) {
  case 0:
    fuzz_model(data + 1, size - 1);
    break;
  case 1:
    fuzz_frames(scene, data + 1, size - 1);
    break;
  default:
    fuzz_encode(scene, data + 1, size - 1);
    break;
  }
  return 0;
}
