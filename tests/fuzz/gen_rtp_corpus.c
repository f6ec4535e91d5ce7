/* Writes the seed corpus of fuzz_rtp into a directory:
 *   fuzz_gen_rtp_corpus tests/fuzz/corpus-rtp
 * Packet sequences of the fixed scene as rtpwfpay sends them: a config,
 * whole frames, fragments, slices (65536 levels, slices of 128 bytes, one
 * or two per packet), empty runs; with packets lost, reordered and
 * duplicated, and truncated copies; a sender restart 4 s back in RTP time;
 * segment-mode streams (access units, a basis prefixed to its segment's
 * first frame, whole or fragmented, a basis lost) (control bytes:
 * fuzz_rtp.c). */
#include "fuzz_scene.h"
#include "wireframe.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *out_dir;
static uint8_t seq[1 << 17];
static size_t seq_len;

static void write_seed(const char *name, const uint8_t *data, size_t size)
{
  char path[4096];
  snprintf(path, sizeof(path), "%s/%s", out_dir, name);
  FILE *f = fopen(path, "wb");
  if (!f || fwrite(data, 1, size, f) != size) {
    fprintf(stderr, "gen_rtp_corpus: cannot write %s\n", path);
    exit(1);
  }
  fclose(f);
}

/* Appends one record: u16 length, u8 timestamp step, payload. */
static void record(uint8_t step, const WfRtpHeader *h, const uint8_t *d, size_t n)
{
  uint8_t hb[WF_RTP_CONFIG_HEADER];
  size_t hs = 0;
  if (wf_rtp_header_write(h, hb, sizeof(hb), &hs) != WF_OK ||
      seq_len + 3 + hs + n > sizeof(seq)) {
    fprintf(stderr, "gen_rtp_corpus: bad packet\n");
    exit(1);
  }
  seq[seq_len++] = (uint8_t)(hs + n);
  seq[seq_len++] = (uint8_t)((hs + n) >> 8);
  seq[seq_len++] = step;
  memcpy(seq + seq_len, hb, hs);
  memcpy(seq + seq_len + hs, d, n);
  seq_len += hs + n;
}

/* Pieces of a unit (FRAGMENT or CONFIG) of at most max bytes each. */
static void pieces(uint8_t step, WfRtpHeader *h, const uint8_t *u, uint32_t total,
                   uint32_t max, int reverse)
{
  uint32_t count = 0, off, len;
  if (wf_rtp_piece_count(total, max, &count) != WF_OK)
    exit(1);
  h->count = (uint16_t)count;
  h->total = total;
  for (uint32_t j = 0; j < count; j++) {
    uint32_t i = reverse ? count - 1 - j : j;
    wf_rtp_piece_range(total, count, i, &off, &len);
    h->index = (uint16_t)i;
    record(j == 0 ? step : 0, h, u + off, len);
  }
}

/* A stream: config, then frames coded at `levels` (sliced at max_slice),
 * sent as FRAME (<= mtu), SLICE or FRAGMENT packets. drop: lose the
 * second packet of every third sliced frame; shuffle: send each frame's
 * packets in reverse. */
/* Appends a loss notice record that moves the RTP time back by 31 frames
 * (control 0x80 | 0x40 | 31, no bytes). */
static void notice_back(void)
{
  seq[seq_len++] = 0;
  seq[seq_len++] = 0;
  seq[seq_len++] = 0xdf;
}

