/*
 * The encoder (FORMAT.md "Frames", "Slices"): the object, its settings, and
 * the pass every profile shares. The profile (WfProfileOps) decides the
 * frame type and table and quantises; this pass lays the frame out as one
 * header, table and range-coded body, or as slices of at most max_slice
 * bytes, and commits.
 */
#include "frame_internal.h"
#include "bytes.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define VARINT_MAX_BYTES 3u
#define TABLE_AXIS_MAX_BYTES (4u + 2u * VARINT_MAX_BYTES)
#define TABLE_NODE_MAX_BYTES (1u + 3u * TABLE_AXIS_MAX_BYTES)

void wf_encoder_params_default(WfEncoderParams *params)
{
  if (!params)
    return;
  params->profile = WF_PROFILE_PAPER;
  params->levels = 256;
  params->key_int = 0;
  params->range_mode = WF_RANGE_SEQUENCE;
  params->range = 0.0f;
  params->max_error = 0.0f;
}

static int max_error_valid(float e)
{
  return e == 0.0f || (e >= WF_MAX_ERROR_MIN && e <= WF_MAX_ERROR_MAX);
}

static int params_valid(const WfEncoderParams *p)
{
  return wf_profile_ops(p->profile) && max_error_valid(p->max_error) &&
         p->levels >= WF_LEVELS_MIN && p->levels <= WF_LEVELS_MAX &&
         (p->range_mode == WF_RANGE_SEQUENCE || p->range_mode == WF_RANGE_FIXED ||
          p->range_mode == WF_RANGE_ADAPTIVE) &&
         isfinite(p->range);
}

/* Worst case of the range-coded part: every decision costs at most
 * WF_RC_BIT_MAX_BITS (binary) or WF_RC_SYM_MAX_BITS (class), a vertex at most
 * 3 mask bits plus 3 samples of class, 2 adaptive bits, 15 direct bits (14 in
 * the paper profile, 15 for a predictive residual) and a sign. */
#define SAMPLE_MAX_BITS (WF_RC_SYM_MAX_BITS + 3u * WF_RC_BIT_MAX_BITS + 15u)
#define VERTEX_MAX_BITS (3u * WF_RC_BIT_MAX_BITS + 3u * SAMPLE_MAX_BITS)
/* What a slice adds on top of its vertices: header, one more table entry
 * and node bit than an unsliced frame would have, and the termination. */
#define SLICE_OVERHEAD_MAX \
  (WF_SLICE_HEADER_SIZE + TABLE_NODE_MAX_BYTES + 2u + WF_RC_FLUSH_BYTES + 5u)

static size_t compute_bound(const WfScene *scene, const WfProfileOps *ops, uint32_t max_slice)
{
  const size_t node_bits = ops->node_max_bits ? ops->node_max_bits : WF_RC_BIT_MAX_BITS;
  const size_t vertex_bits = ops->vertex_max_bits ? ops->vertex_max_bits : VERTEX_MAX_BITS;
  size_t bits =
      (size_t)scene->num_nodes * node_bits + (size_t)scene->num_vertices * vertex_bits;
  size_t b = WF_FRAME_HEADER_SIZE + (size_t)scene->num_nodes * TABLE_NODE_MAX_BYTES +
             (bits + 7u) / 8u + WF_RC_FLUSH_BYTES + 4u;
  if (max_slice) {
    /* Every slice covers at least one vertex. */
    size_t slices = scene->num_vertices < WF_MAX_SLICES ? scene->num_vertices : WF_MAX_SLICES;
    b += slices * SLICE_OVERHEAD_MAX;
  }
  return b;
}

