/*
 * Fuzz target for the RTP receive path as it ships: the core's
 * WfRtpReceiver (codec/rtpreceiver.c, which rtpwfdepay drives) on top of
 * the payload format core (codec/rtppayload.c), with every frame it outputs
 * decoded against the model of the config in use.
 *
 * Input: byte 0 picks the receiver's unit limit (bit 0: 512 bytes instead
 * of WF_RTP_MAX_UNIT, so that the limit is reached), the concealment mode
 * (bit 1) and whether the fixed scene of fuzz_scene.h is given out of band
 * first, as from SDP (bit 2 clear), with the profile of the segment mode
 * (bit 3) instead of the paper's. Then records of u16 little-endian
 * length, u8 control and that many bytes. Control bits 0-4: RTP timestamp
 * step in frames (3000 ticks; 0 = the same frame), bit 5: SSRC 1 instead
 * of 0 (another stream), bit 6: step backwards, bit 7: the record is a
 * loss notice at the current time (its bytes are skipped) instead of a
 * packet. The receiver's end of stream comes last.
 *
 * Invariants (abort on violation): a frame that comes out is well formed
 * (wf_frame_peek; in a stream whose config names the segment mode, an
 * access unit by wf_segment_access_peek), of the frame number, type and
 * model checksum announced,
 * newer than the last one unless it starts a new stream, with a plausible
 * counter gap; the counters add up (frames out, frames lost); configs parse
 * and name their model's checksum; decoded frames are finite.
 */
#include "fuzz_scene.h"
#include "wireframe.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The fixed scene's record and a decoder for it, made once: creating a
 * decoder (its tables) and serialising the model cost more than a run. */
static WfScene *fixed_scene;
static uint8_t *fixed_record;
static size_t fixed_size;
static WfDecoder *fixed_dec;
static uint8_t *fixed_record_seg; /* the same with the segment mode's profile */
static WfSegmentDecoder *fixed_sdec;

typedef struct Rx {
  WfRtpReceiver *rx;
  WfScene *scene; /* the model of the config in use (owned), or NULL
                            for the fixed scene */
  WfDecoder *dec;
  WfSegmentDecoder *sdec; /* for the segment mode */
  int segment;            /* the config in use names the segment mode */
  uint32_t crc;
  int have_config;
  int have_last;
  uint32_t last_rtptime;
  uint64_t frames, lost;
  float *out;
  size_t out_floats;
} Rx;

static void use_scene(Rx *r, WfScene *scene)
{
  if (r->dec != fixed_dec)
    wf_decoder_free(r->dec);
  if (r->sdec != fixed_sdec)
    wf_segment_decoder_free(r->sdec);
  wf_scene_free(r->scene);
  r->scene = NULL;
  if (!scene) {
    scene = fixed_scene;
    r->dec = fixed_dec;
    r->sdec = fixed_sdec;
    wf_decoder_reset(fixed_dec);
    wf_segment_decoder_reset(fixed_sdec);
  } else {
    r->scene = scene;
    r->dec = wf_decoder_new(scene, NULL);
    r->sdec = wf_segment_decoder_new(scene, NULL);
  }
  r->out_floats = 3u * (size_t)scene->num_vertices;
  free(r->out);
  r->out = malloc(r->out_floats * sizeof(float) + 1);
  if (!r->dec || !r->sdec || !r->out)
    abort();
  r->crc = wf_scene_checksum(scene);
  r->have_config = 1;
}

