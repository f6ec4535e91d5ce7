/*
 * Frame coding: the paper's DPCM coder (FORMAT.md, "Frames").
 *
 * I-frames code the displacement from the reference model, P-frames the
 * prediction error against the previous decoded frame; both through one
 * uniform quantiser per node and axis, BIFS-Anim-like masks and the adaptive
 * range coder of rangecoder.h, whose models restart with every frame (or
 * with every slice, FORMAT.md "Slices").
 *
 * Encoding runs in two stages: the whole frame is quantised first (so that
 * ADAPTIVE mode can widen its ranges and quantise the same frame again as an
 * I-frame before a single bit is coded), then vertex ranges are entropy
 * coded: one range covering every vertex for an unsliced frame, or a range
 * per slice. Prediction (quantise_node) and context modelling (code_range,
 * decode_range with mask_context and the value models) are small functions
 * so that a second profile can replace them.
 */
#include "wireframe.h"
#include "rangecoder.h"
#include "frame_internal.h"
#include "bytes.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define FRAME_VERSION WF_FRAME_VERSION
#define FRAME_HEADER_SIZE WF_FRAME_HEADER_SIZE
#define FRAME_PROFILE_PAPER WF_FRAME_PROFILE_PAPER
#define FRAME_PROFILE_PREDICTIVE WF_FRAME_PROFILE_PREDICTIVE
#define FRAME_TYPE_SLICE WF_FRAME_TYPE_SLICE
#define SLICE_HEADER_SIZE WF_SLICE_HEADER_SIZE
/* Largest first vertex + count a slice header can hold (u24 fields). */
#define SLICE_VERTEX_LIMIT (1u << 24)
/* ADAPTIVE: quantisation attempts of one frame (the first, then I-frames
 * with wider ranges); more are only needed at the format's limits. */
#define ADAPTIVE_MAX_ATTEMPTS 4u
/* Magnitude classes k = floor(log2 |q|): |q| <= WF_LEVELS_MAX + 1 < 2^17. */
#define NUM_CLASSES 17u
/* Largest qhi - qlo a table may carry. */
#define TABLE_SPAN_MAX ((int32_t)WF_LEVELS_MAX)
#define VARINT_MAX_BYTES 3u
#define TABLE_AXIS_MAX_BYTES (4u + 2u * VARINT_MAX_BYTES)
#define TABLE_NODE_MAX_BYTES (1u + 3u * TABLE_AXIS_MAX_BYTES)
/* Displacement ranges are clamped to +-RANGE_MAX so that steps, symbols
 * times steps and reconstructions stay far from overflow. */
#define RANGE_MAX 1e30f

/* Every adaptive model of one frame; reset to the fixed initial state at the
 * start of each frame. */
typedef struct Models {
  WfBitModel node[2];              /* NodeMask bit | previous node's bit */
  WfBitModel vmask[3][8];          /* VertexMask bit | see mask_context */
  WfSymModel cls[3];               /* magnitude class per axis */
  WfBitModel hi1[3][NUM_CLASSES];  /* first bit below the leading one */
  WfBitModel hi2[3][NUM_CLASSES][2]; /* second bit | first bit */
  WfBitModel sign[3][3];           /* sign | previous coded sign on the axis */
} Models;


/* ------------------------------------------------------------ shared */

static void models_init(Models *m)
{
  wf_rc_bit_init(m->node, 2);
  wf_rc_bit_init(&m->vmask[0][0], 3 * 8);
  for (unsigned i = 0; i < 3; i++)
    wf_rc_sym_init(&m->cls[i], NUM_CLASSES);
  wf_rc_bit_init(&m->hi1[0][0], 3 * NUM_CLASSES);
  wf_rc_bit_init(&m->hi2[0][0][0], 3 * NUM_CLASSES * 2);
  wf_rc_bit_init(&m->sign[0][0], 3 * 3);
}

static unsigned axes_animated(const AxisQuant *aq)
{
  return (aq[0].delta > 0.0f ? 1u : 0u) | (aq[1].delta > 0.0f ? 2u : 0u) |
         (aq[2].delta > 0.0f ? 4u : 0u);
}

/* Bounds of a symbol: I-frames [qlo, qhi], P-frames +-(qhi - qlo + 1). */
static void symbol_bounds(const AxisQuant *aq, WfFrameType type, int32_t *lo,
                          int32_t *hi)
{
  if (type == WF_FRAME_I) {
    *lo = aq->qlo;
    *hi = aq->qhi;
  } else {
    *hi = aq->qhi - aq->qlo + 1;
    *lo = -*hi;
  }
}

/* The reconstruction rule, identical in encoder and decoder: the product
 * rounded to binary32, then the sum (two statements: no fused multiply-add). */
static inline float reconstruct(float base, int32_t q, float delta)
{
  float step = (float)q * delta;
  return base + step;
}

static uint32_t *node_offsets(const WfScene *scene, uint32_t *max_nv)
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

