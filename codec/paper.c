/*
 * Profile paper (FORMAT.md "Frames"): the paper's DPCM coder. I-frames code
 * the displacement from the reference model, P-frames the prediction error
 * against the previous decoded frame, through the quantiser of quant.c;
 * each node segment codes its BIFS-Anim-like VertexMasks, then the values
 * of each axis (magnitude class, the bits below the leading one, sign) with
 * the adaptive range coder of rangecoder.h, whose models restart with every
 * frame (or slice).
 */
#include "frame_internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* Magnitude classes k = floor(log2 |q|): |q| <= WF_LEVELS_MAX + 1 < 2^17. */
#define NUM_CLASSES 17u

/* Every adaptive model of one stream; reset to the fixed initial state at
 * the start of each frame or slice. */
typedef struct Models {
  WfBitModel vmask[3][8];            /* VertexMask bit | see mask_context */
  WfSymModel cls[3];                 /* magnitude class per axis */
  WfBitModel hi1[3][NUM_CLASSES];    /* first bit below the leading one */
  WfBitModel hi2[3][NUM_CLASSES][2]; /* second bit | first bit */
  WfBitModel sign[3][3];             /* sign | previous coded sign on the axis */
} Models;

static void models_init(Models *m)
{
  wf_rc_bit_init(&m->vmask[0][0], 3 * 8);
  for (unsigned i = 0; i < 3; i++)
    wf_rc_sym_init(&m->cls[i], NUM_CLASSES);
  wf_rc_bit_init(&m->hi1[0][0], 3 * NUM_CLASSES);
  wf_rc_bit_init(&m->hi2[0][0][0], 3 * NUM_CLASSES * 2);
  wf_rc_bit_init(&m->sign[0][0], 3 * 3);
}

/* The coders below use the range coder's fast paths: the same decisions
 * and bytes as wf_rc_enc_bit and friends, their costs counted in whole
 * units (WF_RC_UNIT) and converted once per node and axis: the same
 * doubles in WfFrameInfo as adding each decision's cost. */
static inline void enc_value(WfRcEncoder *rc, Models *m, unsigned i, int32_t q,
                             unsigned *prev_sign, uint64_t *units)
{
  uint32_t mag = (uint32_t)(q < 0 ? -q : q);
  unsigned k = wf_magnitude_class(mag);
  wf_rc_enc_sym_u(rc, &m->cls[i], k, units);
  if (k >= 1) {
    unsigned b1 = (mag >> (k - 1u)) & 1u;
    wf_rc_enc_bit_u(rc, &m->hi1[i][k], b1, units);
    if (k >= 2) {
      wf_rc_enc_bit_u(rc, &m->hi2[i][k][b1], (mag >> (k - 2u)) & 1u, units);
      if (k >= 3) {
        wf_rc_enc_direct_fast(rc, mag & ((1u << (k - 2u)) - 1u), k - 2u);
        *units += (uint64_t)(k - 2u) << 23;
      }
    }
  }
  unsigned s = q < 0;
  wf_rc_enc_bit_u(rc, &m->sign[i][*prev_sign], s, units);
  *prev_sign = 1u + s;
}

static inline int32_t dec_value(WfRcDecoder *rc, Models *m, unsigned i, unsigned *prev_sign,
                                uint64_t *units)
{
  unsigned k = wf_rc_dec_sym_u(rc, &m->cls[i], units);
  uint32_t mag = 1u << k;
  if (k >= 1) {
    unsigned b1 = wf_rc_dec_bit_u(rc, &m->hi1[i][k], units);
    mag |= b1 << (k - 1u);
    if (k >= 2) {
      mag |= wf_rc_dec_bit_u(rc, &m->hi2[i][k][b1], units) << (k - 2u);
      if (k >= 3) {
        mag |= wf_rc_dec_direct_fast(rc, k - 2u);
        *units += (uint64_t)(k - 2u) << 23;
      }
    }
  }
  unsigned s = wf_rc_dec_bit_u(rc, &m->sign[i][*prev_sign], units);
  *prev_sign = 1u + s;
  return s ? -(int32_t)mag : (int32_t)mag;
}

