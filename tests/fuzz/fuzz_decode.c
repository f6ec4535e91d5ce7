/*
 * Fuzz target for everything that reads untrusted bytes in the core.
 * The first byte selects:
 *   0: the rest is a model for wf_scene_parse; a parsed model must serialise
 *      and parse again; wf_scene_parse_limited with limits taken from the
 *      input must accept it exactly when it is within them (WF_ERR_LIMIT
 *      beyond), and accept nothing wf_scene_parse refuses.
 *   1: the rest is a sequence of frames, each a u16 little-endian length and
 *      the frame, decoded in turn against the fixed scene of fuzz_scene.h; a
 *      length of 0 is a lost frame (concealment alternates between modes).
 *      Decoded through WfAccessDecoder of a coded-frame stream.
 *   4: as 1, the units segment-mode access units (a basis unit leading its
 *      segment's first frame unit) for a WfAccessDecoder of the segment
 *      mode: wf_access_peek must agree with what decodes, a failed decode
 *      leave out untouched, wf_access_decoder_check (the fixed fields) be
 *      OK for what decodes and change no state, every output finite, a
 *      coded frame refused with WF_ERR_VERSION as the frame kind refuses
 *      segment units.
 *   2: encoder round trip: byte 1 picks levels and range mode, byte 2 the
 *      key interval (bit 7 set: the low-delay profile, byte 1's low bits
 *      picking max_error); the rest are frames of floats for the fixed scene. The
 *      decoder must reproduce the encoder's reconstruction bit-exactly and
 *      every frame must fit wf_encoder_frame_bound().
 *   3: sliced encoder round trip: as 2, with byte 3 picking the slice limit
 *      and byte 4 a loss pattern: every slice within the limit and listed
 *      by wf_frame_slices, a full frame decoded bit-exactly, a decoder that
 *      gets only some slices keeping the received vertex ranges as the
 *      encoder has them while nothing was concealed before, every output
 *      finite.
 * Frames (selector 1) may be sliced: wf_frame_slices and wf_frame_peek must
 * agree with the decoder, and a failed decode must leave out untouched;
 * wf_decoder_check must say what the decode then returns (it changes no
 * state: odd-numbered frames are checked twice first).
 * Invariant violations abort(), which libFuzzer reports.
 */
#include "fuzz_scene.h"
#include "wireframe.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The receiver limits' rule against the full parse. */
static void fuzz_model_limits(const uint8_t *data, size_t size, const WfScene *full)
{
  WfLimits l;
  wf_limits_default(&l);
  /* limits from the input: around the model's own counts */
  uint32_t h = wf_crc32(0, data, size);
  l.max_vertices = 1u + (h & 0x3FFu);
  l.max_face_indices = 3u + ((h >> 10) & 0xFFFu);
  l.max_model_bytes = (h >> 22) & 1u ? (uint32_t)size - ((h >> 23) & 1u) : 0u;
  WfScene *lim = NULL;
  int st = wf_scene_parse_limited(data, size, &l, &lim);
  if (st != WF_OK && lim)
    abort();
  if (!full) {
    if (st == WF_OK)
      abort(); /* the limited parse accepts no more than the full one */
    return;
  }
  uint32_t indices = 0;
  for (uint32_t n = 0; n < full->num_nodes; n++)
    indices += full->nodes[n].face_start[full->nodes[n].num_faces];
  int within = full->num_vertices <= l.max_vertices && indices <= l.max_face_indices &&
               (!l.max_model_bytes || size <= l.max_model_bytes);
  if (within ? st != WF_OK : st != WF_ERR_LIMIT)
    abort();
  if (lim && wf_scene_checksum(lim) != wf_scene_checksum(full))
    abort();
  wf_scene_free(lim);
}

