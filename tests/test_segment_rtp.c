/* The segment mode over RTP (FORMAT.md "Segment mode", "Carriage"): access
 * units (a segment's basis unit prefixed to its first frame unit) are the
 * concatenation of the encoder's units, split and checked by
 * wf_segment_access_peek on every prefix; the receiver outputs them one per
 * timestamp in order (duplicates and late ones dropped), checks key flag,
 * number, model and size, refuses the other kind of unit in either kind of
 * stream, joins at the next key basis; a lost basis unit is concealed until
 * the next key unit and the frames after it are within the bound again. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wireframe.h"
#include "wf_sim.h"
#include "wftest.h"

#define FRAMES 40u
#define SEG 8u
#define KEY_SEGMENTS 3u /* key units at frames 0, 24 */
#define TICKS 3000u     /* 30 fps at 90 kHz */
#define NS 33333333ull
#define MAX_PIECE 700u /* data bytes per packet: bases are fragmented */
#define MAX_ERROR 0.002f

typedef struct Stream {
  uint8_t *au[FRAMES];
  size_t size[FRAMES];
  WfSegmentAccess info[FRAMES];
} Stream;

static void stream_free(Stream *s)
{
  for (unsigned k = 0; k < FRAMES; k++)
    free(s->au[k]);
}

static void encode(const WfScene *scene, const float *frames, Stream *s)
{
  WfSegmentParams p;
  wf_segment_params_default(&p);
  p.frames = SEG;
  p.key_segments = KEY_SEGMENTS;
  p.max_error = MAX_ERROR;
  int st;
  WfSegmentEncoder *enc = wf_segment_encoder_new(scene, &p, &st);
  CHECK(enc != NULL);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  unsigned got = 0;
  for (unsigned k = 0; k <= FRAMES; k++) {
    if (k < FRAMES) {
      CHECK_OK(wf_segment_encoder_push(enc, frames + k * n3));
      CHECK(wf_segment_encoder_held(enc) == (k + 1) % SEG);
    } else {
      CHECK_OK(wf_segment_encoder_flush(enc)); /* 40 = 5 x 8: nothing held */
    }
    while (wf_segment_encoder_pending(enc)) {
      size_t need = wf_segment_encoder_access_size(enc), n = 0;
      CHECK(need > 0 && got < FRAMES);
      s->au[got] = malloc(need);
      CHECK(wf_segment_encoder_next_access(enc, s->au[got], need - 1, &n, NULL) ==
            WF_ERR_BUFFER_TOO_SMALL);
      CHECK_OK(wf_segment_encoder_next_access(enc, s->au[got], need, &n, &s->info[got]));
      CHECK(n == need);
      s->size[got] = n;
      WfSegmentAccess peek;
      CHECK_OK(wf_segment_access_peek(s->au[got], n, &peek));
      CHECK(peek.key == s->info[got].key && peek.number == got &&
            peek.basis_size == s->info[got].basis_size && peek.tag == s->info[got].tag);
      /* a basis leads exactly the segments' first frames, a key basis the
       * key segments' */
      CHECK_MSG((peek.basis_size > 0) == (got % SEG == 0), "frame %u", got);
      CHECK_MSG(peek.key == (got % (SEG * KEY_SEGMENTS) == 0), "frame %u", got);
      got++;
    }
  }
  CHECK(got == FRAMES);
  wf_segment_encoder_free(enc);
}

/* The access units are the encoder's units back to back, basis first. */
static void check_units(const WfScene *scene, const float *frames, const Stream *s)
{
  WfSegmentParams p;
  wf_segment_params_default(&p);
  p.frames = SEG;
  p.key_segments = KEY_SEGMENTS;
  p.max_error = MAX_ERROR;
  int st;
  WfSegmentEncoder *enc = wf_segment_encoder_new(scene, &p, &st);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  unsigned k = 0;
  size_t pos = 0;
  for (unsigned f = 0; f < FRAMES; f++) {
    CHECK_OK(wf_segment_encoder_push(enc, frames + f * n3));
    while (wf_segment_encoder_pending(enc)) {
      size_t need = wf_segment_encoder_next_size(enc), n = 0;
      uint8_t *u = malloc(need);
      WfSegmentUnit unit;
      CHECK_OK(wf_segment_encoder_next(enc, u, need, &n, &unit));
      CHECK(k < FRAMES && pos + n <= s->size[k] && memcmp(s->au[k] + pos, u, n) == 0);
      pos += n;
      if (unit.type == WF_SEGMENT_UNIT_FRAME) {
        CHECK(pos == s->size[k]);
        k++;
        pos = 0;
      }
      free(u);
    }
  }
  CHECK(k == FRAMES);
  wf_segment_encoder_free(enc);
}

