/*
 * The RTP receiver (wireframe.h "RTP receiver"): packets and loss notices
 * in, configs, frames, end-of-stream losses and key-unit needs out. The
 * reassemblers of rtppayload.c do the byte work; this file decides what a
 * packet means for the stream.
 */
#include "wireframe.h"

#include <stdlib.h>
#include <string.h>

/* A packet held while it may be the start of a new stream. */
#define HOLD_MAX 65535u

struct WfRtpReceiver {
  WfRtpEventFunc cb;
  void *user;
  uint32_t max_unit;
  uint32_t restart_ticks;
  uint32_t max_run; /* entries an empty run may hold */
  WfRtpAssembler *frames, *configs;
  WfRtpSliceAssembler *slices;

  uint8_t *record; /* the config record in use, or NULL */
  size_t record_size;
  uint32_t crc;
  uint64_t frame_ns; /* frame duration of that config */
  WfProfile profile; /* and its profile */
  uint8_t *pending;  /* a config of another model under the same
                             stream: in use from its model's first frame */
  size_t pending_size;
  uint32_t pending_crc;
  WfProfile pending_profile;

  int stream; /* ssrc/cur_rtptime describe the stream followed */
  uint32_t ssrc, cur_rtptime;
  int wait_key; /* nothing out before an I-frame */
  int restart;  /* the next frame starts a new stream */
  int discont;  /* something lost or dropped since the last frame */

  int last_valid; /* the last frame output */
  uint32_t last_rtptime, last_number;
  uint64_t last_ts;
  uint64_t unit_ts; /* first packet of the frame in progress */

  uint64_t lost_end; /* end of the loss notices after the last frame */

  int resume; /* after a jump: a P-frame continuing resume_number
                             (a paused sender) is not a new stream */
  uint32_t resume_number;
  int held; /* a packet that jumped: a restart if the next agrees */
  uint32_t held_ssrc, held_rtptime;
  uint64_t held_ts;
  uint8_t *held_data;
  size_t held_size;

  WfRtpReceiverStats st;
};

static void emit(WfRtpReceiver *rx, WfRtpEvent *ev)
{
  if (ev->type == WF_RTP_EVENT_NEED_KEY)
    rx->st.key_needed++;
  rx->cb(ev, rx->user);
}

static void need_key(WfRtpReceiver *rx, uint64_t ts)
{
  WfRtpEvent ev;
  memset(&ev, 0, sizeof(ev));
  ev.type = WF_RTP_EVENT_NEED_KEY;
  ev.ts = ts;
  emit(rx, &ev);
}

WfRtpReceiver *wf_rtp_receiver_new(uint32_t max_unit, WfRtpEventFunc cb, void *user,
                                   int *status)
{
  int st = WF_OK;
  WfRtpReceiver *rx = NULL;
  if (!cb || max_unit == 0 || max_unit > WF_RTP_MAX_UNIT) {
    st = WF_ERR_BAD_ARG;
    goto fail;
  }
  rx = calloc(1, sizeof(*rx));
  if (!rx) {
    st = WF_ERR_NOMEM;
    goto fail;
  }
  rx->cb = cb;
  rx->user = user;
  rx->max_unit = max_unit;
  rx->restart_ticks = WF_RTP_RESTART_TICKS_DEFAULT;
  rx->max_run = WF_RTP_MAX_RUN_DEFAULT;
  rx->frames = wf_rtp_assembler_new(max_unit, &st);
  if (rx->frames)
    rx->configs = wf_rtp_assembler_new(max_unit, &st);
  if (rx->configs)
    rx->slices = wf_rtp_slices_new(max_unit, &st);
  if (!rx->slices)
    goto fail;
  wf_rtp_receiver_reset(rx);
  if (status)
    *status = WF_OK;
  return rx;
fail:
  wf_rtp_receiver_free(rx);
  if (status)
    *status = st;
  return NULL;
}