static void write_header(uint8_t *out, unsigned profile, WfFrameType type,
                         uint32_t number, uint32_t checksum16, uint32_t table_id)
{
  out[0] = (uint8_t)((FRAME_VERSION << 4) | (profile << 2) | (uint32_t)type);
  wf_put_le16(out + 1, number & 0xFFFFu);
  wf_put_le16(out + 3, checksum16);
  out[5] = (uint8_t)table_id;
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
static size_t table_write(const AxisQuant *axes, uint32_t n0, uint32_t n1,
                          uint8_t *out)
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
static int table_read_node(const uint8_t *data, size_t size, size_t *pos,
                           AxisQuant *aq)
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

/* Node containing vertex v (v < num_vertices): the last node with
 * offset <= v that has vertices. */
static uint32_t node_of_vertex(const uint32_t *offset, uint32_t num_nodes,
                               uint32_t v)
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

/* Context of a VertexMask bit: the previous vertex's bit on the same axis,
 * and this vertex's bits on the axes coded before. */
static inline unsigned mask_context(unsigned axis, unsigned prev, unsigned bits)
{
  return prev | ((bits & ((1u << axis) - 1u)) << 1);
}

static inline unsigned magnitude_class(uint32_t m)
{
#if defined(__GNUC__)
  return 31u - (unsigned)__builtin_clz(m);
#else
  unsigned k = 0;
  while (m >>= 1)
    k++;
  return k;
#endif
}

/* ------------------------------------------- profile predictive */

/* FORMAT.md, "Profile: predictive": the paper's signal and quantiser, the
 * symbols coded with the face neighbours already decoded. N(v): the distinct
 * vertices u < v of v's node joined to v by a face edge, node-local indices,
 * ascending; only those inside the coded vertex range [v0, v1) count. */
#define PRED_CLASSES 18u  /* |q - pred| <= 2 (WF_LEVELS_MAX + 1) < 2^18 */
#define PRED_SUB_CTX 5u
#define PRED_THRESHOLD 2u /* subtract the prediction when |pred| >= this */

typedef struct PredModels {
  WfBitModel vmask[3][8][4];         /* paper context x neighbour context */
  WfSymModel cls[3][2];              /* direct: q != 0 | |pred| (0 or 1) */
  WfSymModel zcls[3][PRED_SUB_CTX];  /* subtracted: q - pred | neighbours' magnitude */
  WfBitModel hi1[3][PRED_CLASSES];
  WfBitModel hi2[3][PRED_CLASSES][2];
  WfBitModel sign[3][3][3];          /* sign | sign(pred) (direct only), previous sign */
} PredModels;

static void pred_models_init(PredModels *m)
{
  wf_rc_bit_init(&m->vmask[0][0][0], 3 * 8 * 4);
  for (unsigned i = 0; i < 3; i++) {
    for (unsigned c = 0; c < 2; c++)
      wf_rc_sym_init(&m->cls[i][c], PRED_CLASSES - 1u);
    for (unsigned c = 0; c < PRED_SUB_CTX; c++)
      wf_rc_sym_init(&m->zcls[i][c], PRED_CLASSES + 1u);
  }
  wf_rc_bit_init(&m->hi1[0][0], 3 * PRED_CLASSES);
  wf_rc_bit_init(&m->hi2[0][0][0], 3 * PRED_CLASSES * 2);
  wf_rc_bit_init(&m->sign[0][0][0], 3 * 3 * 3);
}

static void neighbours_free(Neighbours *nb)
{
  free(nb->start);
  free(nb->list);
  nb->start = nb->list = NULL;
}

static int cmp_u32(const void *a, const void *b)
{
  uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
  return (x > y) - (x < y);
}

/* Built once per encoder/decoder: O(face indices log degree). */
static int neighbours_build(const WfScene *scene, Neighbours *nb)
{
  size_t total = 0;
  for (uint32_t n = 0; n < scene->num_nodes; n++)
    total += scene->nodes[n].face_start[scene->nodes[n].num_faces];
  nb->start = calloc((size_t)scene->num_vertices + 1u, sizeof(uint32_t));
  nb->list = malloc((total + 1u) * sizeof(uint32_t));
  if (!nb->start || !nb->list) {
    neighbours_free(nb);
    return WF_ERR_NOMEM;
  }
  /* Count (with duplicates), place, then sort and dedupe each list. */
  uint32_t *start = nb->start, first = 0;
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    const WfNode *node = &scene->nodes[n];
    for (uint32_t f = 0; f < node->num_faces; f++)
      for (uint32_t j = node->face_start[f], e = node->face_start[f + 1]; j < e; j++) {
        uint32_t a = node->face_index[j], b = node->face_index[j + 1 < e ? j + 1 : node->face_start[f]];
        if (a != b)
          start[first + (a > b ? a : b) + 1u]++;
      }
    first += node->num_vertices;
  }
  for (uint32_t v = 0; v < scene->num_vertices; v++)
    start[v + 1] += start[v];
  first = 0;
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    const WfNode *node = &scene->nodes[n];
    for (uint32_t f = 0; f < node->num_faces; f++)
      for (uint32_t j = node->face_start[f], e = node->face_start[f + 1]; j < e; j++) {
        uint32_t a = node->face_index[j], b = node->face_index[j + 1 < e ? j + 1 : node->face_start[f]];
        if (a == b)
          continue;
        uint32_t hi = a > b ? a : b, lo = a > b ? b : a;
        /* start[v] is advanced as a fill cursor and restored below. */
        nb->list[start[first + hi]++] = lo;
      }
    first += node->num_vertices;
  }
  /* start[v] now points at the end of v's list, i.e. the old start[v+1]. */
  uint32_t out = 0, begin = 0;
  for (uint32_t v = 0; v < scene->num_vertices; v++) {
    uint32_t end = start[v];
    uint32_t *l = nb->list + begin;
    uint32_t len = end - begin;
    if (len > 1)
      qsort(l, len, sizeof(uint32_t), cmp_u32);
    start[v] = out;
    for (uint32_t t = 0; t < len; t++)
      if (t == 0 || l[t] != l[t - 1])
        nb->list[out++] = l[t];
    begin = end;
  }
  start[scene->num_vertices] = out;
  return WF_OK;
}

/* Neighbour context of a VertexMask bit: 0 no neighbour in range, 1 none of
 * them has the bit, 2 fewer than half, 3 at least half. */
static inline unsigned pred_mask_ctx(uint32_t set, uint32_t n)
{
  return n == 0 ? 0u : set == 0 ? 1u : 2u * set < n ? 2u : 3u;
}

/* round(sum / n), halves up, in integers; n > 0. */
static inline int32_t pred_mean(int64_t sum, uint32_t n)
{
  int64_t num = 2 * sum + (int64_t)n, den = 2 * (int64_t)n;
  return (int32_t)(num >= 0 ? num / den : -((-num + den - 1) / den));
}

/* Context of a subtracted value: the neighbours' mean coded magnitude. */
static inline unsigned pred_sub_ctx(uint64_t msum, uint32_t n)
{
  uint64_t a = (2u * msum + n / 2u) / n;
  if (a >= 15u)
    return 4u;
  unsigned k = magnitude_class((uint32_t)a + 1u);
  return k < 4u ? k : 4u;
}

/* One value: magnitude class (with a zero symbol when zero_ok), bits below
 * the leading one as in the paper, sign. */
static inline void pred_enc_mag(WfRcEncoder *rc, PredModels *m, unsigned i,
                                WfSymModel *cls, int zero_ok, int32_t v,
                                unsigned psign, unsigned *prev_sign, double *bits)
{
  uint32_t mag = (uint32_t)(v < 0 ? -(int64_t)v : v);
  if (zero_ok && mag == 0) {
    wf_rc_enc_sym(rc, cls, 0, bits);
    return;
  }
  unsigned k = magnitude_class(mag);
  wf_rc_enc_sym(rc, cls, k + (zero_ok ? 1u : 0u), bits);
  if (k >= 1) {
    unsigned b1 = (mag >> (k - 1u)) & 1u;
    wf_rc_enc_bit(rc, &m->hi1[i][k], b1, bits);
    if (k >= 2) {
      wf_rc_enc_bit(rc, &m->hi2[i][k][b1], (mag >> (k - 2u)) & 1u, bits);
      if (k >= 3)
        wf_rc_enc_direct(rc, mag & ((1u << (k - 2u)) - 1u), k - 2u, bits);
    }
  }
  unsigned s = v < 0;
  wf_rc_enc_bit(rc, &m->sign[i][psign][*prev_sign], s, bits);
  *prev_sign = 1u + s;
}

static inline int32_t pred_dec_mag(WfRcDecoder *rc, PredModels *m, unsigned i,
                                   WfSymModel *cls, int zero_ok, unsigned psign,
                                   unsigned *prev_sign, double *bits)
{
  unsigned k = wf_rc_dec_sym(rc, cls, bits);
  if (zero_ok) {
    if (k == 0)
      return 0;
    k--;
  }
  uint32_t mag = 1u << k;
  if (k >= 1) {
    unsigned b1 = wf_rc_dec_bit(rc, &m->hi1[i][k], bits);
    mag |= b1 << (k - 1u);
    if (k >= 2) {
      mag |= wf_rc_dec_bit(rc, &m->hi2[i][k][b1], bits) << (k - 2u);
      if (k >= 3)
        mag |= wf_rc_dec_direct(rc, k - 2u, bits);
    }
  }
  unsigned s = wf_rc_dec_bit(rc, &m->sign[i][psign][*prev_sign], bits);
  *prev_sign = 1u + s;
  return s ? -(int32_t)mag : (int32_t)mag;
}

/* Codes the VertexMasks and values of node vertices [v0, v1) (node-local)
 * of a node whose first vertex is first. q holds 3 symbols per vertex,
 * indexed node-locally; row is scratch of v1 entries. */
