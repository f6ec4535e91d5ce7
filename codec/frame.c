/*
 * Frame coding: the paper's DPCM coder (FORMAT.md, "Frames").
 *
 * I-frames code the displacement from the reference model, P-frames the
 * prediction error against the previous decoded frame; both through one
 * uniform quantiser per node and axis, BIFS-Anim-like masks and the adaptive
 * range coder of rangecoder.h, whose models restart with every frame.
 */
#include "wireframe.h"
#include "rangecoder.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define FRAME_VERSION 1u
#define FRAME_HEADER_SIZE 6u
#define FRAME_PROFILE_PAPER 0u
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

/* One node and axis of a quantiser table; delta == 0: the axis never moves
 * and is never coded. */
typedef struct AxisQuant {
  float delta;
  int32_t qlo, qhi;
} AxisQuant;

typedef struct QuantTable {
  uint32_t id; /* 8 bits */
  AxisQuant *axes; /* 3 * num_nodes */
} QuantTable;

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

struct WfEncoder {
  const WfScene *scene;
  WfEncoderParams params;
  uint32_t checksum16;
  uint32_t *offset;          /* first vertex of each node */
  uint32_t max_node_vertices;
  float *ref;                /* reference frame */
  float *recon, *scratch;    /* last reconstruction, frame being coded */
  int32_t *q;                /* 3 * max_node_vertices symbols of one node */
  float *dmin, *dmax;        /* displacement ranges per node and axis */
  float *clip_lo, *clip_hi;  /* ADAPTIVE: displacements that clipped */
  uint8_t *clip_axis;
  QuantTable table[2];       /* current, and the next one being built */
  unsigned cur_table;
  int has_table;
  int table_dirty;           /* ranges or levels changed since the table */
  int has_ranges;
  int has_prev;
  int force_key;
  uint32_t levels;           /* takes effect at the next I-frame */
  uint32_t key_int;
  uint32_t frame_counter;
  uint32_t since_key;
  size_t bound;
  float log2[WF_RC_LOG2_SIZE];
};

struct WfDecoder {
  const WfScene *scene;
  uint32_t checksum16;
  uint32_t *offset;
  uint32_t max_node_vertices;
  float *ref;
  float *cur, *prev, *scratch;
  uint8_t *mask;             /* per vertex of one node: bit i = coded on axis i */
  QuantTable table;
  AxisQuant *table_scratch;
  int has_table;
  int has_state;
  float log2[WF_RC_LOG2_SIZE];
};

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

static void put_u16(uint8_t *p, uint32_t v)
{
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
}

static uint32_t get_u16(const uint8_t *p)
{
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8);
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

static void write_header(uint8_t *out, WfFrameType type, uint32_t number,
                         uint32_t checksum16, uint32_t table_id)
{
  out[0] = (uint8_t)((FRAME_VERSION << 4) | (FRAME_PROFILE_PAPER << 2) |
                     (uint32_t)type);
  put_u16(out + 1, number & 0xFFFFu);
  put_u16(out + 3, checksum16);
  out[5] = (uint8_t)table_id;
}

static size_t varint_size(uint32_t v)
{
  return v < (1u << 7) ? 1u : v < (1u << 14) ? 2u : 3u;
}

static size_t table_size(const AxisQuant *axes, uint32_t num_nodes)
{
  size_t size = num_nodes;
  for (uint32_t a = 0; a < 3u * num_nodes; a++)
    if (axes[a].delta > 0.0f)
      size += 4u + varint_size((uint32_t)(-axes[a].qlo)) + varint_size((uint32_t)axes[a].qhi);
  return size;
}

static size_t table_write(const AxisQuant *axes, uint32_t num_nodes,
                          uint8_t *out)
{
  size_t pos = 0;
  for (uint32_t n = 0; n < num_nodes; n++) {
    const AxisQuant *aq = axes + 3u * n;
    unsigned anim = axes_animated(aq);
    out[pos++] = (uint8_t)anim;
    for (unsigned i = 0; i < 3; i++) {
      if (!(anim & (1u << i)))
        continue;
      uint32_t bits;
      memcpy(&bits, &aq[i].delta, 4);
      out[pos++] = (uint8_t)bits;
      out[pos++] = (uint8_t)(bits >> 8);
      out[pos++] = (uint8_t)(bits >> 16);
      out[pos++] = (uint8_t)(bits >> 24);
      pos += put_varint(out + pos, (uint32_t)(-aq[i].qlo));
      pos += put_varint(out + pos, (uint32_t)aq[i].qhi);
    }
  }
  return pos;
}