static void stream(const char *name, uint32_t levels, uint32_t max_slice, size_t mtu_data,
                   int drop, int shuffle, uint8_t flags, int restart)
{
  WfScene *s = fuzz_scene_new();
  WfEncoderParams p;
  wf_encoder_params_default(&p);
  p.levels = levels;
  p.key_int = 4;
  p.range_mode = WF_RANGE_FIXED;
  p.range = 1.0f;
  WfEncoder *enc = wf_encoder_new(s, &p, NULL);
  if (!enc || wf_encoder_set_max_slice_bytes(enc, max_slice) != WF_OK)
    exit(1);
  const uint32_t crc = wf_scene_checksum(s);
  seq_len = 0;
  seq[seq_len++] = flags;

  for (int pass = 0; pass <= restart; pass++) {
    if (pass) {
      /* the sender restarts 4 s back in RTP time */
      for (int i = 0; i < 4; i++)
        notice_back();
      wf_encoder_reset(enc);
    }
    uint8_t rec[4096];
    size_t rn = 0;
    WfRtpConfig cfg = {levels > 4096 ? WF_PROFILE_PREDICTIVE : WF_PROFILE_PAPER, 30, 1};
    if (wf_rtp_config_write(s, &cfg, rec, sizeof(rec), &rn) != WF_OK)
      exit(1);
    WfRtpHeader h;
    memset(&h, 0, sizeof(h));
    h.type = WF_RTP_CONFIG;
    h.crc = crc;
    h.config_tag = (uint8_t)crc;
    pieces(1, &h, rec, (uint32_t)rn, 100, 0);

    const size_t bound = wf_encoder_frame_bound(enc);
    uint8_t *buf = malloc(bound);
    float frame[3 * 17];
    WfSlice sl[64];
    for (uint32_t k = 0; k < 12; k++) {
      size_t n = 0;
      WfFrameInfo info;
      wf_scene_reference_frame(s, frame);
      for (uint32_t v = 0; v < 17; v++)
        for (unsigned i = 0; i < 3; i++)
          frame[3 * v + i] += (k >= 6 && k < 9)
                                  ? 0.0f
                                  : 0.3f * sinf(0.5f * (float)k + 1.3f * (float)v + (float)i);
      if (wf_encoder_encode(enc, frame, buf, bound, &n, &info) != WF_OK)
        exit(1);
      memset(&h, 0, sizeof(h));
      h.key = info.type == WF_FRAME_I;
      h.config_tag = (uint8_t)crc;
      h.number = (uint16_t)info.frame_number;
      if (info.type == WF_FRAME_EMPTY) {
        uint8_t run[64];
        size_t w = 0;
        h.type = WF_RTP_EMPTY_RUN;
        h.count = 1;
        wf_rtp_run_entry_write(0, buf, n, run, sizeof(run), &w);
        record(1, &h, run, w);
        continue;
      }
      size_t ns = 0;
      if (wf_frame_slices(buf, n, sl, 64, &ns) != WF_OK)
        exit(1);
      if (n <= mtu_data) {
        h.type = WF_RTP_FRAME;
        record(1, &h, buf, n);
      } else if (sl[0].sliced) {
        /* two slices per packet where they fit */
        size_t starts[64], np = 0;
        for (size_t i = 0; i < ns;) {
          starts[np++] = i;
          i += (i + 1 < ns && sl[i].size + sl[i + 1].size <= mtu_data) ? 2 : 1;
        }
        starts[np] = ns;
        for (size_t j = 0; j < np; j++) {
          size_t q = shuffle ? np - 1 - j : j;
          size_t a = starts[q], b = starts[q + 1], bytes = 0;
          uint32_t verts = 0;
          for (size_t i = a; i < b; i++) {
            bytes += sl[i].size;
            verts += sl[i].num_vertices;
          }
          h.type = WF_RTP_SLICE;
          h.index = (uint16_t)sl[a].index;
          h.count = (uint16_t)sl[a].count;
          h.first_vertex = sl[a].first_vertex;
          h.num_vertices = verts;
          if (drop && k % 3 == 1 && j == 1)
            continue;
          record(j == 0 ? 1 : 0, &h, buf + sl[a].offset, bytes);
          if (shuffle && j == 0)
            record(0, &h, buf + sl[a].offset, bytes); /* a duplicate */
        }
      } else {
        h.type = WF_RTP_FRAGMENT;
        pieces(1, &h, buf, (uint32_t)n, (uint32_t)mtu_data, shuffle);
      }
    }
    free(buf);
  }
  write_seed(name, seq, seq_len);
  /* truncated copies */
  char tname[256];
  for (unsigned t = 1; t <= 3; t++) {
    snprintf(tname, sizeof(tname), "%s-cut%u", name, t);
    write_seed(tname, seq, seq_len * t / 4);
  }
  wf_encoder_free(enc);
  wf_scene_free(s);
}

/* A segment-mode stream of the fixed scene: the config (profile segment),
 * then 12 frames in segments of 4 (a key basis every 2 segments) as access
 * units, FRAME (<= mtu_data) or FRAGMENT packets; lose: the access unit of
 * frame 4 (a delta basis) is not sent. */
