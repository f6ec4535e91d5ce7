/*
 * The quantiser (FORMAT.md "Frames", "Quantiser table"): one uniform
 * quantiser per node and axis, its table, the range modes (SEQUENCE, FIXED,
 * ADAPTIVE), and the passes that the profiles coding against such a table
 * (paper.c, predictive.c) share: quantising a frame, the slice planner, the
 * NodeMask pass over node segments, and the decoder's table handling.
 *
 * Encoding runs in two stages: the whole frame is quantised first (so that
 * ADAPTIVE mode can widen its ranges and quantise the same frame again as an
 * I-frame before a single bit is coded), then vertex ranges are entropy
 * coded by the profile's node coder.
 */
#include "frame_internal.h"
#include "bytes.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ADAPTIVE: quantisation attempts of one frame (the first, then I-frames
 * with wider ranges); more are only needed at the format's limits. */
#define ADAPTIVE_MAX_ATTEMPTS 4u
/* Largest qhi - qlo a table may carry. */
#define TABLE_SPAN_MAX ((int32_t)WF_LEVELS_MAX)
#define VARINT_MAX_BYTES 3u
/* Displacement ranges are clamped to +-RANGE_MAX so that steps, symbols
 * times steps and reconstructions stay far from overflow. */
#define RANGE_MAX 1e30f

#define symbol_bounds wf_quant_symbol_bounds
#define reconstruct wf_quant_reconstruct
#define magnitude_class wf_magnitude_class

static unsigned axes_animated(const AxisQuant *aq)
{
  return (aq[0].delta > 0.0f ? 1u : 0u) | (aq[1].delta > 0.0f ? 2u : 0u) |
         (aq[2].delta > 0.0f ? 4u : 0u);
}

/* ------------------------------------------------------------ tables */

static size_t put_varint(uint8_t *p, uint32_t v)
{
  size_t n = 0;
  while (v >= 0x80u) {
    p[n++] = (uint8_t)(v | 0x80u);
    v >>= 7;
  }
  p[n++] = (uint8_t)v;
  return n;
}

/* LEB128, at most VARINT_MAX_BYTES bytes, no superfluous trailing group. */
static int get_varint(const uint8_t *p, size_t size, size_t *pos, uint32_t *v)
{
  uint32_t x = 0;
  for (unsigned i = 0; i < VARINT_MAX_BYTES; i++) {
    if (*pos >= size)
      return WF_ERR_CORRUPT;
    uint32_t b = p[(*pos)++];
    x |= (b & 0x7Fu) << (7u * i);
    if (!(b & 0x80u)) {
      if (i > 0 && b == 0)
        return WF_ERR_CORRUPT;
      *v = x;
      return WF_OK;
    }
  }
  return WF_ERR_CORRUPT;
}

static size_t varint_size(uint32_t v)
{
  return v < (1u << 7) ? 1u : v < (1u << 14) ? 2u : 3u;
}

/* Bytes of the table entries of nodes [n0, n1). */
static size_t table_size(const AxisQuant *axes, uint32_t n0, uint32_t n1)
{
  size_t size = n1 - n0;
  for (uint32_t a = 3u * n0; a < 3u * n1; a++)
    if (axes[a].delta > 0.0f)
      size += 4u + varint_size((uint32_t)(-axes[a].qlo)) + varint_size((uint32_t)axes[a].qhi);
  return size;
}

/* Writes the table entries of nodes [n0, n1). */
static size_t table_write(const AxisQuant *axes, uint32_t n0, uint32_t n1, uint8_t *out)
{
  size_t pos = 0;
  for (uint32_t n = n0; n < n1; n++) {
    const AxisQuant *aq = axes + 3u * n;
    unsigned anim = axes_animated(aq);
    out[pos++] = (uint8_t)anim;
    for (unsigned i = 0; i < 3; i++) {
      if (!(anim & (1u << i)))
        continue;
      wf_put_lef32(out + pos, aq[i].delta);
      pos += 4;
      pos += put_varint(out + pos, (uint32_t)(-aq[i].qlo));
      pos += put_varint(out + pos, (uint32_t)aq[i].qhi);
    }
  }
  return pos;
}

