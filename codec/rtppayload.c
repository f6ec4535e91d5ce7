/*
 * RTP payload format (docs/rtp-payload.md): payload headers, the split of a
 * unit into pieces, empty-run entries, the config record and reassembly.
 * No RTP fixed header and no GStreamer here: rtpwfpay/rtpwfdepay add those.
 */
#include "wireframe.h"
#include "bytes.h"

#include <stdlib.h>
#include <string.h>

#define TYPE_MAX WF_RTP_CONFIG
/* Config records: version 2 is written; version 1 (which also carried the
 * encoder's range mode and levels, informative only) is still read. */
#define CONFIG_RECORD_VERSION 2u
#define CONFIG_RECORD_V1 1u
#define CONFIG_RECORD_V1_HEADER 16u

/* Network byte order (docs/rtp-payload.md), from bytes.h. */
#define put_u16 wf_put_be16
#define put_u32 wf_put_be32
#define get_u16 wf_get_be16
#define get_u32 wf_get_be32

size_t wf_rtp_header_size(WfRtpType type)
{
  switch (type) {
  case WF_RTP_FRAME:
    return WF_RTP_FRAME_HEADER;
  case WF_RTP_FRAGMENT:
    return WF_RTP_FRAGMENT_HEADER;
  case WF_RTP_SLICE:
    return WF_RTP_SLICE_HEADER;
  case WF_RTP_EMPTY_RUN:
    return WF_RTP_RUN_HEADER;
  case WF_RTP_CONFIG:
    return WF_RTP_CONFIG_HEADER;
  }
  return 0;
}

/* ------------------------------------------------------------- pieces */

int wf_rtp_piece_count(size_t total, size_t max_piece, uint32_t *count)
{
  if (!count || total == 0 || total > WF_RTP_MAX_UNIT || max_piece == 0)
    return WF_ERR_BAD_ARG;
  size_t n = total / max_piece + (total % max_piece != 0);
  if (n > WF_RTP_MAX_PIECES)
    return WF_ERR_BAD_ARG;
  *count = (uint32_t)n;
  return WF_OK;
}

int wf_rtp_piece_range(uint32_t total, uint32_t count, uint32_t index, uint32_t *offset,
                       uint32_t *length)
{
  if (total == 0 || total > WF_RTP_MAX_UNIT || count == 0 || count > WF_RTP_MAX_PIECES ||
      index >= count)
    return WF_ERR_CORRUPT;
  const uint64_t piece = ((uint64_t)total + count - 1u) / count;
  const uint64_t start = piece * index;
  /* with count = ceil(total / max) the last piece is never empty, but a
   * hostile count can make it so (total 5 in 4 pieces of 2) */
  if (piece * (count - 1u) >= total)
    return WF_ERR_CORRUPT;
  const uint64_t end = index + 1u == count ? total : start + piece;
  if (offset)
    *offset = (uint32_t)start;
  if (length)
    *length = (uint32_t)(end - start);
  return WF_OK;
}

/* ------------------------------------------------------------- headers */

/* The checks common to the writer and the parser. */
static int header_valid(const WfRtpHeader *h)
{
  if ((unsigned)h->type > TYPE_MAX || h->key > 1u)
    return 0;
  switch (h->type) {
  case WF_RTP_FRAME:
    return 1;
  case WF_RTP_FRAGMENT:
    return h->count >= 2u &&
           wf_rtp_piece_range(h->total, h->count, h->index, NULL, NULL) == WF_OK;
  case WF_RTP_SLICE:
    return h->count >= 1u && h->index < h->count && h->num_vertices >= 1u &&
           h->first_vertex < WF_MAX_VERTICES &&
           h->num_vertices <= WF_MAX_VERTICES - h->first_vertex;
  case WF_RTP_EMPTY_RUN:
    return h->key == 0 && h->count >= 1u;
  case WF_RTP_CONFIG:
    return h->key == 0 && h->number == 0 && h->config_tag == (h->crc & 0xffu) &&
           wf_rtp_piece_range(h->total, h->count, h->index, NULL, NULL) == WF_OK;
  }
  return 0;
}

