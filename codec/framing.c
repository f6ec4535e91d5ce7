/*
 * Framing (FORMAT.md "Layout", "Slices"): the frame and slice headers, their
 * parsers, wf_frame_peek and wf_frame_slices, and the registry of profiles.
 */
#include "frame_internal.h"
#include "bytes.h"

#include <stdlib.h>
#include <string.h>

/* Largest first vertex + count a slice header can hold (u24 fields). */
#define SLICE_VERTEX_LIMIT (1u << 24)

/* ------------------------------------------------------------ profiles */

static const WfProfileOps *const profiles[] = {
    &wf_profile_paper,
    &wf_profile_predictive,
    &wf_profile_lowdelay,
};

const WfProfileOps *wf_profile_ops(WfProfile profile)
{
  for (size_t i = 0; i < sizeof(profiles) / sizeof(profiles[0]); i++)
    if (profiles[i]->profile == profile)
      return profiles[i];
  return NULL;
}

const WfProfileOps *wf_profile_ops_by_id(unsigned id)
{
  for (size_t i = 0; i < sizeof(profiles) / sizeof(profiles[0]); i++)
    if (profiles[i]->id == id)
      return profiles[i];
  return NULL;
}

/* ------------------------------------------------------------ headers */

uint32_t *wf_frame_node_offsets(const WfScene *scene, uint32_t *max_nv)
{
  uint32_t *off = malloc(sizeof(uint32_t) * (scene->num_nodes + 1u));
  if (!off)
    return NULL;
  uint32_t acc = 0, mx = 1;
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    off[n] = acc;
    acc += scene->nodes[n].num_vertices;
    if (scene->nodes[n].num_vertices > mx)
      mx = scene->nodes[n].num_vertices;
  }
  off[scene->num_nodes] = acc;
  *max_nv = mx;
  return off;
}