/* Reads one node's table entry into aq[0..2]. */
static int table_read_node(const uint8_t *data, size_t size, size_t *pos, AxisQuant *aq)
{
  {
    if (*pos >= size)
      return WF_ERR_CORRUPT;
    unsigned anim = data[(*pos)++];
    if (anim & ~7u)
      return WF_ERR_CORRUPT;
    for (unsigned i = 0; i < 3; i++) {
      aq[i].delta = 0.0f;
      aq[i].qlo = aq[i].qhi = 0;
      if (!(anim & (1u << i)))
        continue;
      if (size - *pos < 4)
        return WF_ERR_CORRUPT;
      float delta = wf_get_lef32(data + *pos);
      *pos += 4;
      uint32_t nlo, hi;
      if (get_varint(data, size, pos, &nlo) || get_varint(data, size, pos, &hi))
        return WF_ERR_CORRUPT;
      if (!(delta > 0.0f && delta <= FLT_MAX) || nlo + hi > (uint32_t)TABLE_SPAN_MAX)
        return WF_ERR_CORRUPT;
      aq[i].delta = delta;
      aq[i].qlo = -(int32_t)nlo;
      aq[i].qhi = (int32_t)hi;
    }
  }
  return WF_OK;
}

/* ------------------------------------------------------------ range modes */

/* The largest extent of the scene's bounding box, or 0. */
static float scene_extent(const WfScene *scene)
{
  float smin[3], smax[3], ext = 0.0f;
  wf_scene_bounds(scene, smin, smax);
  for (unsigned i = 0; i < 3; i++)
    if (smax[i] - smin[i] > ext)
      ext = smax[i] - smin[i];
  return ext;
}

/* FIXED/ADAPTIVE start: [-range, +range]. range <= 0: FIXED takes a quarter
 * of the node's extent on the axis, else of its largest extent, else of the
 * scene's, else 1; ADAPTIVE takes ADAPTIVE_INITIAL of the scene's largest
 * extent (else of 1) for every node and axis: how far a node moves has
 * little to do with its own size (lips and eyelids are small and move most),
 * and the ranges widen as soon as a frame needs it. 1/32 and a margin of 1/4
 * were the best of a sweep over the talking head and the three shared
 * sequences (rate-distortion against sequence mode at equal bitrate). */
#define ADAPTIVE_INITIAL (1.0f / 32.0f)
void wf_quant_fixed_ranges(WfEncoder *enc)
{
  const WfScene *scene = enc->scene;
  const float scene_ext = scene_extent(scene);
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    const WfNode *node = &scene->nodes[n];
    float ext[3] = {0, 0, 0}, lo[3], hi[3], node_ext = 0.0f;
    for (uint32_t v = 0; v < node->num_vertices; v++)
      for (unsigned i = 0; i < 3; i++) {
        float x = node->positions[3u * v + i];
        if (v == 0 || x < lo[i])
          lo[i] = x;
        if (v == 0 || x > hi[i])
          hi[i] = x;
      }
    if (node->num_vertices)
      for (unsigned i = 0; i < 3; i++) {
        ext[i] = hi[i] - lo[i];
        if (ext[i] > node_ext)
          node_ext = ext[i];
      }
    for (unsigned i = 0; i < 3; i++) {
      float r = enc->params.range;
      if (!(r > 0.0f)) {
        if (enc->params.range_mode == WF_RANGE_ADAPTIVE) {
          r = ADAPTIVE_INITIAL * (scene_ext > 0.0f ? scene_ext : 1.0f);
        } else {
          float e = ext[i] > 0.0f      ? ext[i]
                    : node_ext > 0.0f  ? node_ext
                    : scene_ext > 0.0f ? scene_ext
                                       : 4.0f;
          r = 0.25f * e;
        }
      }
      r = r > RANGE_MAX ? RANGE_MAX : r;
      enc->dmin[3u * n + i] = -r;
      enc->dmax[3u * n + i] = r;
    }
  }
}