int wf_rtp_header_write(const WfRtpHeader *h, uint8_t *out, size_t capacity, size_t *written)
{
  if (!h || !out || !header_valid(h))
    return WF_ERR_BAD_ARG;
  const size_t n = wf_rtp_header_size(h->type);
  if (capacity < n)
    return WF_ERR_BUFFER_TOO_SMALL;
  out[0] = (uint8_t)((WF_RTP_VERSION << 6) | ((unsigned)h->type << 3) | (h->key << 2));
  out[1] = h->config_tag;
  put_u16(out + 2, h->number);
  switch (h->type) {
  case WF_RTP_FRAME:
    break;
  case WF_RTP_FRAGMENT:
    put_u16(out + 4, h->index);
    put_u16(out + 6, h->count);
    put_u32(out + 8, h->total);
    break;
  case WF_RTP_SLICE:
    put_u16(out + 4, h->index);
    put_u16(out + 6, h->count);
    put_u32(out + 8, h->first_vertex);
    put_u32(out + 12, h->num_vertices);
    break;
  case WF_RTP_EMPTY_RUN:
    put_u16(out + 4, h->count);
    break;
  case WF_RTP_CONFIG:
    put_u16(out + 4, h->index);
    put_u16(out + 6, h->count);
    put_u32(out + 8, h->total);
    put_u32(out + 12, h->crc);
    break;
  }
  if (written)
    *written = n;
  return WF_OK;
}

/* Walks every entry of an EMPTY_RUN payload: exactly count entries, offsets
 * from 0 strictly increasing, non-empty frames, no trailing bytes. */
static int run_valid(const uint8_t *p, size_t size, uint32_t count)
{
  size_t pos = WF_RTP_RUN_HEADER;
  uint32_t prev = 0;
  for (uint32_t i = 0; i < count; i++) {
    uint32_t ts;
    const uint8_t *frame;
    size_t len;
    if (wf_rtp_run_entry_next(p, size, &pos, &ts, &frame, &len) != WF_OK)
      return 0;
    if (i == 0 ? ts != 0 : ts <= prev)
      return 0;
    prev = ts;
  }
  return pos == size;
}

int wf_rtp_header_parse(const uint8_t *p, size_t size, WfRtpHeader *h, size_t *header_size)
{
  if (!p || !h)
    return WF_ERR_BAD_ARG;
  memset(h, 0, sizeof(*h));
  if (size < 1)
    return WF_ERR_CORRUPT;
  if ((p[0] >> 6) != WF_RTP_VERSION)
    return WF_ERR_VERSION;
  const unsigned type = (p[0] >> 3) & 7u;
  if (type > TYPE_MAX || (p[0] & 3u) != 0)
    return WF_ERR_CORRUPT;
  const size_t n = wf_rtp_header_size((WfRtpType)type);
  if (size < n)
    return WF_ERR_CORRUPT;
  h->type = (WfRtpType)type;
  h->key = (p[0] >> 2) & 1u;
  h->config_tag = p[1];
  h->number = (uint16_t)get_u16(p + 2);
  switch (h->type) {
  case WF_RTP_FRAME:
    break;
  case WF_RTP_FRAGMENT:
    h->index = (uint16_t)get_u16(p + 4);
    h->count = (uint16_t)get_u16(p + 6);
    h->total = get_u32(p + 8);
    break;
  case WF_RTP_SLICE:
    h->index = (uint16_t)get_u16(p + 4);
    h->count = (uint16_t)get_u16(p + 6);
    h->first_vertex = get_u32(p + 8);
    h->num_vertices = get_u32(p + 12);
    break;
  case WF_RTP_EMPTY_RUN:
    h->count = (uint16_t)get_u16(p + 4);
    break;
  case WF_RTP_CONFIG:
    h->index = (uint16_t)get_u16(p + 4);
    h->count = (uint16_t)get_u16(p + 6);
    h->total = get_u32(p + 8);
    h->crc = get_u32(p + 12);
    break;
  }
  if (!header_valid(h))
    return WF_ERR_CORRUPT;
  const size_t data = size - n;
  switch (h->type) {
  case WF_RTP_FRAME:
  case WF_RTP_SLICE:
    if (data == 0)
      return WF_ERR_CORRUPT;
    break;
  case WF_RTP_FRAGMENT:
  case WF_RTP_CONFIG: {
    uint32_t len = 0;
    wf_rtp_piece_range(h->total, h->count, h->index, NULL, &len);
    if (data != len)
      return WF_ERR_CORRUPT;
    break;
  }
  case WF_RTP_EMPTY_RUN:
    if (!run_valid(p, size, h->count))
      return WF_ERR_CORRUPT;
    break;
  }
  if (header_size)
    *header_size = n;
  return WF_OK;
}

