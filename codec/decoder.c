/*
 * The decoder (FORMAT.md "Frames", "Slices", "Loss"): the object, the
 * decode pass every profile shares (reference checks, the frame or slice
 * layout, concealment of what no slice covers, the state commit) and the
 * concealment of lost frames. The profile (WfProfileOps) reads its table
 * and decodes vertex ranges.
 */
#include "frame_internal.h"
#include "bytes.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NUM_PROFILES 4u /* the profile field's values */

WfDecoder *wf_decoder_new(const WfScene *scene, int *status)
{
  int st = WF_ERR_BAD_ARG;
  WfDecoder *dec = NULL;
  if (!scene)
    goto fail;
  st = WF_ERR_NOMEM;
  dec = calloc(1, sizeof(*dec));
  if (!dec)
    goto fail;
  dec->scene = scene;
  dec->checksum16 = wf_scene_checksum(scene) & 0xFFFFu;
  dec->offset = wf_frame_node_offsets(scene, &dec->max_node_vertices);
  size_t nf = 3u * (size_t)scene->num_vertices + 1u;
  size_t na = 3u * (size_t)scene->num_nodes + 1u;
  dec->ref = malloc(nf * sizeof(float));
  dec->cur = malloc(nf * sizeof(float));
  dec->prev = malloc(nf * sizeof(float));
  dec->scratch = malloc(nf * sizeof(float));
  dec->mask = malloc(dec->max_node_vertices);
  dec->table.axes = calloc(na, sizeof(AxisQuant));
  dec->table_scratch = calloc(na, sizeof(AxisQuant));
  dec->node_ok = calloc(scene->num_nodes + 1u, 1);
  dec->node_ok_scratch = calloc(scene->num_nodes + 1u, 1);
  if (!dec->offset || !dec->ref || !dec->cur || !dec->prev || !dec->scratch || !dec->mask ||
      !dec->table.axes || !dec->table_scratch || !dec->node_ok || !dec->node_ok_scratch)
    goto fail;
  /* A decoder reads every profile. */
  for (unsigned id = 0; id < NUM_PROFILES; id++) {
    const WfProfileOps *ops = wf_profile_ops_by_id(id);
    if (ops && ops->dec_init && ops->dec_init(dec))
      goto fail;
  }
  wf_scene_reference_frame(scene, dec->ref);
  dec->log2 = wf_rc_log2();
  dec->conceal = WF_CONCEAL_REPEAT;
  wf_decoder_reset(dec);
  if (status)
    *status = WF_OK;
  return dec;
fail:
  wf_decoder_free(dec);
  if (status)
    *status = st;
  return NULL;
}

void wf_decoder_free(WfDecoder *dec)
{
  if (!dec)
    return;
  for (unsigned id = 0; id < NUM_PROFILES; id++) {
    const WfProfileOps *ops = wf_profile_ops_by_id(id);
    if (ops && ops->dec_free)
      ops->dec_free(dec);
  }
  free(dec->offset);
  free(dec->ref);
  free(dec->cur);
  free(dec->prev);
  free(dec->scratch);
  free(dec->mask);
  free(dec->table.axes);
  free(dec->table_scratch);
  free(dec->node_ok);
  free(dec->node_ok_scratch);
  free(dec);
}

void wf_decoder_reset(WfDecoder *dec)
{
  if (!dec)
    return;
  size_t nf = 3u * (size_t)dec->scene->num_vertices;
  memcpy(dec->cur, dec->ref, nf * sizeof(float));
  memcpy(dec->prev, dec->ref, nf * sizeof(float));
  dec->table_family = WF_TABLE_NONE;
  dec->has_state = 0;
}

int wf_decoder_set_concealment(WfDecoder *dec, WfConcealment mode)
{
  if (!dec || (mode != WF_CONCEAL_REPEAT && mode != WF_CONCEAL_EXTRAPOLATE))
    return WF_ERR_BAD_ARG;
  dec->conceal = mode;
  return WF_OK;
}

/* The decoded (or concealed) frame in dec->scratch becomes the state. */
static void commit_frame(WfDecoder *dec)
{
  float *t = dec->prev;
  if (!dec->has_state)
    memcpy(dec->cur, dec->scratch, 3u * (size_t)dec->scene->num_vertices * sizeof(float));
  dec->prev = dec->cur;
  dec->cur = dec->scratch;
  dec->scratch = t;
  dec->has_state = 1;
}

/* Writes the concealed frame for vertices [v0, v1) into dst: the reference
 * before any state, else the last frame (REPEAT) or its continued motion. */