void wf_rtp_receiver_free(WfRtpReceiver *rx)
{
  if (!rx)
    return;
  wf_rtp_assembler_free(rx->frames);
  wf_rtp_assembler_free(rx->configs);
  wf_rtp_slices_free(rx->slices);
  free(rx->record);
  free(rx->pending);
  free(rx->held_data);
  free(rx);
}

/* Forgets the stream followed, keeping the config. */
static void forget_stream(WfRtpReceiver *rx)
{
  wf_rtp_assembler_reset(rx->frames);
  wf_rtp_assembler_reset(rx->configs);
  wf_rtp_slices_reset(rx->slices);
  rx->stream = 0;
  rx->wait_key = 1;
  rx->restart = 1;
  rx->discont = 1;
  rx->last_valid = 0;
  rx->unit_ts = WF_RTP_TS_NONE;
  rx->lost_end = WF_RTP_TS_NONE;
  rx->held = 0;
  rx->resume = 0;
}

void wf_rtp_receiver_reset(WfRtpReceiver *rx)
{
  if (rx)
    forget_stream(rx);
}

int wf_rtp_receiver_set_restart_ticks(WfRtpReceiver *rx, uint32_t ticks)
{
  if (!rx || ticks < 1u || ticks > (1u << 30))
    return WF_ERR_BAD_ARG;
  rx->restart_ticks = ticks;
  return WF_OK;
}

int wf_rtp_receiver_set_max_run(WfRtpReceiver *rx, uint32_t entries)
{
  if (!rx || entries < 1u || entries > 0xffffu)
    return WF_ERR_BAD_ARG;
  rx->max_run = entries;
  return WF_OK;
}

uint64_t wf_rtp_receiver_frame_duration(const WfRtpReceiver *rx)
{
  return rx ? rx->frame_ns : 0;
}

void wf_rtp_receiver_stats(const WfRtpReceiver *rx, WfRtpReceiverStats *stats)
{
  if (rx && stats)
    *stats = rx->st;
}

static void drop_pending(WfRtpReceiver *rx)
{
  free(rx->pending);
  rx->pending = NULL;
  rx->pending_size = 0;
}

/* Takes a config record. hold: it came in band; one of another model while
 * the stream goes on (no restart) is held until a frame of its model comes,
 * so a forged one cannot switch the model under the stream. */
static int apply_config(WfRtpReceiver *rx, const uint8_t *data, size_t size, uint32_t crc,
                        int check_crc, int hold)
{
  if (rx->record && rx->record_size == size && memcmp(rx->record, data, size) == 0) {
    drop_pending(rx); /* the model in use is still sent */
    return WF_OK;     /* a repeat */
  }
  if (hold && rx->pending && rx->pending_size == size && memcmp(rx->pending, data, size) == 0)
    return WF_OK; /* a repeat of the one held */
  WfRtpConfig cfg;
  WfScene *scene = NULL;
  int st = wf_rtp_config_parse(data, size, &cfg, &scene);
  if (st)
    return st;
  const uint32_t got = wf_scene_checksum(scene);
  if (check_crc && got != crc) {
    wf_scene_free(scene);
    return WF_ERR_MISMATCH;
  }
  uint8_t *copy = malloc(size);
  if (!copy) {
    wf_scene_free(scene);
    return WF_ERR_NOMEM;
  }
  memcpy(copy, data, size);
  if (hold && rx->record && got != rx->crc && !rx->restart) {
    wf_scene_free(scene);
    free(rx->pending);
    rx->pending = copy;
    rx->pending_size = size;
    rx->pending_crc = got;
    rx->pending_profile = cfg.profile;
    rx->st.configs_held++;
    return WF_OK;
  }
  drop_pending(rx);
  /* frames of a new model are decodable from its first I-frame on, and
   * their counter does not continue the old model's */
  if (!rx->record || got != rx->crc) {
    rx->wait_key = 1;
    rx->restart = 1;
    rx->resume = 0;
  }
  free(rx->record);
  rx->record = copy;
  rx->record_size = size;
  rx->crc = got;
  rx->frame_ns = (uint64_t)1000000000u * cfg.fps_d / cfg.fps_n;
  rx->profile = cfg.profile;

  WfRtpEvent ev;
  memset(&ev, 0, sizeof(ev));
  ev.type = WF_RTP_EVENT_CONFIG;
  ev.data = rx->record;
  ev.size = rx->record_size;
  ev.ts = WF_RTP_TS_NONE;
  ev.crc = got;
  ev.scene = scene;
  ev.config = cfg;
  emit(rx, &ev);
  wf_scene_free(scene);
  return WF_OK;
}