/* ----------------------------------------------------------- empty runs */

int wf_rtp_run_entry_write(uint32_t ts_offset, const uint8_t *frame, size_t frame_size,
                           uint8_t *out, size_t capacity, size_t *written)
{
  if (!frame || !out || frame_size == 0 || frame_size > 0xffffu)
    return WF_ERR_BAD_ARG;
  if (capacity < WF_RTP_RUN_ENTRY_HEADER + frame_size)
    return WF_ERR_BUFFER_TOO_SMALL;
  put_u32(out, ts_offset);
  put_u16(out + 4, (uint32_t)frame_size);
  memcpy(out + WF_RTP_RUN_ENTRY_HEADER, frame, frame_size);
  if (written)
    *written = WF_RTP_RUN_ENTRY_HEADER + frame_size;
  return WF_OK;
}

int wf_rtp_run_entry_next(const uint8_t *payload, size_t size, size_t *pos,
                          uint32_t *ts_offset, const uint8_t **frame, size_t *frame_size)
{
  if (!payload || !pos || !ts_offset || !frame || !frame_size)
    return WF_ERR_BAD_ARG;
  if (*pos > size || size - *pos < WF_RTP_RUN_ENTRY_HEADER)
    return WF_ERR_CORRUPT;
  const uint8_t *p = payload + *pos;
  const size_t len = get_u16(p + 4);
  if (len == 0 || size - *pos - WF_RTP_RUN_ENTRY_HEADER < len)
    return WF_ERR_CORRUPT;
  *ts_offset = get_u32(p);
  *frame = p + WF_RTP_RUN_ENTRY_HEADER;
  *frame_size = len;
  *pos += WF_RTP_RUN_ENTRY_HEADER + len;
  return WF_OK;
}

/* -------------------------------------------------------- config record */

size_t wf_rtp_config_size(const WfScene *scene)
{
  const size_t m = scene ? wf_scene_serialized_size(scene) : 0;
  return m ? WF_RTP_CONFIG_RECORD_HEADER + m : 0;
}

static int config_valid(const WfRtpConfig *cfg)
{
  return (unsigned)cfg->profile <= (unsigned)WF_PROFILE_SEGMENT && cfg->fps_n >= 1u &&
         cfg->fps_n <= 0x7fffffffu && cfg->fps_d >= 1u && cfg->fps_d <= 0x7fffffffu;
}

int wf_rtp_config_write(const WfScene *scene, const WfRtpConfig *cfg, uint8_t *out,
                        size_t capacity, size_t *written)
{
  if (!scene || !cfg || !out || !config_valid(cfg))
    return WF_ERR_BAD_ARG;
  const size_t n = wf_rtp_config_size(scene);
  if (n == 0)
    return WF_ERR_BAD_ARG;
  if (capacity < n)
    return WF_ERR_BUFFER_TOO_SMALL;
  out[0] = CONFIG_RECORD_VERSION;
  out[1] = (uint8_t)cfg->profile;
  out[2] = 0;
  out[3] = 0;
  put_u32(out + 4, cfg->fps_n);
  put_u32(out + 8, cfg->fps_d);
  size_t m = 0;
  int st = wf_scene_serialize(scene, out + WF_RTP_CONFIG_RECORD_HEADER,
                              capacity - WF_RTP_CONFIG_RECORD_HEADER, &m);
  if (st)
    return st;
  if (written)
    *written = WF_RTP_CONFIG_RECORD_HEADER + m;
  return WF_OK;
}

