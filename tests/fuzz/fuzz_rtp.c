/*
 * Fuzz target for the RTP payload format core (codec/rtppayload.c): the
 * payload header parser, empty-run entries, the fragment/config
 * reassembler, the config record and the slice reassembler, the way
 * rtpwfdepay drives them, with every frame that comes out decoded against
 * the fixed scene of fuzz_scene.h.
 *
 * Input: byte 0 picks the reassemblers' size limit (bit 0: 512 bytes
 * instead of WF_RTP_MAX_UNIT, so that the limit is reached); then records
 * of u16 little-endian payload length, u8 timestamp step (the RTP
 * timestamp advances by step * 3000; 0 = the same frame) and the payload.
 * A packet of a later timestamp ends the frame in progress: a sliced frame
 * then goes out with the slices that arrived. Invariants (abort on
 * violation): a parsed header writes back to the same bytes, an empty run
 * has exactly its count of entries, a complete unit has its announced
 * size, a partial sliced frame is a valid in-order subset of received
 * slices, decoded frames are finite.
 */
#include "fuzz_scene.h"
#include "wireframe.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

typedef struct Rx {
  WfRtpAssembler *frames, *configs;
  WfRtpSliceAssembler *slices;
  WfDecoder *dec;
  float out[3 * 17];
  unsigned decoded;
} Rx;

static void decode(Rx *rx, const uint8_t *frame, size_t size)
{
  WfFrameInfo info;
  if (wf_decoder_decode(rx->dec, frame, size, rx->out, &info) != WF_OK)
    return;
  for (unsigned i = 0; i < 3 * 17; i++)
    if (!isfinite(rx->out[i]))
      abort();
  rx->decoded++;
}

static void end_slices(Rx *rx)
{
  WfRtpSliceFrame fr;
  int r = wf_rtp_slices_finish(rx->slices, &fr);
  if (r == 0)
    return;
  if (fr.received == 0 || fr.received > fr.count)
    abort();
  size_t n = 0, found = 0;
  const uint8_t *d = wf_rtp_slices_data(rx->slices, &n);
  if (r != 1) {
    if (d)
      abort();
    return;
  }
  if (!d || wf_frame_slices(d, n, NULL, 0, &found) != WF_OK || found != fr.received)
    abort();
  decode(rx, d, n);
}

static void packet(Rx *rx, uint32_t ts, const uint8_t *p, size_t size)
{
  WfRtpHeader h;
  size_t hs = 0;
  uint8_t back[WF_RTP_CONFIG_HEADER];
  WfRtpUnit unit;
  WfRtpSliceFrame fr;

  if (wf_rtp_header_parse(p, size, &h, &hs) != WF_OK)
    return;
  size_t w = 0;
  if (hs != wf_rtp_header_size(h.type) || hs > size ||
      wf_rtp_header_write(&h, back, sizeof(back), &w) != WF_OK || w != hs ||
      memcmp(back, p, hs) != 0)
    abort();
  if (wf_rtp_slices_pending(rx->slices, &fr) && fr.unit_id != ts)
    end_slices(rx);
  if (wf_rtp_assembler_pending(rx->frames, &unit) && unit.unit_id != ts)
    wf_rtp_assembler_drop(rx->frames, NULL);

  const uint8_t *d = p + hs;
  const size_t dn = size - hs;
  switch (h.type) {
  case WF_RTP_FRAME:
    decode(rx, d, dn);
    break;
  case WF_RTP_FRAGMENT:
  case WF_RTP_CONFIG: {
    WfRtpAssembler *a = h.type == WF_RTP_CONFIG ? rx->configs : rx->frames;
    int dropped = 0;
    int r = wf_rtp_assembler_add(a, ts, &h, d, dn, &unit, &dropped);
    if (r != WF_RTP_COMPLETE)
      break;
    size_t n = 0;
    const uint8_t *u = wf_rtp_assembler_data(a, &n);
    if (!u || n != h.total)
      abort();
    if (h.type == WF_RTP_FRAGMENT) {
      decode(rx, u, n);
    } else {
      WfRtpConfig cfg;
      WfScene *scene = (WfScene *)1;
      r = wf_rtp_config_parse(u, n, &cfg, &scene);
      if (r == WF_OK) {
        if (!scene || cfg.fps_n == 0 || cfg.fps_d == 0 ||
            (unsigned)cfg.profile > (unsigned)WF_PROFILE_PREDICTIVE)
          abort();
        wf_scene_free(scene);
      } else if (scene) {
        abort();
      }
    }
    break;
  }
  case WF_RTP_SLICE: {
    int r = wf_rtp_slices_add(rx->slices, ts, &h, d, dn, &fr);
    if (r == WF_ERR_BAD_ARG)
      abort(); /* the frame in progress was ended above */
    if (r == WF_RTP_COMPLETE) {
      size_t n = 0;
      const uint8_t *u = wf_rtp_slices_data(rx->slices, &n);
      if (!u || fr.received != fr.count)
        abort();
      decode(rx, u, n);
    }
    break;
  }
  case WF_RTP_EMPTY_RUN: {
    size_t pos = hs;
    uint32_t prev = 0;
    for (unsigned i = 0; i < h.count; i++) {
      uint32_t off;
      const uint8_t *f;
      size_t len;
      if (wf_rtp_run_entry_next(p, size, &pos, &off, &f, &len) != WF_OK ||
          (i == 0 ? off != 0 : off <= prev))
        abort();
      prev = off;
      decode(rx, f, len);
    }
    if (pos != size)
      abort();
    break;
  }
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  static WfScene *scene;
  if (!scene && !(scene = fuzz_scene_new()))
    abort();
  if (size < 1)
    return 0;
  const uint32_t max = (data[0] & 1) ? 512u : WF_RTP_MAX_UNIT;
  Rx rx;
  memset(&rx, 0, sizeof(rx));
  rx.frames = wf_rtp_assembler_new(max, NULL);
  rx.configs = wf_rtp_assembler_new(max, NULL);
  rx.slices = wf_rtp_slices_new(max, NULL);
  rx.dec = wf_decoder_new(scene, NULL);
  if (!rx.frames || !rx.configs || !rx.slices || !rx.dec)
    abort();
  wf_decoder_set_concealment(rx.dec, (data[0] & 2) ? WF_CONCEAL_EXTRAPOLATE
                                                     : WF_CONCEAL_REPEAT);
  data++;
  size--;
  uint32_t ts = 0;
  while (size >= 3) {
    size_t len = (size_t)data[0] | ((size_t)data[1] << 8);
    ts += 3000u * data[2];
    data += 3;
    size -= 3;
    if (len > size)
      len = size;
    packet(&rx, ts, data, len);
    data += len;
    size -= len;
  }
  end_slices(&rx);
  wf_rtp_assembler_free(rx.frames);
  wf_rtp_assembler_free(rx.configs);
  wf_rtp_slices_free(rx.slices);
  wf_decoder_free(rx.dec);
  return 0;
}