/* A frame of the held config's model came: that model is the stream's now. */
static int take_pending(WfRtpReceiver *rx)
{
  uint8_t *rec = rx->pending;
  const size_t size = rx->pending_size;
  rx->pending = NULL;
  rx->pending_size = 0;
  int st = apply_config(rx, rec, size, 0, 0, 0);
  free(rec);
  return st;
}

int wf_rtp_receiver_set_config(WfRtpReceiver *rx, const uint8_t *record, size_t size,
                               uint32_t crc, int check_crc)
{
  if (!rx || !record || size == 0)
    return WF_ERR_BAD_ARG;
  return apply_config(rx, record, size, crc, check_crc, 0);
}

/* TRUE when a frame at rtptime comes after the last one output. */
static int is_new(WfRtpReceiver *rx, uint32_t rtptime)
{
  if (!rx->last_valid || (int32_t)(rtptime - rx->last_rtptime) > 0)
    return 1;
  if (rtptime == rx->last_rtptime)
    rx->st.duplicates++;
  else
    rx->st.late++;
  return 0;
}

/* Checks a complete frame against its payload header and the model, and
 * reports it. Returns WF_OK or why it was dropped. Frames go out in
 * timestamp order: one not after the last one output (a sliced frame ended
 * after a whole frame of its time came, say) is a duplicate or late. A
 * stream whose config names the segment mode carries its access units,
 * every other stream coded frames (wf_access_peek tells them apart and
 * checks either the same way: key flag, number, size, model); the other
 * kind is WF_ERR_VERSION. */
static int deliver(WfRtpReceiver *rx, const uint8_t *data, size_t size, int key,
                   uint32_t number, int empty_run, uint32_t rtptime, uint32_t run_offset,
                   uint64_t ts, int partial)
{
  if (!is_new(rx, rtptime))
    return WF_OK;
  WfAccessInfo ai;
  int st = wf_access_peek(data, size, &ai);
  if (st == WF_OK) {
    /* the profile of the config whose model the frame names */
    WfProfile want = rx->profile;
    if (ai.tag != (rx->crc & 0xffffu) && rx->pending && ai.tag == (rx->pending_crc & 0xffffu))
      want = rx->pending_profile;
    if ((ai.profile == WF_PROFILE_SEGMENT) != (want == WF_PROFILE_SEGMENT))
      st = WF_ERR_VERSION;
  }
  if (st == WF_OK &&
      ((ai.type == WF_FRAME_I) != (key != 0) || (ai.number & 0xffffu) != number ||
       (empty_run && ai.type != WF_FRAME_EMPTY)))
    st = WF_ERR_CORRUPT;
  if (st) {
    rx->discont = 1;
    return st;
  }
  if (ai.tag != (rx->crc & 0xffffu) && rx->pending && ai.tag == (rx->pending_crc & 0xffffu)) {
    st = take_pending(rx);
    if (st) {
      rx->discont = 1;
      return st;
    }
  }
  if (ai.tag != (rx->crc & 0xffffu)) {
    /* another model's frame (or a forged one): not ours to decode; its
     * config (if it is real) is what to wait for */
    rx->st.foreign++;
    rx->discont = 1;
    need_key(rx, ts);
    return WF_OK;
  }
  int cont = 0;
  if (rx->wait_key && !key) {
    if (!rx->resume || number != ((rx->resume_number + 1u) & 0xffffu)) {
      rx->st.skipped++;
      need_key(rx, ts);
      return WF_OK;
    }
    cont = 1; /* the same stream, its timestamps moved on */
  }
  WfRtpEvent ev;
  memset(&ev, 0, sizeof(ev));
  ev.type = WF_RTP_EVENT_FRAME;
  ev.data = data;
  ev.size = size;
  ev.ts = ts;
  ev.rtptime = rtptime;
  ev.run_offset = run_offset;
  ev.number = number;
  ev.key = key;
  ev.partial = partial;
  if (cont) {
    rx->wait_key = 0;
  } else if (rx->restart || !rx->last_valid) {
    ev.restart = 1;
  } else {
    ev.lost = (number - rx->last_number - 1u) & 0xffffu;
    if (ev.lost >= 0x8000u)
      ev.lost = 0; /* an older counter at a later time: no count to trust */
    rx->st.frames_lost += ev.lost;
  }
  ev.discont = rx->discont || ev.lost > 0 || ev.restart;
  if (key)
    rx->wait_key = 0;
  rx->restart = 0;
  rx->resume = 0;
  rx->discont = 0;
  rx->last_valid = 1;
  rx->last_rtptime = rtptime;
  rx->last_number = number;
  rx->last_ts = ts;
  rx->lost_end = WF_RTP_TS_NONE;
  rx->st.frames++;
  if (partial)
    rx->st.partial_frames++;
  emit(rx, &ev);
  return WF_OK;
}