static void on_event(const WfRtpEvent *ev, void *user)
{
  Rx *r = user;
  switch (ev->type) {
  case WF_RTP_EVENT_CONFIG: {
    WfRtpConfig cfg;
    WfScene *scene = NULL;
    if (!ev->data || !ev->scene || ev->crc != wf_scene_checksum(ev->scene) ||
        ev->config.fps_n == 0 || ev->config.fps_d == 0)
      abort();
    r->segment = ev->config.profile == WF_PROFILE_SEGMENT;
    if (ev->crc == wf_scene_checksum(fixed_scene)) {
      /* (parsing the model again costs more than the rest of a run) */
      use_scene(r, NULL);
      break;
    }
    if (wf_rtp_config_parse(ev->data, ev->size, &cfg, &scene) != WF_OK ||
        wf_scene_checksum(scene) != ev->crc)
      abort();
    use_scene(r, scene);
    break;
  }
  case WF_RTP_EVENT_FRAME: {
    WfFrameType type = WF_FRAME_EMPTY;
    uint32_t number = 0;
    WfSegmentAccess au;
    int peek = WF_ERR_CORRUPT;
    if (ev->data && !r->segment) {
      peek = wf_frame_peek(ev->data, ev->size, &type, &number);
    } else if (ev->data && (peek = wf_segment_access_peek(ev->data, ev->size, &au)) == WF_OK) {
      type = au.key ? WF_FRAME_I : WF_FRAME_P;
      number = au.number;
    }
    if (!r->have_config || !ev->data || ev->size < 6 || peek != WF_OK ||
        (number & 0xffffu) != ev->number || (type == WF_FRAME_I) != (ev->key != 0) ||
        (((uint32_t)ev->data[3] | ((uint32_t)ev->data[4] << 8)) != (r->crc & 0xffffu)) ||
        ev->lost >= 0x8000u)
      abort();
    if (r->have_last && !ev->restart && (int32_t)(ev->rtptime - r->last_rtptime) <= 0)
      abort();
    r->have_last = 1;
    r->last_rtptime = ev->rtptime;
    r->frames++;
    r->lost += ev->lost;
    WfFrameInfo info;
    for (uint32_t l = 0; r->segment && l < ev->lost && l < 4u; l++)
      if (wf_segment_decoder_lost(r->sdec, r->out) != WF_OK)
        abort();
    if (r->segment ? wf_segment_decoder_decode_access(r->sdec, ev->data, ev->size, r->out,
                                                      NULL, NULL) == WF_OK
                   : wf_decoder_decode(r->dec, ev->data, ev->size, r->out, &info) == WF_OK)
      for (size_t i = 0; i < r->out_floats; i++)
        if (!isfinite(r->out[i]))
          abort();
    break;
  }
  case WF_RTP_EVENT_LOST:
    if (ev->lost == 0)
      abort();
    r->lost += ev->lost;
    break;
  case WF_RTP_EVENT_NEED_KEY:
    break;
  default:
    abort();
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  if (!fixed_scene) {
    WfRtpConfig cfg = {WF_PROFILE_PAPER, 30, 1};
    fixed_scene = fuzz_scene_new();
    fixed_size = fixed_scene ? wf_rtp_config_size(fixed_scene) : 0;
    fixed_record = fixed_size ? malloc(fixed_size) : NULL;
    fixed_record_seg = fixed_size ? malloc(fixed_size) : NULL;
    fixed_dec = fixed_scene ? wf_decoder_new(fixed_scene, NULL) : NULL;
    fixed_sdec = fixed_scene ? wf_segment_decoder_new(fixed_scene, NULL) : NULL;
    if (!fixed_record || !fixed_record_seg || !fixed_dec || !fixed_sdec ||
        wf_rtp_config_write(fixed_scene, &cfg, fixed_record, fixed_size, NULL))
      abort();
    cfg.profile = WF_PROFILE_SEGMENT;
    if (wf_rtp_config_write(fixed_scene, &cfg, fixed_record_seg, fixed_size, NULL))
      abort();
  }
  if (size < 1)
    return 0;
  const uint32_t max = (data[0] & 1) ? 512u : WF_RTP_MAX_UNIT;
  Rx r;
  memset(&r, 0, sizeof(r));
  int st = WF_OK;
  r.rx = wf_rtp_receiver_new(max, on_event, &r, &st);
  if (!r.rx)
    abort();
  if (!(data[0] & 4)) {
    /* the fixed scene, as SDP would give it */
    if (wf_rtp_receiver_set_config(r.rx, (data[0] & 8) ? fixed_record_seg : fixed_record,
                                   fixed_size, wf_scene_checksum(fixed_scene), 1) != WF_OK ||
        !r.have_config)
      abort();
  }
  const WfConcealment mode = (data[0] & 2) ? WF_CONCEAL_EXTRAPOLATE : WF_CONCEAL_REPEAT;
  if (r.dec)
    wf_decoder_set_concealment(r.dec, mode);
  data++;
  size--;
  uint32_t ts = 0x7ffff000u;
  uint64_t now = 1000000000u;
  while (size >= 3) {
    size_t len = (size_t)data[0] | ((size_t)data[1] << 8);
    const uint8_t ctl = data[2];
    const uint32_t step = 3000u * (ctl & 0x1fu);
    ts = (ctl & 0x40) ? ts - step : ts + step;
    now += (uint64_t)(ctl & 0x1fu) * 33333333u;
    data += 3;
    size -= 3;
    if (len > size)
      len = size;
    if (ctl & 0x80)
      wf_rtp_receiver_lost(r.rx, now, len ? 33333333u : WF_RTP_TS_NONE);
    else
      wf_rtp_receiver_packet(r.rx, (ctl >> 5) & 1u, ts, now, 0, len ? data : NULL, len);
    data += len;
    size -= len;
  }
  wf_rtp_receiver_finish(r.rx);
  WfRtpReceiverStats stats;
  wf_rtp_receiver_stats(r.rx, &stats);
  if (stats.frames != r.frames || stats.frames_lost != r.lost)
    abort();
  wf_rtp_receiver_free(r.rx);
  if (r.dec != fixed_dec)
    wf_decoder_free(r.dec);
  if (r.sdec != fixed_sdec)
    wf_segment_decoder_free(r.sdec);
  wf_scene_free(r.scene);
  free(r.out);
  return 0;
}