int wf_rtp_config_parse(const uint8_t *data, size_t size, WfRtpConfig *cfg, WfScene **scene)
{
  if (!data || !cfg || !scene)
    return WF_ERR_BAD_ARG;
  *scene = NULL;
  if (size < 1)
    return WF_ERR_CORRUPT;
  if (data[0] != CONFIG_RECORD_VERSION && data[0] != CONFIG_RECORD_V1)
    return WF_ERR_VERSION;
  const int v1 = data[0] == CONFIG_RECORD_V1;
  const size_t fixed = v1 ? CONFIG_RECORD_V1_HEADER : WF_RTP_CONFIG_RECORD_HEADER;
  if (size < fixed)
    return WF_ERR_CORRUPT;
  /* version 1 predates the segment mode */
  if (data[1] > (unsigned)(v1 ? WF_PROFILE_LOWDELAY : WF_PROFILE_SEGMENT))
    return WF_ERR_VERSION;
  WfRtpConfig c;
  c.profile = (WfProfile)data[1];
  if (v1) {
    /* range mode and levels: checked as version 1 did, then dropped */
    const uint32_t levels = get_u32(data + 4);
    if (data[2] > (unsigned)WF_RANGE_ADAPTIVE || data[3] != 0 || levels < WF_LEVELS_MIN ||
        levels > WF_LEVELS_MAX)
      return WF_ERR_CORRUPT;
    c.fps_n = get_u32(data + 8);
    c.fps_d = get_u32(data + 12);
  } else {
    if (data[2] != 0 || data[3] != 0)
      return WF_ERR_CORRUPT;
    c.fps_n = get_u32(data + 4);
    c.fps_d = get_u32(data + 8);
  }
  if (!config_valid(&c))
    return WF_ERR_CORRUPT;
  int st = wf_scene_parse(data + fixed, size - fixed, scene);
  if (st)
    return st;
  *cfg = c;
  return WF_OK;
}

/* ----------------------------------------------------------- reassembly */

struct WfRtpAssembler {
  uint32_t max_size;
  uint8_t *buf;
  size_t cap;
  int active; /* a unit is in progress */
  WfRtpUnit unit;
  int done; /* done_* describe the last completed unit */
  uint32_t done_id;
  WfRtpHeader done_header;
  int data_valid; /* buf holds the unit completed by the last add */
  size_t data_size;
  uint8_t seen[(WF_RTP_MAX_PIECES + 7u) / 8u];
};

WfRtpAssembler *wf_rtp_assembler_new(uint32_t max_size, int *status)
{
  if (max_size == 0 || max_size > WF_RTP_MAX_UNIT) {
    if (status)
      *status = WF_ERR_BAD_ARG;
    return NULL;
  }
  WfRtpAssembler *a = calloc(1, sizeof(*a));
  if (!a) {
    if (status)
      *status = WF_ERR_NOMEM;
    return NULL;
  }
  a->max_size = max_size;
  if (status)
    *status = WF_OK;
  return a;
}

void wf_rtp_assembler_free(WfRtpAssembler *a)
{
  if (!a)
    return;
  free(a->buf);
  free(a);
}

void wf_rtp_assembler_reset(WfRtpAssembler *a)
{
  if (!a)
    return;
  a->active = 0;
  a->done = 0;
  a->data_valid = 0;
}

/* Two packets belong to the same unit when everything but the index agrees. */
static int same_unit(const WfRtpHeader *a, const WfRtpHeader *b)
{
  return a->type == b->type && a->key == b->key && a->config_tag == b->config_tag &&
         a->number == b->number && a->count == b->count && a->total == b->total &&
         a->crc == b->crc;
}

int wf_rtp_assembler_drop(WfRtpAssembler *a, WfRtpUnit *unit)
{
  if (!a || !a->active)
    return 0;
  if (unit)
    *unit = a->unit;
  a->active = 0;
  return 1;
}

int wf_rtp_assembler_pending(const WfRtpAssembler *a, WfRtpUnit *unit)
{
  if (!a || !a->active)
    return 0;
  if (unit)
    *unit = a->unit;
  return 1;
}