WfEncoder *wf_encoder_new(const WfScene *scene, const WfEncoderParams *params, int *status)
{
  WfEncoderParams def;
  int st = WF_ERR_BAD_ARG;
  WfEncoder *enc = NULL;
  if (!params) {
    wf_encoder_params_default(&def);
    params = &def;
  }
  if (!scene || !params_valid(params))
    goto fail;
  st = WF_ERR_NOMEM;
  enc = calloc(1, sizeof(*enc));
  if (!enc)
    goto fail;
  enc->scene = scene;
  enc->params = *params;
  enc->levels = params->levels;
  enc->key_int = params->key_int;
  enc->checksum16 = wf_scene_checksum(scene) & 0xFFFFu;
  enc->offset = wf_frame_node_offsets(scene, &enc->max_node_vertices);
  size_t nf = 3u * (size_t)scene->num_vertices + 1u;
  size_t na = 3u * (size_t)scene->num_nodes + 1u;
  enc->ref = malloc(nf * sizeof(float));
  enc->recon = malloc(nf * sizeof(float));
  enc->scratch = malloc(nf * sizeof(float));
  enc->q = malloc(nf * sizeof(int32_t));
  enc->node_any = calloc(scene->num_nodes + 1u, 1);
  enc->cost = malloc(((size_t)scene->num_vertices + 1u) * sizeof(double));
  enc->dmin = calloc(na, sizeof(float));
  enc->dmax = calloc(na, sizeof(float));
  enc->clip_lo = calloc(na, sizeof(float));
  enc->clip_hi = calloc(na, sizeof(float));
  enc->clip_motion = calloc(na, sizeof(float));
  enc->clip_axis = calloc(na, 1);
  enc->table[0].axes = calloc(na, sizeof(AxisQuant));
  enc->table[1].axes = calloc(na, sizeof(AxisQuant));
  if (!enc->offset || !enc->ref || !enc->recon || !enc->scratch || !enc->q || !enc->node_any ||
      !enc->cost || !enc->dmin || !enc->dmax || !enc->clip_lo || !enc->clip_hi ||
      !enc->clip_motion || !enc->clip_axis || !enc->table[0].axes || !enc->table[1].axes)
    goto fail;
  wf_scene_reference_frame(scene, enc->ref);
  memcpy(enc->recon, enc->ref, nf * sizeof(float));
  enc->log2 = wf_rc_log2();
  enc->ops = wf_profile_ops(params->profile);
  enc->bound = compute_bound(scene, enc->ops, 0);
  if (enc->ops->enc_init && enc->ops->enc_init(enc))
    goto fail;
  enc->slice_ratio[0] = enc->slice_ratio[1] = 1.0;
  enc->table[0].id = 0xFFu; /* the first table built gets id 0 */
  if (params->range_mode != WF_RANGE_SEQUENCE) {
    wf_quant_fixed_ranges(enc);
    enc->has_ranges = 1;
  }
  enc->table_dirty = 1;
  if (status)
    *status = WF_OK;
  return enc;
fail:
  wf_encoder_free(enc);
  if (status)
    *status = st;
  return NULL;
}

void wf_encoder_free(WfEncoder *enc)
{
  if (!enc)
    return;
  free(enc->offset);
  free(enc->ref);
  free(enc->recon);
  free(enc->scratch);
  free(enc->q);
  free(enc->node_any);
  free(enc->cost);
  free(enc->dmin);
  free(enc->dmax);
  free(enc->clip_lo);
  free(enc->clip_hi);
  free(enc->clip_motion);
  free(enc->clip_axis);
  free(enc->table[0].axes);
  free(enc->table[1].axes);
  if (enc->ops && enc->ops->enc_free)
    enc->ops->enc_free(enc);
  free(enc);
}

int wf_encoder_set_levels(WfEncoder *enc, uint32_t levels)
{
  if (!enc || levels < WF_LEVELS_MIN || levels > WF_LEVELS_MAX)
    return WF_ERR_BAD_ARG;
  if (levels != enc->levels) {
    enc->levels = levels;
    enc->table_dirty = 1;
  }
  return WF_OK;
}

int wf_encoder_set_levels_now(WfEncoder *enc, uint32_t levels)
{
  if (!enc || levels < WF_LEVELS_MIN || levels > WF_LEVELS_MAX)
    return WF_ERR_BAD_ARG;
  if (levels != enc->levels)
    enc->force_key = 1;
  return wf_encoder_set_levels(enc, levels);
}

int wf_encoder_get_params(const WfEncoder *enc, WfEncoderParams *params)
{
  if (!enc || !params)
    return WF_ERR_BAD_ARG;
  *params = enc->params;
  params->levels = enc->levels;
  params->key_int = enc->key_int;
  if (enc->ops->max_error)
    params->max_error = enc->max_error;
  return WF_OK;
}

uint32_t wf_encoder_get_max_slice_bytes(const WfEncoder *enc)
{
  return enc ? enc->max_slice : 0;
}

int wf_encoder_set_max_error(WfEncoder *enc, float max_error)
{
  if (!enc || !enc->ops->max_error || !max_error_valid(max_error))
    return WF_ERR_BAD_ARG;
  enc->max_error = max_error;
  return WF_OK;
}

int wf_encoder_set_frame_max_error(WfEncoder *enc, float max_error)
{
  int st = wf_encoder_set_max_error(enc, max_error);
  if (st == WF_OK)
    enc->ld_step_now = 1;
  return st;
}

int wf_encoder_next_is_key(const WfEncoder *enc)
{
  return !enc->has_prev || enc->force_key || !enc->has_table ||
         (enc->key_int > 0 && enc->since_key >= enc->key_int);
}

int wf_encoder_set_key_int(WfEncoder *enc, uint32_t key_int)
{
  if (!enc)
    return WF_ERR_BAD_ARG;
  enc->key_int = key_int;
  return WF_OK;
}

