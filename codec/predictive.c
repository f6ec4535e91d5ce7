/*
 * Profile predictive (FORMAT.md "Profile: predictive"): the paper's signal
 * and quantiser (quant.c), the symbols coded with the face neighbours
 * already decoded. N(v): the distinct
 * vertices u < v of v's node joined to v by a face edge, node-local indices,
 * ascending; only those inside the coded vertex range [v0, v1) count.
 */
#include "frame_internal.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PRED_CLASSES 18u /* |q - pred| <= 2 (WF_LEVELS_MAX + 1) < 2^18 */
#define PRED_SUB_CTX 5u
#define PRED_THRESHOLD 2u /* subtract the prediction when |pred| >= this */

typedef struct PredModels {
  WfBitModel vmask[3][8][4];        /* paper context x neighbour context */
  WfSymModel cls[3][2];             /* direct: q != 0 | |pred| (0 or 1) */
  WfSymModel zcls[3][PRED_SUB_CTX]; /* subtracted: q - pred | neighbours' magnitude */
  WfBitModel hi1[3][PRED_CLASSES];
  WfBitModel hi2[3][PRED_CLASSES][2];
  WfBitModel sign[3][3][3]; /* sign | sign(pred) (direct only), previous sign */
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
        uint32_t a = node->face_index[j],
                 b = node->face_index[j + 1 < e ? j + 1 : node->face_start[f]];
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
        uint32_t a = node->face_index[j],
                 b = node->face_index[j + 1 < e ? j + 1 : node->face_start[f]];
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
  unsigned k = wf_magnitude_class((uint32_t)a + 1u);
  return k < 4u ? k : 4u;
}

/* One value: magnitude class (with a zero symbol when zero_ok), bits below
 * the leading one as in the paper, sign. */
/* Over the counted neighbours u of v (FORMAT.md "Profile: predictive"):
 * their number, the sum of their symbols q_i(u) and of their magnitudes
 * a(u), kept in row. */
static inline uint32_t nb_sums(const uint32_t *start, const uint32_t *list, const int32_t *q,
                               const int32_t *row, uint32_t v, uint32_t v0, unsigned i,
                               int64_t *qsum, uint64_t *msum)
{
  uint32_t n = 0;
  int64_t qs = 0;
  uint64_t ms = 0;
  for (uint32_t t = start[v]; t < start[v + 1]; t++) {
    uint32_t u = list[t];
    if (u < v0)
      continue;
    n++;
    qs += q[3u * u + i];
    ms += (uint32_t)row[u];
  }
  *qsum = qs;
  *msum = ms;
  return n;
}