static void pred_enc_node(WfRcEncoder *rc, PredModels *m, const Neighbours *nb,
                          uint32_t first, uint32_t v0, uint32_t v1,
                          unsigned anim, const int32_t *q, int32_t *row,
                          WfFrameInfo *fi)
{
  const uint32_t *start = nb->start + first, *list = nb->list;
  unsigned pm[3] = {0, 0, 0};
  for (uint32_t v = v0; v < v1; v++) {
    unsigned bits = 0;
    uint32_t set[3] = {0, 0, 0}, n = 0;
    for (uint32_t t = start[v]; t < start[v + 1]; t++) {
      uint32_t u = list[t];
      if (u < v0)
        continue;
      n++;
      set[0] += q[3u * u] != 0;
      set[1] += q[3u * u + 1] != 0;
      set[2] += q[3u * u + 2] != 0;
    }
    for (unsigned i = 0; i < 3; i++) {
      if (!(anim & (1u << i)))
        continue;
      unsigned b = q[3u * v + i] != 0;
      wf_rc_enc_bit(rc, &m->vmask[i][mask_context(i, pm[i], bits)][pred_mask_ctx(set[i], n)], b,
                    &fi->mask_bits[i]);
      pm[i] = b;
      bits |= b << i;
    }
  }
  for (unsigned i = 0; i < 3; i++) {
    if (!(anim & (1u << i)))
      continue;
    unsigned prev_sign = 0;
    double vb = 0.0;
    uint32_t coded = 0;
    for (uint32_t v = v0; v < v1; v++) {
      int32_t x = q[3u * v + i];
      row[v] = 0;
      if (!x)
        continue;
      uint32_t n = 0;
      int64_t qsum = 0;
      uint64_t msum = 0;
      for (uint32_t t = start[v]; t < start[v + 1]; t++) {
        uint32_t u = list[t];
        if (u < v0)
          continue;
        n++;
        qsum += q[3u * u + i];
        msum += (uint32_t)row[u];
      }
      int32_t pred = n ? pred_mean(qsum, n) : 0;
      uint32_t ap = (uint32_t)(pred < 0 ? -pred : pred);
      if (ap >= PRED_THRESHOLD) {
        int32_t r = x - pred;
        pred_enc_mag(rc, m, i, &m->zcls[i][pred_sub_ctx(msum, n)], 1, r, 0, &prev_sign, &vb);
        row[v] = r < 0 ? -r : r;
      } else {
        pred_enc_mag(rc, m, i, &m->cls[i][ap], 0, x, pred > 0 ? 1u : pred < 0 ? 2u : 0u,
                     &prev_sign, &vb);
        row[v] = x < 0 ? -x : x;
      }
      coded++;
    }
    fi->value_bits[i] += vb;
    fi->samples[i] += coded;
  }
}

/* Decodes what pred_enc_node coded: mask (v1 bytes, node-local) gets the
 * VertexMask bits, q (3 per vertex, node-local) the symbols; row is scratch.
 * lo/hi: the symbol bounds per axis. Returns WF_ERR_CORRUPT on an empty
 * mask, a symbol out of bounds or a failed range decoder. */
static int pred_dec_node(WfRcDecoder *rc, PredModels *m, const Neighbours *nb,
                         uint32_t first, uint32_t v0, uint32_t v1, unsigned anim,
                         const int32_t lo[3], const int32_t hi[3], uint8_t *mask,
                         int32_t *q, int32_t *row, WfFrameInfo *fi)
{
  const uint32_t *start = nb->start + first, *list = nb->list;
  unsigned pm[3] = {0, 0, 0}, any = 0;
  for (uint32_t v = v0; v < v1; v++) {
    unsigned bits = 0;
    uint32_t set[3] = {0, 0, 0}, n = 0;
    for (uint32_t t = start[v]; t < start[v + 1]; t++) {
      uint32_t u = list[t];
      if (u < v0)
        continue;
      n++;
      set[0] += mask[u] & 1u;
      set[1] += (mask[u] >> 1) & 1u;
      set[2] += (mask[u] >> 2) & 1u;
    }
    for (unsigned i = 0; i < 3; i++) {
      if (!(anim & (1u << i)))
        continue;
      unsigned b = wf_rc_dec_bit(rc, &m->vmask[i][mask_context(i, pm[i], bits)][pred_mask_ctx(set[i], n)],
                                 &fi->mask_bits[i]);
      pm[i] = b;
      bits |= b << i;
    }
    mask[v] = (uint8_t)bits;
    any |= bits;
  }
  if (!any || wf_rc_dec_failed(rc))
    return WF_ERR_CORRUPT;
  for (unsigned i = 0; i < 3; i++) {
    if (!(anim & (1u << i))) {
      for (uint32_t v = v0; v < v1; v++)
        q[3u * v + i] = 0;
      continue;
    }
    unsigned prev_sign = 0;
    double vb = 0.0;
    uint32_t coded = 0;
    for (uint32_t v = v0; v < v1; v++) {
      row[v] = 0;
      q[3u * v + i] = 0;
      if (!((mask[v] >> i) & 1u))
        continue;
      uint32_t n = 0;
      int64_t qsum = 0;
      uint64_t msum = 0;
      for (uint32_t t = start[v]; t < start[v + 1]; t++) {
        uint32_t u = list[t];
        if (u < v0)
          continue;
        n++;
        qsum += q[3u * u + i];
        msum += (uint32_t)row[u];
      }
      int32_t pred = n ? pred_mean(qsum, n) : 0;
      uint32_t ap = (uint32_t)(pred < 0 ? -pred : pred);
      int64_t x;
      if (ap >= PRED_THRESHOLD) {
        int32_t r = pred_dec_mag(rc, m, i, &m->zcls[i][pred_sub_ctx(msum, n)], 1, 0, &prev_sign, &vb);
        x = (int64_t)r + pred;
        row[v] = r < 0 ? -r : r;
      } else {
        x = pred_dec_mag(rc, m, i, &m->cls[i][ap], 0, pred > 0 ? 1u : pred < 0 ? 2u : 0u,
                         &prev_sign, &vb);
        row[v] = (int32_t)(x < 0 ? -x : x);
      }
      if (x == 0 || x < lo[i] || x > hi[i])
        return WF_ERR_CORRUPT;
      q[3u * v + i] = (int32_t)x;
      coded++;
    }
    fi->value_bits[i] += vb;
    fi->samples[i] += coded;
    if (wf_rc_dec_failed(rc))
      return WF_ERR_CORRUPT;
  }
  return WF_OK;
}

/* Decodes node n's vertices [a, b) (global) and writes the reconstruction of
 * the coded samples into dec->scratch, which holds base there. */
static int pred_decode_segment(WfDecoder *dec, WfRcDecoder *rc, PredModels *pm,
                               WfFrameType type, uint32_t n, const AxisQuant *aq,
                               unsigned anim, const float *base, uint32_t a,
                               uint32_t b, WfFrameInfo *fi)
{
  const uint32_t first = dec->offset[n], v0 = a - first, v1 = b - first;
  int32_t lo[3], hi[3];
  for (unsigned i = 0; i < 3; i++)
    symbol_bounds(&aq[i], type, &lo[i], &hi[i]);
  int st = pred_dec_node(rc, pm, &dec->nb, first, v0, v1, anim, lo, hi, dec->mask, dec->q,
                         dec->row, fi);
  if (st)
    return st;
  const float *bs = base + 3u * (size_t)first;
  float *rec = dec->scratch + 3u * (size_t)first;
  for (unsigned i = 0; i < 3; i++) {
    if (!(anim & (1u << i)))
      continue;
    const float delta = aq[i].delta;
    for (uint32_t v = v0; v < v1; v++) {
      int32_t qq = dec->q[3u * v + i];
      if (!qq)
        continue;
      float r = reconstruct(bs[3u * v + i], qq, delta);
      if (!(fabsf(r) <= FLT_MAX))
        return WF_ERR_CORRUPT;
      rec[3u * v + i] = r;
    }
  }
  return WF_OK;
}