static void test_peek_hostile(const Stream *s)
{
  /* every prefix of a unit with a basis, and of a frame unit alone */
  const unsigned which[2] = {0, 3};
  for (unsigned w = 0; w < 2; w++) {
    const uint8_t *a = s->au[which[w]];
    for (size_t n = 0; n < s->size[which[w]]; n++)
      CHECK_MSG(wf_segment_access_peek(a, n, NULL) != WF_OK, "au %u prefix %zu", which[w], n);
  }
  /* the basis unit alone, a trailing byte, frame units that disagree with
   * their basis */
  WfSegmentAccess au = s->info[8];
  CHECK(au.basis_size > 0);
  CHECK(wf_segment_access_peek(s->au[8], au.basis_size, NULL) == WF_ERR_CORRUPT);
  uint8_t *b = malloc(s->size[8] + 1);
  memcpy(b, s->au[8], s->size[8]);
  b[s->size[8]] = 0;
  CHECK(wf_segment_access_peek(b, s->size[8] + 1, NULL) == WF_ERR_CORRUPT);
  b[au.basis_size + 1] ^= 1; /* the frame's number */
  CHECK(wf_segment_access_peek(b, s->size[8], NULL) == WF_ERR_CORRUPT);
  b[au.basis_size + 1] ^= 1;
  b[au.basis_size + 5] ^= 1; /* its basis id */
  CHECK(wf_segment_access_peek(b, s->size[8], NULL) == WF_ERR_CORRUPT);
  b[au.basis_size + 5] ^= 1;
  b[au.basis_size + 3] ^= 1; /* its model checksum */
  CHECK(wf_segment_access_peek(b, s->size[8], NULL) == WF_ERR_CORRUPT);
  b[au.basis_size + 3] ^= 1;
  CHECK_OK(wf_segment_access_peek(b, s->size[8], NULL));
  /* a unit of another profile, and a frame of the low-delay profile as the
   * frame part */
  b[0] = (uint8_t)((b[0] & ~0x0cu) | (2u << 2));
  CHECK(wf_segment_access_peek(b, s->size[8], NULL) == WF_ERR_VERSION);
  free(b);
  b = malloc(s->size[8]);
  memcpy(b, s->au[8], s->size[8]);
  b[au.basis_size] = (uint8_t)((b[au.basis_size] & ~0x0cu) | (2u << 2));
  CHECK(wf_segment_access_peek(b, s->size[8], NULL) == WF_ERR_CORRUPT);
  free(b);
}

/* ------------------------------------------------------------ receiver */

typedef struct Log {
  unsigned frames, need_key;
  uint32_t number[4 * FRAMES];
  uint32_t rtptime[4 * FRAMES];
  uint32_t lost[4 * FRAMES];
  int key[4 * FRAMES];
  uint8_t *data[4 * FRAMES];
  size_t size[4 * FRAMES];
  int order_ok;
} Log;

static void cb(const WfRtpEvent *ev, void *user)
{
  Log *log = user;
  if (ev->type == WF_RTP_EVENT_NEED_KEY)
    log->need_key++;
  if (ev->type != WF_RTP_EVENT_FRAME || log->frames >= 4 * FRAMES)
    return;
  unsigned i = log->frames++;
  if (i > 0 && (int32_t)(ev->rtptime - log->rtptime[i - 1]) <= 0)
    log->order_ok = 0;
  log->number[i] = ev->number;
  log->rtptime[i] = ev->rtptime;
  log->lost[i] = ev->lost;
  log->key[i] = ev->key;
  log->data[i] = malloc(ev->size);
  memcpy(log->data[i], ev->data, ev->size);
  log->size[i] = ev->size;
}

static void log_free(Log *log)
{
  for (unsigned i = 0; i < log->frames; i++)
    free(log->data[i]);
  memset(log, 0, sizeof(*log));
  log->order_ok = 1;
}