const uint8_t *wf_rtp_assembler_data(const WfRtpAssembler *a, size_t *size)
{
  if (!a || !a->data_valid)
    return NULL;
  if (size)
    *size = a->data_size;
  return a->buf;
}

int wf_rtp_assembler_add(WfRtpAssembler *a, uint32_t unit_id, const WfRtpHeader *h,
                         const uint8_t *data, size_t size, WfRtpUnit *dropped,
                         int *has_dropped)
{
  if (has_dropped)
    *has_dropped = 0;
  if (!a || !h || !data || (h->type != WF_RTP_FRAGMENT && h->type != WF_RTP_CONFIG))
    return WF_ERR_BAD_ARG;
  uint32_t offset, length;
  if (wf_rtp_piece_range(h->total, h->count, h->index, &offset, &length) || size != length)
    return WF_ERR_CORRUPT;
  a->data_valid = 0;

  if (a->done && a->done_id == unit_id && same_unit(&a->done_header, h))
    return WF_RTP_DUPLICATE;
  if (a->active && a->unit.unit_id == unit_id) {
    if (!same_unit(&a->unit.header, h))
      return WF_ERR_CORRUPT;
    if (a->seen[h->index >> 3] & (1u << (h->index & 7u)))
      return WF_RTP_DUPLICATE;
  } else {
    if (h->total > a->max_size)
      return WF_ERR_BUFFER_TOO_SMALL;
    if (a->cap < h->total) {
      uint8_t *nb = realloc(a->buf, h->total);
      if (!nb)
        return WF_ERR_NOMEM;
      a->buf = nb;
      a->cap = h->total;
    }
    if (a->active) {
      if (dropped)
        *dropped = a->unit;
      if (has_dropped)
        *has_dropped = 1;
    }
    a->active = 1;
    a->unit.unit_id = unit_id;
    a->unit.header = *h;
    a->unit.header.index = 0;
    a->unit.received = 0;
    memset(a->seen, 0, (h->count + 7u) / 8u);
  }
  memcpy(a->buf + offset, data, length);
  a->seen[h->index >> 3] |= (uint8_t)(1u << (h->index & 7u));
  if (++a->unit.received < h->count)
    return WF_RTP_INCOMPLETE;
  a->active = 0;
  a->done = 1;
  a->done_id = unit_id;
  a->done_header = a->unit.header;
  a->data_valid = 1;
  a->data_size = h->total;
  return WF_RTP_COMPLETE;
}

/* ------------------------------------------------------ slice reassembly */

/* Where the slices of one packet are kept: entry[i] describes the packet
 * whose first slice has index i (nslices 0: no packet starts there). */
typedef struct SliceEntry {
  uint32_t offset, size; /* bytes in buf */
  uint32_t nslices;
  uint32_t gen; /* the frame it belongs to (a->gen) */
} SliceEntry;

struct WfRtpSliceAssembler {
  uint32_t max_size;
  uint8_t *buf; /* packet data in arrival order */
  size_t cap, used;
  uint8_t *out; /* the frame in index order, when arrival was not */
  size_t out_cap;
  SliceEntry *entry; /* count entries */
  size_t entry_cap;
  uint8_t *seen; /* a bit per slice index */
  size_t seen_cap;
  uint32_t gen;     /* counts frames, to tell stale entries */
  WfSlice *scratch; /* slices of one packet or of the finished frame */
  size_t scratch_cap;
  int active;
  WfRtpSliceFrame frame;
  uint32_t next_index; /* in_order: the index the next in-order packet has */
  int in_order;
  int done; /* done_id: the frame completed or ended last */
  uint32_t done_id;
  const uint8_t *data; /* the output of the last add/finish, or NULL */
  size_t data_size;
};

WfRtpSliceAssembler *wf_rtp_slices_new(uint32_t max_size, int *status)
{
  if (max_size == 0 || max_size > WF_RTP_MAX_UNIT) {
    if (status)
      *status = WF_ERR_BAD_ARG;
    return NULL;
  }
  WfRtpSliceAssembler *a = calloc(1, sizeof(*a));
  if (!a) {
    if (status)
      *status = WF_ERR_NOMEM;
    return NULL;
  }
  a->max_size = max_size;
  if (status)
    *status = WF_OK;
  return a;
}