int wf_encoder_set_max_slice_bytes(WfEncoder *enc, uint32_t bytes)
{
  if (!enc || (bytes != 0 && (bytes < WF_SLICE_BYTES_MIN || bytes > WF_SLICE_BYTES_MAX)))
    return WF_ERR_BAD_ARG;
  enc->max_slice = bytes;
  enc->bound = compute_bound(enc->scene, enc->ops, bytes);
  return WF_OK;
}

void wf_encoder_force_key(WfEncoder *enc)
{
  if (enc)
    enc->force_key = 1;
}

void wf_encoder_keep(WfEncoder *enc, WfEncoder *kept)
{
  *kept = *enc;
  if (enc->ops->enc_keep)
    enc->ops->enc_keep(enc);
}

/* The encoder swaps its reconstruction with its scratch buffer, so the
 * kept pointers find the old one intact. */
void wf_encoder_rewind(WfEncoder *enc, const WfEncoder *kept)
{
  *enc = *kept;
  if (enc->ops->enc_rewind)
    enc->ops->enc_rewind(enc);
}

void wf_encoder_reset(WfEncoder *enc)
{
  if (!enc)
    return;
  enc->has_prev = 0;
  enc->frame_counter = 0;
  enc->since_key = 0;
  memcpy(enc->recon, enc->ref, 3u * (size_t)enc->scene->num_vertices * sizeof(float));
}

size_t wf_encoder_frame_bound(const WfEncoder *enc)
{
  return enc ? enc->bound : 0;
}

const float *wf_encoder_reconstruction(const WfEncoder *enc)
{
  return enc ? enc->recon : NULL;
}

uint64_t wf_encoder_clipped(const WfEncoder *enc)
{
  return enc ? enc->clipped : 0;
}

/* ------------------------------------------------------------ the pass */

/* Codes the prepared frame as slices of at most enc->max_slice bytes. */
static int code_slices(WfEncoder *enc, const WfEncodeCtx *c, const float *frame, uint8_t *out,
                       size_t capacity, size_t *written, WfFrameInfo *fi, double *node_bits)
{
  const WfProfileOps *ops = enc->ops;
  const uint32_t nv = enc->scene->num_vertices, nn = enc->scene->num_nodes;
  double *ratio = &enc->slice_ratio[c->type == WF_FRAME_I ? 0 : 1];
  size_t o = 0;
  uint32_t pos = 0, index = 0;
  uint32_t header_bytes = 0;
  while (pos < nv) {
    if (index >= WF_MAX_SLICES)
      return WF_ERR_BUFFER_TOO_SMALL;
    size_t budget = enc->max_slice;
    int limited = capacity - o < budget;
    if (limited)
      budget = capacity - o;
    uint32_t end = ops->plan_slice(enc, c, pos, budget, *ratio);
    if (end == 0)
      return WF_ERR_BUFFER_TOO_SMALL;
    for (;;) {
      uint32_t n0 = wf_frame_node_of_vertex(enc->offset, nn, pos);
      uint32_t n1 = wf_frame_node_of_vertex(enc->offset, nn, end - 1u) + 1u;
      size_t tbytes = c->table ? ops->table_size(enc, c, n0, n1) : 0;
      size_t head = WF_SLICE_HEADER_SIZE + tbytes;
      WfFrameInfo sfi;
      memset(&sfi, 0, sizeof(sfi));
      double sbits = 0.0;
      int overflow = 1;
      size_t body = 0;
      if (head < budget)
        body = ops->code_range(enc, c, frame, n0, pos, end, out + o + head, budget - head,
                               &overflow, &sfi, &sbits);
      double est = enc->cost[end] - enc->cost[pos];
      if (est > 0.0 && body > 8u) {
        double r = 8.0 * (double)(body - WF_RC_FLUSH_BYTES) / est;
        *ratio = r < 0.05 ? 0.05 : r > 20.0 ? 20.0 : r;
      }
      if (!overflow) {
        if (c->table)
          ops->table_write(enc, c, n0, n1, out + o + WF_SLICE_HEADER_SIZE);
        wf_frame_write_slice_header(out + o, c->version, ops->id, c->type, enc->frame_counter,
                                    enc->checksum16, c->table_id, head + body, index, pos,
                                    end - pos);
        for (unsigned i = 0; i < 3; i++) {
          fi->mask_bits[i] += sfi.mask_bits[i];
          fi->value_bits[i] += sfi.value_bits[i];
          fi->samples[i] += sfi.samples[i];
        }
        fi->nodes_coded += sfi.nodes_coded;
        fi->clipped += sfi.clipped;
        *node_bits += sbits;
        header_bytes += (uint32_t)head;
        o += head + body;
        break;
      }
      if (limited || end - pos == 1u)
        return WF_ERR_BUFFER_TOO_SMALL;
      /* Too large: shrink in proportion, with some room. */
      double fit = (double)(budget - head) / (double)(body > 0 ? body : 1);
      uint32_t count = (uint32_t)((double)(end - pos) * fit * 0.9);
      count = count < 1u ? 1u : count >= end - pos ? end - pos - 1u : count;
      end = pos + count;
    }
    pos = end;
    index++;
  }
  /* The count, now known. */
  for (size_t p = 0; p < o; p += wf_get_le16(out + p + 7))
    wf_put_le16(out + p + 11, index);
  fi->slices = fi->slices_received = index;
  fi->header_bits = 8u * header_bytes;
  *written = o;
  return WF_OK;
}