/* A fragmented frame that will not complete: lost (the counter of the next
 * frame output says so). */
static void unit_lost(WfRtpReceiver *rx, const WfRtpUnit *unit)
{
  rx->st.fragments_lost += unit->header.count - unit->received;
  rx->discont = 1;
}

/* Ends the sliced frame in progress: the slices that arrived go out as a
 * partial frame; one whose slices do not hold together is lost. */
static int slices_end(WfRtpReceiver *rx)
{
  WfRtpSliceFrame fr;
  int r = wf_rtp_slices_finish(rx->slices, &fr);
  if (r == 0)
    return WF_OK;
  rx->st.slices_lost += fr.count - fr.received;
  size_t n = 0;
  const uint8_t *data = r == 1 ? wf_rtp_slices_data(rx->slices, &n) : NULL;
  rx->discont = 1;
  if (!data)
    return WF_ERR_CORRUPT;
  return deliver(rx, data, n, fr.header.key, fr.header.number, 0, fr.unit_id, 0, rx->unit_ts,
                 1);
}

/* Ends the frames in progress that a packet (or loss) at rtptime shows are
 * over. */
static int end_before(WfRtpReceiver *rx, uint32_t rtptime)
{
  WfRtpUnit unit;
  WfRtpSliceFrame sf;
  int st = WF_OK;
  if (wf_rtp_assembler_pending(rx->frames, &unit) && (int32_t)(rtptime - unit.unit_id) > 0) {
    wf_rtp_assembler_drop(rx->frames, NULL);
    unit_lost(rx, &unit);
  }
  if (wf_rtp_slices_pending(rx->slices, &sf) && (int32_t)(rtptime - sf.unit_id) > 0)
    st = slices_end(rx);
  return st;
}

static int config_packet(WfRtpReceiver *rx, const WfRtpHeader *h, const uint8_t *data,
                         size_t size, uint32_t rtptime)
{
  int r = wf_rtp_assembler_add(rx->configs, rtptime, h, data, size, NULL, NULL);
  if (r < 0)
    return r;
  if (r == WF_RTP_DUPLICATE)
    rx->st.duplicates++;
  if (r != WF_RTP_COMPLETE)
    return WF_OK;
  rx->st.configs++;
  size_t n = 0;
  const uint8_t *record = wf_rtp_assembler_data(rx->configs, &n);
  return record ? apply_config(rx, record, n, h->crc, 1, 1) : WF_ERR_CORRUPT;
}