void wf_rtp_slices_free(WfRtpSliceAssembler *a)
{
  if (!a)
    return;
  free(a->buf);
  free(a->out);
  free(a->entry);
  free(a->seen);
  free(a->scratch);
  free(a);
}

void wf_rtp_slices_reset(WfRtpSliceAssembler *a)
{
  if (!a)
    return;
  a->active = 0;
  a->done = 0;
  a->data = NULL;
}

/* Grows *p (of *cap elements of size elem) to at least n elements. */
static int grow(void **p, size_t *cap, size_t n, size_t elem)
{
  if (*cap >= n)
    return WF_OK;
  void *q = realloc(*p, n * elem);
  if (!q)
    return WF_ERR_NOMEM;
  *p = q;
  *cap = n;
  return WF_OK;
}

/* Parses the slices of one packet into a->scratch and checks them against
 * the packet header; *n gets how many, *vertices what they cover. */
static int packet_slices(WfRtpSliceAssembler *a, const WfRtpHeader *h, const uint8_t *data,
                         size_t size, size_t *n, uint32_t *vertices)
{
  /* a slice is more than its header: this bounds the count */
  const size_t most = size / (WF_SLICE_HEADER_SIZE + 1u) + 1u;
  int st = grow((void **)&a->scratch, &a->scratch_cap, most, sizeof(WfSlice));
  if (st)
    return st;
  st = wf_frame_slices(data, size, a->scratch, a->scratch_cap, n);
  if (st == WF_ERR_BUFFER_TOO_SMALL)
    return WF_ERR_CORRUPT;
  if (st)
    return st;
  const WfSlice *s = a->scratch;
  if (*n == 0 || !s[0].sliced || s[0].count != h->count ||
      (s[0].frame_number & 0xffffu) != h->number ||
      (s[0].type == WF_FRAME_I) != (h->key != 0) || s[0].first_vertex != h->first_vertex)
    return WF_ERR_CORRUPT;
  /* wf_frame_slices checked one frame, increasing indices and ascending
   * ranges; a packet also needs them consecutive and contiguous */
  uint64_t end = s[0].first_vertex;
  for (size_t i = 0; i < *n; i++) {
    if (s[i].index != (uint32_t)h->index + i || s[i].first_vertex != end)
      return WF_ERR_CORRUPT;
    end += s[i].num_vertices;
  }
  if (end - h->first_vertex != h->num_vertices)
    return WF_ERR_CORRUPT;
  *vertices = h->num_vertices;
  return WF_OK;
}

static int same_frame(const WfRtpHeader *a, const WfRtpHeader *b)
{
  return a->type == b->type && a->key == b->key && a->config_tag == b->config_tag &&
         a->number == b->number && a->count == b->count;
}

/* Points a->data at the frame's slices in index order. */
static void slices_collect(WfRtpSliceAssembler *a)
{
  if (a->in_order) {
    a->data = a->buf;
    a->data_size = a->used;
    return;
  }
  size_t pos = 0;
  for (uint32_t i = 0; i < a->frame.count;) {
    const SliceEntry *e = &a->entry[i];
    if ((a->seen[i >> 3] & (1u << (i & 7u))) && e->gen == a->gen && e->nslices) {
      memcpy(a->out + pos, a->buf + e->offset, e->size);
      pos += e->size;
      i += e->nslices;
    } else {
      i++;
    }
  }
  a->data = a->out;
  a->data_size = pos;
}

/* Ends the frame in progress and points a->data at its slices; the slices
 * were checked per packet, the subset must also hold together (one frame:
 * table id, checksum, profile) for the decoder to take it. */
static int slices_end(WfRtpSliceAssembler *a)
{
  a->active = 0;
  a->done = 1;
  a->done_id = a->frame.unit_id;
  slices_collect(a);
  size_t n = 0;
  if (wf_frame_slices(a->data, a->data_size, NULL, 0, &n) != WF_OK || n != a->frame.received) {
    a->data = NULL;
    return WF_ERR_CORRUPT;
  }
  return WF_OK;
}