static int table_read(const uint8_t *data, size_t size, size_t *pos,
                      uint32_t num_nodes, AxisQuant *axes)
{
  for (uint32_t n = 0; n < num_nodes; n++) {
    AxisQuant *aq = axes + 3u * n;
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
      const uint8_t *p = data + *pos;
      uint32_t bits = (uint32_t)p[0] | ((uint32_t)p[1] << 8) |
                      ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
      *pos += 4;
      float delta;
      memcpy(&delta, &bits, 4);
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
}

static int params_valid(const WfEncoderParams *p)
{
  return p->profile == WF_PROFILE_PAPER && p->levels >= WF_LEVELS_MIN &&
         p->levels <= WF_LEVELS_MAX &&
         (p->range_mode == WF_RANGE_SEQUENCE || p->range_mode == WF_RANGE_FIXED ||
          p->range_mode == WF_RANGE_ADAPTIVE) &&
         isfinite(p->range);
}

/* FIXED/ADAPTIVE start: [-range, +range]; range <= 0: a quarter of the
 * node's extent on the axis, else of its largest extent, else of the
 * scene's, else 1. */
static void fixed_ranges(WfEncoder *enc)
{
  const WfScene *scene = enc->scene;
  float smin[3], smax[3];
  wf_scene_bounds(scene, smin, smax);
  float scene_ext = 0.0f;
  for (unsigned i = 0; i < 3; i++)
    if (smax[i] - smin[i] > scene_ext)
      scene_ext = smax[i] - smin[i];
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
        float e = ext[i] > 0.0f ? ext[i] : node_ext > 0.0f ? node_ext
                                   : scene_ext > 0.0f ? scene_ext : 4.0f;
        r = 0.25f * e;
      }
      r = r > RANGE_MAX ? RANGE_MAX : r;
      enc->dmin[3u * n + i] = -r;
      enc->dmax[3u * n + i] = r;
    }
  }
}