static int fragment_packet(WfRtpReceiver *rx, const WfRtpHeader *h, const uint8_t *data,
                           size_t size, uint32_t rtptime, uint64_t ts)
{
  WfRtpUnit unit;
  int dropped = 0, first = 1;
  if (wf_rtp_assembler_pending(rx->frames, &unit)) {
    if ((int32_t)(rtptime - unit.unit_id) < 0) {
      rx->st.late++; /* a piece of a frame older than the one in progress */
      return WF_OK;
    }
    first = 0;
  }
  int r = wf_rtp_assembler_add(rx->frames, rtptime, h, data, size, &unit, &dropped);
  if (dropped)
    unit_lost(rx, &unit);
  if (r < 0)
    return r;
  if (r == WF_RTP_DUPLICATE) {
    rx->st.duplicates++;
    return WF_OK;
  }
  if (first || dropped)
    rx->unit_ts = ts;
  if (r != WF_RTP_COMPLETE)
    return WF_OK;
  size_t n = 0;
  const uint8_t *frame = wf_rtp_assembler_data(rx->frames, &n);
  return deliver(rx, frame, n, h->key, h->number, 0, rtptime, 0, rx->unit_ts, 0);
}

static int slice_packet(WfRtpReceiver *rx, const WfRtpHeader *h, const uint8_t *data,
                        size_t size, uint32_t rtptime, uint64_t ts)
{
  WfRtpSliceFrame sf;
  const int first = !wf_rtp_slices_pending(rx->slices, &sf);
  if (!first && sf.unit_id != rtptime) {
    rx->st.late++; /* a slice of a frame older than the one in progress */
    return WF_OK;
  }
  int r = wf_rtp_slices_add(rx->slices, rtptime, h, data, size, &sf);
  if (r < 0) {
    if (!first && !wf_rtp_slices_pending(rx->slices, NULL))
      rx->discont = 1; /* the last slice came, but they make no frame */
    return r;
  }
  if (r == WF_RTP_DUPLICATE) {
    rx->st.duplicates++;
    return WF_OK;
  }
  if (first)
    rx->unit_ts = ts;
  if (r != WF_RTP_COMPLETE)
    return WF_OK;
  size_t n = 0;
  const uint8_t *frame = wf_rtp_slices_data(rx->slices, &n);
  return deliver(rx, frame, n, h->key, h->number, 0, rtptime, 0, rx->unit_ts, 0);
}

static int run_packet(WfRtpReceiver *rx, const WfRtpHeader *h, const uint8_t *payload,
                      size_t size, size_t hsize, uint32_t rtptime, uint64_t ts)
{
  /* a run is a few empty frames (the sender's max-empty-run): one claiming
   * more entries, or reaching further than a restart would (or, at a low
   * frame rate, than its entries' frame intervals), is refused whole before
   * any frame of it goes out */
  size_t pos = hsize;
  uint32_t last = 0;
  const uint8_t *frame;
  size_t len;
  int ok = h->count <= rx->max_run;
  for (uint32_t i = 0; ok && i < h->count; i++)
    ok = wf_rtp_run_entry_next(payload, size, &pos, &last, &frame, &len) == WF_OK;
  uint64_t tick = rx->frame_ns / 1000000000u * WF_RTP_CLOCK_RATE +
                  rx->frame_ns % 1000000000u * WF_RTP_CLOCK_RATE / 1000000000u;
  if (tick > UINT32_MAX)
    tick = UINT32_MAX;
  uint64_t reach = tick * h->count;
  if (reach < rx->restart_ticks)
    reach = rx->restart_ticks;
  if (!ok || last > reach) {
    rx->st.runs_refused++;
    rx->discont = 1;
    return WF_ERR_CORRUPT;
  }
  pos = hsize;
  for (uint32_t i = 0; i < h->count; i++) {
    uint32_t offset = 0;
    if (wf_rtp_run_entry_next(payload, size, &pos, &offset, &frame, &len))
      return WF_ERR_CORRUPT; /* cannot happen: the parser walked them */
    uint64_t ets = ts;
    if (ts != WF_RTP_TS_NONE)
      ets = ts + (uint64_t)offset * 1000000000u / WF_RTP_CLOCK_RATE;
    int st = deliver(rx, frame, len, 0, (h->number + i) & 0xffffu, 1, rtptime + offset, offset,
                     ets, 0);
    if (st)
      return st;
  }
  return WF_OK;
}