/* Sends access unit k of s (whole, or fragmented), at its time or `at`. */
static void send_au(WfRtpReceiver *rx, const uint8_t *au, size_t size, int key,
                    uint32_t number, uint8_t tag, uint32_t rtptime, int expect)
{
  uint8_t pkt[MAX_PIECE + 64];
  WfRtpHeader h;
  memset(&h, 0, sizeof(h));
  h.key = key != 0;
  h.config_tag = tag;
  h.number = (uint16_t)number;
  size_t hs = 0;
  if (size <= MAX_PIECE) {
    h.type = WF_RTP_FRAME;
    CHECK_OK(wf_rtp_header_write(&h, pkt, sizeof(pkt), &hs));
    memcpy(pkt + hs, au, size);
    CHECK(wf_rtp_receiver_packet(rx, 1, rtptime, rtptime / TICKS * NS, 0, pkt, hs + size) ==
          expect);
    return;
  }
  uint32_t count = 0;
  CHECK_OK(wf_rtp_piece_count(size, MAX_PIECE, &count));
  h.type = WF_RTP_FRAGMENT;
  h.count = (uint16_t)count;
  h.total = (uint32_t)size;
  for (uint32_t i = 0; i < count; i++) {
    uint32_t off = 0, len = 0;
    CHECK_OK(wf_rtp_piece_range((uint32_t)size, count, i, &off, &len));
    h.index = (uint16_t)i;
    CHECK_OK(wf_rtp_header_write(&h, pkt, sizeof(pkt), &hs));
    memcpy(pkt + hs, au + off, len);
    int st = wf_rtp_receiver_packet(rx, 1, rtptime, rtptime / TICKS * NS, 0, pkt, hs + len);
    CHECK(st == (i + 1 == count ? expect : WF_OK));
  }
}

static void send(WfRtpReceiver *rx, const Stream *s, unsigned k, uint32_t rtptime, int expect)
{
  send_au(rx, s->au[k], s->size[k], s->info[k].key, k, (uint8_t)(s->info[k].tag & 0xffu),
          rtptime, expect);
}

static WfRtpReceiver *receiver(const WfScene *scene, WfProfile profile, Log *log)
{
  int st;
  WfRtpReceiver *rx = wf_rtp_receiver_new(WF_RTP_MAX_UNIT, cb, log, &st);
  CHECK(rx != NULL);
  WfRtpConfig cfg = {profile, 30, 1};
  size_t n = wf_rtp_config_size(scene), w = 0;
  uint8_t *rec = malloc(n);
  CHECK_OK(wf_rtp_config_write(scene, &cfg, rec, n, &w));
  CHECK_OK(wf_rtp_receiver_set_config(rx, rec, w, wf_scene_checksum(scene), 1));
  free(rec);
  return rx;
}

static double max_err(const float *a, const float *b, size_t n)
{
  double m = 0;
  for (size_t i = 0; i < n; i++)
    m = fmax(m, fabs((double)a[i] - (double)b[i]));
  return m;
}

/* Every frame out, in order, key flags as sent, decoded within the bound;
 * repeats and older units are dropped. */
static void test_round_trip(const WfScene *scene, const float *frames, const Stream *s)
{
  Log log = {0};
  log.order_ok = 1;
  WfRtpReceiver *rx = receiver(scene, WF_PROFILE_SEGMENT, &log);
  for (unsigned k = 0; k < FRAMES; k++) {
    send(rx, s, k, k * TICKS, WF_OK);
    if (k == 10) {
      send(rx, s, 10, 10 * TICKS, WF_OK); /* a duplicate */
      send(rx, s, 9, 9 * TICKS, WF_OK);   /* late */
      send(rx, s, 8, 10 * TICKS, WF_OK);  /* another unit at a time seen */
    }
  }
  wf_rtp_receiver_finish(rx);
  WfRtpReceiverStats st;
  wf_rtp_receiver_stats(rx, &st);
  CHECK_MSG(log.frames == FRAMES, "%u frames out", log.frames);
  CHECK(log.order_ok && st.frames_lost == 0 && st.bad_packets == 0);
  CHECK(st.duplicates >= 2 && st.late >= 1);
  int status;
  WfSegmentDecoder *dec = wf_segment_decoder_new(scene, &status);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  float *out = malloc(n3 * sizeof(float));
  for (unsigned k = 0; k < log.frames; k++) {
    CHECK(log.number[k] == k && log.rtptime[k] == k * TICKS && log.key[k] == s->info[k].key);
    CHECK(log.size[k] == s->size[k] && memcmp(log.data[k], s->au[k], s->size[k]) == 0);
    CHECK_OK(wf_segment_decoder_check(dec, log.data[k], log.size[k]));
    WfSegmentAccess au;
    CHECK_OK(wf_segment_decoder_decode_access(dec, log.data[k], log.size[k], out, &au, NULL));
    CHECK(au.number == k);
    double e = max_err(out, frames + k * n3, n3);
    CHECK_MSG(e <= MAX_ERROR * 1.001 + 1e-5, "frame %u: error %g", k, e);
  }
  free(out);
  wf_segment_decoder_free(dec);
  wf_rtp_receiver_free(rx);
  log_free(&log);
}