static size_t compute_bound(const WfScene *scene)
{
  /* Header, the largest table, then the range coder: every decision costs
   * at most WF_RC_BIT_MAX_BITS (binary) or WF_RC_SYM_MAX_BITS (class), a
   * vertex at most 3 mask bits plus 3 samples of class, 2 adaptive bits,
   * 14 direct bits and a sign. */
  const size_t sample_bits = WF_RC_SYM_MAX_BITS + 3u * WF_RC_BIT_MAX_BITS + 14u;
  const size_t vertex_bits = 3u * WF_RC_BIT_MAX_BITS + 3u * sample_bits;
  size_t bits = (size_t)scene->num_nodes * WF_RC_BIT_MAX_BITS +
                (size_t)scene->num_vertices * vertex_bits;
  return FRAME_HEADER_SIZE + (size_t)scene->num_nodes * TABLE_NODE_MAX_BYTES +
         (bits + 7u) / 8u + WF_RC_FLUSH_BYTES + 4u;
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
  enc->q = malloc(3u * (size_t)enc->max_node_vertices * sizeof(int32_t));
  enc->dmin = calloc(na, sizeof(float));
  enc->dmax = calloc(na, sizeof(float));
  enc->clip_lo = calloc(na, sizeof(float));
  enc->clip_hi = calloc(na, sizeof(float));
  enc->clip_axis = calloc(na, 1);
  enc->table[0].axes = calloc(na, sizeof(AxisQuant));
  enc->table[1].axes = calloc(na, sizeof(AxisQuant));
  if (!enc->offset || !enc->ref || !enc->recon || !enc->scratch || !enc->q ||
      !enc->dmin || !enc->dmax || !enc->clip_lo || !enc->clip_hi ||
      !enc->clip_axis || !enc->table[0].axes || !enc->table[1].axes)
    goto fail;
  wf_scene_reference_frame(scene, enc->ref);
  memcpy(enc->recon, enc->ref, nf * sizeof(float));
  wf_rc_log2_table(enc->log2);
  enc->bound = compute_bound(scene);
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
  free(enc->dmin);
  free(enc->dmax);
  free(enc->clip_lo);
  free(enc->clip_hi);
  free(enc->clip_axis);
  free(enc->table[0].axes);
  free(enc->table[1].axes);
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

int wf_encoder_set_key_int(WfEncoder *enc, uint32_t key_int)
{
  if (!enc)
    return WF_ERR_BAD_ARG;
  enc->key_int = key_int;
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

/* Quantises one node into enc->q (zero on axes never coded) and writes the
 * reconstruction of the non-zero symbols into enc->scratch (which holds the
 * base); returns 1 when any symbol is non-zero. */
static int quantise_node(WfEncoder *enc, uint32_t n, WfFrameType type,
                         const AxisQuant *aq, unsigned anim, const float *frame,
                         const float *base, uint32_t *clipped)
{
  uint32_t first = enc->offset[n], count = enc->scene->nodes[n].num_vertices;
  const float *s = frame + 3u * first, *b = base + 3u * first;
  float *rec = enc->scratch + 3u * first;
  int32_t *q = enc->q;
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
      double t = ((double)s[3u * v + i] - (double)b[3u * v + i]) * inv;
      t = t < tlo ? tlo : t > thi ? thi : t;
      int32_t qq = (int32_t)(t + (t >= 0.0 ? 0.5 : -0.5));
      if (qq < lo || qq > hi) {
        qq = qq < lo ? lo : hi;
        (*clipped)++;
        if (enc->params.range_mode == WF_RANGE_ADAPTIVE) {
          uint32_t a = 3u * n + i;
          float d = s[3u * v + i] - enc->ref[3u * (first + v) + i];
          d = d < -RANGE_MAX ? -RANGE_MAX : d > RANGE_MAX ? RANGE_MAX : d;
          if (!enc->clip_axis[a] || d < enc->clip_lo[a])
            enc->clip_lo[a] = d;
          if (!enc->clip_axis[a] || d > enc->clip_hi[a])
            enc->clip_hi[a] = d;
          enc->clip_axis[a] = 1;
        }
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

/* ADAPTIVE: widens the ranges that clipped by a quarter of the new span on
 * the side that overflowed; the next frame is an I-frame with a new table. */
static void widen_ranges(WfEncoder *enc)
{
  int widened = 0;
  for (uint32_t a = 0; a < 3u * enc->scene->num_nodes; a++) {
    if (!enc->clip_axis[a])
      continue;
    float lo = enc->dmin[a], hi = enc->dmax[a];
    float nlo = enc->clip_lo[a] < lo ? enc->clip_lo[a] : lo;
    float nhi = enc->clip_hi[a] > hi ? enc->clip_hi[a] : hi;
    float margin = 0.25f * (nhi - nlo);
    if (nlo < lo)
      enc->dmin[a] = nlo - margin < -RANGE_MAX ? -RANGE_MAX : nlo - margin;
    if (nhi > hi)
      enc->dmax[a] = nhi + margin > RANGE_MAX ? RANGE_MAX : nhi + margin;
    enc->clip_axis[a] = 0;
    widened = 1;
  }
  if (widened) {
    enc->table_dirty = 1;
    enc->force_key = 1;
  }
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
  if (!enc->has_ranges)
    return WF_ERR_NO_REFERENCE;
  if (capacity < FRAME_HEADER_SIZE)
    return WF_ERR_BUFFER_TOO_SMALL;

  WfFrameType type = WF_FRAME_P;
  if (!enc->has_prev || enc->force_key || !enc->has_table ||
      (enc->key_int > 0 && enc->since_key >= enc->key_int))
    type = WF_FRAME_I;

  /* The table this frame uses; a new one is committed only on success. */
  unsigned ti = enc->cur_table;
  if (type == WF_FRAME_I && (enc->table_dirty || !enc->has_table)) {
    ti ^= 1u;
    build_table(enc, &enc->table[ti], enc->table[ti ^ 1u].id + 1u);
  }
  const QuantTable *tab = &enc->table[ti];
  const float *base = type == WF_FRAME_I ? enc->ref : enc->recon;

  WfFrameInfo fi;
  memset(&fi, 0, sizeof(fi));
  fi.type = type;
  fi.frame_number = enc->frame_counter & 0xFFFFu;

  size_t pos = FRAME_HEADER_SIZE;
  if (type == WF_FRAME_I) {
    if (capacity - pos < table_size(tab->axes, scene->num_nodes))
      return WF_ERR_BUFFER_TOO_SMALL;
    pos += table_write(tab->axes, scene->num_nodes, out + pos);
  }

  if (enc->params.range_mode == WF_RANGE_ADAPTIVE)
    memset(enc->clip_axis, 0, 3u * (size_t)scene->num_nodes);
  memcpy(enc->scratch, base, nf * sizeof(float));

  Models m;
  models_init(&m);
  WfRcEncoder rc;
  wf_rc_enc_init(&rc, out + pos, capacity - pos, enc->log2);
  double node_bits = 0.0;
  unsigned prev_node = 0;
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    const AxisQuant *aq = tab->axes + 3u * n;
    unsigned anim = axes_animated(aq);
    uint32_t count = scene->nodes[n].num_vertices;
    if (!anim || !count)
      continue;
    unsigned flag = (unsigned)quantise_node(enc, n, type, aq, anim, frame, base,
                                            &fi.clipped);
    wf_rc_enc_bit(&rc, &m.node[prev_node], flag, &node_bits);
    prev_node = flag;
    if (!flag)
      continue;
    fi.nodes_coded++;
    const int32_t *q = enc->q;
    unsigned px = 0, py = 0, pz = 0;
    for (uint32_t v = 0; v < count; v++) {
      unsigned bx = q[3u * v] != 0, by = q[3u * v + 1] != 0, bz = q[3u * v + 2] != 0;
      unsigned bits = bx | (by << 1);
      if (anim & 1u) {
        wf_rc_enc_bit(&rc, &m.vmask[0][px], bx, &fi.mask_bits[0]);
        px = bx;
      }
      if (anim & 2u) {
        wf_rc_enc_bit(&rc, &m.vmask[1][mask_context(1, py, bits)], by, &fi.mask_bits[1]);
        py = by;
      }
      if (anim & 4u) {
        wf_rc_enc_bit(&rc, &m.vmask[2][mask_context(2, pz, bits)], bz, &fi.mask_bits[2]);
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
      fi.value_bits[i] += vb;
      fi.samples[i] += coded;
    }
  }
  int overflow = 0;
  size_t rc_bytes = wf_rc_enc_finish(&rc, &overflow);
  if (overflow)
    return WF_ERR_BUFFER_TOO_SMALL;

  if (type == WF_FRAME_P && fi.nodes_coded == 0) {
    /* Nothing to code: an EMPTY frame, just the header. */
    type = fi.type = WF_FRAME_EMPTY;
    pos = FRAME_HEADER_SIZE;
    fi.header_bits = 8u * FRAME_HEADER_SIZE;
  } else {
    fi.header_bits = (uint32_t)(8u * pos + (uint32_t)(node_bits + 0.5));
    pos += rc_bytes;
  }
  write_header(out, type, enc->frame_counter, enc->checksum16, tab->id);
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
  enc->frame_counter = (enc->frame_counter + 1u) & 0xFFFFu;
  if (type == WF_FRAME_I) {
    enc->since_key = 1;
    enc->force_key = 0;
  } else {
    enc->since_key++;
  }
  if (enc->params.range_mode == WF_RANGE_ADAPTIVE && fi.clipped)
    widen_ranges(enc);
  *written = pos;
  if (info)
    *info = fi;
  return WF_OK;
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
  if (!dec->offset || !dec->ref || !dec->cur || !dec->prev || !dec->scratch ||
      !dec->mask || !dec->table.axes || !dec->table_scratch)
    goto fail;
  wf_scene_reference_frame(scene, dec->ref);
  wf_rc_log2_table(dec->log2);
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
  dec->has_state = 0;
}

int wf_frame_peek(const uint8_t *data, size_t size, WfFrameType *type,
                  uint32_t *frame_number)
{
  if (!data)
    return WF_ERR_BAD_ARG;
  if (size < FRAME_HEADER_SIZE)
    return WF_ERR_CORRUPT;
  if ((data[0] >> 4) != FRAME_VERSION || ((data[0] >> 2) & 3u) != FRAME_PROFILE_PAPER)
    return WF_ERR_VERSION;
  unsigned t = data[0] & 3u;
  if (t > WF_FRAME_EMPTY)
    return WF_ERR_CORRUPT;
  if (type)
    *type = (WfFrameType)t;
  if (frame_number)
    *frame_number = get_u16(data + 1);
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

/* Decodes the range-coded body into dec->scratch (already holding base). */
static int decode_body(WfDecoder *dec, WfFrameType type, const AxisQuant *axes,
                       const float *base, const uint8_t *data, size_t size,
                       WfFrameInfo *fi, double *node_bits)
{
  const WfScene *scene = dec->scene;
  Models m;
  models_init(&m);
  WfRcDecoder rc;
  wf_rc_dec_init(&rc, data, size, dec->log2);
  unsigned prev_node = 0;
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    const AxisQuant *aq = axes + 3u * n;
    unsigned anim = axes_animated(aq);
    uint32_t count = scene->nodes[n].num_vertices;
    if (!anim || !count)
      continue;
    unsigned flag = wf_rc_dec_bit(&rc, &m.node[prev_node], node_bits);
    prev_node = flag;
    if (!flag)
      continue;
    fi->nodes_coded++;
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
    uint32_t first = dec->offset[n];
    const float *b = base + 3u * first;
    float *rec = dec->scratch + 3u * first;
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
        float r = reconstruct(b[3u * v + i], qq, delta);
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

int wf_decoder_decode(WfDecoder *dec, const uint8_t *data, size_t size,
                      float *out, WfFrameInfo *info)
{
  if (!dec || !data || !out)
    return WF_ERR_BAD_ARG;
  WfFrameType type;
  uint32_t number;
  int st = wf_frame_peek(data, size, &type, &number);
  if (st)
    return st;
  if (get_u16(data + 3) != dec->checksum16)
    return WF_ERR_MISMATCH;
  const uint32_t table_id = data[5];
  const size_t nf = 3u * (size_t)dec->scene->num_vertices;

  WfFrameInfo fi;
  memset(&fi, 0, sizeof(fi));
  fi.type = type;
  fi.frame_number = number;
  fi.bytes = size;

  if (type != WF_FRAME_I &&
      (!dec->has_state || !dec->has_table || dec->table.id != table_id))
    return WF_ERR_NO_REFERENCE;

  if (type == WF_FRAME_EMPTY) {
    if (size != FRAME_HEADER_SIZE)
      return WF_ERR_CORRUPT;
    memcpy(dec->prev, dec->cur, nf * sizeof(float));
    memcpy(out, dec->cur, nf * sizeof(float));
    fi.header_bits = 8u * FRAME_HEADER_SIZE;
    if (info)
      *info = fi;
    return WF_OK;
  }

  size_t pos = FRAME_HEADER_SIZE;
  const AxisQuant *axes = dec->table.axes;
  const float *base = dec->cur;
  if (type == WF_FRAME_I) {
    st = table_read(data, size, &pos, dec->scene->num_nodes, dec->table_scratch);
    if (st)
      return st;
    axes = dec->table_scratch;
    base = dec->ref;
  }
  memcpy(dec->scratch, base, nf * sizeof(float));
  double node_bits = 0.0;
  st = decode_body(dec, type, axes, base, data + pos, size - pos, &fi, &node_bits);
  if (st)
    return st;

  if (type == WF_FRAME_I) {
    AxisQuant *t = dec->table.axes;
    dec->table.axes = dec->table_scratch;
    dec->table_scratch = t;
    dec->table.id = table_id;
    dec->has_table = 1;
  }
  commit_frame(dec);
  memcpy(out, dec->cur, nf * sizeof(float));
  fi.header_bits = (uint32_t)(8u * pos + (uint32_t)(node_bits + 0.5));
  if (info)
    *info = fi;
  return WF_OK;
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
    const float *c = dec->cur, *p = dec->prev;
    float *s = dec->scratch;
    for (size_t j = 0; j < nf; j++) {
      float motion = c[j] - p[j];
      float x = c[j] + motion;
      s[j] = fabsf(x) <= FLT_MAX ? x : c[j];
    }
    commit_frame(dec);
  }
  memcpy(out, dec->cur, nf * sizeof(float));
  return WF_OK;
}