/* One packet of the stream followed. */
static int take(WfRtpReceiver *rx, uint32_t rtptime, uint64_t ts, const uint8_t *payload,
                size_t size)
{
  WfRtpHeader h;
  size_t hsize = 0;
  int st = wf_rtp_header_parse(payload, size, &h, &hsize);
  if (st)
    return st;
  /* any packet of a later frame ends the frame in progress */
  int end = end_before(rx, rtptime);
  const uint8_t *data = payload + hsize;
  const size_t dsize = size - hsize;
  if (h.type == WF_RTP_CONFIG) {
    st = config_packet(rx, &h, data, dsize, rtptime);
    return st ? st : end;
  }
  if (h.type != WF_RTP_EMPTY_RUN && !is_new(rx, rtptime))
    return end;
  const int tag_ok =
      rx->record && (h.config_tag == (rx->crc & 0xffu) ||
                     (rx->pending && h.config_tag == (rx->pending_crc & 0xffu)));
  if (!tag_ok || (rx->wait_key && !h.key && !rx->resume)) {
    /* joining, or another model: wait for the model and an I-frame */
    rx->st.skipped++;
    need_key(rx, ts);
    return end;
  }
  switch (h.type) {
  case WF_RTP_FRAME:
    st = deliver(rx, data, dsize, h.key, h.number, 0, rtptime, 0, ts, 0);
    break;
  case WF_RTP_FRAGMENT:
    st = fragment_packet(rx, &h, data, dsize, rtptime, ts);
    break;
  case WF_RTP_SLICE:
    st = slice_packet(rx, &h, data, dsize, rtptime, ts);
    break;
  case WF_RTP_EMPTY_RUN:
    st = run_packet(rx, &h, payload, size, hsize, rtptime, ts);
    break;
  case WF_RTP_CONFIG:
    break;
  }
  return st ? st : end;
}

/* Whether a packet (ssrc, a) is of another stream than (ref_ssrc, b). */
static int jumped(const WfRtpReceiver *rx, uint32_t ssrc, uint32_t a, uint32_t ref_ssrc,
                  uint32_t b)
{
  const int32_t d = (int32_t)(a - b);
  return ssrc != ref_ssrc || d > (int32_t)rx->restart_ticks || d < -(int32_t)rx->restart_ticks;
}

int wf_rtp_receiver_packet(WfRtpReceiver *rx, uint32_t ssrc, uint32_t rtptime, uint64_t ts,
                           int discont, const uint8_t *payload, size_t size)
{
  if (!rx || (!payload && size))
    return WF_ERR_BAD_ARG;
  rx->st.packets++;
  if (discont)
    rx->discont = 1;
  if (!payload) {
    rx->st.bad_packets++;
    return WF_ERR_CORRUPT;
  }
  if (rx->stream && jumped(rx, ssrc, rtptime, rx->ssrc, rx->cur_rtptime)) {
    /* a new stream, or one damaged packet: a second packet near this one
     * tells (a restart is followed, a glitch costs one packet) */
    if (!rx->held || jumped(rx, ssrc, rtptime, rx->held_ssrc, rx->held_rtptime)) {
      if (size > HOLD_MAX) {
        rx->st.bad_packets++;
        return WF_ERR_CORRUPT;
      }
      uint8_t *p = realloc(rx->held_data, size ? size : 1);
      if (!p)
        return WF_ERR_NOMEM;
      memcpy(p, payload, size);
      rx->held_data = p;
      rx->held_size = size;
      rx->held_ssrc = ssrc;
      rx->held_rtptime = rtptime;
      rx->held_ts = ts;
      rx->held = 1;
      return WF_OK;
    }
    /* confirmed: follow the new stream from its first I-frame */
    rx->st.restarts++;
    /* a pause moves the timestamps on; back is always a new stream */
    const int resume = rx->last_valid && (int32_t)(rx->held_rtptime - rx->last_rtptime) > 0;
    const uint32_t resume_number = rx->last_number;
    forget_stream(rx);
    rx->resume = resume;
    rx->resume_number = resume_number;
    rx->stream = 1;
    rx->ssrc = ssrc;
    rx->cur_rtptime = rx->held_rtptime;
    int st = take(rx, rx->held_rtptime, rx->held_ts, rx->held_data, rx->held_size);
    if (st)
      rx->st.bad_packets++;
  } else if (rx->held) {
    rx->held = 0;
    rx->st.bad_packets++; /* the held packet was a stray */
  }
  rx->stream = 1;
  rx->ssrc = ssrc;
  rx->cur_rtptime = rtptime;
  int st = take(rx, rtptime, ts, payload, size);
  if (st)
    rx->st.bad_packets++;
  return st;
}