/* ------------------------------------------------------------ encoder */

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
  return (p->profile == WF_PROFILE_PAPER || p->profile == WF_PROFILE_PREDICTIVE ||
          p->profile == WF_PROFILE_LOWDELAY) && max_error_valid(p->max_error) &&
         p->levels >= WF_LEVELS_MIN &&
         p->levels <= WF_LEVELS_MAX &&
         (p->range_mode == WF_RANGE_SEQUENCE || p->range_mode == WF_RANGE_FIXED ||
          p->range_mode == WF_RANGE_ADAPTIVE) &&
         isfinite(p->range);
}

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
static void fixed_ranges(WfEncoder *enc)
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
          float e = ext[i] > 0.0f ? ext[i] : node_ext > 0.0f ? node_ext
                                     : scene_ext > 0.0f ? scene_ext : 4.0f;
          r = 0.25f * e;
        }
      }
      r = r > RANGE_MAX ? RANGE_MAX : r;
      enc->dmin[3u * n + i] = -r;
      enc->dmax[3u * n + i] = r;
    }
  }
}

/* Worst case of the range-coded part: every decision costs at most
 * WF_RC_BIT_MAX_BITS (binary) or WF_RC_SYM_MAX_BITS (class), a vertex at most
 * 3 mask bits plus 3 samples of class, 2 adaptive bits, 15 direct bits (14 in
 * the paper profile, 15 for a predictive residual) and a sign. */
#define SAMPLE_MAX_BITS (WF_RC_SYM_MAX_BITS + 3u * WF_RC_BIT_MAX_BITS + 15u)
#define VERTEX_MAX_BITS (3u * WF_RC_BIT_MAX_BITS + 3u * SAMPLE_MAX_BITS)
/* What a slice adds on top of its vertices: header, one more table entry
 * and node bit than an unsliced frame would have, and the termination. */
#define SLICE_OVERHEAD_MAX (SLICE_HEADER_SIZE + TABLE_NODE_MAX_BYTES + 2u + \
                            WF_RC_FLUSH_BYTES + 5u)

static size_t compute_bound(const WfScene *scene, uint32_t max_slice)
{
  size_t bits = (size_t)scene->num_nodes * WF_RC_BIT_MAX_BITS +
                (size_t)scene->num_vertices * VERTEX_MAX_BITS;
  size_t b = FRAME_HEADER_SIZE + (size_t)scene->num_nodes * TABLE_NODE_MAX_BYTES +
             (bits + 7u) / 8u + WF_RC_FLUSH_BYTES + 4u;
  if (max_slice) {
    /* Every slice covers at least one vertex. */
    size_t slices = scene->num_vertices < WF_MAX_SLICES ? scene->num_vertices
                                                         : WF_MAX_SLICES;
    b += slices * SLICE_OVERHEAD_MAX;
  }
  return b;
}

WfEncoder *wf_encoder_new(const WfScene *scene, const WfEncoderParams *params,
                          int *status)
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
  enc->offset = node_offsets(scene, &enc->max_node_vertices);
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
  if (!enc->offset || !enc->ref || !enc->recon || !enc->scratch || !enc->q ||
      !enc->node_any || !enc->cost || !enc->dmin || !enc->dmax ||
      !enc->clip_lo || !enc->clip_hi || !enc->clip_motion || !enc->clip_axis ||
      !enc->table[0].axes || !enc->table[1].axes)
    goto fail;
  wf_scene_reference_frame(scene, enc->ref);
  memcpy(enc->recon, enc->ref, nf * sizeof(float));
  wf_rc_log2_table(enc->log2);
  enc->bound = compute_bound(scene, 0);
  if (params->profile == WF_PROFILE_PREDICTIVE) {
    enc->row = malloc(((size_t)enc->max_node_vertices + 1u) * sizeof(int32_t));
    if (!enc->row || neighbours_build(scene, &enc->nb))
      goto fail;
  }
  if (params->profile == WF_PROFILE_LOWDELAY) {
    enc->max_error = params->max_error;
    enc->ld_table_id = 0xFFu; /* the first grid gets id 0 */
    if (!(enc->ld = wf_ld_new(scene, enc->offset)))
      goto fail;
  }
  enc->slice_ratio[0] = enc->slice_ratio[1] = 1.0;
  enc->table[0].id = 0xFFu; /* the first table built gets id 0 */
  if (params->range_mode != WF_RANGE_SEQUENCE) {
    fixed_ranges(enc);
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
  neighbours_free(&enc->nb);
  free(enc->row);
  wf_ld_free(enc->ld);
  free(enc);
}

int wf_encoder_set_sequence_ranges(WfEncoder *enc, const float *frames,
                                   uint32_t num_frames)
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
  if (enc->ld)
    params->max_error = enc->max_error;
  return WF_OK;
}

uint32_t wf_encoder_get_max_slice_bytes(const WfEncoder *enc)
{
  return enc ? enc->max_slice : 0;
}

int wf_encoder_set_max_error(WfEncoder *enc, float max_error)
{
  if (!enc || !enc->ld || !max_error_valid(max_error))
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
  return !enc->has_prev || enc->force_key ||
         !(enc->ld ? enc->ld_has_table : enc->has_table) ||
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
  enc->bound = compute_bound(enc->scene, bytes);
  return WF_OK;
}

void wf_encoder_force_key(WfEncoder *enc)
{
  if (enc)
    enc->force_key = 1;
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

static inline void enc_value(WfRcEncoder *rc, Models *m, unsigned i,
                             int32_t q, unsigned *prev_sign, double *bits)
{
  uint32_t mag = (uint32_t)(q < 0 ? -q : q);
  unsigned k = magnitude_class(mag);
  wf_rc_enc_sym(rc, &m->cls[i], k, bits);
  if (k >= 1) {
    unsigned b1 = (mag >> (k - 1u)) & 1u;
    wf_rc_enc_bit(rc, &m->hi1[i][k], b1, bits);
    if (k >= 2) {
      wf_rc_enc_bit(rc, &m->hi2[i][k][b1], (mag >> (k - 2u)) & 1u, bits);
      if (k >= 3)
        wf_rc_enc_direct(rc, mag & ((1u << (k - 2u)) - 1u), k - 2u, bits);
    }
  }
  unsigned s = q < 0;
  wf_rc_enc_bit(rc, &m->sign[i][*prev_sign], s, bits);
  *prev_sign = 1u + s;
}

/* Records a clipped sample for ADAPTIVE: its displacement from the
 * reference and, in P-frames, its prediction error. */
static void note_clip(WfEncoder *enc, uint32_t a, float d, double e,
                      WfFrameType type)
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
static int quantise_node(WfEncoder *enc, uint32_t n, WfFrameType type,
                         const AxisQuant *aq, unsigned anim, const float *frame,
                         const float *base, uint32_t *clipped)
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
          note_clip(enc, 3u * n + i, s[3u * v + i] - enc->ref[3u * (first + v) + i],
                    e, type);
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
      enc->node_any[n] = (uint8_t)quantise_node(enc, n, type, aq, anim, frame,
                                                base, clipped);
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

/* Entropy coding of the paper profile: vertices [v0, v1) of enc->q, node
 * segments in node-table order starting with node n0 (the node holding v0),
 * as one range-coder stream with fresh models. Adds its figures to *fi and
 * the NodeMask bits to *node_bits. Returns the bytes written (possibly more
 * than capacity: then the stream overflowed and *overflow is set). */
static size_t code_range(WfEncoder *enc, const QuantTable *tab, uint32_t n0,
                         uint32_t v0, uint32_t v1, uint8_t *out, size_t capacity,
                         int *overflow, WfFrameInfo *fi, double *node_bits)
{
  const WfScene *scene = enc->scene;
  const int predictive = enc->params.profile == WF_PROFILE_PREDICTIVE;
  Models m;
  PredModels pm;
  models_init(&m);
  if (predictive)
    pred_models_init(&pm);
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
    wf_rc_enc_bit(&rc, &m.node[prev_node], flag, node_bits);
    prev_node = flag;
    if (!flag)
      continue;
    fi->nodes_coded++;
    if (predictive) {
      const uint32_t first = enc->offset[n];
      pred_enc_node(&rc, &pm, &enc->nb, first, a - first, b - first, anim,
                    enc->q + 3u * (size_t)first, enc->row, fi);
      continue;
    }
    unsigned px = 0, py = 0, pz = 0;
    for (uint32_t v = 0; v < count; v++) {
      unsigned bx = q[3u * v] != 0, by = q[3u * v + 1] != 0, bz = q[3u * v + 2] != 0;
      unsigned bits = bx | (by << 1);
      if (anim & 1u) {
        wf_rc_enc_bit(&rc, &m.vmask[0][px], bx, &fi->mask_bits[0]);
        px = bx;
      }
      if (anim & 2u) {
        wf_rc_enc_bit(&rc, &m.vmask[1][mask_context(1, py, bits)], by, &fi->mask_bits[1]);
        py = by;
      }
      if (anim & 4u) {
        wf_rc_enc_bit(&rc, &m.vmask[2][mask_context(2, pz, bits)], bz, &fi->mask_bits[2]);
        pz = bz;
      }
    }
    for (unsigned i = 0; i < 3; i++) {
      if (!(anim & (1u << i)))
        continue;
      unsigned prev_sign = 0;
      double vb = 0.0;
      uint32_t coded = 0;
      for (uint32_t v = 0; v < count; v++) {
        int32_t qq = q[3u * v + i];
        if (!qq)
          continue;
        enc_value(&rc, &m, i, qq, &prev_sign, &vb);
        coded++;
      }
      fi->value_bits[i] += vb;
      fi->samples[i] += coded;
    }
  }
  size_t bytes = wf_rc_enc_finish(&rc, overflow);
  return *overflow ? rc.pos : bytes;
}