/* Codes the segment [a, b) (global vertices) of node n. */
static inline void enc_node_body(void *models, WfRcEncoder *rc, WfEncoder *enc, uint32_t n,
                                 uint32_t a, uint32_t b, unsigned anim, WfFrameInfo *fi)
{
  (void)n;
  Models *m = models;
  const int32_t *q = enc->q + 3u * (size_t)a;
  const uint32_t count = b - a;
  unsigned px = 0, py = 0, pz = 0;
  uint64_t mu[3] = {0, 0, 0};
  for (uint32_t v = 0; v < count; v++) {
    unsigned bx = q[3u * v] != 0, by = q[3u * v + 1] != 0, bz = q[3u * v + 2] != 0;
    unsigned bits = bx | (by << 1);
    if (anim & 1u) {
      wf_rc_enc_bit_u(rc, &m->vmask[0][px], bx, &mu[0]);
      px = bx;
    }
    if (anim & 2u) {
      wf_rc_enc_bit_u(rc, &m->vmask[1][wf_quant_mask_context(1, py, bits)], by, &mu[1]);
      py = by;
    }
    if (anim & 4u) {
      wf_rc_enc_bit_u(rc, &m->vmask[2][wf_quant_mask_context(2, pz, bits)], bz, &mu[2]);
      pz = bz;
    }
  }
  for (unsigned i = 0; i < 3; i++) {
    if (!(anim & (1u << i)))
      continue;
    fi->mask_bits[i] += (double)mu[i] * WF_RC_UNIT;
    unsigned prev_sign = 0;
    uint64_t vu = 0;
    uint32_t coded = 0;
    for (uint32_t v = 0; v < count; v++) {
      int32_t qq = q[3u * v + i];
      if (!qq)
        continue;
      enc_value(rc, m, i, qq, &prev_sign, &vu);
      coded++;
    }
    fi->value_bits[i] += (double)vu * WF_RC_UNIT;
    fi->samples[i] += coded;
  }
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

/* Decodes what enc_node coded and writes the reconstruction of the coded
 * samples into dec->scratch. */
static inline int dec_node_body(void *models, WfRcDecoder *rc, WfDecoder *dec,
                                const WfDecodeCtx *c, uint32_t n, uint32_t a, uint32_t b,
                                unsigned anim, WfFrameInfo *fi)
{
  Models *m = models;
  const AxisQuant *aq = c->axes + 3u * n;
  const uint32_t count = b - a;
  uint8_t *mask = dec->mask;
  unsigned px = 0, py = 0, pz = 0, any = 0;
  uint64_t mu[3] = {0, 0, 0};
  for (uint32_t v = 0; v < count; v++) {
    unsigned bits = 0;
    if (anim & 1u) {
      px = wf_rc_dec_bit_u(rc, &m->vmask[0][px], &mu[0]);
      bits = px;
    }
    if (anim & 2u) {
      py = wf_rc_dec_bit_u(rc, &m->vmask[1][wf_quant_mask_context(1, py, bits)], &mu[1]);
      bits |= py << 1;
    }
    if (anim & 4u) {
      pz = wf_rc_dec_bit_u(rc, &m->vmask[2][wf_quant_mask_context(2, pz, bits)], &mu[2]);
      bits |= pz << 2;
    }
    mask[v] = (uint8_t)bits;
    any |= bits;
  }
  for (unsigned i = 0; i < 3; i++)
    if (anim & (1u << i))
      fi->mask_bits[i] += (double)mu[i] * WF_RC_UNIT;
  /* A node in the NodeMask codes at least one sample. */
  if (!any || wf_rc_dec_failed(rc))
    return WF_ERR_CORRUPT;
  const float *bs = c->base + 3u * (size_t)a;
  float *rec = dec->scratch + 3u * (size_t)a;
  for (unsigned i = 0; i < 3; i++) {
    if (!(anim & (1u << i)))
      continue;
    int32_t lo, hi;
    wf_quant_symbol_bounds(&aq[i], c->type, &lo, &hi);
    const float delta = aq[i].delta;
    unsigned prev_sign = 0;
    uint64_t vu = 0;
    uint32_t coded = 0;
    for (uint32_t v = 0; v < count; v++) {
      if (!((mask[v] >> i) & 1u))
        continue;
      int32_t qq = dec_value(rc, m, i, &prev_sign, &vu);
      float r = wf_quant_reconstruct(bs[3u * v + i], qq, delta);
      if (qq < lo || qq > hi || !(fabsf(r) <= FLT_MAX))
        return WF_ERR_CORRUPT;
      rec[3u * v + i] = r;
      coded++;
    }
    fi->value_bits[i] += (double)vu * WF_RC_UNIT;
    fi->samples[i] += coded;
  }
  if (wf_rc_dec_failed(rc))
    return WF_ERR_CORRUPT;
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
  Models m;
  models_init(&m);
  return wf_quant_code_range(enc, c, n0, v0, v1, out, capacity, overflow, fi, node_bits,
                             enc_node, &m);
}

static int decode_range(WfDecoder *dec, const WfDecodeCtx *c, uint32_t n0, uint32_t v0,
                        uint32_t v1, const uint8_t *data, size_t size, WfFrameInfo *fi,
                        double *node_bits)
{
  Models m;
  models_init(&m);
  return wf_quant_decode_range(dec, c, n0, v0, v1, data, size, fi, node_bits, dec_node, &m);
}

const WfProfileOps wf_profile_paper = {
    .profile = WF_PROFILE_PAPER,
    .id = WF_FRAME_PROFILE_PAPER,
    .table_family = WF_TABLE_QUANT,
    .step_version = 0,
    .max_error = 0,
    .slice_table_min = 0,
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