int wf_rtp_slices_add(WfRtpSliceAssembler *a, uint32_t unit_id, const WfRtpHeader *h,
                      const uint8_t *data, size_t size, WfRtpSliceFrame *done)
{
  if (!a || !h || !data || h->type != WF_RTP_SLICE || h->count == 0 || h->index >= h->count)
    return WF_ERR_BAD_ARG;
  if (a->active && a->frame.unit_id != unit_id)
    return WF_ERR_BAD_ARG;
  if (!a->active && a->done && a->done_id == unit_id)
    return WF_RTP_DUPLICATE;
  if (a->active && !same_frame(&a->frame.header, h))
    return WF_ERR_CORRUPT;
  size_t n = 0;
  uint32_t vertices = 0;
  int st = packet_slices(a, h, data, size, &n, &vertices);
  if (st)
    return st;
  if (n > (size_t)h->count - h->index)
    return WF_ERR_CORRUPT;
  const size_t used = a->active ? a->used : 0;
  if (a->active) {
    /* all of these slices stored already (as one packet): a duplicate;
     * some of them: a packet that contradicts the stored ones */
    size_t have = 0;
    for (size_t i = h->index; i < h->index + n; i++)
      have += (a->seen[i >> 3] >> (i & 7u)) & 1u;
    const SliceEntry *e = &a->entry[h->index];
    if (have == n && e->gen == a->gen && e->nslices == n && e->size == size &&
        memcmp(a->buf + e->offset, data, size) == 0)
      return WF_RTP_DUPLICATE;
    if (have)
      return WF_ERR_CORRUPT;
  }
  if (size > a->max_size - used)
    return WF_ERR_BUFFER_TOO_SMALL;
  if ((st = grow((void **)&a->buf, &a->cap, used + size, 1)) ||
      (st = grow((void **)&a->out, &a->out_cap, used + size, 1)) ||
      (st = grow((void **)&a->entry, &a->entry_cap, h->count, sizeof(SliceEntry))))
    return st;
  const size_t seen_bytes = (h->count + 7u) / 8u;
  if ((st = grow((void **)&a->seen, &a->seen_cap, seen_bytes, 1)))
    return st;
  a->data = NULL;
  if (!a->active) {
    a->active = 1;
    a->used = 0;
    a->gen++;
    memset(a->seen, 0, seen_bytes);
    a->frame.unit_id = unit_id;
    a->frame.header = *h;
    a->frame.count = h->count;
    a->frame.received = 0;
    a->frame.vertices = 0;
    a->in_order = h->index == 0;
    a->next_index = 0;
  }
  if (h->index != a->next_index)
    a->in_order = 0;
  a->next_index = (uint32_t)(h->index + n);
  SliceEntry *e = &a->entry[h->index];
  e->offset = (uint32_t)a->used;
  e->size = (uint32_t)size;
  e->nslices = (uint32_t)n;
  e->gen = a->gen;
  memcpy(a->buf + a->used, data, size);
  a->used += size;
  for (size_t i = h->index; i < h->index + n; i++)
    a->seen[i >> 3] |= (uint8_t)(1u << (i & 7u));
  a->frame.received += (uint32_t)n;
  a->frame.vertices += vertices;
  if (a->frame.received < a->frame.count)
    return WF_RTP_INCOMPLETE;
  if (done)
    *done = a->frame;
  return slices_end(a) == WF_OK ? WF_RTP_COMPLETE : WF_ERR_CORRUPT;
}

int wf_rtp_slices_pending(const WfRtpSliceAssembler *a, WfRtpSliceFrame *frame)
{
  if (!a || !a->active)
    return 0;
  if (frame)
    *frame = a->frame;
  return 1;
}

int wf_rtp_slices_finish(WfRtpSliceAssembler *a, WfRtpSliceFrame *frame)
{
  if (!a || !a->active)
    return 0;
  if (frame)
    *frame = a->frame;
  return slices_end(a) == WF_OK ? 1 : WF_ERR_CORRUPT;
}

const uint8_t *wf_rtp_slices_data(const WfRtpSliceAssembler *a, size_t *size)
{
  if (!a || !a->data)
    return NULL;
  if (size)
    *size = a->data_size;
  return a->data;
}