/* Nodes with vertices that overlap [v0, v1): [*n0, *n1). */
static void covered_nodes(const uint32_t *offset, uint32_t num_nodes, uint32_t v0,
                          uint32_t v1, uint32_t *n0, uint32_t *n1)
{
  uint32_t a = node_of_vertex(offset, num_nodes, v0);
  uint32_t b = node_of_vertex(offset, num_nodes, v1 - 1u) + 1u;
  *n0 = a;
  *n1 = b;
}

static void write_slice_header(uint8_t *p, unsigned profile, WfFrameType type,
                               uint32_t number, uint32_t checksum16, uint32_t table_id,
                               size_t size, uint32_t index, uint32_t first, uint32_t count)
{
  write_header(p, profile, (WfFrameType)FRAME_TYPE_SLICE, number, checksum16, table_id);
  p[6] = (uint8_t)type;
  wf_put_le16(p + 7, (uint32_t)size);
  wf_put_le16(p + 9, index);
  wf_put_le16(p + 11, 0); /* the count, once known */
  wf_put_le24(p + 13, first);
  wf_put_le24(p + 16, count);
}

/* End of the next slice from pos, chosen on the estimate: whole nodes while
 * they fit the budget; a node that does not fit ends the slice before it if
 * it fits a slice of its own, else it is split. At least one vertex. */