void wf_rtp_receiver_lost(WfRtpReceiver *rx, uint64_t ts, uint64_t duration)
{
  if (!rx)
    return;
  rx->st.lost_notices++;
  rx->discont = 1;
  /* a lost frame means drift until the next I-frame: ask for one now, not
   * only when the next frame shows the loss (after a burst, that is the
   * burst's length later) */
  if (rx->record && rx->last_valid)
    need_key(rx, ts);
  if (ts == WF_RTP_TS_NONE)
    return;
  /* a lost packet of a later frame (its time an estimate: more than half a
   * frame after the frame in progress) ends that frame, as a packet would */
  if (rx->unit_ts != WF_RTP_TS_NONE && ts > rx->unit_ts + rx->frame_ns / 2) {
    WfRtpUnit unit;
    if (wf_rtp_slices_pending(rx->slices, NULL) && slices_end(rx))
      rx->st.bad_packets++;
    if (wf_rtp_assembler_drop(rx->frames, &unit))
      unit_lost(rx, &unit);
  }
  if (!rx->last_valid || rx->last_ts == WF_RTP_TS_NONE || ts <= rx->last_ts)
    return;
  const uint64_t end = ts + (duration != WF_RTP_TS_NONE ? duration : 0);
  if (rx->lost_end == WF_RTP_TS_NONE || end > rx->lost_end)
    rx->lost_end = end;
}

void wf_rtp_receiver_finish(WfRtpReceiver *rx)
{
  if (!rx)
    return;
  WfRtpUnit unit;
  if (wf_rtp_assembler_drop(rx->frames, &unit))
    unit_lost(rx, &unit);
  if (slices_end(rx))
    rx->st.bad_packets++;
  rx->held = 0;
  if (!rx->last_valid || rx->lost_end == WF_RTP_TS_NONE || rx->frame_ns == 0 ||
      rx->last_ts == WF_RTP_TS_NONE || rx->lost_end <= rx->last_ts)
    return;
  /* the frame slots the notices after the last frame reach into */
  const uint64_t span = rx->lost_end - rx->last_ts;
  uint64_t n = (span + rx->frame_ns / 2) / rx->frame_ns;
  n = n > 0 ? n - 1 : 0;
  /* a notice reaching into a slot counts it (a lost packet stands for at
   * least one frame) */
  if (n == 0)
    n = 1;
  if (n > 0xffffu)
    n = 0xffffu;
  WfRtpEvent ev;
  memset(&ev, 0, sizeof(ev));
  ev.type = WF_RTP_EVENT_LOST;
  ev.ts = rx->last_ts + rx->frame_ns;
  ev.lost = (uint32_t)n;
  ev.number = (rx->last_number + 1u) & 0xffffu;
  rx->st.frames_lost += n;
  rx->last_number = (rx->last_number + (uint32_t)n) & 0xffffu;
  rx->last_ts += n * rx->frame_ns;
  rx->lost_end = WF_RTP_TS_NONE;
  emit(rx, &ev);
}