/* One frame: header, table, one range-coded body. */
static int code_frame(WfEncoder *enc, const WfEncodeCtx *c, const float *frame, uint8_t *out,
                      size_t capacity, size_t *written, WfFrameInfo *fi, double *node_bits)
{
  const WfProfileOps *ops = enc->ops;
  const WfScene *scene = enc->scene;
  size_t pos = WF_FRAME_HEADER_SIZE;
  if (c->table) {
    size_t tb = ops->table_size(enc, c, 0, scene->num_nodes);
    if (capacity - pos < tb)
      return WF_ERR_BUFFER_TOO_SMALL;
    ops->table_write(enc, c, 0, scene->num_nodes, out + pos);
    pos += tb;
  }
  int overflow = 0;
  size_t rc_bytes = ops->code_range(enc, c, frame, 0, 0, scene->num_vertices, out + pos,
                                    capacity - pos, &overflow, fi, node_bits);
  if (overflow)
    return WF_ERR_BUFFER_TOO_SMALL;
  wf_frame_write_header(out, c->version, ops->id, c->type, enc->frame_counter, enc->checksum16,
                        c->table_id);
  fi->header_bits = (uint32_t)(8u * pos + (uint32_t)(*node_bits + 0.5));
  pos += rc_bytes;
  fi->slices = fi->slices_received = 1;
  *written = pos;
  return WF_OK;
}

int wf_encoder_encode(WfEncoder *enc, const float *frame, uint8_t *out, size_t capacity,
                      size_t *written, WfFrameInfo *info)
{
  if (!enc || !frame || !out || !written)
    return WF_ERR_BAD_ARG;
  const WfScene *scene = enc->scene;
  const size_t nf = 3u * (size_t)scene->num_vertices;
  for (size_t j = 0; j < nf; j++)
    if (!isfinite(frame[j]))
      return WF_ERR_BAD_ARG;
  if (capacity < WF_FRAME_HEADER_SIZE)
    return WF_ERR_BUFFER_TOO_SMALL;

  WfEncodeCtx c;
  memset(&c, 0, sizeof(c));
  c.type = wf_encoder_next_is_key(enc) ? WF_FRAME_I : WF_FRAME_P;
  WfFrameInfo fi;
  memset(&fi, 0, sizeof(fi));
  fi.frame_number = enc->frame_counter & 0xFFFFu;
  int st = enc->ops->prepare(enc, frame, &c, &fi);
  if (st)
    return st;

  size_t pos = WF_FRAME_HEADER_SIZE;
  double node_bits = 0.0;
  if (c.type == WF_FRAME_EMPTY) {
    wf_frame_write_header(out, WF_FRAME_VERSION, enc->ops->id, c.type, enc->frame_counter,
                          enc->checksum16, c.table_id);
    fi.header_bits = 8u * WF_FRAME_HEADER_SIZE;
    fi.slices = fi.slices_received = 1;
  } else if (enc->max_slice) {
    st = code_slices(enc, &c, frame, out, capacity, &pos, &fi, &node_bits);
    if (st)
      return st;
    fi.header_bits += (uint32_t)(node_bits + 0.5);
  } else {
    st = code_frame(enc, &c, frame, out, capacity, &pos, &fi, &node_bits);
    if (st)
      return st;
  }
  fi.type = c.type;
  fi.bytes = pos;

  /* Commit. */
  enc->ops->commit(enc, &c);
  float *t = enc->recon;
  enc->recon = enc->scratch;
  enc->scratch = t;
  enc->has_prev = 1;
  enc->clipped += fi.clipped;
  enc->frame_counter = (enc->frame_counter + 1u) & 0xFFFFu;
  if (c.type == WF_FRAME_I) {
    enc->since_key = 1;
    enc->force_key = 0;
  } else {
    enc->since_key++;
  }
  *written = pos;
  if (info)
    *info = fi;
  return WF_OK;
}