int wf_encoder_set_sequence_ranges(WfEncoder *enc, const float *frames, uint32_t num_frames)
{
  if (!enc || !frames || num_frames == 0)
    return WF_ERR_BAD_ARG;
  const WfScene *scene = enc->scene;
  size_t nf = 3u * (size_t)scene->num_vertices;
  for (size_t j = 0; j < nf * num_frames; j++)
    if (!isfinite(frames[j]))
      return WF_ERR_BAD_ARG;
  /* The range includes displacement 0: the reference model is the paper's
   * I0, and an unmoved vertex must stay representable (q = 0). */
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    uint32_t first = enc->offset[n], count = scene->nodes[n].num_vertices;
    for (uint32_t f = 0; f < num_frames; f++) {
      const float *fr = frames + nf * f + 3u * first;
      const float *rf = enc->ref + 3u * first;
      for (uint32_t j = 0; j < 3u * count; j++) {
        float d = fr[j] - rf[j];
        unsigned i = j % 3u;
        if (d < lo[i])
          lo[i] = d;
        if (d > hi[i])
          hi[i] = d;
      }
    }
    for (unsigned i = 0; i < 3; i++) {
      enc->dmin[3u * n + i] = lo[i] < -RANGE_MAX ? -RANGE_MAX : lo[i];
      enc->dmax[3u * n + i] = hi[i] > RANGE_MAX ? RANGE_MAX : hi[i];
    }
  }
  enc->has_ranges = 1;
  enc->table_dirty = 1;
  enc->force_key = 1;
  return WF_OK;
}

/* ------------------------------------------------------------ quantising */

/* Builds the quantiser table for the current ranges and levels. */
static void build_table(const WfEncoder *enc, QuantTable *t, uint32_t id)
{
  const double steps = (double)(enc->levels - 1u);
  t->id = id & 0xFFu;
  for (uint32_t a = 0; a < 3u * enc->scene->num_nodes; a++) {
    AxisQuant *aq = &t->axes[a];
    double lo = enc->dmin[a], hi = enc->dmax[a];
    double r = hi - lo;
    float delta = (float)(r / steps);
    aq->delta = 0.0f;
    aq->qlo = aq->qhi = 0;
    if (!(r > 0.0) || !(delta > 0.0f) || !(delta <= FLT_MAX))
      continue;
    const double lv = (double)enc->levels;
    double qlo = floor(lo / delta + 0.5), qhi = floor(hi / delta + 0.5);
    qlo = qlo < -lv ? -lv : qlo;
    qhi = qhi > lv ? lv : qhi;
    if (qhi - qlo > lv) {
      if (-qlo > qhi)
        qlo = qhi - lv;
      else
        qhi = qlo + lv;
    }
    aq->delta = delta;
    aq->qlo = (int32_t)qlo;
    aq->qhi = (int32_t)qhi;
  }
}

/* Records a clipped sample for ADAPTIVE: its displacement from the
 * reference and, in P-frames, its prediction error. */
static void note_clip(WfEncoder *enc, uint32_t a, float d, double e, WfFrameType type)
{
  d = d < -RANGE_MAX ? -RANGE_MAX : d > RANGE_MAX ? RANGE_MAX : d;
  if (!enc->clip_axis[a] || d < enc->clip_lo[a])
    enc->clip_lo[a] = d;
  if (!enc->clip_axis[a] || d > enc->clip_hi[a])
    enc->clip_hi[a] = d;
  if (type != WF_FRAME_I) {
    float m = (float)fabs(e);
    m = m > RANGE_MAX ? RANGE_MAX : m;
    if (m > enc->clip_motion[a])
      enc->clip_motion[a] = m;
  }
  enc->clip_axis[a] = 1;
}

/* The prediction of the paper profile: quantises node n into enc->q (zero on
 * axes never coded) and writes the reconstruction of the non-zero symbols
 * into enc->scratch (which holds the base); returns 1 when any symbol is
 * non-zero. */