static uint32_t plan_slice(const WfEncoder *enc, const QuantTable *tab,
                           WfFrameType type, uint32_t pos, double ratio)
{
  const uint32_t nv = enc->scene->num_vertices, nn = enc->scene->num_nodes;
  const double avail = 8.0 * ((double)enc->max_slice - SLICE_HEADER_SIZE -
                              WF_RC_FLUSH_BYTES - 2.0);
  const double *cost = enc->cost;
  double used = 0.0;
  uint32_t end = pos;
  while (end < nv) {
    uint32_t n = node_of_vertex(enc->offset, nn, end);
    uint32_t a = end, b = enc->offset[n + 1u];
    double fixed = 2.0 + (type == WF_FRAME_I ? 8.0 * (double)table_size(tab->axes, n, n + 1u) : 0.0);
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

/* Codes the quantised frame as slices of at most enc->max_slice bytes. */
static int code_slices(WfEncoder *enc, const QuantTable *tab, WfFrameType type,
                       uint8_t *out, size_t capacity, size_t *written,
                       WfFrameInfo *fi, double *node_bits)
{
  const uint32_t nv = enc->scene->num_vertices, nn = enc->scene->num_nodes;
  double *ratio = &enc->slice_ratio[type == WF_FRAME_I ? 0 : 1];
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
    uint32_t end = plan_slice(enc, tab, type, pos, *ratio);
    for (;;) {
      uint32_t n0, n1;
      covered_nodes(enc->offset, nn, pos, end, &n0, &n1);
      size_t tbytes = type == WF_FRAME_I ? table_size(tab->axes, n0, n1) : 0;
      size_t head = SLICE_HEADER_SIZE + tbytes;
      WfFrameInfo sfi;
      memset(&sfi, 0, sizeof(sfi));
      double sbits = 0.0;
      int overflow = 1;
      size_t body = 0;
      if (head < budget)
        body = code_range(enc, tab, n0, pos, end, out + o + head, budget - head,
                          &overflow, &sfi, &sbits);
      double est = enc->cost[end] - enc->cost[pos];
      if (est > 0.0 && body > 8u) {
        double r = 8.0 * (double)(body - 4u) / est;
        *ratio = r < 0.05 ? 0.05 : r > 20.0 ? 20.0 : r;
      }
      if (!overflow) {
        if (type == WF_FRAME_I)
          table_write(tab->axes, n0, n1, out + o + SLICE_HEADER_SIZE);
        write_slice_header(out + o, (unsigned)enc->params.profile, type,
                           enc->frame_counter, enc->checksum16,
                           tab->id, head + body, index, pos, end - pos);
        for (unsigned i = 0; i < 3; i++) {
          fi->mask_bits[i] += sfi.mask_bits[i];
          fi->value_bits[i] += sfi.value_bits[i];
          fi->samples[i] += sfi.samples[i];
        }
        fi->nodes_coded += sfi.nodes_coded;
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

int wf_encoder_encode(WfEncoder *enc, const float *frame, uint8_t *out,
                      size_t capacity, size_t *written, WfFrameInfo *info)
{
  if (!enc || !frame || !out || !written)
    return WF_ERR_BAD_ARG;
  const WfScene *scene = enc->scene;
  const size_t nf = 3u * (size_t)scene->num_vertices;
  for (size_t j = 0; j < nf; j++)
    if (!isfinite(frame[j]))
      return WF_ERR_BAD_ARG;
  if (capacity < FRAME_HEADER_SIZE)
    return WF_ERR_BUFFER_TOO_SMALL;
  if (enc->ld)
    return wf_ld_encode(enc, frame, out, capacity, written, info);
  if (!enc->has_ranges)
    return WF_ERR_NO_REFERENCE;

  WfFrameType type = WF_FRAME_P;
  if (!enc->has_prev || enc->force_key || !enc->has_table ||
      (enc->key_int > 0 && enc->since_key >= enc->key_int))
    type = WF_FRAME_I;

  WfFrameInfo fi;
  memset(&fi, 0, sizeof(fi));
  fi.frame_number = enc->frame_counter & 0xFFFFu;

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
    any = quantise_frame(enc, type, &enc->table[ti], frame, base, &fi.clipped);
    if (enc->params.range_mode != WF_RANGE_ADAPTIVE || !fi.clipped ||
        attempt + 1u >= ADAPTIVE_MAX_ATTEMPTS || !widen_ranges(enc))
      break;
    type = WF_FRAME_I;
    fi.recoded++;
  }
  const QuantTable *tab = &enc->table[ti];
  fi.type = type;

  size_t pos = FRAME_HEADER_SIZE;
  double node_bits = 0.0;
  if (type == WF_FRAME_P && !any) {
    /* Nothing to code: an EMPTY frame, just the header. */
    type = fi.type = WF_FRAME_EMPTY;
    write_header(out, (unsigned)enc->params.profile, type, enc->frame_counter,
                 enc->checksum16, tab->id);
    fi.header_bits = 8u * FRAME_HEADER_SIZE;
    fi.slices = fi.slices_received = 1;
  } else if (enc->max_slice) {
    int st = code_slices(enc, tab, type, out, capacity, &pos, &fi, &node_bits);
    if (st)
      return st;
    fi.header_bits += (uint32_t)(node_bits + 0.5);
  } else {
    if (type == WF_FRAME_I) {
      if (capacity - pos < table_size(tab->axes, 0, scene->num_nodes))
        return WF_ERR_BUFFER_TOO_SMALL;
      pos += table_write(tab->axes, 0, scene->num_nodes, out + pos);
    }
    int overflow = 0;
    size_t rc_bytes = code_range(enc, tab, 0, 0, scene->num_vertices, out + pos,
                                 capacity - pos, &overflow, &fi, &node_bits);
    if (overflow)
      return WF_ERR_BUFFER_TOO_SMALL;
    write_header(out, (unsigned)enc->params.profile, type, enc->frame_counter,
                 enc->checksum16, tab->id);
    fi.header_bits = (uint32_t)(8u * pos + (uint32_t)(node_bits + 0.5));
    pos += rc_bytes;
    fi.slices = fi.slices_received = 1;
  }
  fi.bytes = pos;

  /* Commit. */
  if (ti != enc->cur_table || !enc->has_table) {
    enc->cur_table = ti;
    enc->has_table = 1;
    enc->table_dirty = 0;
  }
  float *t = enc->recon;
  enc->recon = enc->scratch;
  enc->scratch = t;
  enc->has_prev = 1;
  enc->clipped += fi.clipped;
  enc->frame_counter = (enc->frame_counter + 1u) & 0xFFFFu;
  if (type == WF_FRAME_I) {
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

/* ------------------------------------------------------------ slices */

/* Byte 0 of a frame or slice: version and profile. */
static int check_version(uint8_t b)
{
  if ((b >> 4) == WF_FRAME_VERSION_STEP)
    return ((b >> 2) & 3u) == WF_FRAME_PROFILE_LOWDELAY;
  return (b >> 4) == FRAME_VERSION && (((b >> 2) & 3u) == FRAME_PROFILE_PAPER ||
                                       ((b >> 2) & 3u) == FRAME_PROFILE_PREDICTIVE ||
                                       ((b >> 2) & 3u) == WF_FRAME_PROFILE_LOWDELAY);
}

/* Parses the slice header at p (left bytes from there on): lengths, type,
 * index < count, a non-empty vertex range within the u24 fields. */
static int slice_header_parse(const uint8_t *p, size_t left, SliceHeader *h)
{
  if (left < SLICE_HEADER_SIZE)
    return WF_ERR_CORRUPT;
  if (!check_version(p[0]))
    return WF_ERR_VERSION;
  if ((p[0] & 3u) != FRAME_TYPE_SLICE || p[6] > WF_FRAME_P)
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
  if (h->size <= SLICE_HEADER_SIZE || h->size > left || h->count == 0 ||
      h->index >= h->count || h->num == 0 || h->first + h->num > SLICE_VERTEX_LIMIT)
    return WF_ERR_CORRUPT;
  return WF_OK;
}

/* Checks that slice h may follow prev (the previous slice of the same data)
 * in one frame. */
static int slice_follows(const SliceHeader *prev, const SliceHeader *h)
{
  return h->type == prev->type && h->profile == prev->profile &&
         h->version == prev->version && h->number == prev->number &&
         h->checksum16 == prev->checksum16 && h->table_id == prev->table_id &&
         h->count == prev->count && h->index > prev->index &&
         h->first >= prev->first + prev->num;
}

int wf_frame_slices(const uint8_t *data, size_t size, WfSlice *out, size_t max,
                    size_t *n)
{
  if (!data || !n || (!out && max))
    return WF_ERR_BAD_ARG;
  *n = 0;
  if (size < 1)
    return WF_ERR_CORRUPT;
  if ((data[0] & 3u) != FRAME_TYPE_SLICE) {
    WfFrameType type;
    uint32_t number;
    int st = wf_frame_peek(data, size, &type, &number);
    if (st)
      return st;
    if (type == WF_FRAME_EMPTY && size != FRAME_HEADER_SIZE)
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
    int st = slice_header_parse(data + pos, size - pos, &h);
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

/* ------------------------------------------------------------ decoder */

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
  dec->offset = node_offsets(scene, &dec->max_node_vertices);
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
  dec->q = malloc(3u * ((size_t)dec->max_node_vertices + 1u) * sizeof(int32_t));
  dec->row = malloc(((size_t)dec->max_node_vertices + 1u) * sizeof(int32_t));
  if (!dec->offset || !dec->ref || !dec->cur || !dec->prev || !dec->scratch ||
      !dec->mask || !dec->table.axes || !dec->table_scratch || !dec->node_ok ||
      !dec->node_ok_scratch || !dec->q || !dec->row ||
      neighbours_build(scene, &dec->nb) || !(dec->ld = wf_ld_new(scene, dec->offset)))
    goto fail;
  wf_scene_reference_frame(scene, dec->ref);
  wf_rc_log2_table(dec->log2);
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
  free(dec->q);
  free(dec->row);
  neighbours_free(&dec->nb);
  wf_ld_free(dec->ld);
  free(dec);
}

void wf_decoder_reset(WfDecoder *dec)
{
  if (!dec)
    return;
  size_t nf = 3u * (size_t)dec->scene->num_vertices;
  memcpy(dec->cur, dec->ref, nf * sizeof(float));
  memcpy(dec->prev, dec->ref, nf * sizeof(float));
  dec->has_table = 0;
  dec->ld_has_table = 0;
  dec->has_state = 0;
}

int wf_decoder_set_concealment(WfDecoder *dec, WfConcealment mode)
{
  if (!dec || (mode != WF_CONCEAL_REPEAT && mode != WF_CONCEAL_EXTRAPOLATE))
    return WF_ERR_BAD_ARG;
  dec->conceal = mode;
  return WF_OK;
}

int wf_frame_peek(const uint8_t *data, size_t size, WfFrameType *type,
                  uint32_t *frame_number)
{
  if (!data)
    return WF_ERR_BAD_ARG;
  if (size < FRAME_HEADER_SIZE)
    return WF_ERR_CORRUPT;
  if (!check_version(data[0]))
    return WF_ERR_VERSION;
  unsigned t = data[0] & 3u;
  if (t == FRAME_TYPE_SLICE) {
    SliceHeader h;
    int st = slice_header_parse(data, size, &h);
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

static inline int32_t dec_value(WfRcDecoder *rc, Models *m, unsigned i,
                                unsigned *prev_sign, double *bits)
{
  unsigned k = wf_rc_dec_sym(rc, &m->cls[i], bits);
  uint32_t mag = 1u << k;
  if (k >= 1) {
    unsigned b1 = wf_rc_dec_bit(rc, &m->hi1[i][k], bits);
    mag |= b1 << (k - 1u);
    if (k >= 2) {
      mag |= wf_rc_dec_bit(rc, &m->hi2[i][k][b1], bits) << (k - 2u);
      if (k >= 3)
        mag |= wf_rc_dec_direct(rc, k - 2u, bits);
    }
  }
  unsigned s = wf_rc_dec_bit(rc, &m->sign[i][*prev_sign], bits);
  *prev_sign = 1u + s;
  return s ? -(int32_t)mag : (int32_t)mag;
}

/* Decodes one range-coded stream covering vertices [v0, v1) (node segments
 * from n0 on, as code_range) into dec->scratch, which holds base there. */
static int decode_range(WfDecoder *dec, WfFrameType type, const AxisQuant *axes,
                        const float *base, uint32_t n0, uint32_t v0, uint32_t v1,
                        const uint8_t *data, size_t size, WfFrameInfo *fi,
                        double *node_bits)
{
  const WfScene *scene = dec->scene;
  const int predictive = dec->profile == FRAME_PROFILE_PREDICTIVE;
  Models m;
  PredModels pm;
  models_init(&m);
  if (predictive)
    pred_models_init(&pm);
  WfRcDecoder rc;
  wf_rc_dec_init(&rc, data, size, dec->log2);
  unsigned prev_node = 0;
  for (uint32_t n = n0; n < scene->num_nodes && dec->offset[n] < v1; n++) {
    const AxisQuant *aq = axes + 3u * n;
    unsigned anim = axes_animated(aq);
    uint32_t a = dec->offset[n] > v0 ? dec->offset[n] : v0;
    uint32_t b = dec->offset[n + 1u] < v1 ? dec->offset[n + 1u] : v1;
    if (!anim || a >= b)
      continue;
    const uint32_t count = b - a;
    unsigned flag = wf_rc_dec_bit(&rc, &m.node[prev_node], node_bits);
    prev_node = flag;
    if (!flag)
      continue;
    fi->nodes_coded++;
    if (predictive) {
      int st = pred_decode_segment(dec, &rc, &pm, type, n, aq, anim, base, a, b, fi);
      if (st)
        return st;
      continue;
    }
    uint8_t *mask = dec->mask;
    unsigned px = 0, py = 0, pz = 0, any = 0;
    for (uint32_t v = 0; v < count; v++) {
      unsigned bits = 0;
      if (anim & 1u) {
        px = wf_rc_dec_bit(&rc, &m.vmask[0][px], &fi->mask_bits[0]);
        bits = px;
      }
      if (anim & 2u) {
        py = wf_rc_dec_bit(&rc, &m.vmask[1][mask_context(1, py, bits)], &fi->mask_bits[1]);
        bits |= py << 1;
      }
      if (anim & 4u) {
        pz = wf_rc_dec_bit(&rc, &m.vmask[2][mask_context(2, pz, bits)], &fi->mask_bits[2]);
        bits |= pz << 2;
      }
      mask[v] = (uint8_t)bits;
      any |= bits;
    }
    /* A node in the NodeMask codes at least one sample. */
    if (!any || wf_rc_dec_failed(&rc))
      return WF_ERR_CORRUPT;
    const float *bs = base + 3u * (size_t)a;
    float *rec = dec->scratch + 3u * (size_t)a;
    for (unsigned i = 0; i < 3; i++) {
      if (!(anim & (1u << i)))
        continue;
      int32_t lo, hi;
      symbol_bounds(&aq[i], type, &lo, &hi);
      const float delta = aq[i].delta;
      unsigned prev_sign = 0;
      double vb = 0.0;
      uint32_t coded = 0;
      for (uint32_t v = 0; v < count; v++) {
        if (!((mask[v] >> i) & 1u))
          continue;
        int32_t qq = dec_value(&rc, &m, i, &prev_sign, &vb);
        float r = reconstruct(bs[3u * v + i], qq, delta);
        if (qq < lo || qq > hi || !(fabsf(r) <= FLT_MAX))
          return WF_ERR_CORRUPT;
        rec[3u * v + i] = r;
        coded++;
      }
      fi->value_bits[i] += vb;
      fi->samples[i] += coded;
    }
    if (wf_rc_dec_failed(&rc))
      return WF_ERR_CORRUPT;
  }
  return wf_rc_dec_finish(&rc) ? WF_OK : WF_ERR_CORRUPT;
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
static void conceal_range(const WfDecoder *dec, WfConcealment mode, float *dst,
                          uint32_t v0, uint32_t v1)
{
  const size_t j0 = 3u * (size_t)v0, j1 = 3u * (size_t)v1;
  if (!dec->has_state) {
    memcpy(dst + j0, dec->ref + j0, (j1 - j0) * sizeof(float));
  } else if (mode == WF_CONCEAL_REPEAT) {
    memcpy(dst + j0, dec->cur + j0, (j1 - j0) * sizeof(float));
  } else {
    const float *c = dec->cur, *p = dec->prev;
    for (size_t j = j0; j < j1; j++) {
      float motion = c[j] - p[j];
      float x = c[j] + motion;
      dst[j] = fabsf(x) <= FLT_MAX ? x : c[j];
    }
  }
}

/* Makes the I-frame table in table_scratch/node_ok_scratch the current one. */
static void commit_table(WfDecoder *dec, uint32_t table_id)
{
  AxisQuant *t = dec->table.axes;
  dec->table.axes = dec->table_scratch;
  dec->table_scratch = t;
  uint8_t *o = dec->node_ok;
  dec->node_ok = dec->node_ok_scratch;
  dec->node_ok_scratch = o;
  dec->table.id = table_id;
  dec->has_table = 1;
  dec->ld_has_table = 0; /* a P-frame of the low-delay profile needs its own */
}

static int decode_unsliced(WfDecoder *dec, const uint8_t *data, size_t size,
                           float *out, WfFrameInfo *fi)
{
  const WfScene *scene = dec->scene;
  const size_t nf = 3u * (size_t)scene->num_vertices;
  const WfFrameType type = fi->type;
  const uint32_t table_id = data[5];
  fi->slices = 1;

  if (type != WF_FRAME_I &&
      (!dec->has_state || !dec->has_table || dec->table.id != table_id))
    return WF_ERR_NO_REFERENCE;
  if (type == WF_FRAME_P)
    for (uint32_t n = 0; n < scene->num_nodes; n++)
      if (!dec->node_ok[n])
        return WF_ERR_NO_REFERENCE; /* part of the table's I-frame was lost */

  if (type == WF_FRAME_EMPTY) {
    if (size != FRAME_HEADER_SIZE)
      return WF_ERR_CORRUPT;
    if (dec->dry)
      return WF_OK;
    memcpy(dec->prev, dec->cur, nf * sizeof(float));
    memcpy(out, dec->cur, nf * sizeof(float));
    fi->header_bits = 8u * FRAME_HEADER_SIZE;
    fi->slices_received = 1;
    return WF_OK;
  }

  size_t pos = FRAME_HEADER_SIZE;
  const AxisQuant *axes = dec->table.axes;
  const float *base = dec->cur;
  if (type == WF_FRAME_I) {
    for (uint32_t n = 0; n < scene->num_nodes; n++) {
      int st = table_read_node(data, size, &pos, dec->table_scratch + 3u * n);
      if (st)
        return st;
    }
    axes = dec->table_scratch;
    base = dec->ref;
  }
  memcpy(dec->scratch, base, nf * sizeof(float));
  double node_bits = 0.0;
  int st = decode_range(dec, type, axes, base, 0, 0, scene->num_vertices,
                        data + pos, size - pos, fi, &node_bits);
  if (st || dec->dry)
    return st;
  if (type == WF_FRAME_I) {
    memset(dec->node_ok_scratch, 1, scene->num_nodes);
    commit_table(dec, table_id);
  }
  commit_frame(dec);
  memcpy(out, dec->cur, nf * sizeof(float));
  fi->header_bits = (uint32_t)(8u * pos + (uint32_t)(node_bits + 0.5));
  fi->slices_received = 1;
  return WF_OK;
}

static int decode_sliced(WfDecoder *dec, const uint8_t *data, size_t size,
                         float *out, WfFrameInfo *fi)
{
  const WfScene *scene = dec->scene;
  const uint32_t nv = scene->num_vertices, nn = scene->num_nodes;
  const size_t nf = 3u * (size_t)nv;

  /* Pass 1: headers. */
  SliceHeader first, h;
  uint32_t received = 0;
  uint64_t covered = 0;
  int st0 = wf_frame_slices_walk(dec, data, size, 0, &first, &received, &covered);
  if (st0)
    return st0;
  const WfFrameType type = first.type;
  fi->type = type;
  fi->slices = first.count;
  if (type == WF_FRAME_P &&
      (!dec->has_state || !dec->has_table || dec->table.id != first.table_id))
    return WF_ERR_NO_REFERENCE;

  /* Pass 2: bodies, into scratch holding the concealed frame where no slice
   * is decoded. */
  const int complete = covered == nv;
  const float *base = type == WF_FRAME_I ? dec->ref : dec->cur;
  if (complete)
    memcpy(dec->scratch, base, nf * sizeof(float));
  else
    conceal_range(dec, dec->conceal, dec->scratch, 0, nv);
  if (type == WF_FRAME_I) {
    /* Nodes without vertices need no entry; the others get theirs from the
     * slices that cover them, or stay unknown. */
    for (uint32_t n = 0; n < nn; n++) {
      dec->node_ok_scratch[n] = scene->nodes[n].num_vertices == 0;
      AxisQuant *aq = dec->table_scratch + 3u * n;
      memset(aq, 0, 3u * sizeof(*aq));
    }
  }
  const AxisQuant *axes = type == WF_FRAME_I ? dec->table_scratch : dec->table.axes;
  uint32_t decoded = 0, vertices = 0;
  double node_bits = 0.0;
  uint32_t header_bytes = 0;
  for (size_t pos = 0; pos < size; pos += h.size) {
    slice_header_parse(data + pos, size - pos, &h);
    const uint8_t *p = data + pos;
    uint32_t n0, n1;
    covered_nodes(dec->offset, nn, h.first, h.first + h.num, &n0, &n1);
    size_t tp = SLICE_HEADER_SIZE;
    int usable = 1;
    if (type == WF_FRAME_I) {
      for (uint32_t n = n0; n < n1; n++) {
        AxisQuant aq[3];
        int st = table_read_node(p, h.size, &tp, aq);
        if (st)
          return st;
        AxisQuant *dst = dec->table_scratch + 3u * n;
        if (dec->node_ok_scratch[n] && scene->nodes[n].num_vertices) {
          /* Another slice of this node: the entries must agree. */
          for (unsigned i = 0; i < 3; i++)
            if (memcmp(&aq[i].delta, &dst[i].delta, sizeof(float)) ||
                aq[i].qlo != dst[i].qlo || aq[i].qhi != dst[i].qhi)
              return WF_ERR_CORRUPT;
        }
        memcpy(dst, aq, sizeof(aq));
        dec->node_ok_scratch[n] = 1;
      }
    } else {
      for (uint32_t n = n0; n < n1 && usable; n++)
        usable = dec->node_ok[n];
    }
    if (!usable)
      continue; /* its I-frame slice was lost: stays concealed */
    if (!complete)
      memcpy(dec->scratch + 3u * (size_t)h.first, base + 3u * (size_t)h.first,
             3u * (size_t)h.num * sizeof(float));
    int st = decode_range(dec, type, axes, base, n0, h.first, h.first + h.num,
                          p + tp, h.size - tp, fi, &node_bits);
    if (st)
      return st;
    header_bytes += (uint32_t)tp;
    decoded++;
    vertices += h.num;
  }
  if (decoded == 0)
    return WF_ERR_NO_REFERENCE;
  if (dec->dry)
    return WF_OK;
  if (type == WF_FRAME_I)
    commit_table(dec, first.table_id);
  commit_frame(dec);
  memcpy(out, dec->cur, nf * sizeof(float));
  fi->header_bits = 8u * header_bytes + (uint32_t)(node_bits + 0.5);
  fi->slices_received = decoded;
  fi->vertices_concealed = nv - vertices;
  return WF_OK;
}

int wf_decoder_decode(WfDecoder *dec, const uint8_t *data, size_t size,
                      float *out, WfFrameInfo *info)
{
  if (!dec || !out || (!data && size))
    return WF_ERR_BAD_ARG;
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
  dec->profile = (data[0] >> 2) & 3u;
  if (dec->profile == WF_FRAME_PROFILE_LOWDELAY)
    st = wf_ld_decode(dec, data, size, out, &fi);
  else if ((data[0] & 3u) == FRAME_TYPE_SLICE)
    st = decode_sliced(dec, data, size, out, &fi);
  else
    st = decode_unsliced(dec, data, size, out, &fi);
  if (st == WF_OK && info)
    *info = fi;
  return st;
}

int wf_decoder_check(WfDecoder *dec, const uint8_t *data, size_t size)
{
  if (!dec || !data)
    return WF_ERR_BAD_ARG;
  WfFrameInfo fi;
  dec->dry = 1;
  /* out is never written in a dry run */
  int st = wf_decoder_decode(dec, data, size, dec->scratch, &fi);
  dec->dry = 0;
  return st;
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
    conceal_range(dec, mode, dec->scratch, 0, dec->scene->num_vertices);
    commit_frame(dec);
  }
  memcpy(out, dec->cur, nf * sizeof(float));
  return WF_OK;
}

/* ------------------------------------------- shared with other profiles */

void wf_frame_write_header(uint8_t *out, unsigned profile, WfFrameType type,
                           uint32_t number, uint32_t checksum16, uint32_t table_id)
{
  write_header(out, profile, type, number, checksum16, table_id);
}

void wf_frame_write_slice_header(uint8_t *p, unsigned profile, WfFrameType type,
                                 uint32_t number, uint32_t checksum16,
                                 uint32_t table_id, size_t size, uint32_t index,
                                 uint32_t first, uint32_t count)
{
  write_slice_header(p, profile, type, number, checksum16, table_id, size, index,
                     first, count);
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
    int st = slice_header_parse(data + pos, size - pos, &h);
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
        h.size < SLICE_HEADER_SIZE + table_bytes)
      return WF_ERR_CORRUPT;
    *covered += h.num;
    (*received)++;
    prev = h;
  }
  return WF_OK;
}

int wf_frame_version_ok(uint8_t first_byte)
{
  return check_version(first_byte);
}

int wf_frame_slice_header_parse(const uint8_t *p, size_t left, SliceHeader *h)
{
  return slice_header_parse(p, left, h);
}

void wf_frame_conceal_range(const WfDecoder *dec, WfConcealment mode, float *dst,
                            uint32_t v0, uint32_t v1)
{
  conceal_range(dec, mode, dst, v0, v1);
}

void wf_frame_commit_frame(WfDecoder *dec)
{
  commit_frame(dec);
}