/* A receiver that joins at frame 3 waits for the key unit at frame 24 and
 * asks for one meanwhile. */
static void test_late_join(const WfScene *scene, const Stream *s)
{
  Log log = {0};
  log.order_ok = 1;
  WfRtpReceiver *rx = receiver(scene, WF_PROFILE_SEGMENT, &log);
  for (unsigned k = 3; k < FRAMES; k++)
    send(rx, s, k, k * TICKS, WF_OK);
  WfRtpReceiverStats st;
  wf_rtp_receiver_stats(rx, &st);
  CHECK_MSG(log.frames == FRAMES - 24 && log.number[0] == 24 && log.key[0], "%u frames",
            log.frames);
  CHECK(st.skipped >= 21 && log.need_key > 0 && log.order_ok);
  wf_rtp_receiver_free(rx);
  log_free(&log);
}

/* The basis of the second segment (frame 8) lost: the receiver says so at
 * frame 9, the decoder refuses that segment and the delta basis after it
 * (frames 9..23, concealed) and is within the bound again from the key
 * unit at frame 24. */
static void test_lost_basis(const WfScene *scene, const float *frames, const Stream *s)
{
  Log log = {0};
  log.order_ok = 1;
  WfRtpReceiver *rx = receiver(scene, WF_PROFILE_SEGMENT, &log);
  for (unsigned k = 0; k < FRAMES; k++)
    if (k != 8)
      send(rx, s, k, k * TICKS, WF_OK);
  CHECK(log.frames == FRAMES - 1 && log.number[8] == 9 && log.lost[8] == 1);
  int status;
  WfSegmentDecoder *dec = wf_segment_decoder_new(scene, &status);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  float *out = malloc(n3 * sizeof(float));
  unsigned concealed = 0;
  for (unsigned i = 0; i < log.frames; i++) {
    const unsigned k = log.number[i];
    for (unsigned l = 0; l < log.lost[i]; l++)
      CHECK_OK(wf_segment_decoder_lost(dec, out));
    int chk = wf_segment_decoder_check(dec, log.data[i], log.size[i]);
    int st = wf_segment_decoder_decode_access(dec, log.data[i], log.size[i], out, NULL, NULL);
    CHECK_MSG(st == chk, "frame %u: check %d, decode %d", k, chk, st);
    if (k > 8 && k < 24) {
      CHECK_MSG(st == WF_ERR_NO_REFERENCE, "frame %u: %d", k, st);
      CHECK_OK(wf_segment_decoder_lost(dec, out));
      concealed++;
    } else {
      CHECK_OK(st);
      double e = max_err(out, frames + k * n3, n3);
      CHECK_MSG(e <= MAX_ERROR * 1.001 + 1e-5, "frame %u: error %g", k, e);
    }
  }
  CHECK(concealed == 15);
  free(out);
  wf_segment_decoder_free(dec);
  wf_rtp_receiver_free(rx);
  log_free(&log);
}

/* Truncated and corrupt units are refused as bad packets; a segment unit
 * in a low-delay stream and a low-delay frame in a segment stream are
 * WF_ERR_VERSION; nothing wrong goes out. */