static int quantise_node(WfEncoder *enc, uint32_t n, WfFrameType type, const AxisQuant *aq,
                         unsigned anim, const float *frame, const float *base,
                         uint32_t *clipped)
{
  uint32_t first = enc->offset[n], count = enc->scene->nodes[n].num_vertices;
  const float *s = frame + 3u * first, *b = base + 3u * first;
  float *rec = enc->scratch + 3u * first;
  int32_t *q = enc->q + 3u * first;
  int32_t any = 0;
  for (unsigned i = 0; i < 3; i++) {
    if (!(anim & (1u << i))) {
      for (uint32_t v = 0; v < count; v++)
        q[3u * v + i] = 0;
      continue;
    }
    int32_t lo, hi;
    symbol_bounds(&aq[i], type, &lo, &hi);
    const double inv = 1.0 / (double)aq[i].delta;
    const double tlo = (double)lo - 1.0, thi = (double)hi + 1.0;
    for (uint32_t v = 0; v < count; v++) {
      double e = (double)s[3u * v + i] - (double)b[3u * v + i];
      double t = e * inv;
      t = t < tlo ? tlo : t > thi ? thi : t;
      int32_t qq = (int32_t)(t + (t >= 0.0 ? 0.5 : -0.5));
      if (qq < lo || qq > hi) {
        qq = qq < lo ? lo : hi;
        (*clipped)++;
        if (enc->params.range_mode == WF_RANGE_ADAPTIVE)
          note_clip(enc, 3u * n + i, s[3u * v + i] - enc->ref[3u * (first + v) + i], e, type);
      }
      if (qq) {
        float r = reconstruct(b[3u * v + i], qq, aq[i].delta);
        if (fabsf(r) <= FLT_MAX) {
          rec[3u * v + i] = r;
        } else {
          /* Only near FLT_MAX: keep the decoder's output finite. */
          qq = 0;
          (*clipped)++;
        }
      }
      q[3u * v + i] = qq;
      any |= qq;
    }
  }
  return any != 0;
}

/* Estimated bits of the vertices of node n (for choosing slice ranges; the
 * slice coder corrects it by the ratio it measures): prefix sums into
 * enc->cost. */
static void estimate_node(WfEncoder *enc, uint32_t n, unsigned anim)
{
  uint32_t first = enc->offset[n], count = enc->scene->nodes[n].num_vertices;
  const int32_t *q = enc->q + 3u * first;
  double acc = enc->cost[first];
  for (uint32_t v = 0; v < count; v++) {
    if (enc->node_any[n])
      for (unsigned i = 0; i < 3; i++) {
        if (!(anim & (1u << i)))
          continue;
        int32_t qq = q[3u * v + i];
        uint32_t mag = (uint32_t)(qq < 0 ? -qq : qq);
        acc += mag ? 4.0 + magnitude_class(mag) : 0.4;
      }
    enc->cost[first + v + 1u] = acc;
  }
}

/* Quantises the whole frame; returns 1 when any symbol is non-zero. */
static int quantise_frame(WfEncoder *enc, WfFrameType type, const QuantTable *tab,
                          const float *frame, const float *base, uint32_t *clipped)
{
  const WfScene *scene = enc->scene;
  int any = 0;
  *clipped = 0;
  if (enc->params.range_mode == WF_RANGE_ADAPTIVE) {
    memset(enc->clip_axis, 0, 3u * (size_t)scene->num_nodes);
    memset(enc->clip_motion, 0, 3u * (size_t)scene->num_nodes * sizeof(float));
  }
  memcpy(enc->scratch, base, 3u * (size_t)scene->num_vertices * sizeof(float));
  enc->cost[0] = 0.0;
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    const AxisQuant *aq = tab->axes + 3u * n;
    unsigned anim = axes_animated(aq);
    uint32_t count = scene->nodes[n].num_vertices;
    enc->node_any[n] = 0;
    if (anim && count)
      enc->node_any[n] = (uint8_t)quantise_node(enc, n, type, aq, anim, frame, base, clipped);
    else
      memset(enc->q + 3u * (size_t)enc->offset[n], 0, 3u * (size_t)count * sizeof(int32_t));
    any |= enc->node_any[n];
    if (enc->max_slice)
      estimate_node(enc, n, anim);
  }
  return any;
}

