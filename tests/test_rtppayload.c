/* The RTP payload format core (codec/rtppayload.c): header round trips,
 * piece geometry, empty-run entries, the config record (with the profile),
 * reassembly in any order with duplicates, every truncated prefix, hostile
 * headers and random garbage; sliced frames: SLICE packets in any order,
 * duplicates, a lost packet concealed alone, hostile slice packets; the
 * receiver object: joining, loss by the frame counter, duplicates, late
 * frames, end-of-stream loss, sender restarts either way, a flipped
 * timestamp bit, a paused sender, foreign and forged frames, a forged
 * config of another model (held until a frame of its model), forged empty
 * runs above the run limit. */
#include "wireframe.h"
#include "wftest.h"

#include <stdlib.h>
#include <string.h>

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;

/* Bits 16..47 of the shared generator (the sequence these cases were made with). */
static uint32_t rnd(void)
{
  return (uint32_t)(wfrng_next(&rng_state) >> 16);
}

static WfScene *small_scene(void)
{
  WfScene *s = wf_scene_new();
  const float pos[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  const uint32_t idx[] = {0, 1, 2, 1, 3, 2};
  CHECK_OK(wf_scene_add_node(s, "quad", 4, pos, 2, NULL, idx));
  return s;
}

/* Builds a full packet: header, then data bytes. */
static size_t packet(const WfRtpHeader *h, const uint8_t *data, size_t n, uint8_t *out,
                     size_t cap)
{
  size_t w = 0;
  CHECK_OK(wf_rtp_header_write(h, out, cap, &w));
  memcpy(out + w, data, n);
  return w + n;
}

static void test_headers(void)
{
  uint8_t buf[256], data[64];
  for (unsigned i = 0; i < sizeof(data); i++)
    data[i] = (uint8_t)(i * 7 + 1);

  WfRtpHeader hs[5];
  memset(hs, 0, sizeof(hs));
  hs[0].type = WF_RTP_FRAME;
  hs[0].key = 1;
  hs[0].config_tag = 0xab;
  hs[0].number = 65535;
  hs[1].type = WF_RTP_FRAGMENT;
  hs[1].config_tag = 3;
  hs[1].number = 7;
  hs[1].index = 2;
  hs[1].count = 3;
  hs[1].total = 70; /* pieces 24, 24, 22 */
  hs[2].type = WF_RTP_SLICE;
  hs[2].key = 1;
  hs[2].number = 9;
  hs[2].index = 1;
  hs[2].count = 4;
  hs[2].first_vertex = 100;
  hs[2].num_vertices = 50;
  hs[3].type = WF_RTP_EMPTY_RUN;
  hs[3].number = 12;
  hs[3].count = 1;
  hs[4].type = WF_RTP_CONFIG;
  hs[4].crc = 0xdeadbe01u;
  hs[4].config_tag = 0x01;
  hs[4].index = 0;
  hs[4].count = 1;
  hs[4].total = 20;
  const size_t dlen[5] = {10, 22, 5, 0, 20};

  for (unsigned t = 0; t < 5; t++) {
    size_t n;
    if (hs[t].type == WF_RTP_EMPTY_RUN) {
      size_t w = 0, e = 0;
      CHECK_OK(wf_rtp_header_write(&hs[t], buf, sizeof(buf), &w));
      CHECK_OK(wf_rtp_run_entry_write(0, data, 6, buf + w, sizeof(buf) - w, &e));
      n = w + e;
    } else {
      n = packet(&hs[t], data, dlen[t], buf, sizeof(buf));
    }
    WfRtpHeader p;
    size_t hsize = 0;
    CHECK_MSG(wf_rtp_header_parse(buf, n, &p, &hsize) == WF_OK, "type %u", t);
    CHECK(hsize == wf_rtp_header_size(hs[t].type));
    CHECK(memcmp(&p, &hs[t], sizeof(p)) == 0);
    /* every truncated prefix is rejected (FRAME and SLICE data have no
     * length of their own: the frame decoder checks it) */
    const int open_ended = hs[t].type == WF_RTP_FRAME || hs[t].type == WF_RTP_SLICE;
    for (size_t k = 0; k < (open_ended ? hsize + 1 : n); k++)
      CHECK_MSG(wf_rtp_header_parse(buf, k, &p, NULL) != WF_OK, "type %u prefix %zu", t, k);
    /* trailing bytes: exact-length types reject them */
    if (!open_ended) {
      buf[n] = 0;
      CHECK_MSG(wf_rtp_header_parse(buf, n + 1, &p, NULL) != WF_OK, "type %u trailing", t);
    }
    /* every single bit flip: no crash, and a flipped version or reserved
     * bit is always rejected */
    for (size_t bit = 0; bit < 8 * n; bit++) {
      buf[bit / 8] ^= (uint8_t)(1u << (bit % 8));
      int st = wf_rtp_header_parse(buf, n, &p, NULL);
      if (bit < 2 || (bit >= 6 && bit < 8))
        CHECK_MSG(st != WF_OK, "type %u bit %zu", t, bit);
      buf[bit / 8] ^= (uint8_t)(1u << (bit % 8));
    }
  }

  /* version 2 is another version, not corrupt */
  uint8_t v2[8] = {0x80, 0, 0, 0, 1};
  WfRtpHeader p;
  CHECK(wf_rtp_header_parse(v2, 5, &p, NULL) == WF_ERR_VERSION);
  /* unknown types 5..7 */
  for (unsigned t = 5; t < 8; t++) {
    uint8_t b[8] = {(uint8_t)(0x40 | (t << 3)), 0, 0, 0, 1, 1, 1, 1};
    CHECK(wf_rtp_header_parse(b, 8, &p, NULL) == WF_ERR_CORRUPT);
  }
  /* writer refuses inconsistent headers */
  WfRtpHeader bad = hs[4];
  bad.config_tag = 0x02; /* != crc & 0xff */
  CHECK(wf_rtp_header_write(&bad, buf, sizeof(buf), NULL) == WF_ERR_BAD_ARG);
  bad = hs[1];
  bad.count = 1; /* a one-piece fragment is a FRAME */
  CHECK(wf_rtp_header_write(&bad, buf, sizeof(buf), NULL) == WF_ERR_BAD_ARG);
  bad = hs[3];
  bad.key = 1;
  CHECK(wf_rtp_header_write(&bad, buf, sizeof(buf), NULL) == WF_ERR_BAD_ARG);
  CHECK(wf_rtp_header_write(&hs[4], buf, 15, NULL) == WF_ERR_BUFFER_TOO_SMALL);
  /* a fragment whose data length disagrees with its geometry */
  size_t n = packet(&hs[1], data, 23, buf, sizeof(buf));
  CHECK(wf_rtp_header_parse(buf, n, &p, NULL) == WF_ERR_CORRUPT);
}

static void test_pieces(void)
{
  for (uint32_t total = 1; total <= 1500; total += (total < 200 ? 1 : 37)) {
    for (uint32_t max = 1; max <= 64; max++) {
      uint32_t count = 0;
      if (wf_rtp_piece_count(total, max, &count) != WF_OK) {
        CHECK_MSG(total / max > WF_RTP_MAX_PIECES, "total %u max %u", total, max);
        continue;
      }
      CHECK(count == (total + max - 1) / max);
      uint32_t expect = 0;
      for (uint32_t i = 0; i < count; i++) {
        uint32_t off = 0, len = 0;
        CHECK_MSG(wf_rtp_piece_range(total, count, i, &off, &len) == WF_OK,
                  "total %u count %u index %u", total, count, i);
        CHECK(off == expect && len >= 1 && len <= max);
        expect = off + len;
      }
      CHECK_MSG(expect == total, "total %u max %u", total, max);
    }
  }
  uint32_t c;
  CHECK(wf_rtp_piece_count(0, 10, &c) == WF_ERR_BAD_ARG);
  CHECK(wf_rtp_piece_count(10, 0, &c) == WF_ERR_BAD_ARG);
  CHECK(wf_rtp_piece_count(WF_RTP_MAX_UNIT + 1u, 1400, &c) == WF_ERR_BAD_ARG);
  CHECK(wf_rtp_piece_count(WF_RTP_MAX_PIECES + 1u, 1, &c) == WF_ERR_BAD_ARG);
  /* impossible triples: an empty last piece, index out of range */
  CHECK(wf_rtp_piece_range(5, 4, 0, NULL, NULL) == WF_ERR_CORRUPT);
  CHECK(wf_rtp_piece_range(10, 3, 3, NULL, NULL) == WF_ERR_CORRUPT);
  CHECK(wf_rtp_piece_range(0, 1, 0, NULL, NULL) == WF_ERR_CORRUPT);
  CHECK(wf_rtp_piece_range(10, 11, 0, NULL, NULL) == WF_ERR_CORRUPT);
}

static void test_runs(void)
{
  uint8_t buf[256], frames[3][6];
  WfRtpHeader h;
  memset(&h, 0, sizeof(h));
  h.type = WF_RTP_EMPTY_RUN;
  h.number = 40;
  h.count = 3;
  size_t n = 0, w;
  CHECK_OK(wf_rtp_header_write(&h, buf, sizeof(buf), &n));
  for (unsigned i = 0; i < 3; i++) {
    memset(frames[i], (int)(0x10 + i), 6);
    CHECK_OK(wf_rtp_run_entry_write(3000u * i, frames[i], 6, buf + n, sizeof(buf) - n, &w));
    n += w;
  }
  WfRtpHeader p;
  size_t pos = 0;
  CHECK_OK(wf_rtp_header_parse(buf, n, &p, &pos));
  CHECK(p.count == 3 && p.number == 40);
  for (unsigned i = 0; i < 3; i++) {
    uint32_t ts;
    const uint8_t *f;
    size_t len;
    CHECK_OK(wf_rtp_run_entry_next(buf, n, &pos, &ts, &f, &len));
    CHECK(ts == 3000u * i && len == 6 && memcmp(f, frames[i], 6) == 0);
  }
  CHECK(pos == n);
  uint32_t ts;
  const uint8_t *f;
  size_t len;
  CHECK(wf_rtp_run_entry_next(buf, n, &pos, &ts, &f, &len) == WF_ERR_CORRUPT);
  for (size_t k = 0; k < n; k++)
    CHECK_MSG(wf_rtp_header_parse(buf, k, &p, NULL) != WF_OK, "run prefix %zu", k);
  /* a count that disagrees with the entries, a non-increasing offset */
  buf[5] = 2;
  CHECK(wf_rtp_header_parse(buf, n, &p, NULL) == WF_ERR_CORRUPT);
  buf[5] = 3;
  buf[WF_RTP_RUN_HEADER + 12 + 2] = 0; /* second offset 3000 -> 0x0000 low bytes */
  buf[WF_RTP_RUN_HEADER + 12 + 3] = 0;
  CHECK(wf_rtp_header_parse(buf, n, &p, NULL) == WF_ERR_CORRUPT);
  CHECK(wf_rtp_run_entry_write(0, frames[0], 0, buf, sizeof(buf), &w) == WF_ERR_BAD_ARG);
  CHECK(wf_rtp_run_entry_write(0, frames[0], 6, buf, 11, &w) == WF_ERR_BUFFER_TOO_SMALL);
}

static void test_config(void)
{
  WfScene *s = small_scene();
  WfRtpConfig cfg = {WF_PROFILE_PAPER, 30000, 1001};
  const size_t n = wf_rtp_config_size(s);
  CHECK(n == WF_RTP_CONFIG_RECORD_HEADER + wf_scene_serialized_size(s));
  uint8_t *rec = malloc(n + 1);
  size_t w = 0;
  CHECK(wf_rtp_config_write(s, &cfg, rec, n - 1, &w) == WF_ERR_BUFFER_TOO_SMALL);
  CHECK_OK(wf_rtp_config_write(s, &cfg, rec, n, &w));
  CHECK(w == n);
  WfRtpConfig out;
  WfScene *back = NULL;
  CHECK_OK(wf_rtp_config_parse(rec, n, &out, &back));
  CHECK(back && wf_scene_checksum(back) == wf_scene_checksum(s));
  CHECK(rec[0] == 2 && rec[2] == 0 && rec[3] == 0);
  CHECK(out.fps_n == 30000 && out.fps_d == 1001 && out.profile == WF_PROFILE_PAPER);
  wf_scene_free(back);
  for (size_t k = 0; k < n; k++) {
    back = (WfScene *)1;
    CHECK_MSG(wf_rtp_config_parse(rec, k, &out, &back) != WF_OK && back == NULL,
              "config prefix %zu", k);
  }
  rec[n] = 0;
  CHECK(wf_rtp_config_parse(rec, n + 1, &out, &back) != WF_OK);
  rec[0] = 3;
  CHECK(wf_rtp_config_parse(rec, n, &out, &back) == WF_ERR_VERSION);
  rec[0] = 0;
  CHECK(wf_rtp_config_parse(rec, n, &out, &back) == WF_ERR_VERSION);
  rec[0] = 2;
  rec[2] = 1; /* reserved */
  CHECK(wf_rtp_config_parse(rec, n, &out, &back) == WF_ERR_CORRUPT && back == NULL);
  rec[2] = 0;
  rec[3] = 0x80;
  CHECK(wf_rtp_config_parse(rec, n, &out, &back) == WF_ERR_CORRUPT && back == NULL);
  rec[3] = 0;
  /* the profile travels: predictive is read back, an unknown one is a
   * version the receiver does not know */
  WfRtpConfig pred = cfg;
  pred.profile = WF_PROFILE_PREDICTIVE;
  CHECK_OK(wf_rtp_config_write(s, &pred, rec, n, &w));
  CHECK(rec[1] == 1);
  CHECK_OK(wf_rtp_config_parse(rec, n, &out, &back));
  CHECK(out.profile == WF_PROFILE_PREDICTIVE);
  wf_scene_free(back);
  back = NULL;
  pred.profile = WF_PROFILE_LOWDELAY;
  CHECK_OK(wf_rtp_config_write(s, &pred, rec, n, &w));
  CHECK(rec[1] == 2);
  CHECK_OK(wf_rtp_config_parse(rec, n, &out, &back));
  CHECK(out.profile == WF_PROFILE_LOWDELAY);
  wf_scene_free(back);
  back = NULL;
  /* the segment mode (profile 3) travels too; 4 is unknown */
  pred.profile = WF_PROFILE_SEGMENT;
  CHECK_OK(wf_rtp_config_write(s, &pred, rec, n, &w));
  CHECK(rec[1] == 3);
  CHECK_OK(wf_rtp_config_parse(rec, n, &out, &back));
  CHECK(out.profile == WF_PROFILE_SEGMENT);
  wf_scene_free(back);
  back = NULL;
  rec[1] = 4;
  CHECK(wf_rtp_config_parse(rec, n, &out, &back) == WF_ERR_VERSION && back == NULL);
  pred.profile = (WfProfile)4;
  CHECK(wf_rtp_config_write(s, &pred, rec, n, &w) == WF_ERR_BAD_ARG);
  CHECK_OK(wf_rtp_config_write(s, &cfg, rec, n, &w));
  rec[7] = 0;
  rec[6] = 0;
  rec[5] = 0;
  rec[4] = 0; /* fps_n = 0 */
  CHECK(wf_rtp_config_parse(rec, n, &out, &back) == WF_ERR_CORRUPT);
  cfg.fps_d = 0;
  CHECK(wf_rtp_config_write(s, &cfg, rec, n, &w) == WF_ERR_BAD_ARG);
  free(rec);

  /* version 1 (earlier senders): 16 fixed bytes with the range mode and
   * levels, which are checked and dropped */
  const size_t m = wf_scene_serialized_size(s), n1 = 16 + m;
  uint8_t *v1 = malloc(n1);
  const uint8_t fixed1[16] = {1, 1, 2, 0, 0, 0, 1, 0, 0, 0, 0x75, 0x30, 0, 0, 3, 0xe9};
  memcpy(v1, fixed1, 16);
  CHECK_OK(wf_scene_serialize(s, v1 + 16, m, &w));
  CHECK_OK(wf_rtp_config_parse(v1, n1, &out, &back));
  CHECK(back && wf_scene_checksum(back) == wf_scene_checksum(s));
  CHECK(out.profile == WF_PROFILE_PREDICTIVE && out.fps_n == 30000 && out.fps_d == 1001);
  wf_scene_free(back);
  for (size_t k = 0; k < n1; k++) {
    back = (WfScene *)1;
    CHECK_MSG(wf_rtp_config_parse(v1, k, &out, &back) != WF_OK && back == NULL,
              "v1 config prefix %zu", k);
  }
  v1[2] = 3; /* range mode */
  CHECK(wf_rtp_config_parse(v1, n1, &out, &back) == WF_ERR_CORRUPT && back == NULL);
  v1[2] = 2;
  v1[3] = 1; /* reserved */
  CHECK(wf_rtp_config_parse(v1, n1, &out, &back) == WF_ERR_CORRUPT && back == NULL);
  v1[3] = 0;
  v1[6] = 0; /* levels 0 */
  CHECK(wf_rtp_config_parse(v1, n1, &out, &back) == WF_ERR_CORRUPT && back == NULL);
  v1[6] = 1;
  v1[1] = 3; /* profile */
  CHECK(wf_rtp_config_parse(v1, n1, &out, &back) == WF_ERR_VERSION && back == NULL);
  free(v1);
  wf_scene_free(s);
}

/* Splits a unit into packets (header + piece) in a flat array. */
typedef struct Pkt {
  uint8_t data[64];
  size_t size;
} Pkt;

static uint32_t split(WfRtpType type, const uint8_t *unit, uint32_t total, uint32_t max_piece,
                      Pkt *pkts, WfRtpHeader *base)
{
  uint32_t count = 0;
  CHECK_OK(wf_rtp_piece_count(total, max_piece, &count));
  for (uint32_t i = 0; i < count; i++) {
    uint32_t off, len;
    CHECK_OK(wf_rtp_piece_range(total, count, i, &off, &len));
    WfRtpHeader h = *base;
    h.type = type;
    h.index = (uint16_t)i;
    h.count = (uint16_t)count;
    h.total = total;
    pkts[i].size = packet(&h, unit + off, len, pkts[i].data, sizeof(pkts[i].data));
  }
  return count;
}

static int add_pkt(WfRtpAssembler *a, uint32_t id, const Pkt *p, WfRtpUnit *dropped,
                   int *has_dropped)
{
  WfRtpHeader h;
  size_t hs;
  int st = wf_rtp_header_parse(p->data, p->size, &h, &hs);
  if (st)
    return st;
  return wf_rtp_assembler_add(a, id, &h, p->data + hs, p->size - hs, dropped, has_dropped);
}

static void test_assembler(void)
{
  uint8_t unit[500];
  for (unsigned i = 0; i < sizeof(unit); i++)
    unit[i] = (uint8_t)(rnd() & 0xff);
  Pkt pkts[64];
  WfRtpHeader base;
  memset(&base, 0, sizeof(base));
  base.number = 77;
  base.key = 1;
  base.config_tag = 5;
  const uint32_t n = split(WF_RTP_FRAGMENT, unit, 500, 40, pkts, &base);
  CHECK(n == 13);

  int st;
  WfRtpAssembler *a = wf_rtp_assembler_new(1000, &st);
  CHECK(a && st == WF_OK);
  for (unsigned order = 0; order < 20; order++) {
    /* order 0: in order; 1: reversed; others: shuffled with duplicates */
    uint32_t perm[64];
    for (uint32_t i = 0; i < n; i++)
      perm[i] = order == 1 ? n - 1 - i : i;
    if (order >= 2)
      for (uint32_t i = n - 1; i > 0; i--) {
        uint32_t j = rnd() % (i + 1), t = perm[i];
        perm[i] = perm[j];
        perm[j] = t;
      }
    int complete = 0, dups = 0;
    const uint32_t id = 1000u + order;
    for (uint32_t k = 0; k < n; k++) {
      int hd = 1;
      int r = add_pkt(a, id, &pkts[perm[k]], NULL, &hd);
      CHECK(hd == 0);
      CHECK(r == (k + 1 == n ? WF_RTP_COMPLETE : WF_RTP_INCOMPLETE));
      if (r == WF_RTP_COMPLETE) {
        size_t size = 0;
        const uint8_t *d = wf_rtp_assembler_data(a, &size);
        CHECK(d && size == 500 && memcmp(d, unit, 500) == 0);
        complete++;
      }
      if (order >= 2 && k + 1 < n && (rnd() & 3) == 0) {
        CHECK(add_pkt(a, id, &pkts[perm[k]], NULL, NULL) == WF_RTP_DUPLICATE);
        dups++;
      }
    }
    CHECK(complete == 1);
    /* a late duplicate of the completed unit */
    CHECK(add_pkt(a, id, &pkts[0], NULL, NULL) == WF_RTP_DUPLICATE);
    CHECK(wf_rtp_assembler_data(a, NULL) == NULL);
    CHECK(!wf_rtp_assembler_pending(a, NULL));
  }

  /* a unit with a piece lost is dropped by the next unit */
  for (uint32_t k = 0; k < n; k++)
    if (k != 4)
      CHECK(add_pkt(a, 1, &pkts[k], NULL, NULL) == WF_RTP_INCOMPLETE);
  WfRtpUnit u;
  CHECK(wf_rtp_assembler_pending(a, &u) && u.received == n - 1 && u.unit_id == 1);
  int hd = 0;
  CHECK(add_pkt(a, 2, &pkts[0], &u, &hd) == WF_RTP_INCOMPLETE);
  CHECK(hd == 1 && u.unit_id == 1 && u.received == n - 1 && u.header.number == 77 &&
        u.header.count == n && u.header.key == 1);
  /* a packet contradicting its unit is refused and the unit kept */
  WfRtpHeader other = base;
  other.number = 78;
  Pkt alt[64];
  split(WF_RTP_FRAGMENT, unit, 500, 40, alt, &other);
  CHECK(add_pkt(a, 2, &alt[1], NULL, NULL) == WF_ERR_CORRUPT);
  CHECK(wf_rtp_assembler_pending(a, &u) && u.received == 1 && u.unit_id == 2);
  CHECK(wf_rtp_assembler_drop(a, &u) == 1 && u.unit_id == 2);
  CHECK(wf_rtp_assembler_drop(a, &u) == 0);
  /* a unit larger than the assembler accepts */
  WfRtpAssembler *small = wf_rtp_assembler_new(100, &st);
  CHECK(add_pkt(small, 9, &pkts[0], NULL, NULL) == WF_ERR_BUFFER_TOO_SMALL);
  CHECK(!wf_rtp_assembler_pending(small, NULL));
  wf_rtp_assembler_free(small);
  CHECK(wf_rtp_assembler_new(0, &st) == NULL && st == WF_ERR_BAD_ARG);
  CHECK(wf_rtp_assembler_new(WF_RTP_MAX_UNIT + 1u, &st) == NULL && st == WF_ERR_BAD_ARG);

  /* config pieces carry their crc; a repeat with another id completes again */
  WfRtpHeader cb;
  memset(&cb, 0, sizeof(cb));
  cb.crc = 0x12345678u;
  cb.config_tag = 0x78;
  const uint32_t cn = split(WF_RTP_CONFIG, unit, 300, 48, pkts, &cb);
  for (unsigned rep = 0; rep < 2; rep++)
    for (uint32_t k = 0; k < cn; k++)
      CHECK(add_pkt(a, 500u + rep, &pkts[k], NULL, NULL) ==
            (k + 1 == cn ? WF_RTP_COMPLETE : WF_RTP_INCOMPLETE));
  wf_rtp_assembler_reset(a);
  CHECK(!wf_rtp_assembler_pending(a, NULL) && !wf_rtp_assembler_data(a, NULL));
  wf_rtp_assembler_free(a);
  wf_rtp_assembler_free(NULL);
}

/* Random bytes and mutated valid packets through parser and assembler. */
static void test_garbage(void)
{
  int st;
  WfRtpAssembler *a = wf_rtp_assembler_new(1u << 16, &st);
  uint8_t buf[80];
  unsigned parsed = 0;
  for (unsigned iter = 0; iter < 200000; iter++) {
    const size_t n = rnd() % sizeof(buf);
    for (size_t i = 0; i < n; i++)
      buf[i] = (uint8_t)rnd();
    if (n > 0 && (iter & 1))
      buf[0] = (uint8_t)(0x40 | (buf[0] & 0x3c)); /* valid version, reserved 0 */
    WfRtpHeader h;
    size_t hs = 0;
    if (wf_rtp_header_parse(buf, n, &h, &hs) != WF_OK)
      continue;
    parsed++;
    CHECK(hs <= n);
    if (h.type == WF_RTP_FRAGMENT || h.type == WF_RTP_CONFIG) {
      int r = wf_rtp_assembler_add(a, rnd() & 3, &h, buf + hs, n - hs, NULL, NULL);
      CHECK(r == WF_RTP_INCOMPLETE || r == WF_RTP_COMPLETE || r == WF_RTP_DUPLICATE ||
            r == WF_ERR_CORRUPT || r == WF_ERR_BUFFER_TOO_SMALL);
    } else if (h.type == WF_RTP_EMPTY_RUN) {
      size_t pos = hs;
      for (unsigned i = 0; i < h.count; i++) {
        uint32_t ts;
        const uint8_t *f;
        size_t len;
        CHECK(wf_rtp_run_entry_next(buf, n, &pos, &ts, &f, &len) == WF_OK);
      }
      CHECK(pos == n);
    }
  }
  CHECK(parsed > 1000);
  wf_rtp_assembler_free(a);
}

/* ------------------------------------------------------------ slices */

/* SLICE packets of one coded frame, grouped as a payloader does: whole
 * consecutive slices while they fit max_data. */
typedef struct SPkt {
  WfRtpHeader h;
  const uint8_t *data;
  size_t size;
} SPkt;

static size_t slice_packets(const uint8_t *frame, size_t size, size_t max_data, uint8_t tag,
                            SPkt *pkts, size_t max_pkts)
{
  WfSlice sl[512];
  size_t n = 0, np = 0;
  CHECK_OK(wf_frame_slices(frame, size, sl, 512, &n));
  CHECK(n > 2 && sl[0].sliced);
  for (size_t i = 0; i < n && np < max_pkts;) {
    size_t j = i, bytes = 0;
    uint32_t verts = 0;
    while (j < n && bytes + sl[j].size <= max_data) {
      bytes += sl[j].size;
      verts += sl[j].num_vertices;
      j++;
    }
    CHECK(j > i);
    SPkt *p = &pkts[np++];
    memset(&p->h, 0, sizeof(p->h));
    p->h.type = WF_RTP_SLICE;
    p->h.key = sl[i].type == WF_FRAME_I;
    p->h.config_tag = tag;
    p->h.number = (uint16_t)sl[i].frame_number;
    p->h.index = (uint16_t)sl[i].index;
    p->h.count = (uint16_t)sl[i].count;
    p->h.first_vertex = sl[i].first_vertex;
    p->h.num_vertices = verts;
    p->data = frame + sl[i].offset;
    p->size = bytes;
    i = j;
  }
  return np;
}

static void test_slices(void)
{
  WfSynth *syn = wf_synth_new(WF_PATTERN_CLOTH, 3000, 5, 30.0, NULL);
  CHECK(syn != NULL);
  if (!syn)
    return;
  const WfScene *scene = wf_synth_scene(syn);
  const size_t nf = 3u * scene->num_vertices;
  WfEncoderParams par;
  wf_encoder_params_default(&par);
  par.range_mode = WF_RANGE_FIXED;
  WfEncoder *enc = wf_encoder_new(scene, &par, NULL);
  CHECK_OK(wf_encoder_set_max_slice_bytes(enc, 300));
  size_t bound = wf_encoder_frame_bound(enc), fs[2];
  uint8_t *frames[2] = {malloc(bound), malloc(bound)};
  float *in = malloc(sizeof(float) * nf), *full = malloc(sizeof(float) * nf),
        *part = malloc(sizeof(float) * nf), *prev = malloc(sizeof(float) * nf);
  for (unsigned k = 0; k < 2; k++) {
    wf_synth_frame(syn, k + 1, in);
    CHECK_OK(wf_encoder_encode(enc, in, frames[k], bound, &fs[k], NULL));
  }
  SPkt pk[2][64];
  size_t np[2];
  for (unsigned k = 0; k < 2; k++) {
    np[k] = slice_packets(frames[k], fs[k], 700, 0x5a, pk[k], 64);
    CHECK(np[k] >= 4);
  }
  int st;
  WfRtpSliceAssembler *a = wf_rtp_slices_new(1u << 20, &st);
  CHECK(a && st == WF_OK);
  WfRtpSliceFrame fr;
  const uint8_t *d;
  size_t dn = 0;

  /* in order, one frame, then the next: bit-exact */
  for (unsigned k = 0; k < 2; k++) {
    for (size_t i = 0; i < np[k]; i++) {
      int r = wf_rtp_slices_add(a, 1000 + k, &pk[k][i].h, pk[k][i].data, pk[k][i].size, &fr);
      CHECK_MSG(r == (i + 1 == np[k] ? WF_RTP_COMPLETE : WF_RTP_INCOMPLETE),
                "frame %u packet %zu: %d", k, i, r);
    }
    d = wf_rtp_slices_data(a, &dn);
    CHECK(d && dn == fs[k] && memcmp(d, frames[k], dn) == 0);
    CHECK(fr.received == fr.count && fr.vertices == scene->num_vertices &&
          fr.unit_id == 1000 + k);
    CHECK(!wf_rtp_slices_pending(a, NULL));
    /* a late copy of the completed frame */
    CHECK(wf_rtp_slices_add(a, 1000 + k, &pk[k][0].h, pk[k][0].data, pk[k][0].size, NULL) ==
          WF_RTP_DUPLICATE);
  }

  /* any order with duplicates: still the coded frame */
  for (unsigned round = 0; round < 20; round++) {
    size_t order[64];
    for (size_t i = 0; i < np[1]; i++)
      order[i] = i;
    for (size_t i = np[1] - 1; i > 0; i--) {
      size_t j = rnd() % (i + 1), t = order[i];
      order[i] = order[j];
      order[j] = t;
    }
    int complete = 0;
    for (size_t i = 0; i < np[1]; i++) {
      const SPkt *p = &pk[1][order[i]];
      int r = wf_rtp_slices_add(a, 2000 + round, &p->h, p->data, p->size, NULL);
      CHECK(r == WF_RTP_INCOMPLETE || r == WF_RTP_COMPLETE);
      complete += r == WF_RTP_COMPLETE;
      if (r == WF_RTP_INCOMPLETE && (rnd() & 1))
        CHECK(wf_rtp_slices_add(a, 2000 + round, &p->h, p->data, p->size, NULL) ==
              WF_RTP_DUPLICATE);
    }
    CHECK(complete == 1);
    d = wf_rtp_slices_data(a, &dn);
    CHECK_MSG(d && dn == fs[1] && memcmp(d, frames[1], dn) == 0, "round %u", round);
  }

  /* one packet lost: the others, in index order, decode; the lost range
   * is concealed and every other vertex equals the full decode */
  WfDecoder *dref = wf_decoder_new(scene, NULL), *dpart = wf_decoder_new(scene, NULL);
  CHECK_OK(wf_decoder_decode(dref, frames[0], fs[0], prev, NULL));
  CHECK_OK(wf_decoder_decode(dref, frames[1], fs[1], full, NULL));
  for (size_t lost = 0; lost < np[1]; lost++) {
    wf_decoder_reset(dpart);
    CHECK_OK(wf_decoder_decode(dpart, frames[0], fs[0], part, NULL));
    for (size_t i = np[1]; i-- > 0;) /* backwards: not in order */
      if (i != lost)
        CHECK(wf_rtp_slices_add(a, 3000 + lost, &pk[1][i].h, pk[1][i].data, pk[1][i].size,
                                NULL) == WF_RTP_INCOMPLETE);
    CHECK(wf_rtp_slices_pending(a, &fr) == 1);
    CHECK(wf_rtp_slices_finish(a, &fr) == 1);
    CHECK(wf_rtp_slices_finish(a, NULL) == 0);
    CHECK(fr.vertices == scene->num_vertices - pk[1][lost].h.num_vertices);
    d = wf_rtp_slices_data(a, &dn);
    CHECK(d && dn == fs[1] - pk[1][lost].size);
    WfFrameInfo info;
    CHECK_OK(wf_decoder_decode(dpart, d, dn, part, &info));
    CHECK(info.vertices_concealed == pk[1][lost].h.num_vertices);
    const uint32_t lo = pk[1][lost].h.first_vertex, hi = lo + pk[1][lost].h.num_vertices;
    size_t wrong = 0;
    for (uint32_t v = 0; v < scene->num_vertices; v++)
      for (unsigned c = 0; c < 3; c++) {
        float want = v >= lo && v < hi ? prev[3 * v + c] : full[3 * v + c];
        wrong += part[3 * v + c] != want;
      }
    CHECK_MSG(wrong == 0, "lost packet %zu: %zu samples differ", lost, wrong);
  }

  /* hostile packets: each rejected with nothing changed */
  uint8_t buf[4096];
  const SPkt *p0 = &pk[1][1];
  CHECK(wf_rtp_slices_add(a, 4000, &p0->h, p0->data, p0->size, NULL) == WF_RTP_INCOMPLETE);
  WfRtpHeader bad;
  const struct {
    int field;
    int want;
  } cases[] = {{0, WF_ERR_CORRUPT}, {1, WF_ERR_CORRUPT}, {2, WF_ERR_CORRUPT},
               {3, WF_ERR_CORRUPT}, {4, WF_ERR_CORRUPT}, {5, WF_ERR_CORRUPT},
               {6, WF_ERR_CORRUPT}};
  const SPkt *p2 = &pk[1][2];
  for (unsigned c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
    bad = p2->h;
    switch (cases[c].field) {
    case 0:
      bad.index++;
      break;
    case 1:
      bad.first_vertex++;
      break;
    case 2:
      bad.num_vertices--;
      break;
    case 3:
      bad.key ^= 1u;
      break;
    case 4:
      bad.number++;
      break;
    case 5:
      bad.count++;
      break;
    case 6:
      bad.config_tag ^= 1u;
      break;
    }
    CHECK_MSG(wf_rtp_slices_add(a, 4000, &bad, p2->data, p2->size, NULL) == cases[c].want,
              "case %u", c);
  }
  /* truncated and extended data */
  for (size_t k = 0; k < p2->size; k++)
    CHECK_MSG(wf_rtp_slices_add(a, 4000, &p2->h, p2->data, k, NULL) < 0, "prefix %zu", k);
  memcpy(buf, p2->data, p2->size);
  buf[p2->size] = 0;
  CHECK(wf_rtp_slices_add(a, 4000, &p2->h, buf, p2->size + 1, NULL) == WF_ERR_CORRUPT);
  /* a packet overlapping a stored one (the stored packet's slices plus the
   * next) and one of another frame while this one is in progress */
  bad = p0->h;
  bad.num_vertices += p2->h.num_vertices;
  memcpy(buf, p0->data, p0->size);
  memcpy(buf + p0->size, p2->data, p2->size);
  CHECK(wf_rtp_slices_add(a, 4000, &bad, buf, p0->size + p2->size, NULL) == WF_ERR_CORRUPT);
  CHECK(wf_rtp_slices_add(a, 4001, &p2->h, p2->data, p2->size, NULL) == WF_ERR_BAD_ARG);
  /* none of them changed the frame: only p0's slices are in */
  CHECK(wf_rtp_slices_pending(a, &fr) == 1 &&
        fr.received == (uint32_t)(p2->h.index - p0->h.index) &&
        fr.vertices == p0->h.num_vertices);
  /* an unsliced frame is not a SLICE packet */
  {
    WfRtpHeader u = p2->h;
    u.index = 0;
    u.count = 1;
    u.first_vertex = 0;
    u.num_vertices = 1;
    const uint8_t empty[6] = {0x12, 0, 0, 0, 0, 0};
    CHECK(wf_rtp_slices_add(a, 4000, &u, empty, 6, NULL) < 0);
  }
  CHECK(wf_rtp_slices_add(a, 4000, &p2->h, p2->data, p2->size, NULL) == WF_RTP_INCOMPLETE);
  CHECK(wf_rtp_slices_finish(a, &fr) == 1 && fr.received > 0);
  d = wf_rtp_slices_data(a, &dn);
  CHECK(d && dn == p0->size + p2->size);
  /* max_size bounds a frame's slices */
  WfRtpSliceAssembler *small = wf_rtp_slices_new((uint32_t)p0->size, NULL);
  CHECK(wf_rtp_slices_add(small, 1, &p0->h, p0->data, p0->size, NULL) == WF_RTP_INCOMPLETE);
  CHECK(wf_rtp_slices_add(small, 1, &p2->h, p2->data, p2->size, NULL) ==
        WF_ERR_BUFFER_TOO_SMALL);
  wf_rtp_slices_reset(small);
  CHECK(!wf_rtp_slices_pending(small, NULL) && !wf_rtp_slices_data(small, NULL));
  wf_rtp_slices_free(small);
  CHECK(wf_rtp_slices_new(0, &st) == NULL && st == WF_ERR_BAD_ARG);
  wf_rtp_slices_free(NULL);

  /* bit flips in the slices under a valid header: errors, never a crash */
  for (unsigned it = 0; it < 3000; it++) {
    const SPkt *p = &pk[1][rnd() % np[1]];
    size_t n = p->size;
    memcpy(buf, p->data, n);
    for (unsigned f = 0; f < 1 + it % 5; f++)
      buf[rnd() % n] ^= (uint8_t)(1u << (rnd() % 8));
    int r = wf_rtp_slices_add(a, 5000 + it / 7, &p->h, buf, n, NULL);
    if (r == WF_ERR_BAD_ARG) {
      wf_rtp_slices_finish(a, NULL);
      r = wf_rtp_slices_add(a, 5000 + it / 7, &p->h, buf, n, NULL);
    }
    CHECK(r != WF_ERR_BAD_ARG && r != WF_ERR_NOMEM);
  }
  wf_rtp_slices_free(a);
  wf_decoder_free(dref);
  wf_decoder_free(dpart);
  wf_encoder_free(enc);
  free(frames[0]);
  free(frames[1]);
  free(in);
  free(full);
  free(part);
  free(prev);
  wf_synth_free(syn);
}

/* ------------------------------------------------------------ the receiver */

typedef struct RxEv {
  WfRtpEventType type;
  uint32_t number, lost, rtptime;
  uint64_t ts;
  int key, restart, discont;
} RxEv;

typedef struct RxLog {
  RxEv ev[512];
  unsigned n, frames, configs, need_key;
  int have_last;
  uint32_t last_rtptime;
} RxLog;

static void rx_cb(const WfRtpEvent *ev, void *user)
{
  RxLog *log = user;
  if (ev->type == WF_RTP_EVENT_FRAME) {
    log->frames++;
    /* every frame out is whole and of the config's model, and after the
     * last one unless a new stream starts */
    CHECK(ev->size >= 6 && ev->data != NULL);
    CHECK_MSG(!log->have_last || ev->restart || (int32_t)(ev->rtptime - log->last_rtptime) > 0,
              "frame at %u after one at %u", ev->rtptime, log->last_rtptime);
    log->have_last = 1;
    log->last_rtptime = ev->rtptime;
  }
  if (ev->type == WF_RTP_EVENT_CONFIG)
    log->configs++;
  if (ev->type == WF_RTP_EVENT_NEED_KEY) {
    log->need_key++;
    return;
  }
  if (log->n < 512) {
    RxEv *e = &log->ev[log->n++];
    e->type = ev->type;
    e->number = ev->number;
    e->lost = ev->lost;
    e->rtptime = ev->rtptime;
    e->ts = ev->ts;
    e->key = ev->key;
    e->restart = ev->restart;
    e->discont = ev->discont;
  }
}

/* A coded stream of the small scene: frames[k], I-frame every key_int. */
typedef struct TxStream {
  WfScene *scene;
  uint8_t *rec;
  size_t rec_size;
  uint8_t frame[64][256];
  size_t size[64];
  int key[64];
} TxStream;

static void tx_stream_of(TxStream *tx, unsigned n, uint32_t key_int, WfScene *scene)
{
  memset(tx, 0, sizeof(*tx));
  tx->scene = scene;
  WfEncoderParams params;
  wf_encoder_params_default(&params);
  params.key_int = key_int;
  params.range_mode = WF_RANGE_ADAPTIVE;
  params.range = 2.0f;
  WfEncoder *enc = wf_encoder_new(tx->scene, &params, NULL);
  CHECK(enc != NULL);
  float pos[12];
  for (unsigned k = 0; k < n && k < 64; k++) {
    const float base[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
    for (unsigned i = 0; i < 12; i++)
      pos[i] = base[i] + 0.05f * (float)((k * 7 + i * 3) % 11);
    WfFrameInfo info;
    CHECK_OK(
        wf_encoder_encode(enc, pos, tx->frame[k], sizeof(tx->frame[k]), &tx->size[k], &info));
    tx->key[k] = info.type == WF_FRAME_I;
  }
  wf_encoder_free(enc);
  WfRtpConfig cfg = {WF_PROFILE_PAPER, 30, 1};
  tx->rec_size = wf_rtp_config_size(tx->scene);
  tx->rec = malloc(tx->rec_size);
  CHECK_OK(wf_rtp_config_write(tx->scene, &cfg, tx->rec, tx->rec_size, NULL));
}

static void tx_stream(TxStream *tx, unsigned n, uint32_t key_int)
{
  tx_stream_of(tx, n, key_int, small_scene());
}

static void tx_free(TxStream *tx)
{
  free(tx->rec);
  wf_scene_free(tx->scene);
}

static uint32_t tx_crc(const TxStream *tx)
{
  return wf_scene_checksum(tx->scene);
}

/* Sends frame k as one FRAME packet. */
static int tx_frame(const TxStream *tx, WfRtpReceiver *rx, uint32_t ssrc, unsigned k,
                    uint32_t rtptime, uint64_t ts)
{
  WfRtpHeader h;
  uint8_t buf[512];
  memset(&h, 0, sizeof(h));
  h.type = WF_RTP_FRAME;
  h.key = (uint8_t)tx->key[k];
  h.config_tag = (uint8_t)(tx_crc(tx) & 0xffu);
  h.number = (uint16_t)k;
  size_t n = packet(&h, tx->frame[k], tx->size[k], buf, sizeof(buf));
  return wf_rtp_receiver_packet(rx, ssrc, rtptime, ts, 0, buf, n);
}

static int tx_config(const TxStream *tx, WfRtpReceiver *rx, uint32_t ssrc, uint32_t rtptime)
{
  WfRtpHeader h;
  uint8_t buf[1024];
  memset(&h, 0, sizeof(h));
  h.type = WF_RTP_CONFIG;
  h.crc = tx_crc(tx);
  h.config_tag = (uint8_t)(h.crc & 0xffu);
  h.count = 1;
  h.total = (uint32_t)tx->rec_size;
  size_t n = packet(&h, tx->rec, tx->rec_size, buf, sizeof(buf));
  return wf_rtp_receiver_packet(rx, ssrc, rtptime, WF_RTP_TS_NONE, 0, buf, n);
}

#define FRAME_TICKS 3000u
#define FRAME_NS 33333333u

static unsigned frames_of(const RxLog *log, unsigned from)
{
  unsigned n = 0;
  for (unsigned i = from; i < log->n; i++)
    n += log->ev[i].type == WF_RTP_EVENT_FRAME;
  return n;
}

static void test_receiver_basic(void)
{
  TxStream tx;
  tx_stream(&tx, 20, 10);
  RxLog log = {0};
  int st;
  WfRtpReceiver *rx = wf_rtp_receiver_new(WF_RTP_MAX_UNIT, rx_cb, &log, &st);
  CHECK(rx && st == WF_OK);
  CHECK(wf_rtp_receiver_new(0, rx_cb, &log, &st) == NULL && st == WF_ERR_BAD_ARG);
  /* joining: P-frames before the config are skipped and ask for a key */
  CHECK_OK(tx_frame(&tx, rx, 7, 1, 1000 + FRAME_TICKS, FRAME_NS));
  CHECK(log.frames == 0 && log.need_key == 1);
  CHECK_OK(tx_config(&tx, rx, 7, 1000));
  CHECK(log.configs == 1);
  CHECK_OK(tx_config(&tx, rx, 7, 1000)); /* a repeat: no event */
  CHECK(log.configs == 1);
  /* frames 0..19, 3 and 4 lost, 12 lost */
  for (unsigned k = 0; k < 20; k++) {
    if (k == 3 || k == 4 || k == 12)
      continue;
    CHECK_OK(tx_frame(&tx, rx, 7, k, 1000 + k * FRAME_TICKS, (uint64_t)k * FRAME_NS + 5));
  }
  CHECK(log.frames == 17);
  WfRtpReceiverStats stats;
  wf_rtp_receiver_stats(rx, &stats);
  CHECK(stats.frames == 17 && stats.frames_lost == 3 && stats.bad_packets == 0);
  unsigned seen = 0;
  for (unsigned i = 0; i < log.n; i++) {
    const RxEv *e = &log.ev[i];
    if (e->type != WF_RTP_EVENT_FRAME)
      continue;
    /* the timestamp passes through; the counter tells the loss */
    CHECK(e->ts == (uint64_t)e->number * FRAME_NS + 5);
    CHECK(e->restart == (seen == 0));
    CHECK(e->lost == (e->number == 5 ? 2u : e->number == 13 ? 1u : 0u));
    CHECK(e->discont == (seen == 0 || e->number == 5 || e->number == 13));
    seen++;
  }
  /* duplicates and late frames are not output again */
  CHECK_OK(tx_frame(&tx, rx, 7, 19, 1000 + 19 * FRAME_TICKS, 0));
  CHECK_OK(tx_frame(&tx, rx, 7, 12, 1000 + 12 * FRAME_TICKS, 0));
  wf_rtp_receiver_stats(rx, &stats);
  /* (the repeated config packet was a duplicate too) */
  CHECK_MSG(log.frames == 17 && stats.duplicates == 2 && stats.late == 1,
            "%u frames, %llu duplicates, %llu late", log.frames,
            (unsigned long long)stats.duplicates, (unsigned long long)stats.late);
  /* frames lost at the end: loss notices after the last frame */
  wf_rtp_receiver_lost(rx, 20ull * FRAME_NS, 2ull * FRAME_NS);
  const unsigned before = log.n;
  wf_rtp_receiver_finish(rx);
  CHECK(log.n == before + 1 && log.ev[before].type == WF_RTP_EVENT_LOST);
  CHECK(log.ev[before].lost == 2 && log.ev[before].ts == 20ull * FRAME_NS + 5);
  wf_rtp_receiver_stats(rx, &stats);
  CHECK(stats.frames_lost == 5);
  wf_rtp_receiver_free(rx);
  wf_rtp_receiver_free(NULL);
  tx_free(&tx);
}

/* A sender restart: new timestamps lower or higher by more than the
 * threshold, with a new config and I-frame: followed within one I-frame.
 * One packet with a flipped high timestamp bit costs that packet only. */
static void test_receiver_restart(void)
{
  TxStream tx;
  tx_stream(&tx, 20, 10);
  const uint32_t starts[] = {0x80000000u, 0x80000000u - 5u * 90000u, 0x80000000u + 7u * 90000u,
                             100u};
  for (unsigned way = 0; way < 4; way++) {
    RxLog log = {0};
    WfRtpReceiver *rx = wf_rtp_receiver_new(WF_RTP_MAX_UNIT, rx_cb, &log, NULL);
    const uint32_t t0 = 0x80000000u + 40u * 90000u;
    CHECK_OK(tx_config(&tx, rx, 1, t0));
    for (unsigned k = 0; k < 10; k++)
      CHECK_OK(tx_frame(&tx, rx, 1, k, t0 + k * FRAME_TICKS, k * FRAME_NS));
    CHECK(log.frames == 10);
    /* the restarted sender: its first packets are a config and an I-frame */
    const uint32_t t1 = starts[way];
    const uint32_t ssrc = way == 3 ? 2u : 1u;
    const unsigned mark = log.n;
    CHECK_OK(tx_config(&tx, rx, ssrc, t1));
    for (unsigned k = 0; k < 20; k++)
      CHECK_OK(tx_frame(&tx, rx, ssrc, k, t1 + (k + 1) * FRAME_TICKS, (10 + k) * FRAME_NS));
    WfRtpReceiverStats stats;
    wf_rtp_receiver_stats(rx, &stats);
    /* 0, 1: 40 s and 45 s back; 2: 33 s on; 3: a new SSRC far back */
    CHECK_MSG(stats.restarts == 1, "way %u: %llu restarts", way,
              (unsigned long long)stats.restarts);
    CHECK_MSG(frames_of(&log, mark) == 20, "way %u: %u of 20 frames after the restart", way,
              frames_of(&log, mark));
    for (unsigned i = mark; i < log.n; i++)
      if (log.ev[i].type == WF_RTP_EVENT_FRAME) {
        CHECK(log.ev[i].restart && log.ev[i].number == 0 && log.ev[i].key);
        break;
      }
    wf_rtp_receiver_free(rx);
  }
  /* a flipped bit: one stray packet, no restart */
  {
    RxLog log = {0};
    WfRtpReceiver *rx = wf_rtp_receiver_new(WF_RTP_MAX_UNIT, rx_cb, &log, NULL);
    CHECK_OK(tx_config(&tx, rx, 1, 0));
    for (unsigned k = 0; k < 20; k++) {
      uint32_t t = k * FRAME_TICKS;
      if (k == 5)
        t ^= 0x40000000u;
      CHECK_OK(tx_frame(&tx, rx, 1, k, t, k * FRAME_NS));
    }
    WfRtpReceiverStats stats;
    wf_rtp_receiver_stats(rx, &stats);
    CHECK(log.frames == 19 && stats.restarts == 0 && stats.frames_lost == 1);
    CHECK(stats.bad_packets == 1);
    wf_rtp_receiver_free(rx);
  }
  /* a sender that paused: the timestamps jump, the counter continues */
  {
    RxLog log = {0};
    WfRtpReceiver *rx = wf_rtp_receiver_new(WF_RTP_MAX_UNIT, rx_cb, &log, NULL);
    CHECK_OK(tx_config(&tx, rx, 1, 0));
    for (unsigned k = 0; k < 20; k++) {
      const uint32_t t = k * FRAME_TICKS + (k >= 8 ? 20u * 90000u : 0u);
      CHECK_OK(tx_frame(&tx, rx, 1, k, t, k * FRAME_NS));
    }
    WfRtpReceiverStats stats;
    wf_rtp_receiver_stats(rx, &stats);
    /* frame 8 is held to confirm the jump, then both go out */
    CHECK_MSG(log.frames == 20 && stats.frames_lost == 0, "%u frames, %llu lost", log.frames,
              (unsigned long long)stats.frames_lost);
    CHECK(wf_rtp_receiver_set_restart_ticks(rx, 0) == WF_ERR_BAD_ARG);
    CHECK_OK(wf_rtp_receiver_set_restart_ticks(rx, 90000));
    wf_rtp_receiver_free(rx);
  }
  tx_free(&tx);
}

/* A frame of another model (a flipped checksum bit, or a forged 22-byte
 * packet with the right config tag) is counted and not output; the stream
 * goes on; never an error that stops it. */
static void test_receiver_foreign(void)
{
  TxStream tx;
  tx_stream(&tx, 20, 10);
  RxLog log = {0};
  WfRtpReceiver *rx = wf_rtp_receiver_new(WF_RTP_MAX_UNIT, rx_cb, &log, NULL);
  CHECK_OK(tx_config(&tx, rx, 1, 0));
  for (unsigned k = 0; k < 20; k++) {
    if (k == 4) {
      TxStream bad = tx;
      bad.frame[4][3] ^= 0x10; /* model checksum, low byte */
      CHECK_OK(tx_frame(&bad, rx, 1, 4, k * FRAME_TICKS, k * FRAME_NS));
      continue;
    }
    if (k == 7) {
      /* forged: FRAME header + an 18-byte P-frame-looking body of frame 7 */
      uint8_t forged[22];
      WfRtpHeader h;
      memset(&h, 0, sizeof(h));
      h.type = WF_RTP_FRAME;
      h.config_tag = (uint8_t)(tx_crc(&tx) & 0xffu);
      h.number = 7;
      CHECK_OK(wf_rtp_header_write(&h, forged, sizeof(forged), NULL));
      memcpy(forged + 4, tx.frame[7], 6);
      forged[4 + 3] ^= 0xff;
      forged[4 + 4] ^= 0x5a;
      memset(forged + 10, 0x33, 12);
      CHECK_OK(wf_rtp_receiver_packet(rx, 1, k * FRAME_TICKS, k * FRAME_NS, 0, forged,
                                      sizeof(forged)));
    }
    CHECK_OK(tx_frame(&tx, rx, 1, k, k * FRAME_TICKS, k * FRAME_NS));
  }
  WfRtpReceiverStats stats;
  wf_rtp_receiver_stats(rx, &stats);
  CHECK_MSG(stats.foreign == 2 && log.frames == 19, "%llu foreign, %u frames",
            (unsigned long long)stats.foreign, log.frames);
  /* frame 7 itself came after the forged one (same RTP time): a duplicate
   * of nothing output, so it goes out */
  CHECK(stats.frames_lost == 1);
  wf_rtp_receiver_free(rx);
  tx_free(&tx);
}

/* Another model: the same 4 vertices, other faces (another checksum). */
static WfScene *other_scene(void)
{
  WfScene *s = wf_scene_new();
  const float pos[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  const uint32_t idx[] = {0, 1, 3, 0, 3, 2};
  CHECK_OK(wf_scene_add_node(s, "other", 4, pos, 2, NULL, idx));
  return s;
}

/* A config of another model with the stream's SSRC, forged in the middle
 * of the stream: held, the stream's frames go on (not one foreign or lost);
 * the real model change that follows (its config, then its frames) is
 * taken at the new model's first frame; a new SSRC takes its config at
 * once. */
static void test_receiver_forged_config(void)
{
  TxStream a, b;
  tx_stream(&a, 20, 10);
  tx_stream_of(&b, 20, 10, other_scene());
  CHECK(tx_crc(&a) != tx_crc(&b));
  RxLog log = {0};
  WfRtpReceiver *rx = wf_rtp_receiver_new(WF_RTP_MAX_UNIT, rx_cb, &log, NULL);
  CHECK_OK(tx_config(&a, rx, 1, 0));
  for (unsigned k = 0; k < 20; k++) {
    if (k == 4 || k == 13)
      CHECK_OK(tx_config(&b, rx, 1, k * FRAME_TICKS)); /* forged */
    CHECK_OK(tx_frame(&a, rx, 1, k, k * FRAME_TICKS, k * FRAME_NS));
  }
  WfRtpReceiverStats stats;
  wf_rtp_receiver_stats(rx, &stats);
  CHECK_MSG(log.frames == 20 && log.configs == 1 && stats.foreign == 0 &&
                stats.frames_lost == 0 && stats.configs_held == 1,
            "%u of 20 frames, %u configs, %llu foreign, %llu lost", log.frames, log.configs,
            (unsigned long long)stats.foreign, (unsigned long long)stats.frames_lost);
  /* (the second forged config repeated the one held) */
  /* the sender changes its model: the config, then the new model's frames
   * (a P-frame of it before its I-frame waits for the I-frame) */
  const unsigned mark = log.n;
  CHECK_OK(tx_config(&b, rx, 1, 20 * FRAME_TICKS));
  CHECK(log.configs == 1);
  CHECK_OK(tx_frame(&b, rx, 1, 1, 20 * FRAME_TICKS, 20 * FRAME_NS));
  CHECK(log.configs == 2 && log.frames == 20);
  for (unsigned k = 0; k < 10; k++)
    CHECK_OK(tx_frame(&b, rx, 1, k, (21 + k) * FRAME_TICKS, (21 + k) * FRAME_NS));
  CHECK_MSG(frames_of(&log, mark) == 10, "%u of 10 frames of the new model",
            frames_of(&log, mark));
  for (unsigned i = mark; i < log.n; i++)
    if (log.ev[i].type == WF_RTP_EVENT_FRAME) {
      CHECK(log.ev[i].restart && log.ev[i].key && log.ev[i].number == 0);
      break;
    }
  /* frames of the old model are not decoded now */
  wf_rtp_receiver_stats(rx, &stats);
  const uint64_t refused = stats.foreign + stats.skipped;
  CHECK_OK(tx_frame(&a, rx, 1, 11, 31 * FRAME_TICKS, 31 * FRAME_NS));
  wf_rtp_receiver_stats(rx, &stats);
  CHECK(stats.foreign + stats.skipped == refused + 1 && log.frames == 30);
  /* a restart (new SSRC) with the other model: taken at once */
  CHECK_OK(tx_config(&a, rx, 2, 5000000));
  CHECK_OK(tx_frame(&a, rx, 2, 0, 5000000 + FRAME_TICKS, 40 * FRAME_NS));
  CHECK(log.configs == 3 && log.frames == 31);
  wf_rtp_receiver_stats(rx, &stats);
  CHECK(stats.restarts == 1 && stats.configs_held == 1);
  wf_rtp_receiver_free(rx);
  tx_free(&a);
  tx_free(&b);
}

/* An EMPTY_RUN packet of count empty frames numbered from number, entry i
 * step * i ticks after the packet. */
static size_t run_pkt(const uint8_t *empty, size_t len, uint32_t tag, uint32_t number,
                      uint32_t count, uint32_t step, uint8_t *buf, size_t cap)
{
  WfRtpHeader h;
  memset(&h, 0, sizeof(h));
  h.type = WF_RTP_EMPTY_RUN;
  h.config_tag = (uint8_t)tag;
  h.number = (uint16_t)number;
  h.count = (uint16_t)count;
  size_t n = 0, w = 0;
  CHECK_OK(wf_rtp_header_write(&h, buf, cap, &n));
  uint8_t f[64];
  memcpy(f, empty, len);
  for (uint32_t i = 0; i < count; i++) {
    f[1] = (uint8_t)(number + i);
    f[2] = (uint8_t)((number + i) >> 8);
    CHECK_OK(wf_rtp_run_entry_write(step * i, f, len, buf + n, cap - n, &w));
    n += w;
  }
  return n;
}

/* Forged empty runs: one of more entries than the limit (before: each one
 * out, and the stream's frames after them refused as late) and one whose
 * last entry is 2^30 ticks on (before: every later frame late) are refused
 * whole; a run within the limit goes out. */
static void test_receiver_runs(void)
{
  TxStream tx;
  tx_stream(&tx, 20, 10);
  /* an empty frame of the model: the same positions twice */
  uint8_t empty[64];
  size_t elen = 0;
  {
    WfEncoderParams params;
    wf_encoder_params_default(&params);
    params.range_mode = WF_RANGE_ADAPTIVE;
    params.range = 2.0f;
    WfEncoder *enc = wf_encoder_new(tx.scene, &params, NULL);
    const float pos[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
    uint8_t tmp[256];
    size_t n;
    WfFrameInfo info;
    CHECK_OK(wf_encoder_encode(enc, pos, tmp, sizeof(tmp), &n, &info));
    CHECK_OK(wf_encoder_encode(enc, pos, empty, sizeof(empty), &elen, &info));
    CHECK(info.type == WF_FRAME_EMPTY && elen <= 16);
    wf_encoder_free(enc);
  }
  const uint32_t tag = tx_crc(&tx) & 0xffu;
  static uint8_t buf[4096];
  size_t n;
  RxLog log = {0};
  WfRtpReceiver *rx = wf_rtp_receiver_new(WF_RTP_MAX_UNIT, rx_cb, &log, NULL);
  CHECK(wf_rtp_receiver_set_max_run(rx, 0) == WF_ERR_BAD_ARG);
  CHECK(wf_rtp_receiver_set_max_run(rx, 65536) == WF_ERR_BAD_ARG);
  CHECK_OK(tx_config(&tx, rx, 1, 0));
  for (unsigned k = 0; k < 20; k++) {
    if (k == 10) {
      /* 80 entries (> WF_RTP_MAX_RUN_DEFAULT), one frame apart */
      n = run_pkt(empty, elen, tag, 10, 80, FRAME_TICKS, buf, sizeof(buf));
      CHECK(wf_rtp_receiver_packet(rx, 1, k * FRAME_TICKS, k * FRAME_NS, 0, buf, n) ==
            WF_ERR_CORRUPT);
    }
    if (k == 15) {
      /* two entries, the second 2^30 ticks on */
      n = run_pkt(empty, elen, tag, 15, 2, 1u << 30, buf, sizeof(buf));
      CHECK(wf_rtp_receiver_packet(rx, 1, k * FRAME_TICKS, k * FRAME_NS, 0, buf, n) ==
            WF_ERR_CORRUPT);
    }
    CHECK_OK(tx_frame(&tx, rx, 1, k, k * FRAME_TICKS, k * FRAME_NS));
  }
  WfRtpReceiverStats stats;
  wf_rtp_receiver_stats(rx, &stats);
  CHECK_MSG(log.frames == 20 && stats.runs_refused == 2 && stats.bad_packets == 2 &&
                stats.late == 0 && stats.frames_lost == 0,
            "%u of 20 frames, %llu runs refused, %llu late", log.frames,
            (unsigned long long)stats.runs_refused, (unsigned long long)stats.late);
  /* a run of 3 within the limit: 3 frames out, one frame apart */
  n = run_pkt(empty, elen, tag, 20, 3, FRAME_TICKS, buf, sizeof(buf));
  CHECK_OK(wf_rtp_receiver_packet(rx, 1, 20 * FRAME_TICKS, 20 * FRAME_NS, 0, buf, n));
  CHECK(log.frames == 23);
  CHECK(log.ev[log.n - 1].rtptime == 22 * FRAME_TICKS &&
        log.ev[log.n - 1].ts ==
            20ull * FRAME_NS + 2ull * FRAME_TICKS * 1000000000u / WF_RTP_CLOCK_RATE);
  /* a lower limit refuses it; the limit itself passes */
  CHECK_OK(wf_rtp_receiver_set_max_run(rx, 2));
  n = run_pkt(empty, elen, tag, 23, 3, FRAME_TICKS, buf, sizeof(buf));
  CHECK(wf_rtp_receiver_packet(rx, 1, 23 * FRAME_TICKS, 23 * FRAME_NS, 0, buf, n) ==
        WF_ERR_CORRUPT);
  n = run_pkt(empty, elen, tag, 23, 2, FRAME_TICKS, buf, sizeof(buf));
  CHECK_OK(wf_rtp_receiver_packet(rx, 1, 23 * FRAME_TICKS, 23 * FRAME_NS, 0, buf, n));
  wf_rtp_receiver_stats(rx, &stats);
  CHECK(log.frames == 25 && stats.runs_refused == 3 && stats.frames_lost == 0);
  wf_rtp_receiver_free(rx);
  /* at 1 frame/s a run of 5 reaches 4 s on (past the 3 s restart
   * threshold): its entries' frame intervals allow it */
  {
    RxLog slow = {0};
    WfRtpConfig cfg = {WF_PROFILE_PAPER, 1, 1};
    uint8_t rec[1024];
    size_t rn = wf_rtp_config_size(tx.scene);
    CHECK(rn <= sizeof(rec));
    CHECK_OK(wf_rtp_config_write(tx.scene, &cfg, rec, rn, NULL));
    rx = wf_rtp_receiver_new(WF_RTP_MAX_UNIT, rx_cb, &slow, NULL);
    CHECK_OK(wf_rtp_receiver_set_config(rx, rec, rn, tx_crc(&tx), 1));
    CHECK_OK(tx_frame(&tx, rx, 1, 0, 0, 0));
    n = run_pkt(empty, elen, tag, 1, 5, 90000, buf, sizeof(buf));
    CHECK_OK(wf_rtp_receiver_packet(rx, 1, 90000, 1000000000u, 0, buf, n));
    /* but not 10 s on */
    n = run_pkt(empty, elen, tag, 6, 2, 10 * 90000, buf, sizeof(buf));
    CHECK(wf_rtp_receiver_packet(rx, 1, 3 * 90000, 3000000000u, 0, buf, n) == WF_ERR_CORRUPT);
    wf_rtp_receiver_stats(rx, &stats);
    CHECK_MSG(slow.frames == 6 && stats.runs_refused == 1, "%u of 6 frames", slow.frames);
    wf_rtp_receiver_free(rx);
  }
  tx_free(&tx);
}

/* A sliced frame cut short, then the whole frame under the same timestamp
 * (or a forgery of one): one frame goes out at that time, never a second
 * one when the slices end. */
static void test_receiver_order(void)
{
  WfSynth *syn = wf_synth_new(WF_PATTERN_CLOTH, 3000, 5, 30.0, NULL);
  CHECK(syn != NULL);
  if (!syn)
    return;
  const WfScene *scene = wf_synth_scene(syn);
  const uint32_t crc = wf_scene_checksum(scene);
  WfEncoderParams par;
  wf_encoder_params_default(&par);
  par.range_mode = WF_RANGE_FIXED;
  WfEncoder *enc = wf_encoder_new(scene, &par, NULL);
  CHECK_OK(wf_encoder_set_max_slice_bytes(enc, 300));
  const size_t bound = wf_encoder_frame_bound(enc);
  uint8_t *frame = malloc(bound), *buf = malloc(bound + 64);
  float *in = malloc(sizeof(float) * 3u * scene->num_vertices);
  size_t fs = 0;
  wf_synth_frame(syn, 1, in);
  CHECK_OK(wf_encoder_encode(enc, in, frame, bound, &fs, NULL));
  SPkt pk[64];
  const size_t np = slice_packets(frame, fs, 700, (uint8_t)(crc & 0xffu), pk, 64);
  CHECK(np >= 4);

  WfRtpConfig cfg = {WF_PROFILE_PAPER, 30, 1};
  const size_t rn = wf_rtp_config_size(scene);
  uint8_t *rec = malloc(rn);
  CHECK_OK(wf_rtp_config_write(scene, &cfg, rec, rn, NULL));
  for (int whole_first = 0; whole_first < 2; whole_first++) {
    RxLog log = {0};
    WfRtpReceiver *rx = wf_rtp_receiver_new(WF_RTP_MAX_UNIT, rx_cb, &log, NULL);
    CHECK_OK(wf_rtp_receiver_set_config(rx, rec, rn, crc, 1));
    WfRtpHeader h = pk[0].h;
    h.type = WF_RTP_FRAME;
    h.index = h.count = 0;
    h.first_vertex = h.num_vertices = 0;
    const size_t n = packet(&h, frame, fs, buf, bound + 64);
    if (whole_first)
      CHECK_OK(wf_rtp_receiver_packet(rx, 1, 9000, FRAME_NS, 0, buf, n));
    for (size_t i = 0; i + 1 < np; i++) {
      size_t m = packet(&pk[i].h, pk[i].data, pk[i].size, buf + n, 64 + bound - n);
      wf_rtp_receiver_packet(rx, 1, 9000, FRAME_NS, 0, buf + n, m);
    }
    if (!whole_first)
      CHECK_OK(wf_rtp_receiver_packet(rx, 1, 9000, FRAME_NS, 0, buf, n));
    wf_rtp_receiver_finish(rx);
    WfRtpReceiverStats st;
    wf_rtp_receiver_stats(rx, &st);
    CHECK_MSG(log.frames == 1 && st.frames == 1 && st.partial_frames == 0 &&
                  st.duplicates >= 1,
              "whole frame %s: %u frames out, %llu partial, %llu duplicates",
              whole_first ? "first" : "last", log.frames,
              (unsigned long long)st.partial_frames, (unsigned long long)st.duplicates);
    wf_rtp_receiver_free(rx);
  }
  free(rec);
  free(in);
  free(buf);
  free(frame);
  wf_encoder_free(enc);
  wf_synth_free(syn);
}

int main(void)
{
  test_headers();
  test_pieces();
  test_runs();
  test_config();
  test_assembler();
  test_garbage();
  test_slices();
  test_receiver_basic();
  test_receiver_restart();
  test_receiver_foreign();
  test_receiver_forged_config();
  test_receiver_runs();
  test_receiver_order();
  return WFTEST_RESULT();
}