/* The last node with offset <= v that has vertices. */
uint32_t wf_frame_node_of_vertex(const uint32_t *offset, uint32_t num_nodes, uint32_t v)
{
  uint32_t lo = 0, hi = num_nodes; /* offset[lo] <= v < offset[hi] */
  while (hi - lo > 1u) {
    uint32_t mid = lo + (hi - lo) / 2u;
    if (offset[mid] <= v)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

void wf_frame_write_header(uint8_t *out, unsigned version, unsigned profile, WfFrameType type,
                           uint32_t number, uint32_t checksum16, uint32_t table_id)
{
  out[0] = (uint8_t)((version << 4) | (profile << 2) | (uint32_t)type);
  wf_put_le16(out + 1, number & 0xFFFFu);
  wf_put_le16(out + 3, checksum16);
  out[5] = (uint8_t)table_id;
}

void wf_frame_write_slice_header(uint8_t *p, unsigned version, unsigned profile,
                                 WfFrameType type, uint32_t number, uint32_t checksum16,
                                 uint32_t table_id, size_t size, uint32_t index,
                                 uint32_t first, uint32_t count)
{
  wf_frame_write_header(p, version, profile, (WfFrameType)WF_FRAME_TYPE_SLICE, number,
                        checksum16, table_id);
  p[6] = (uint8_t)type;
  wf_put_le16(p + 7, (uint32_t)size);
  wf_put_le16(p + 9, index);
  wf_put_le16(p + 11, 0); /* the count, once known */
  wf_put_le24(p + 13, first);
  wf_put_le24(p + 16, count);
}

/* Byte 0 of a frame or slice: version and profile. */
int wf_frame_version_ok(uint8_t b)
{
  const WfProfileOps *ops = wf_profile_ops_by_id((b >> 2) & 3u);
  if (!ops)
    return 0;
  if ((b >> 4) == WF_FRAME_VERSION_STEP)
    return ops->step_version;
  return (b >> 4) == WF_FRAME_VERSION;
}

/* Parses the slice header at p (left bytes from there on): lengths, type,
 * index < count, a non-empty vertex range within the u24 fields. */
int wf_frame_slice_header_parse(const uint8_t *p, size_t left, SliceHeader *h)
{
  if (left < WF_SLICE_HEADER_SIZE)
    return WF_ERR_CORRUPT;
  if (!wf_frame_version_ok(p[0]))
    return WF_ERR_VERSION;
  if ((p[0] & 3u) != WF_FRAME_TYPE_SLICE || p[6] > WF_FRAME_P)
    return WF_ERR_CORRUPT;
  h->type = (WfFrameType)p[6];
  h->profile = (p[0] >> 2) & 3u;
  h->version = p[0] >> 4u;
  if (h->version == WF_FRAME_VERSION_STEP && h->type != WF_FRAME_P)
    return WF_ERR_CORRUPT;
  h->number = wf_get_le16(p + 1);
  h->checksum16 = wf_get_le16(p + 3);
  h->table_id = p[5];
  h->size = wf_get_le16(p + 7);
  h->index = wf_get_le16(p + 9);
  h->count = wf_get_le16(p + 11);
  h->first = wf_get_le24(p + 13);
  h->num = wf_get_le24(p + 16);
  if (h->size <= WF_SLICE_HEADER_SIZE || h->size > left || h->count == 0 ||
      h->index >= h->count || h->num == 0 || h->first + h->num > SLICE_VERTEX_LIMIT)
    return WF_ERR_CORRUPT;
  return WF_OK;
}

/* Checks that slice h may follow prev (the previous slice of the same data)
 * in one frame. */
static int slice_follows(const SliceHeader *prev, const SliceHeader *h)
{
  return h->type == prev->type && h->profile == prev->profile && h->version == prev->version &&
         h->number == prev->number && h->checksum16 == prev->checksum16 &&
         h->table_id == prev->table_id && h->count == prev->count && h->index > prev->index &&
         h->first >= prev->first + prev->num;
}

int wf_frame_slices(const uint8_t *data, size_t size, WfSlice *out, size_t max, size_t *n)
{
  if (!data || !n || (!out && max))
    return WF_ERR_BAD_ARG;
  *n = 0;
  if (size < 1)
    return WF_ERR_CORRUPT;
  if ((data[0] & 3u) != WF_FRAME_TYPE_SLICE) {
    WfFrameType type;
    uint32_t number;
    int st = wf_frame_peek(data, size, &type, &number);
    if (st)
      return st;
    if (type == WF_FRAME_EMPTY && size != WF_FRAME_HEADER_SIZE)
      return WF_ERR_CORRUPT;
    *n = 1;
    if (!out)
      return WF_OK;
    if (max < 1)
      return WF_ERR_BUFFER_TOO_SMALL;
    memset(out, 0, sizeof(*out));
    out->size = size;
    out->type = type;
    out->frame_number = number;
    out->table_id = data[5];
    out->count = 1;
    *n = 1;
    return WF_OK;
  }
  SliceHeader prev, h;
  size_t found = 0;
  for (size_t pos = 0; pos < size; pos += h.size) {
    int st = wf_frame_slice_header_parse(data + pos, size - pos, &h);
    if (st)
      return st;
    if (found > 0 && !slice_follows(&prev, &h))
      return WF_ERR_CORRUPT;
    if (found < max) {
      WfSlice *s = &out[found];
      s->offset = pos;
      s->size = h.size;
      s->type = h.type;
      s->frame_number = h.number;
      s->table_id = h.table_id;
      s->index = h.index;
      s->count = h.count;
      s->first_vertex = h.first;
      s->num_vertices = h.num;
      s->sliced = 1;
    }
    found++;
    prev = h;
  }
  *n = found;
  return out && found > max ? WF_ERR_BUFFER_TOO_SMALL : WF_OK;
}

int wf_frame_slices_walk(const WfDecoder *dec, const uint8_t *data, size_t size,
                         size_t table_bytes, SliceHeader *first, uint32_t *received,
                         uint64_t *covered)
{
  const uint32_t nv = dec->scene->num_vertices;
  SliceHeader prev, h;
  memset(first, 0, sizeof(*first));
  prev = h = *first;
  *received = 0;
  *covered = 0;
  for (size_t pos = 0; pos < size; pos += h.size) {
    int st = wf_frame_slice_header_parse(data + pos, size - pos, &h);
    if (st)
      return st;
    if (*received == 0) {
      if (h.checksum16 != dec->checksum16)
        return WF_ERR_MISMATCH;
      *first = h;
    } else if (!slice_follows(&prev, &h)) {
      return WF_ERR_CORRUPT;
    }
    if ((uint64_t)h.first + h.num > nv)
      return WF_ERR_CORRUPT;
    if ((h.type == WF_FRAME_I || h.version == WF_FRAME_VERSION_STEP) &&
        h.size < WF_SLICE_HEADER_SIZE + table_bytes)
      return WF_ERR_CORRUPT;
    *covered += h.num;
    (*received)++;
    prev = h;
  }
  return WF_OK;
}

int wf_frame_peek(const uint8_t *data, size_t size, WfFrameType *type, uint32_t *frame_number)
{
  if (!data)
    return WF_ERR_BAD_ARG;
  if (size < WF_FRAME_HEADER_SIZE)
    return WF_ERR_CORRUPT;
  if (!wf_frame_version_ok(data[0]))
    return WF_ERR_VERSION;
  unsigned t = data[0] & 3u;
  if (t == WF_FRAME_TYPE_SLICE) {
    SliceHeader h;
    int st = wf_frame_slice_header_parse(data, size, &h);
    if (st)
      return st;
    t = h.type;
  } else if ((data[0] >> 4) == WF_FRAME_VERSION_STEP && t != WF_FRAME_P) {
    return WF_ERR_CORRUPT;
  }
  if (type)
    *type = (WfFrameType)t;
  if (frame_number)
    *frame_number = wf_get_le16(data + 1);
  return WF_OK;
}

int wf_frame_model_tag(const uint8_t *data, size_t size, uint32_t *tag)
{
  int st = wf_frame_peek(data, size, NULL, NULL);
  if (st)
    return st;
  if (tag)
    *tag = wf_get_le16(data + 3);
  return WF_OK;
}