/* ADAPTIVE: widens every node/axis that clipped so that its range covers the
 * clipped displacements and its span the clipped P-frame errors, each with a
 * margin of ADAPTIVE_MARGIN of the new span on the side that overflowed.
 * Returns 1 when a range changed (then the frame is quantised again as an
 * I-frame with a new table), 0 at the limits. */
#define ADAPTIVE_MARGIN 0.25
static int widen_ranges(WfEncoder *enc)
{
  int widened = 0;
  for (uint32_t a = 0; a < 3u * enc->scene->num_nodes; a++) {
    if (!enc->clip_axis[a])
      continue;
    enc->clip_axis[a] = 0;
    double lo = enc->dmin[a], hi = enc->dmax[a];
    double nlo = enc->clip_lo[a] < lo ? enc->clip_lo[a] : lo;
    double nhi = enc->clip_hi[a] > hi ? enc->clip_hi[a] : hi;
    double need = (1.0 + 2.0 * ADAPTIVE_MARGIN) * enc->clip_motion[a];
    double span = nhi - nlo > need ? nhi - nlo : need;
    double margin = ADAPTIVE_MARGIN * span;
    if (nlo < lo)
      nlo -= margin;
    if (nhi > hi)
      nhi += margin;
    if (nhi - nlo < need) {
      double grow = 0.5 * (need - (nhi - nlo));
      nlo -= grow;
      nhi += grow;
    }
    float flo = (float)(nlo < -RANGE_MAX ? -RANGE_MAX : nlo);
    float fhi = (float)(nhi > RANGE_MAX ? RANGE_MAX : nhi);
    if (flo < enc->dmin[a] || fhi > enc->dmax[a]) {
      enc->dmin[a] = flo < enc->dmin[a] ? flo : enc->dmin[a];
      enc->dmax[a] = fhi > enc->dmax[a] ? fhi : enc->dmax[a];
      widened = 1;
    }
  }
  if (widened)
    enc->table_dirty = 1;
  return widened;
}

/* ------------------------------------------------------------ encoder pass */

int wf_quant_prepare(WfEncoder *enc, const float *frame, WfEncodeCtx *c, WfFrameInfo *fi)
{
  if (!enc->has_ranges)
    return WF_ERR_NO_REFERENCE;
  WfFrameType type = c->type;
  /* Quantise; in ADAPTIVE mode a frame that clips is quantised again as an
   * I-frame with wider ranges, so that no output frame carries clipping
   * error short of the format's limits. The table a frame uses is
   * committed only on success. */
  unsigned ti;
  int any;
  for (uint32_t attempt = 0;; attempt++) {
    ti = enc->cur_table;
    if (type == WF_FRAME_I && (enc->table_dirty || !enc->has_table)) {
      ti ^= 1u;
      build_table(enc, &enc->table[ti], enc->table[enc->cur_table].id + 1u);
    }
    const float *base = type == WF_FRAME_I ? enc->ref : enc->recon;
    any = quantise_frame(enc, type, &enc->table[ti], frame, base, &fi->clipped);
    if (enc->params.range_mode != WF_RANGE_ADAPTIVE || !fi->clipped ||
        attempt + 1u >= ADAPTIVE_MAX_ATTEMPTS || !widen_ranges(enc))
      break;
    type = WF_FRAME_I;
    fi->recoded++;
  }
  /* Nothing to code: an EMPTY frame, just the header. */
  if (type == WF_FRAME_P && !any)
    type = WF_FRAME_EMPTY;
  c->type = type;
  c->ti = ti;
  c->table_id = enc->table[ti].id;
  c->table = type == WF_FRAME_I;
  c->version = WF_FRAME_VERSION;
  return WF_OK;
}

size_t wf_quant_table_size(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t n0,
                           uint32_t n1)
{
  return table_size(enc->table[c->ti].axes, n0, n1);
}

void wf_quant_table_write(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t n0, uint32_t n1,
                          uint8_t *out)
{
  table_write(enc->table[c->ti].axes, n0, n1, out);
}

/* Chosen on the estimate: whole nodes while they fit the budget; a node
 * that does not fit ends the slice before it if it fits a slice of its own,
 * else it is split. At least one vertex. */