void wf_frame_conceal_range(const WfDecoder *dec, WfConcealment mode, float *dst, uint32_t v0,
                            uint32_t v1)
{
  const size_t j0 = 3u * (size_t)v0, j1 = 3u * (size_t)v1;
  if (!dec->has_state) {
    memcpy(dst + j0, dec->ref + j0, (j1 - j0) * sizeof(float));
  } else if (mode == WF_CONCEAL_REPEAT) {
    memcpy(dst + j0, dec->cur + j0, (j1 - j0) * sizeof(float));
  } else {
    wf_conceal_extrapolate(dec->cur, dec->prev, dst, j0, j1);
  }
}

void wf_conceal_extrapolate(const float *cur, const float *prev, float *dst, size_t j0,
                            size_t j1)
{
  for (size_t j = j0; j < j1; j++) {
    float motion = cur[j] - prev[j];
    float x = cur[j] + motion;
    dst[j] = fabsf(x) <= FLT_MAX ? x : cur[j];
  }
}

/* I-frames and step changes carry their table; I-frames code against the
 * reference, the others against the last output. */
static void frame_ctx(const WfDecoder *dec, WfDecodeCtx *c)
{
  c->table = c->type == WF_FRAME_I || c->version == WF_FRAME_VERSION_STEP;
  c->base = c->type == WF_FRAME_I ? dec->ref : dec->cur;
}

/* The frame's table is the decoder's (or it carries its own). */
static int has_reference(const WfDecoder *dec, const WfDecodeCtx *c)
{
  return dec->has_state && dec->table_family == c->ops->table_family &&
         (c->table || dec->table_id == c->table_id);
}

/* The decoded frame becomes the state and the output. */
static void commit(WfDecoder *dec, const WfDecodeCtx *c, float *out)
{
  if (c->table) {
    c->ops->dec_commit(dec, c);
    dec->table_family = c->ops->table_family;
    dec->table_id = c->table_id;
  }
  commit_frame(dec);
  memcpy(out, dec->cur, 3u * (size_t)dec->scene->num_vertices * sizeof(float));
}

static int decode_unsliced(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *data, size_t size,
                           float *out, WfFrameInfo *fi)
{
  const WfScene *scene = dec->scene;
  const size_t nf = 3u * (size_t)scene->num_vertices;
  c->type = fi->type;
  c->version = data[0] >> 4;
  c->table_id = data[5];
  frame_ctx(dec, c);
  fi->slices = 1;
  if (c->type != WF_FRAME_I && !has_reference(dec, c))
    return WF_ERR_NO_REFERENCE;
  int st = c->ops->dec_begin(dec, c, data, size, 0);
  if (st)
    return st;
  if (c->type == WF_FRAME_EMPTY) {
    if (size != WF_FRAME_HEADER_SIZE)
      return WF_ERR_CORRUPT;
    if (c->dry)
      return WF_OK;
    memcpy(dec->prev, dec->cur, nf * sizeof(float));
    memcpy(out, dec->cur, nf * sizeof(float));
    fi->header_bits = 8u * WF_FRAME_HEADER_SIZE;
    fi->slices_received = 1;
    return WF_OK;
  }

  size_t pos = WF_FRAME_HEADER_SIZE;
  if (c->table && (st = c->ops->dec_table(dec, c, data, size, &pos, 0, scene->num_nodes)))
    return st;
  memcpy(dec->scratch, c->base, nf * sizeof(float));
  double node_bits = 0.0;
  st = c->ops->dec_range(dec, c, 0, 0, scene->num_vertices, data + pos, size - pos, fi,
                         &node_bits);
  if (st || c->dry)
    return st;
  commit(dec, c, out);
  fi->header_bits = (uint32_t)(8u * pos + (uint32_t)(node_bits + 0.5));
  fi->slices_received = 1;
  return WF_OK;
}