static inline void pred_enc_mag(WfRcEncoder *rc, PredModels *m, unsigned i, WfSymModel *cls,
                                int zero_ok, int32_t v, unsigned psign, unsigned *prev_sign,
                                double *bits)
{
  uint32_t mag = (uint32_t)(v < 0 ? -(int64_t)v : v);
  if (zero_ok && mag == 0) {
    wf_rc_enc_sym(rc, cls, 0, bits);
    return;
  }
  unsigned k = wf_magnitude_class(mag);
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

static inline int32_t pred_dec_mag(WfRcDecoder *rc, PredModels *m, unsigned i, WfSymModel *cls,
                                   int zero_ok, unsigned psign, unsigned *prev_sign,
                                   double *bits)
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
static void pred_enc_node(WfRcEncoder *rc, PredModels *m, const Neighbours *nb, uint32_t first,
                          uint32_t v0, uint32_t v1, unsigned anim, const int32_t *q,
                          int32_t *row, WfFrameInfo *fi)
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
      wf_rc_enc_bit(
          rc, &m->vmask[i][wf_quant_mask_context(i, pm[i], bits)][pred_mask_ctx(set[i], n)], b,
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
      int64_t qsum;
      uint64_t msum;
      const uint32_t n = nb_sums(start, list, q, row, v, v0, i, &qsum, &msum);
      int32_t pred = n ? pred_mean(qsum, n) : 0;
      uint32_t ap = (uint32_t)(pred < 0 ? -pred : pred);
      if (ap >= PRED_THRESHOLD) {
        int32_t r = x - pred;
        pred_enc_mag(rc, m, i, &m->zcls[i][pred_sub_ctx(msum, n)], 1, r, 0, &prev_sign, &vb);
        row[v] = r < 0 ? -r : r;
      } else {
        pred_enc_mag(rc, m, i, &m->cls[i][ap], 0, x,
                     pred > 0   ? 1u
                     : pred < 0 ? 2u
                                : 0u,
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
static int pred_dec_node(WfRcDecoder *rc, PredModels *m, const Neighbours *nb, uint32_t first,
                         uint32_t v0, uint32_t v1, unsigned anim, const int32_t lo[3],
                         const int32_t hi[3], uint8_t *mask, int32_t *q, int32_t *row,
                         WfFrameInfo *fi)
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
      unsigned b = wf_rc_dec_bit(
          rc, &m->vmask[i][wf_quant_mask_context(i, pm[i], bits)][pred_mask_ctx(set[i], n)],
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
      int64_t qsum;
      uint64_t msum;
      const uint32_t n = nb_sums(start, list, q, row, v, v0, i, &qsum, &msum);
      int32_t pred = n ? pred_mean(qsum, n) : 0;
      uint32_t ap = (uint32_t)(pred < 0 ? -pred : pred);
      int64_t x;
      if (ap >= PRED_THRESHOLD) {
        int32_t r =
            pred_dec_mag(rc, m, i, &m->zcls[i][pred_sub_ctx(msum, n)], 1, 0, &prev_sign, &vb);
        x = (int64_t)r + pred;
        row[v] = r < 0 ? -r : r;
      } else {
        x = pred_dec_mag(rc, m, i, &m->cls[i][ap], 0,
                         pred > 0   ? 1u
                         : pred < 0 ? 2u
                                    : 0u,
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

/* Codes node n's segment [a, b) (global vertices). */
static inline void enc_node_body(void *models, WfRcEncoder *rc, WfEncoder *enc, uint32_t n,
                                 uint32_t a, uint32_t b, unsigned anim, WfFrameInfo *fi)
{
  const uint32_t first = enc->offset[n];
  pred_enc_node(rc, models, &enc->nb, first, a - first, b - first, anim,
                enc->q + 3u * (size_t)first, enc->row, fi);
}

/* The coder state in a local for the segment: what the compiler keeps in
 * registers across the per-sample loops, whatever the stores alias. */
static void enc_node(void *models, WfRcEncoder *rc, WfEncoder *enc, uint32_t n, uint32_t a,
                     uint32_t b, unsigned anim, WfFrameInfo *fi)
{
  WfRcEncoder r = *rc;
  enc_node_body(models, &r, enc, n, a, b, anim, fi);
  *rc = r;
}

/* Decodes node n's vertices [a, b) (global) and writes the reconstruction of
 * the coded samples into dec->scratch, which holds the base there. */
static inline int dec_node_body(void *models, WfRcDecoder *rc, WfDecoder *dec,
                                const WfDecodeCtx *c, uint32_t n, uint32_t a, uint32_t b,
                                unsigned anim, WfFrameInfo *fi)
{
  const AxisQuant *aq = c->axes + 3u * n;
  const uint32_t first = dec->offset[n], v0 = a - first, v1 = b - first;
  int32_t lo[3], hi[3];
  for (unsigned i = 0; i < 3; i++)
    wf_quant_symbol_bounds(&aq[i], c->type, &lo[i], &hi[i]);
  int st = pred_dec_node(rc, models, &dec->nb, first, v0, v1, anim, lo, hi, dec->mask, dec->q,
                         dec->row, fi);
  if (st)
    return st;
  const float *bs = c->base + 3u * (size_t)first;
  float *rec = dec->scratch + 3u * (size_t)first;
  for (unsigned i = 0; i < 3; i++) {
    if (!(anim & (1u << i)))
      continue;
    const float delta = aq[i].delta;
    for (uint32_t v = v0; v < v1; v++) {
      int32_t qq = dec->q[3u * v + i];
      if (!qq)
        continue;
      float r = wf_quant_reconstruct(bs[3u * v + i], qq, delta);
      if (!(fabsf(r) <= FLT_MAX))
        return WF_ERR_CORRUPT;
      rec[3u * v + i] = r;
    }
  }
  return WF_OK;
}

/* The coder state in a local for the segment: what the compiler keeps in
 * registers across the per-sample loops, whatever the stores alias. */
static int dec_node(void *models, WfRcDecoder *rc, WfDecoder *dec, const WfDecodeCtx *c,
                    uint32_t n, uint32_t a, uint32_t b, unsigned anim, WfFrameInfo *fi)
{
  WfRcDecoder r = *rc;
  int st = dec_node_body(models, &r, dec, c, n, a, b, anim, fi);
  *rc = r;
  return st;
}

static size_t code_range(WfEncoder *enc, const WfEncodeCtx *c, const float *frame, uint32_t n0,
                         uint32_t v0, uint32_t v1, uint8_t *out, size_t capacity,
                         int *overflow, WfFrameInfo *fi, double *node_bits)
{
  (void)frame;
  PredModels pm;
  pred_models_init(&pm);
  return wf_quant_code_range(enc, c, n0, v0, v1, out, capacity, overflow, fi, node_bits,
                             enc_node, &pm);
}

static int decode_range(WfDecoder *dec, const WfDecodeCtx *c, uint32_t n0, uint32_t v0,
                        uint32_t v1, const uint8_t *data, size_t size, WfFrameInfo *fi,
                        double *node_bits)
{
  PredModels pm;
  pred_models_init(&pm);
  return wf_quant_decode_range(dec, c, n0, v0, v1, data, size, fi, node_bits, dec_node, &pm);
}

static int enc_init(WfEncoder *enc)
{
  enc->row = malloc(((size_t)enc->max_node_vertices + 1u) * sizeof(int32_t));
  if (!enc->row || neighbours_build(enc->scene, &enc->nb))
    return WF_ERR_NOMEM;
  return WF_OK;
}

static void enc_free(WfEncoder *enc)
{
  neighbours_free(&enc->nb);
  free(enc->row);
  enc->row = NULL;
}

static int dec_init(WfDecoder *dec)
{
  dec->q = malloc(3u * ((size_t)dec->max_node_vertices + 1u) * sizeof(int32_t));
  dec->row = malloc(((size_t)dec->max_node_vertices + 1u) * sizeof(int32_t));
  if (!dec->q || !dec->row || neighbours_build(dec->scene, &dec->nb))
    return WF_ERR_NOMEM;
  return WF_OK;
}

static void dec_free(WfDecoder *dec)
{
  neighbours_free(&dec->nb);
  free(dec->q);
  free(dec->row);
  dec->q = dec->row = NULL;
}

const WfProfileOps wf_profile_predictive = {
    .profile = WF_PROFILE_PREDICTIVE,
    .id = WF_FRAME_PROFILE_PREDICTIVE,
    .table_family = WF_TABLE_QUANT,
    .step_version = 0,
    .max_error = 0,
    .slice_table_min = 0,
    .enc_init = enc_init,
    .enc_free = enc_free,
    .dec_init = dec_init,
    .dec_free = dec_free,
    .prepare = wf_quant_prepare,
    .table_size = wf_quant_table_size,
    .table_write = wf_quant_table_write,
    .plan_slice = wf_quant_plan_slice,
    .code_range = code_range,
    .commit = wf_quant_commit,
    .dec_begin = wf_quant_dec_begin,
    .dec_table = wf_quant_dec_table,
    .dec_usable = wf_quant_dec_usable,
    .dec_range = decode_range,
    .dec_commit = wf_quant_dec_commit,
};