uint32_t wf_quant_plan_slice(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t pos,
                             size_t budget, double ratio)
{
  (void)budget; /* planned on the full slice size; code_slices shrinks */
  const QuantTable *tab = &enc->table[c->ti];
  const uint32_t nv = enc->scene->num_vertices, nn = enc->scene->num_nodes;
  const double avail =
      8.0 * ((double)enc->max_slice - WF_SLICE_HEADER_SIZE - WF_RC_FLUSH_BYTES - 2.0);
  const double *cost = enc->cost;
  double used = 0.0;
  uint32_t end = pos;
  while (end < nv) {
    uint32_t n = wf_frame_node_of_vertex(enc->offset, nn, end);
    uint32_t a = end, b = enc->offset[n + 1u];
    double fixed =
        2.0 + (c->type == WF_FRAME_I ? 8.0 * (double)table_size(tab->axes, n, n + 1u) : 0.0);
    double seg = ratio * (cost[b] - cost[a]);
    if (used + fixed + seg <= avail) {
      used += fixed + seg;
      end = b;
      continue;
    }
    if (end > pos && a == enc->offset[n] && fixed + seg <= avail)
      break;
    /* The largest prefix of the segment that fits. */
    double room = (avail - used - fixed) / (ratio > 0.0 ? ratio : 1.0);
    uint32_t lo = a, hi = b; /* cost[lo] - cost[a] <= room < cost[hi] - cost[a] */
    while (hi - lo > 1u) {
      uint32_t mid = lo + (hi - lo) / 2u;
      if (cost[mid] - cost[a] <= room)
        lo = mid;
      else
        hi = mid;
    }
    if (lo > a)
      end = lo;
    else if (end == pos)
      end = a + 1u;
    break;
  }
  return end;
}

/* Node segments in node-table order starting with node n0 (the node holding
 * v0), as one range-coder stream: a NodeMask bit per animated segment (with
 * its own two models), then the profile's coding of the segment. */
size_t wf_quant_code_range(WfEncoder *enc, const WfEncodeCtx *c, uint32_t n0, uint32_t v0,
                           uint32_t v1, uint8_t *out, size_t capacity, int *overflow,
                           WfFrameInfo *fi, double *node_bits, WfQuantEncNode node,
                           void *models)
{
  const WfScene *scene = enc->scene;
  const QuantTable *tab = &enc->table[c->ti];
  WfBitModel nm[2]; /* NodeMask bit | previous node's bit */
  wf_rc_bit_init(nm, 2);
  WfRcEncoder rc;
  wf_rc_enc_init(&rc, out, capacity, enc->log2);
  unsigned prev_node = 0;
  for (uint32_t n = n0; n < scene->num_nodes && enc->offset[n] < v1; n++) {
    const AxisQuant *aq = tab->axes + 3u * n;
    unsigned anim = axes_animated(aq);
    uint32_t a = enc->offset[n] > v0 ? enc->offset[n] : v0;
    uint32_t b = enc->offset[n + 1u] < v1 ? enc->offset[n + 1u] : v1;
    if (!anim || a >= b)
      continue;
    const int32_t *q = enc->q + 3u * (size_t)a;
    const uint32_t count = b - a;
    unsigned flag = 0;
    if (enc->node_any[n])
      for (uint32_t j = 0; j < 3u * count && !flag; j++)
        flag = q[j] != 0;
    wf_rc_enc_bit(&rc, &nm[prev_node], flag, node_bits);
    prev_node = flag;
    if (!flag)
      continue;
    fi->nodes_coded++;
    node(models, &rc, enc, n, a, b, anim, fi);
  }
  size_t bytes = wf_rc_enc_finish(&rc, overflow);
  return *overflow ? rc.pos : bytes;
}

void wf_quant_commit(WfEncoder *enc, const WfEncodeCtx *c)
{
  if (c->ti != enc->cur_table || !enc->has_table) {
    enc->cur_table = c->ti;
    enc->has_table = 1;
    enc->table_dirty = 0;
  }
}

/* ------------------------------------------------------------ decoder pass */