static void test_hostile(const WfScene *scene, const Stream *s)
{
  Log log = {0};
  log.order_ok = 1;
  WfRtpReceiver *rx = receiver(scene, WF_PROFILE_SEGMENT, &log);
  send(rx, s, 0, 0, WF_OK);
  uint8_t tag = (uint8_t)(s->info[1].tag & 0xffu);
  /* frame 1 truncated by one byte, then a byte too many */
  send_au(rx, s->au[1], s->size[1] - 1, 0, 1, tag, TICKS, WF_ERR_CORRUPT);
  uint8_t *b = malloc(s->size[1] + 1);
  memcpy(b, s->au[1], s->size[1]);
  b[s->size[1]] = 7;
  send_au(rx, b, s->size[1] + 1, 0, 1, tag, 2 * TICKS, WF_ERR_CORRUPT);
  free(b);
  /* the key flag or the number against the unit */
  send_au(rx, s->au[1], s->size[1], 1, 1, tag, 3 * TICKS, WF_ERR_CORRUPT);
  send_au(rx, s->au[1], s->size[1], 0, 2, tag, 4 * TICKS, WF_ERR_CORRUPT);
  /* a low-delay frame of the same model */
  WfEncoderParams ep;
  wf_encoder_params_default(&ep);
  ep.profile = WF_PROFILE_LOWDELAY;
  int status;
  WfEncoder *enc = wf_encoder_new(scene, &ep, &status);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  float *ref = malloc(n3 * sizeof(float));
  wf_scene_reference_frame(scene, ref);
  ref[0] += 0.1f;
  size_t cap = wf_encoder_frame_bound(enc), w = 0;
  uint8_t *f = malloc(cap);
  WfFrameInfo info;
  CHECK_OK(wf_encoder_encode(enc, ref, f, cap, &w, &info));
  send_au(rx, f, w, 1, 0, tag, 5 * TICKS, WF_ERR_VERSION);
  WfRtpReceiverStats st;
  wf_rtp_receiver_stats(rx, &st);
  CHECK(log.frames == 1 && st.bad_packets == 5);
  /* the stream goes on */
  send(rx, s, 1, 6 * TICKS, WF_OK);
  CHECK(log.frames == 2);
  wf_rtp_receiver_free(rx);
  log_free(&log);

  /* and the other way round: a low-delay stream refuses segment units */
  rx = receiver(scene, WF_PROFILE_LOWDELAY, &log);
  send_au(rx, f, w, 1, 0, tag, 0, WF_OK);
  send(rx, s, 1, TICKS, WF_ERR_VERSION);
  send(rx, s, 0, 2 * TICKS, WF_ERR_VERSION);
  wf_rtp_receiver_stats(rx, &st);
  CHECK(log.frames == 1 && st.bad_packets == 2);
  wf_rtp_receiver_free(rx);
  log_free(&log);
  free(f);
  free(ref);
  wf_encoder_free(enc);

  /* every byte of a unit with a basis flipped, through the receiver and
   * the decoder: refused or decoded, never more than one frame, never a
   * crash (the sanitizers watch) */
  rx = receiver(scene, WF_PROFILE_SEGMENT, &log);
  WfSegmentDecoder *dec = wf_segment_decoder_new(scene, &status);
  float *out = malloc(n3 * sizeof(float));
  b = malloc(s->size[0]);
  const size_t step = s->size[0] / 97 + 1;
  for (size_t i = 0; i < s->size[0]; i += step) {
    memcpy(b, s->au[0], s->size[0]);
    b[i] ^= (uint8_t)(1u << (i % 8));
    unsigned before = log.frames;
    wf_rtp_receiver_reset(rx);
    send_au(rx, b, s->size[0], 1, 0, tag, (uint32_t)(i + 1) * TICKS * 2,
            wf_segment_access_peek(b, s->size[0], NULL) ? WF_ERR_CORRUPT : WF_OK);
    CHECK(log.frames <= before + 1);
    wf_segment_decoder_reset(dec);
    int r = wf_segment_decoder_decode_access(dec, b, s->size[0], out, NULL, NULL);
    CHECK(r == WF_OK || r < 0);
  }
  free(b);
  free(out);
  wf_segment_decoder_free(dec);
  wf_rtp_receiver_free(rx);
  log_free(&log);
}

int main(void)
{
  int st;
  WfSynth *cloth = wf_synth_new(WF_PATTERN_CLOTH, 600, 5, 30.0, &st);
  if (!cloth) {
    fprintf(stderr, "synth: %s\n", wf_strerror(st));
    return 1;
  }
  const WfScene *scene = wf_synth_scene(cloth);
  const size_t n3 = 3u * (size_t)scene->num_vertices;
  float *frames = malloc(FRAMES * n3 * sizeof(float));
  for (unsigned k = 0; k < FRAMES; k++)
    wf_synth_frame(cloth, k, frames + k * n3);
  Stream s;
  memset(&s, 0, sizeof(s));
  encode(scene, frames, &s);
  CHECK(s.size[0] > MAX_PIECE); /* the key basis is fragmented */
  check_units(scene, frames, &s);
  test_peek_hostile(&s);
  test_round_trip(scene, frames, &s);
  test_late_join(scene, &s);
  test_lost_basis(scene, frames, &s);
  test_hostile(scene, &s);
  stream_free(&s);
  free(frames);
  wf_synth_free(cloth);
  return wftest_failures ? 1 : 0;
}