static void segment_stream(const char *name, size_t mtu_data, int lose, uint8_t flags)
{
  WfScene *s = fuzz_scene_new();
  WfSegmentParams p;
  wf_segment_params_default(&p);
  p.frames = 4;
  p.key_segments = 2;
  p.max_error = 0.01f;
  WfSegmentEncoder *enc = wf_segment_encoder_new(s, &p, NULL);
  if (!enc)
    exit(1);
  const uint32_t crc = wf_scene_checksum(s);
  seq_len = 0;
  seq[seq_len++] = flags;
  uint8_t rec[4096];
  size_t rn = 0;
  WfRtpConfig cfg = {WF_PROFILE_SEGMENT, 30, 1};
  if (wf_rtp_config_write(s, &cfg, rec, sizeof(rec), &rn) != WF_OK)
    exit(1);
  WfRtpHeader h;
  memset(&h, 0, sizeof(h));
  h.type = WF_RTP_CONFIG;
  h.crc = crc;
  h.config_tag = (uint8_t)crc;
  pieces(1, &h, rec, (uint32_t)rn, 100, 0);
  float frame[3 * 17];
  uint8_t au[1 << 15];
  for (uint32_t k = 0; k < 12; k++) {
    wf_scene_reference_frame(s, frame);
    for (uint32_t v = 0; v < 17; v++)
      for (unsigned i = 0; i < 3; i++)
        frame[3 * v + i] += 0.3f * sinf(0.5f * (float)k + 1.3f * (float)v + (float)i);
    if (wf_segment_encoder_push(enc, frame) != WF_OK)
      exit(1);
    while (wf_segment_encoder_pending(enc)) {
      size_t n = 0;
      WfSegmentAccess a;
      if (wf_segment_encoder_next_access(enc, au, sizeof(au), &n, &a) != WF_OK)
        exit(1);
      if (lose && a.number == 4) {
        seq[seq_len++] = 0; /* the timestamp moves on, nothing is sent */
        seq[seq_len++] = 0;
        seq[seq_len++] = 0x80 | 1;
        continue;
      }
      memset(&h, 0, sizeof(h));
      h.key = a.key != 0;
      h.config_tag = (uint8_t)crc;
      h.number = (uint16_t)a.number;
      if (n <= mtu_data) {
        h.type = WF_RTP_FRAME;
        record(1, &h, au, n);
      } else {
        h.type = WF_RTP_FRAGMENT;
        pieces(1, &h, au, (uint32_t)n, (uint32_t)mtu_data, 0);
      }
    }
  }
  write_seed(name, seq, seq_len);
  char tname[256];
  for (unsigned t = 1; t <= 3; t++) {
    snprintf(tname, sizeof(tname), "%s-cut%u", name, t);
    write_seed(tname, seq, seq_len * t / 4);
  }
  wf_segment_encoder_free(enc);
  wf_scene_free(s);
}

int main(int argc, char **argv)
{
  if (argc != 2) {
    fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  out_dir = argv[1];
  stream("frames-256", 256, 0, 1400, 0, 0, 0, 0);
  stream("fragments-65536", 65536, 0, 60, 0, 0, 0, 0);
  stream("fragments-reversed", 65536, 0, 60, 0, 1, 2, 0);
  stream("slices-65536", 65536, 128, 140, 0, 0, 0, 0);
  stream("slices-lost", 65536, 128, 200, 1, 0, 2, 0);
  stream("slices-reordered", 65536, 128, 200, 1, 1, 0, 0);
  stream("slices-small-limit", 65536, 128, 140, 0, 0, 1, 0);
  /* in-band config only (no out-of-band scene), then a restart 4 s back */
  stream("restart-back", 256, 0, 1400, 0, 0, 4, 1);
  stream("restart-fragments", 65536, 0, 60, 1, 0, 4, 1);
  /* the segment mode: the scene out of band with its profile, in band */
  segment_stream("segment-frames", 1400, 0, 8);
  segment_stream("segment-fragments", 60, 0, 4);
  segment_stream("segment-lost-basis", 200, 1, 8 | 2);
  return 0;
}