int wf_quant_dec_begin(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *data, size_t size,
                       int sliced)
{
  (void)data;
  (void)size;
  const WfScene *scene = dec->scene;
  if (!sliced && c->type == WF_FRAME_P)
    for (uint32_t n = 0; n < scene->num_nodes; n++)
      if (!dec->node_ok[n])
        return WF_ERR_NO_REFERENCE; /* part of the table's I-frame was lost */
  if (c->type == WF_FRAME_I) {
    /* Nodes without vertices need no entry; the others get theirs from the
     * frame or the slices that cover them, or stay unknown. */
    for (uint32_t n = 0; n < scene->num_nodes; n++) {
      dec->node_ok_scratch[n] = scene->nodes[n].num_vertices == 0;
      memset(dec->table_scratch + 3u * n, 0, 3u * sizeof(AxisQuant));
    }
  }
  c->axes = c->type == WF_FRAME_I ? dec->table_scratch : dec->table.axes;
  return WF_OK;
}

int wf_quant_dec_table(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *p, size_t size,
                       size_t *pos, uint32_t n0, uint32_t n1)
{
  (void)c;
  const WfScene *scene = dec->scene;
  for (uint32_t n = n0; n < n1; n++) {
    AxisQuant aq[3];
    int st = table_read_node(p, size, pos, aq);
    if (st)
      return st;
    AxisQuant *dst = dec->table_scratch + 3u * n;
    if (dec->node_ok_scratch[n] && scene->nodes[n].num_vertices) {
      /* Another slice of this node: the entries must agree. */
      for (unsigned i = 0; i < 3; i++)
        if (memcmp(&aq[i].delta, &dst[i].delta, sizeof(float)) || aq[i].qlo != dst[i].qlo ||
            aq[i].qhi != dst[i].qhi)
          return WF_ERR_CORRUPT;
    }
    memcpy(dst, aq, sizeof(aq));
    dec->node_ok_scratch[n] = 1;
  }
  return WF_OK;
}

int wf_quant_dec_usable(const WfDecoder *dec, const WfDecodeCtx *c, uint32_t n0, uint32_t n1)
{
  (void)c;
  int usable = 1;
  for (uint32_t n = n0; n < n1 && usable; n++)
    usable = dec->node_ok[n];
  return usable;
}

int wf_quant_decode_range(WfDecoder *dec, const WfDecodeCtx *c, uint32_t n0, uint32_t v0,
                          uint32_t v1, const uint8_t *data, size_t size, WfFrameInfo *fi,
                          double *node_bits, WfQuantDecNode node, void *models)
{
  const WfScene *scene = dec->scene;
  WfBitModel nm[2];
  wf_rc_bit_init(nm, 2);
  WfRcDecoder rc;
  wf_rc_dec_init(&rc, data, size, dec->log2);
  unsigned prev_node = 0;
  for (uint32_t n = n0; n < scene->num_nodes && dec->offset[n] < v1; n++) {
    const AxisQuant *aq = c->axes + 3u * n;
    unsigned anim = axes_animated(aq);
    uint32_t a = dec->offset[n] > v0 ? dec->offset[n] : v0;
    uint32_t b = dec->offset[n + 1u] < v1 ? dec->offset[n + 1u] : v1;
    if (!anim || a >= b)
      continue;
    unsigned flag = wf_rc_dec_bit(&rc, &nm[prev_node], node_bits);
    prev_node = flag;
    if (!flag)
      continue;
    fi->nodes_coded++;
    int st = node(models, &rc, dec, c, n, a, b, anim, fi);
    if (st)
      return st;
  }
  return wf_rc_dec_finish(&rc) ? WF_OK : WF_ERR_CORRUPT;
}

/* Makes the I-frame table in table_scratch/node_ok_scratch the current one. */
void wf_quant_dec_commit(WfDecoder *dec, const WfDecodeCtx *c)
{
  if (!c->table)
    return;
  AxisQuant *t = dec->table.axes;
  dec->table.axes = dec->table_scratch;
  dec->table_scratch = t;
  uint8_t *o = dec->node_ok;
  dec->node_ok = dec->node_ok_scratch;
  dec->node_ok_scratch = o;
}