static int decode_sliced(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *data, size_t size,
                         float *out, WfFrameInfo *fi)
{
  const WfScene *scene = dec->scene;
  const uint32_t nv = scene->num_vertices, nn = scene->num_nodes;
  const size_t nf = 3u * (size_t)nv;

  /* Pass 1: headers. */
  SliceHeader first, h;
  uint32_t received = 0;
  uint64_t covered = 0;
  int st = wf_frame_slices_walk(dec, data, size, c->ops->slice_table_min, &first, &received,
                                &covered);
  if (st)
    return st;
  c->type = first.type;
  c->version = first.version;
  c->table_id = first.table_id;
  fi->type = c->type;
  frame_ctx(dec, c);
  fi->slices = first.count;
  if (c->type == WF_FRAME_P && !has_reference(dec, c))
    return WF_ERR_NO_REFERENCE;
  if ((st = c->ops->dec_begin(dec, c, data, size, 1)))
    return st;

  /* Pass 2: bodies, into scratch holding the concealed frame where no slice
   * is decoded. */
  const int complete = covered == nv;
  if (complete)
    memcpy(dec->scratch, c->base, nf * sizeof(float));
  else
    wf_frame_conceal_range(dec, dec->conceal, dec->scratch, 0, nv);
  uint32_t decoded = 0, vertices = 0;
  double node_bits = 0.0;
  uint32_t header_bytes = 0;
  for (size_t pos = 0; pos < size; pos += h.size) {
    wf_frame_slice_header_parse(data + pos, size - pos, &h);
    const uint8_t *p = data + pos;
    uint32_t n0 = wf_frame_node_of_vertex(dec->offset, nn, h.first);
    uint32_t n1 = wf_frame_node_of_vertex(dec->offset, nn, h.first + h.num - 1u) + 1u;
    size_t tp = WF_SLICE_HEADER_SIZE;
    if (c->table) {
      if ((st = c->ops->dec_table(dec, c, p, h.size, &tp, n0, n1)))
        return st;
    } else if (!c->ops->dec_usable(dec, c, n0, n1)) {
      continue; /* its I-frame slice was lost: stays concealed */
    }
    if (!complete)
      memcpy(dec->scratch + 3u * (size_t)h.first, c->base + 3u * (size_t)h.first,
             3u * (size_t)h.num * sizeof(float));
    st = c->ops->dec_range(dec, c, n0, h.first, h.first + h.num, p + tp, h.size - tp, fi,
                           &node_bits);
    if (st)
      return st;
    header_bytes += (uint32_t)tp;
    decoded++;
    vertices += h.num;
  }
  if (decoded == 0)
    return WF_ERR_NO_REFERENCE;
  if (c->dry)
    return WF_OK;
  commit(dec, c, out);
  fi->header_bits = 8u * header_bytes + (uint32_t)(node_bits + 0.5);
  fi->slices_received = decoded;
  fi->vertices_concealed = nv - vertices;
  return WF_OK;
}

static int decode(WfDecoder *dec, const uint8_t *data, size_t size, float *out,
                  WfFrameInfo *info, int dry)
{
  WfFrameInfo fi;
  memset(&fi, 0, sizeof(fi));
  if (!data) {
    /* Every slice lost. */
    int st = wf_decoder_lost(dec, dec->conceal, out);
    fi.type = WF_FRAME_EMPTY;
    fi.vertices_concealed = dec->scene->num_vertices;
    if (!st && info)
      *info = fi;
    return st;
  }
  WfFrameType type;
  uint32_t number;
  int st = wf_frame_peek(data, size, &type, &number);
  if (st)
    return st;
  if (wf_get_le16(data + 3) != dec->checksum16)
    return WF_ERR_MISMATCH;
  fi.type = type;
  fi.frame_number = number;
  fi.bytes = size;
  WfDecodeCtx c;
  memset(&c, 0, sizeof(c));
  c.ops = wf_profile_ops_by_id((data[0] >> 2) & 3u); /* known: peeked */
  c.dry = dry;
  if ((data[0] & 3u) == WF_FRAME_TYPE_SLICE)
    st = decode_sliced(dec, &c, data, size, out, &fi);
  else
    st = decode_unsliced(dec, &c, data, size, out, &fi);
  if (st == WF_OK && info)
    *info = fi;
  return st;
}

int wf_decoder_decode(WfDecoder *dec, const uint8_t *data, size_t size, float *out,
                      WfFrameInfo *info)
{
  if (!dec || !out || (!data && size))
    return WF_ERR_BAD_ARG;
  return decode(dec, data, size, out, info, 0);
}

int wf_decoder_check(WfDecoder *dec, const uint8_t *data, size_t size)
{
  if (!dec || !data)
    return WF_ERR_BAD_ARG;
  WfFrameInfo fi;
  /* out is never written in a dry run */
  return decode(dec, data, size, dec->scratch, &fi, 1);
}

int wf_decoder_lost(WfDecoder *dec, WfConcealment mode, float *out)
{
  if (!dec || !out || (mode != WF_CONCEAL_REPEAT && mode != WF_CONCEAL_EXTRAPOLATE))
    return WF_ERR_BAD_ARG;
  const size_t nf = 3u * (size_t)dec->scene->num_vertices;
  if (!dec->has_state) {
    memcpy(out, dec->ref, nf * sizeof(float));
    return WF_OK;
  }
  if (mode == WF_CONCEAL_REPEAT) {
    memcpy(dec->prev, dec->cur, nf * sizeof(float));
  } else {
    wf_frame_conceal_range(dec, mode, dec->scratch, 0, dec->scene->num_vertices);
    commit_frame(dec);
  }
  memcpy(out, dec->cur, nf * sizeof(float));
  return WF_OK;
}