static void fuzz_model(const uint8_t *data, size_t size)
{
  WfScene *scene = NULL;
  if (wf_scene_parse(data, size, &scene) != WF_OK) {
    if (scene)
      abort();
    fuzz_model_limits(data, size, NULL);
    return;
  }
  fuzz_model_limits(data, size, scene);
  size_t n = wf_scene_serialized_size(scene);
  uint8_t *buf = malloc(n ? n : 1);
  size_t written = 0;
  WfScene *again = NULL;
  if (!buf || wf_scene_serialize(scene, buf, n, &written) != WF_OK || written != n ||
      wf_scene_parse(buf, n, &again) != WF_OK || again->num_vertices != scene->num_vertices ||
      again->num_nodes != scene->num_nodes ||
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
  WfAccessDecoder *dec = wf_access_decoder_new(scene, WF_PROFILE_PAPER, NULL);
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
      if (wf_access_decoder_lost(
              dec, (losses++ & 1) ? WF_CONCEAL_EXTRAPOLATE : WF_CONCEAL_REPEAT, out) != WF_OK)
        abort();
      continue;
    }
    WfFrameType type = WF_FRAME_EMPTY;
    uint32_t number = 0;
    int peek = wf_frame_peek(data, len, &type, &number);
    WfAccessInfo ai;
    int apeek = wf_access_decoder_peek(dec, data, len, &ai);
    if (apeek != peek || (peek == WF_OK && (ai.type != type || ai.number != number)))
      abort(); /* the access layer reads a coded frame as wf_frame_peek does */
    memset(out, 0x7F, sizeof(out));
    memcpy(before, out, sizeof(out));
    WfFrameInfo info;
    WfSlice slices[64];
    size_t ns = 0;
    int split = wf_frame_slices(data, len, slices, 64, &ns);
    int checked = wf_access_decoder_check(dec, data, len);
    if (number & 1)
      checked = wf_access_decoder_check(dec, data, len);
    int st = wf_access_decoder_decode(dec, data, len, out, &info);
    if (checked != st)
      abort(); /* the check said otherwise, or changed the state */
    if (st == WF_OK) {
      if (peek != WF_OK || info.type != type || info.frame_number != number ||
          info.bytes != len || split != WF_OK || ns < 1 || info.slices_received < 1 ||
          info.slices_received > ns || info.slices < ns || info.vertices_concealed >= 17 ||
          (!slices[0].sliced && info.vertices_concealed != 0))
        abort();
      size_t sum = 0;
      for (size_t k = 0; k < ns; k++) {
        if (slices[k].offset != sum || slices[k].type != type ||
            slices[k].frame_number != number)
          abort();
        sum += slices[k].size;
      }
      if (sum != len)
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
  wf_access_decoder_free(dec);
}

static int finite_frame(const float *f)
{
  for (unsigned j = 0; j < 3 * 17; j++)
    if (!isfinite(f[j]))
      return 0;
  return 1;
}

static void fuzz_segment(const WfScene *scene, const uint8_t *data, size_t size)
{
  WfAccessDecoder *dec = wf_access_decoder_new(scene, WF_PROFILE_SEGMENT, NULL);
  float out[3 * 17], before[3 * 17];
  if (!dec || scene->num_vertices != 17 || !wf_access_decoder_is_segment(dec))
    abort();
  unsigned losses = 0;
  while (size >= 2) {
    size_t len = (size_t)data[0] | ((size_t)data[1] << 8);
    data += 2;
    size -= 2;
    if (len > size)
      len = size;
    if (len == 0) {
      const WfConcealment m = (losses++ & 1) ? WF_CONCEAL_EXTRAPOLATE : WF_CONCEAL_REPEAT;
      /* every other loss as a frame all of whose slices were lost */
      WfFrameInfo li;
      int st = (losses & 2) ? wf_access_decoder_lost(dec, m, out)
                            : (wf_access_decoder_set_concealment(dec, m) ||
                               wf_access_decoder_decode(dec, NULL, 0, out, &li));
      if (st != WF_OK || !finite_frame(out))
        abort();
      continue;
    }
    WfAccessInfo ai;
    memset(&ai, 0, sizeof(ai));
    const int is_segment = ((data[0] >> 2) & 3u) == (unsigned)WF_PROFILE_SEGMENT;
    int peek = wf_access_peek(data, len, &ai);
    int apeek = wf_access_decoder_peek(dec, data, len, NULL);
    if (!is_segment && (apeek == WF_OK || (len >= 6 && apeek != WF_ERR_VERSION)))
      abort(); /* a coded frame, well-formed or not, is of the other kind */
    if (peek == WF_OK &&
        (ai.profile == WF_PROFILE_SEGMENT ? apeek != WF_OK : apeek != WF_ERR_VERSION))
      abort(); /* a unit of the other kind is refused, of this kind taken */
    if (peek != WF_OK && is_segment && apeek != peek)
      abort(); /* a segment-mode unit: the same peek */
    memset(out, 0x7F, sizeof(out));
    memcpy(before, out, sizeof(out));
    int checked = wf_access_decoder_check(dec, data, len);
    if (ai.number & 1)
      if (wf_access_decoder_check(dec, data, len) != checked)
        abort(); /* the check changes nothing */
    WfFrameInfo info;
    int st = wf_access_decoder_decode(dec, data, len, out, &info);
    if (st == WF_OK) {
      if (apeek != WF_OK || checked != WF_OK || info.type != ai.type ||
          info.frame_number != ai.number || info.bytes != len || info.slices != 1 ||
          info.slices_received != 1 ||
          (info.vertices_concealed != 0 && info.vertices_concealed != 17) ||
          !finite_frame(out))
        abort();
    } else {
      if (memcmp(out, before, sizeof(out)) != 0)
        abort(); /* a failed decode must leave out alone */
      if (apeek != WF_OK && st != apeek)
        abort(); /* what the peek refuses, the decoder refuses alike */
      /* a receiver conceals it */
      if (wf_access_decoder_lost(dec, WF_CONCEAL_EXTRAPOLATE, out) != WF_OK ||
          !finite_frame(out))
        abort();
    }
    data += len;
    size -= len;
  }
  wf_access_decoder_free(dec);
}

/* Bit 7 of the key-interval byte: the low-delay profile, max_error from
 * sel's low 3 bits (0: auto). */
static void pick_profile(WfEncoderParams *p, uint8_t sel, uint8_t key)
{
  static const float errors[8] = {0.0f, 1e-6f, 1e-4f, 1e-3f, 1e-2f, 0.1f, 1.0f, 100.0f};
  if (key & 0x80u) {
    p->profile = WF_PROFILE_LOWDELAY;
    p->max_error = errors[sel & 7];
  }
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
  pick_profile(&p, data[0], data[1]);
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

static void fuzz_slices(const WfScene *scene, const uint8_t *data, size_t size)
{
  if (size < 4)
    return;
  static const uint32_t levels[4] = {16, 256, 4096, 65536};
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.levels = levels[data[0] & 3];
  p.range_mode = (WfRangeMode)((data[0] >> 2) % 3);
  p.key_int = data[1] % 5;
  pick_profile(&p, data[0], data[1]);
  const uint32_t max_slice = WF_SLICE_BYTES_MIN + 8u * data[2];
  const uint8_t loss = data[3];
  data += 4;
  size -= 4;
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
  WfDecoder *full = wf_decoder_new(scene, NULL), *part = wf_decoder_new(scene, NULL);
  if (!enc || !full || !part)
    abort();
  int st = WF_OK;
  if (p.range_mode == WF_RANGE_SEQUENCE)
    st = wf_encoder_set_sequence_ranges(enc, frames, nframes);
  if (wf_encoder_set_max_slice_bytes(enc, max_slice) != WF_OK)
    abort();
  size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *buf = malloc(bound), *sub = malloc(bound);
  float out[3 * 17], pout[3 * 17];
  int drifted = 0; /* part concealed something since its last full I-frame */
  for (uint32_t f = 0; f < nframes && st == WF_OK; f++) {
    size_t n = 0;
    WfFrameInfo ei;
    st = wf_encoder_encode(enc, frames + nf * f, buf, bound, &n, &ei);
    if (st == WF_ERR_BAD_ARG)
      break; /* non-finite input */
    if (st != WF_OK || n > bound)
      abort();
    WfSlice sl[64];
    size_t ns = 0;
    if (wf_frame_slices(buf, n, sl, 64, &ns) != WF_OK || ns != ei.slices)
      abort();
    if (wf_decoder_decode(full, buf, n, out, NULL) != WF_OK ||
        memcmp(out, wf_encoder_reconstruction(enc), sizeof(out)) != 0)
      abort();
    /* part loses the slices whose bit in the rotating loss pattern is set */
    size_t m = 0, kept = 0;
    for (size_t k = 0; k < ns; k++) {
      if (sl[k].sliced && sl[k].size > max_slice)
        abort();
      if ((loss >> ((f + k) & 7)) & 1u)
        continue;
      memcpy(sub + m, buf + sl[k].offset, sl[k].size);
      m += sl[k].size;
      kept++;
    }
    WfFrameInfo pi;
    int pst = wf_decoder_decode(part, kept ? sub : NULL, m, pout, &pi);
    if (pst != WF_OK && pst != WF_ERR_NO_REFERENCE)
      abort();
    if (pst == WF_ERR_NO_REFERENCE && wf_decoder_lost(part, WF_CONCEAL_REPEAT, pout) != WF_OK)
      abort();
    for (unsigned j = 0; j < 3 * 17; j++)
      if (!isfinite(pout[j]))
        abort();
    if (ei.type == WF_FRAME_I && pst == WF_OK && pi.vertices_concealed == 0)
      drifted = 0;
    else if (pst != WF_OK || pi.vertices_concealed > 0)
      drifted = 1;
    if (!drifted && memcmp(pout, out, sizeof(out)) != 0)
      abort();
    /* received ranges of an I-frame are exact whatever was lost before */
    if (ei.type == WF_FRAME_I && pst == WF_OK)
      for (size_t k = 0; k < ns; k++)
        if (!((loss >> ((f + k) & 7)) & 1u) && sl[k].sliced)
          if (memcmp(pout + 3u * sl[k].first_vertex, out + 3u * sl[k].first_vertex,
                     3u * sl[k].num_vertices * sizeof(float)) != 0)
            abort();
  }
  free(buf);
  free(sub);
  free(frames);
  wf_encoder_free(enc);
  wf_decoder_free(full);
  wf_decoder_free(part);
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
  /* 0..3 as they always were (the corpus uses them), 4 the segment mode */
  switch (data[0] % 5) {
  case 0:
    fuzz_model(data + 1, size - 1);
    break;
  case 1:
    fuzz_frames(scene, data + 1, size - 1);
    break;
  case 2:
    fuzz_encode(scene, data + 1, size - 1);
    break;
  case 4:
    fuzz_segment(scene, data + 1, size - 1);
    break;
  default:
    fuzz_slices(scene, data + 1, size - 1);
    break;
  }
  return 0;
}
