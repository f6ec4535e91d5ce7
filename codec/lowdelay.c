/*
 * Profile low-delay (FORMAT.md "Profile: low-delay"): quality-driven
 * coding of one frame per access unit.
 *
 * One step for every sample, step = 2 * max_error: the error bound is the
 * target, not a consequence of each node's range. Reconstructions live on a
 * fine grid of step / K (K = 2^k, k <= 4, chosen so that the model fits),
 * so prediction is exact integer arithmetic. A closed-loop DPCM in space
 * and time: each sample is predicted as its base (I-frame: the reference
 * model; P-frame: the previous decoded frame) plus the mean displacement
 * or motion of its face neighbours already decoded in this frame, and the
 * error is quantised with the step (q = round((s - pred) / step), so
 * |s - s'| <= step / 2) and range coded with contexts from the neighbours'
 * symbols. The previous frame's grid points are recovered exactly from the
 * decoder's float output, so concealment after a loss (frame.c) needs
 * nothing of this profile. docs/profile-study.md says what was measured
 * (the parallelogram on displacements, order-2 time prediction and
 * interpolating levels lost to this neighbour mean).
 */
#include "frame_internal.h"
#include "bytes.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* |g| <= GRID_MAX: (float)g is exact and grid(fl(g * step)) == g (the
 * product's rounding moves it by at most |g| 2^-24 < 1/2 step). */
#define GRID_MAX ((1 << 23) - 1)
/* |d| limit in the decoder: only hostile streams reach it. */
#define D_MAX ((int64_t)1 << 30)
/* Parallelograms kept per vertex (the first in vertex order). */
/* Residual classes: 0 for r = 0, 1 + floor(log2 |r|) else; |r| < 2^27. */
#define LD_SYMBOLS 28u
#define LD_KMAX 26u
#define LD_NCTX 9u

struct WfLowDelay {
  uint32_t nv;
  uint32_t *nb_start, *nb_list;   /* prediction neighbours u < v */
  int32_t *d;                     /* 3 * nv: displacement or motion */
  int32_t *qs;                    /* 3 * nv: coded symbols */
  uint32_t *mag;                  /* 3 * nv: |residual| */
  int32_t *base;                  /* 3 * nv: grid of the base frame */
  unsigned enc_k, dec_k;          /* log2 of the sub-grid factor: encoder, decoder table */
  const uint32_t *offset;         /* first vertex of each node (the coder's) */
  uint32_t num_nodes;
  uint8_t *still;                 /* encoder, per node: every sample within the bound of
                                     its base value */
};

typedef struct LdModels {
  WfSymModel cls[3][LD_NCTX];
  WfBitModel hi1[3][LD_KMAX + 1];
  WfBitModel hi2[3][LD_KMAX + 1][2];
  WfBitModel sign[3][3][3];
  WfBitModel node[2];
} LdModels;

static void ld_models_init(LdModels *m)
{
  for (unsigned i = 0; i < 3; i++)
    for (unsigned c = 0; c < LD_NCTX; c++)
      wf_rc_sym_init(&m->cls[i][c], LD_SYMBOLS);
  wf_rc_bit_init(&m->hi1[0][0], 3 * (LD_KMAX + 1));
  wf_rc_bit_init(&m->hi2[0][0][0], 3 * (LD_KMAX + 1) * 2);
  wf_rc_bit_init(&m->sign[0][0][0], 3 * 3 * 3);
  wf_rc_bit_init(m->node, 2);
}

/* ------------------------------------------------------------ tables */

void wf_ld_free(WfLowDelay *ld)
{
  if (!ld)
    return;
  free(ld->nb_start);
  free(ld->nb_list);

  free(ld->d);
  free(ld->mag);
  free(ld->qs);
  free(ld->still);
  free(ld->base);

  free(ld);
}

typedef struct Pair {
  uint32_t a, b;
} Pair;

static int cmp_pair(const void *x, const void *y)
{
  const Pair *p = x, *q = y;
  if (p->a != q->a)
    return p->a < q->a ? -1 : 1;
  return (p->b > q->b) - (p->b < q->b);
}

/* The prediction neighbours of every vertex v: the distinct vertices u < v
 * of its node joined to it by a face edge, ascending, at most PRED_MAX (the
 * smallest). */
#define PRED_MAX 16u
static int build_neighbours(WfLowDelay *ld, const WfScene *scene, const uint32_t *offset)
{
  size_t total = 0;
  for (uint32_t n = 0; n < scene->num_nodes; n++)
    total += scene->nodes[n].face_start[scene->nodes[n].num_faces];
  Pair *e = malloc((total + 1u) * sizeof(Pair));
  ld->nb_start = calloc((size_t)ld->nv + 1u, sizeof(uint32_t));
  ld->nb_list = malloc((total + 1u) * sizeof(uint32_t));
  if (!e || !ld->nb_start || !ld->nb_list) {
    free(e);
    return WF_ERR_NOMEM;
  }
  size_t ne = 0;
  for (uint32_t n = 0; n < scene->num_nodes; n++) {
    const WfNode *node = &scene->nodes[n];
    for (uint32_t f = 0; f < node->num_faces; f++)
      for (uint32_t j = node->face_start[f], end = node->face_start[f + 1]; j < end; j++) {
        uint32_t a = node->face_index[j];
        uint32_t b = node->face_index[j + 1 < end ? j + 1 : node->face_start[f]];
        if (a == b)
          continue;
        e[ne].a = offset[n] + (a > b ? a : b);
        e[ne].b = offset[n] + (a > b ? b : a);
        ne++;
      }
  }
  if (ne > 1)
    qsort(e, ne, sizeof(Pair), cmp_pair);
  size_t out = 0;
  for (size_t k = 0; k < ne; k++) {
    if (k > 0 && e[k].a == e[k - 1].a && e[k].b == e[k - 1].b)
      continue;
    if (ld->nb_start[e[k].a + 1u] >= PRED_MAX)
      continue;
    ld->nb_start[e[k].a + 1u]++;
    ld->nb_list[out++] = e[k].b;
  }
  for (uint32_t v = 0; v < ld->nv; v++)
    ld->nb_start[v + 1] += ld->nb_start[v];
  free(e);
  return WF_OK;
}

WfLowDelay *wf_ld_new(const WfScene *scene, const uint32_t *offset)
{
  WfLowDelay *ld = calloc(1, sizeof(*ld));
  if (!ld)
    return NULL;
  ld->nv = scene->num_vertices;
  size_t nf = 3u * (size_t)ld->nv + 1u;
  ld->d = malloc(nf * sizeof(int32_t));
  ld->mag = malloc(nf * sizeof(uint32_t));
  ld->qs = malloc(nf * sizeof(int32_t));
  ld->still = calloc((size_t)scene->num_nodes + 1u, 1);
  ld->offset = offset;
  ld->num_nodes = scene->num_nodes;
  ld->base = malloc(nf * sizeof(int32_t));
  if (!ld->d || !ld->mag || !ld->qs || !ld->still || !ld->base ||
      build_neighbours(ld, scene, offset)) {
    wf_ld_free(ld);
    return NULL;
  }
  return ld;
}

/* ------------------------------------------------------------ coding */

/* The I-frame's table: the step (float32 LE) and log2 of the sub-grid
 * factor K (u8, 0..SUB_MAX_LOG2). Reconstructions live on the fine grid of
 * step / K. */
#define STEP_BYTES 5u
#define SUB_MAX_LOG2 4u

/* The fine-grid point of x: floor(x * inv + 1/2) in double precision (inv =
 * 1 / fine step), limited to +-GRID_MAX (counted in *clipped if non-NULL).
 * For an x = fl(g * fine) with |g| <= GRID_MAX it returns g exactly. */
static inline int32_t grid_of(float x, double inv, uint32_t *clipped)
{
  double g = floor((double)x * inv + 0.5);
  if (g > GRID_MAX || g < -GRID_MAX) {
    if (clipped)
      (*clipped)++;
    return g > 0 ? GRID_MAX : -GRID_MAX;
  }
  return (int32_t)g;
}

/* The output sample of fine-grid point g: the product rounded to binary32. */
static inline float grid_value(int64_t g, float fine)
{
  float t = (float)g * fine;
  return t;
}

/* round(sum / n), halves up; n > 0. */
static inline int64_t mean_round(int64_t sum, uint32_t n)
{
  if (n == 1)
    return sum;
  int64_t num = 2 * sum + (int64_t)n, den = 2 * (int64_t)n;
  return num >= 0 ? num / den : -((-num + den - 1) / den);
}

/* floor(a / b), b > 0. */
static inline int64_t floor_div(int64_t a, int64_t b)
{
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

static inline unsigned nb_context(uint64_t msum, uint32_t n)
{
  if (n == 0)
    return 0;
  uint64_t a = (4u * msum + n / 2u) / n;
  if (a == 0)
    return 1;
  if (a >= 64)
    return 8;
  return 2u + (31u - (unsigned)__builtin_clz((uint32_t)a));
}

static inline unsigned mag_class(uint32_t m)
{
  return 31u - (unsigned)__builtin_clz(m);
}

/* Prediction and contexts of vertex v from its neighbours in the coded range
 * [v0, v) (else from vertex v - 1 if coded): p[3] the predicted d (fine
 * units), ctx[3] the magnitude contexts, sc[3] the sign contexts (the sign
 * of the neighbours' summed symbols). */
static inline void predict(const WfLowDelay *ld, uint32_t v, uint32_t v0, int32_t p[3],
                           unsigned ctx[3], unsigned sc[3])
{
  int64_t z0 = 0, z1 = 0, z2 = 0;
  const int32_t *d = ld->d;
  int64_t q0 = 0, q1 = 0, q2 = 0;
  uint64_t m0 = 0, m1 = 0, m2 = 0;
  uint32_t nn = 0;
  for (uint32_t t = ld->nb_start[v]; t < ld->nb_start[v + 1]; t++) {
    uint32_t u = ld->nb_list[t];
    if (u < v0)
      continue;
    const int32_t *du = d + 3u * u;
    const uint32_t *mu = ld->mag + 3u * u;
    q0 += du[0];
    q1 += du[1];
    q2 += du[2];
    m0 += mu[0];
    m1 += mu[1];
    m2 += mu[2];
    z0 += ld->qs[3u * u];
    z1 += ld->qs[3u * u + 1];
    z2 += ld->qs[3u * u + 2];
    nn++;
  }
  if (nn == 0 && v > v0) {
    /* No neighbour (a vertex in no face): the vertex before. */
    const uint32_t last = v - 1u;
    const int32_t *du = d + 3u * last;
    const uint32_t *mu = ld->mag + 3u * last;
    q0 = du[0];
    q1 = du[1];
    q2 = du[2];
    m0 = mu[0];
    m1 = mu[1];
    m2 = mu[2];
    z0 = ld->qs[3u * last];
    z1 = ld->qs[3u * last + 1];
    z2 = ld->qs[3u * last + 2];
    nn = 1;
  }
  if (nn) {
    p[0] = (int32_t)mean_round(q0, nn);
    p[1] = (int32_t)mean_round(q1, nn);
    p[2] = (int32_t)mean_round(q2, nn);
  } else {
    p[0] = p[1] = p[2] = 0;
  }
  sc[0] = z0 > 0 ? 1u : z0 < 0 ? 2u : 0u;
  sc[1] = z1 > 0 ? 1u : z1 < 0 ? 2u : 0u;
  sc[2] = z2 > 0 ? 1u : z2 < 0 ? 2u : 0u;
  ctx[0] = nb_context(m0, nn);
  ctx[1] = nb_context(m1, nn);
  ctx[2] = nb_context(m2, nn);
}

static inline unsigned sign_context(int32_t p)
{
  return p > 0 ? 1u : p < 0 ? 2u : 0u;
}

/* The node holding vertex v (< the vertex count): the last with offset <= v. */
static uint32_t node_of(const WfLowDelay *ld, uint32_t v)
{
  uint32_t lo = 0, hi = ld->num_nodes;
  while (hi - lo > 1u) {
    uint32_t mid = lo + (hi - lo) / 2u;
    if (ld->offset[mid] <= v)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

/* A node (part) not coded: d = 0, its samples at their base grid points. */
static void skip_node(WfLowDelay *ld, uint32_t a, uint32_t e, float fine, float *out)
{
  for (size_t j = 3u * (size_t)a; j < 3u * (size_t)e; j++) {
    ld->d[j] = 0;
    ld->mag[j] = 0;
    ld->qs[j] = 0;
    out[j] = grid_value(ld->base[j], fine);
  }
}

/* Quantises and codes vertices [v0, v1) of frame against ld->base as one
 * range-coder stream; the reconstruction goes to enc->scratch. */
static size_t ld_code_range(WfEncoder *enc, const float *frame, float step, uint32_t v0,
                            uint32_t v1, uint8_t *out, size_t capacity, int *overflow,
                            WfFrameInfo *fi, uint32_t *clipped)
{
  WfLowDelay *ld = enc->ld;
  const int64_t K = (int64_t)1 << ld->enc_k;
  const float fine = step / (float)K;
  const double inv = 1.0 / (double)fine, invk = 1.0 / (double)K;
  LdModels m;
  ld_models_init(&m);
  WfRcEncoder rc;
  wf_rc_enc_init(&rc, out, capacity, enc->log2);
  double bits[3] = {0, 0, 0}, node_bits = 0.0;
  unsigned prev_flag = 0;
  for (uint32_t n = node_of(ld, v0); n < ld->num_nodes && ld->offset[n] < v1; n++) {
    const uint32_t a = ld->offset[n] > v0 ? ld->offset[n] : v0;
    const uint32_t e = ld->offset[n + 1u] < v1 ? ld->offset[n + 1u] : v1;
    if (a >= e)
      continue;
    const unsigned flag = !ld->still[n];
    wf_rc_enc_bit(&rc, &m.node[prev_flag], flag, &node_bits);
    prev_flag = flag;
    if (!flag) {
      skip_node(ld, a, e, fine, enc->scratch);
      continue;
    }
  for (uint32_t v = a; v < e; v++) {
    int32_t p[3];
    unsigned ctx[3], sc[3];
    predict(ld, v, v0, p, ctx, sc);
    for (unsigned i = 0; i < 3; i++) {
      const size_t j = 3u * (size_t)v + i;
      const int64_t b = (int64_t)ld->base[j] + p[i];
      /* The nearest point of b + K Z to x / fine, kept on the grid. */
      double t = floor(((double)frame[j] * inv - (double)b) * invk + 0.5);
      int64_t qhi = floor_div(GRID_MAX - b, K), qlo = -floor_div(GRID_MAX + b, K);
      int64_t q;
      if (t > (double)qhi) {
        q = qhi;
        (*clipped)++;
      } else if (t < (double)qlo) {
        q = qlo;
        (*clipped)++;
      } else {
        q = (int64_t)t;
      }
      uint32_t mag = (uint32_t)(q < 0 ? -q : q);
      WfSymModel *cls = &m.cls[i][ctx[i]];
      if (!mag) {
        wf_rc_enc_sym(&rc, cls, 0, &bits[i]);
      } else {
        unsigned k = mag_class(mag);
        wf_rc_enc_sym(&rc, cls, k + 1u, &bits[i]);
        if (k >= 1) {
          unsigned b1 = (mag >> (k - 1u)) & 1u;
          wf_rc_enc_bit(&rc, &m.hi1[i][k], b1, &bits[i]);
          if (k >= 2) {
            wf_rc_enc_bit(&rc, &m.hi2[i][k][b1], (mag >> (k - 2u)) & 1u, &bits[i]);
            if (k >= 3)
              wf_rc_enc_direct(&rc, mag & ((1u << (k - 2u)) - 1u), k - 2u, &bits[i]);
          }
        }
        wf_rc_enc_bit(&rc, &m.sign[i][sign_context(p[i])][sc[i]], q < 0, &bits[i]);
      }
      int64_t g = b + K * q;
      ld->d[j] = (int32_t)(g - ld->base[j]);
      ld->mag[j] = mag;
      ld->qs[j] = (int32_t)q;
      enc->scratch[j] = grid_value(g, fine);
    }
  }
  }
  for (unsigned i = 0; i < 3; i++) {
    fi->value_bits[i] += bits[i];
    fi->samples[i] += v1 - v0;
  }
  fi->header_bits += (uint32_t)(node_bits + 0.5);
  size_t bytes = wf_rc_enc_finish(&rc, overflow);
  return *overflow ? rc.pos : bytes;
}

/* Decodes vertices [v0, v1) against ld->base into dec->scratch;
 * WF_ERR_CORRUPT when the stream is not exactly consumed. */
static int ld_decode_range(WfDecoder *dec, float step, unsigned klog, uint32_t v0,
                           uint32_t v1, const uint8_t *data, size_t size, WfFrameInfo *fi)
{
  WfLowDelay *ld = dec->ld;
  const int64_t K = (int64_t)1 << klog;
  const float fine = step / (float)K;
  LdModels m;
  ld_models_init(&m);
  WfRcDecoder rc;
  wf_rc_dec_init(&rc, data, size, dec->log2);
  double bits[3] = {0, 0, 0}, node_bits = 0.0;
  unsigned prev_flag = 0;
  for (uint32_t n = node_of(ld, v0); n < ld->num_nodes && ld->offset[n] < v1; n++) {
    const uint32_t a = ld->offset[n] > v0 ? ld->offset[n] : v0;
    const uint32_t e = ld->offset[n + 1u] < v1 ? ld->offset[n + 1u] : v1;
    if (a >= e)
      continue;
    const unsigned flag = wf_rc_dec_bit(&rc, &m.node[prev_flag], &node_bits);
    prev_flag = flag;
    if (!flag) {
      skip_node(ld, a, e, fine, dec->scratch);
      continue;
    }
  for (uint32_t v = a; v < e; v++) {
    int32_t p[3];
    unsigned ctx[3], sc[3];
    predict(ld, v, v0, p, ctx, sc);
    for (unsigned i = 0; i < 3; i++) {
      const size_t j = 3u * (size_t)v + i;
      WfSymModel *cls = &m.cls[i][ctx[i]];
      unsigned s = wf_rc_dec_sym(&rc, cls, &bits[i]);
      int64_t q = 0;
      uint32_t mag = 0;
      if (s) {
        unsigned k = s - 1u;
        mag = 1u << k;
        if (k >= 1) {
          unsigned b1 = wf_rc_dec_bit(&rc, &m.hi1[i][k], &bits[i]);
          mag |= b1 << (k - 1u);
          if (k >= 2) {
            mag |= wf_rc_dec_bit(&rc, &m.hi2[i][k][b1], &bits[i]) << (k - 2u);
            if (k >= 3)
              mag |= wf_rc_dec_direct(&rc, k - 2u, &bits[i]);
          }
        }
        q = wf_rc_dec_bit(&rc, &m.sign[i][sign_context(p[i])][sc[i]], &bits[i]) ? -(int64_t)mag
                                                                           : (int64_t)mag;
      }
      /* d depends on the symbols only, so the contexts never depend on
       * the geometry (a valid stream has |d| < 2^25). The encoder keeps
       * |g| <= GRID_MAX; a decoder whose base drifted after a loss may
       * leave the grid: held at its edge, not rejected. */
      int64_t x = (int64_t)p[i] + K * q;
      x = x > D_MAX ? D_MAX : x < -D_MAX ? -D_MAX : x;
      int64_t g = (int64_t)ld->base[j] + x;
      g = g > GRID_MAX ? GRID_MAX : g < -GRID_MAX ? -GRID_MAX : g;
      ld->d[j] = (int32_t)x;
      ld->mag[j] = mag;
      ld->qs[j] = (int32_t)q;
      dec->scratch[j] = grid_value(g, fine);
    }
    if (wf_rc_dec_failed(&rc))
      return WF_ERR_CORRUPT;
  }
  }
  fi->header_bits += (uint32_t)(node_bits + 0.5);
  for (unsigned i = 0; i < 3; i++) {
    fi->value_bits[i] += bits[i];
    fi->samples[i] += v1 - v0;
  }
  return wf_rc_dec_finish(&rc) ? WF_OK : WF_ERR_CORRUPT;
}

/* ------------------------------------------------------------ encoder */

/* The step for the encoder's max_error (0: 1/4096 of the model's largest
 * extent, 1/4096 when it has none), and the largest sub-grid factor that
 * leaves the reference plus twice the extent of motion on the grid. */
static float ld_step(const WfEncoder *enc, unsigned *klog)
{
  float lo[3], hi[3], ext = 0.0f, big = 0.0f;
  wf_scene_bounds(enc->scene, lo, hi);
  for (unsigned i = 0; i < 3; i++) {
    if (hi[i] - lo[i] > ext)
      ext = hi[i] - lo[i];
    big = fabsf(lo[i]) > big ? fabsf(lo[i]) : big;
    big = fabsf(hi[i]) > big ? fabsf(hi[i]) : big;
  }
  double e = enc->max_error;
  if (!(e > 0.0))
    e = (ext > 0.0f ? ext : 1.0f) / 4096.0;
  float step = (float)(2.0 * e);
  double need = ((double)big + 2.0 * (double)ext + 1e-30) / (double)step;
  unsigned k = 0;
  while (k < SUB_MAX_LOG2 && need * (double)(2u << k) <= (double)(GRID_MAX / 2))
    k++;
  *klog = k;
  return step;
}

float wf_ld_min_error(const WfScene *scene)
{
  float lo[3], hi[3], ext = 0.0f, big = 0.0f;
  wf_scene_bounds(scene, lo, hi);
  for (unsigned i = 0; i < 3; i++) {
    if (hi[i] - lo[i] > ext)
      ext = hi[i] - lo[i];
    big = fabsf(lo[i]) > big ? fabsf(lo[i]) : big;
    big = fabsf(hi[i]) > big ? fabsf(hi[i]) : big;
  }
  /* ld_step's condition for k = 1 (S = 2 e, 1 % for the float rounding of
   * the step): at k = 0 the grid then holds the model and twice its extent
   * of motion with a factor 2 to spare. */
  double e = 1.01 * 2.0 * ((double)big + 2.0 * (double)ext + 1e-30) / (double)(GRID_MAX / 2);
  return e < WF_MAX_ERROR_MIN ? WF_MAX_ERROR_MIN : (float)e;
}

static void put_step(uint8_t *p, float step, unsigned klog)
{
  wf_put_lef32(p, step);
  p[4] = (uint8_t)klog;
}

/* A table as coded: the step positive, finite and at most FLT_MAX / 2^23
 * (every grid point's value is finite), the factor's log2 <= SUB_MAX_LOG2. */
static int get_step(const uint8_t *p, float *step, unsigned *klog)
{
  float s = wf_get_lef32(p);
  if (!(s > 0.0f && s <= FLT_MAX / 8388608.0f) || p[4] > SUB_MAX_LOG2)
    return WF_ERR_CORRUPT;
  *step = s;
  *klog = p[4];
  return WF_OK;
}

/* Byte 0 of a P-frame or P slice that carries a new step. */
static void mark_step_change(uint8_t *p)
{
  p[0] = (uint8_t)((p[0] & 0x0Fu) | (WF_FRAME_VERSION_STEP << 4));
}

/* Slices: vertex ranges chosen on the estimate enc->cost, corrected by the
 * ratio measured on the previous slice, shrunk when one does not fit. */
static int ld_code_slices(WfEncoder *enc, const float *frame, WfFrameType type,
                          int step_change, float step, uint32_t tid, uint8_t *out,
                          size_t capacity, size_t *written, WfFrameInfo *fi)
{
  const uint32_t nv = enc->scene->num_vertices;
  const int table = type == WF_FRAME_I || step_change;
  const size_t head = WF_SLICE_HEADER_SIZE + (table ? STEP_BYTES : 0u);
  double *ratio = &enc->slice_ratio[type == WF_FRAME_I ? 0 : 1];
  const double *cost = enc->cost;
  size_t o = 0;
  uint32_t pos = 0, index = 0, header_bytes = 0;
  while (pos < nv) {
    if (index >= WF_MAX_SLICES)
      return WF_ERR_BUFFER_TOO_SMALL;
    size_t budget = enc->max_slice;
    int limited = capacity - o < budget;
    if (limited)
      budget = capacity - o;
    if (head + WF_RC_FLUSH_BYTES + 1u >= budget)
      return WF_ERR_BUFFER_TOO_SMALL;
    double room = 8.0 * ((double)budget - (double)head - WF_RC_FLUSH_BYTES - 2.0) /
                  (*ratio > 0.0 ? *ratio : 1.0);
    uint32_t lo = pos + 1u, hi = nv; /* the largest end with cost <= room */
    if (cost[nv] - cost[pos] <= room) {
      lo = nv;
    } else {
      while (hi - lo > 1u) {
        uint32_t mid = lo + (hi - lo) / 2u;
        if (cost[mid] - cost[pos] <= room)
          lo = mid;
        else
          hi = mid;
      }
    }
    uint32_t end = lo;
    for (;;) {
      WfFrameInfo sfi;
      memset(&sfi, 0, sizeof(sfi));
      int overflow = 1;
      uint32_t clipped = 0;
      size_t body = ld_code_range(enc, frame, step, pos, end, out + o + head, budget - head,
                                  &overflow, &sfi, &clipped);
      double est = cost[end] - cost[pos];
      if (est > 0.0 && body > 8u) {
        double r = 8.0 * (double)(body - WF_RC_FLUSH_BYTES) / est;
        *ratio = r < 0.05 ? 0.05 : r > 20.0 ? 20.0 : r;
      }
      if (!overflow) {
        wf_frame_write_slice_header(out + o, WF_FRAME_PROFILE_LOWDELAY, type,
                                    enc->frame_counter, enc->checksum16, tid, head + body,
                                    index, pos, end - pos);
        if (table)
          put_step(out + o + WF_SLICE_HEADER_SIZE, step, enc->ld->enc_k);
        if (step_change)
          mark_step_change(out + o);
        for (unsigned i = 0; i < 3; i++) {
          fi->value_bits[i] += sfi.value_bits[i];
          fi->samples[i] += sfi.samples[i];
        }
        fi->clipped += clipped;
        header_bytes += (uint32_t)head;
        o += head + body;
        break;
      }
      if (limited || end - pos == 1u)
        return WF_ERR_BUFFER_TOO_SMALL;
      double fit = (double)(budget - head) / (double)(body > 0 ? body : 1);
      uint32_t count = (uint32_t)((double)(end - pos) * fit * 0.9);
      count = count < 1u ? 1u : count >= end - pos ? end - pos - 1u : count;
      end = pos + count;
    }
    pos = end;
    index++;
  }
  /* The count field (bytes 11-12), now known. */
  for (size_t p = 0; p < o;) {
    size_t len = wf_get_le16(out + p + 7);
    wf_put_le16(out + p + 11, index);
    p += len;
  }
  fi->slices = fi->slices_received = index;
  fi->header_bits = 8u * header_bytes;
  *written = o;
  return WF_OK;
}

/* The fine-grid points of base (the reference or the last output) into
 * ld->base. */
static void base_grid(WfLowDelay *ld, const float *base, size_t nf, float step, unsigned klog)
{
  const double inv = 1.0 / (double)(step / (float)(1u << klog));
  for (size_t j = 0; j < nf; j++)
    ld->base[j] = grid_of(base[j], inv, NULL);
}

int wf_ld_encode(WfEncoder *enc, const float *frame, uint8_t *out, size_t capacity,
                 size_t *written, WfFrameInfo *info)
{
  WfLowDelay *ld = enc->ld;
  const uint32_t nv = enc->scene->num_vertices;
  const size_t nf = 3u * (size_t)nv;
  WfFrameType type = wf_encoder_next_is_key(enc) ? WF_FRAME_I : WF_FRAME_P;

  WfFrameInfo fi;
  memset(&fi, 0, sizeof(fi));
  fi.frame_number = enc->frame_counter & 0xFFFFu;
  float step = enc->ld_delta;
  const unsigned klog0 = ld->enc_k;
  unsigned klog = klog0;
  uint32_t tid = enc->ld_table_id;
  /* A P-frame with a new step carries it (version 2, "Step change"). */
  int step_change = 0;
  if (type == WF_FRAME_I || enc->ld_step_now) {
    unsigned k;
    float s = ld_step(enc, &k);
    if (!enc->ld_has_table || s != step || k != klog) {
      step = s;
      klog = k;
      tid = (tid + 1u) & 0xFFu;
      step_change = type == WF_FRAME_P;
    }
  }
  const float *basef = type == WF_FRAME_I ? enc->ref : enc->recon;

  /* EMPTY when every sample is within the bound of the last output; the
   * estimate of each vertex's bits for slicing. */
  const double half = 0.5 * (double)step, istep = 1.0 / (double)step;
  int moved = type == WF_FRAME_I;
  if (enc->max_slice) {
    enc->cost[0] = 0.0;
    for (uint32_t v = 0; v < nv; v++) {
      double c = 0.0;
      for (unsigned i = 0; i < 3; i++) {
        size_t j = 3u * (size_t)v + i;
        double e = fabs((double)frame[j] - (double)basef[j]);
        moved |= e > half;
        c += 1.0 + log2(1.0 + e * istep);
      }
      enc->cost[v + 1u] = enc->cost[v] + c;
    }
  } else {
    for (size_t j = 0; j < nf && !moved; j++)
      moved = fabs((double)frame[j] - (double)basef[j]) > half;
  }

  size_t pos = WF_FRAME_HEADER_SIZE;
  if (!moved) {
    /* Within the new bound of the last output: the step waits for the
     * next frame that codes something. */
    type = WF_FRAME_EMPTY;
    step = enc->ld_delta;
    tid = enc->ld_table_id;
    step_change = 0;
    wf_frame_write_header(out, WF_FRAME_PROFILE_LOWDELAY, type, enc->frame_counter,
                          enc->checksum16, tid);
    memcpy(enc->scratch, enc->recon, nf * sizeof(float));
    fi.header_bits = 8u * WF_FRAME_HEADER_SIZE;
    fi.slices = fi.slices_received = 1;
  } else {
    ld->enc_k = klog;
    base_grid(ld, basef, nf, step, klog);
    const float fine = step / (float)(1u << klog);
    for (uint32_t n = 0; n < ld->num_nodes; n++) {
      int still = 1;
      for (size_t j = 3u * (size_t)ld->offset[n]; still && j < 3u * (size_t)ld->offset[n + 1u]; j++)
        still = fabs((double)frame[j] - (double)grid_value(ld->base[j], fine)) <= half;
      ld->still[n] = (uint8_t)still;
    }
    int st = WF_OK;
    if (enc->max_slice) {
      st = ld_code_slices(enc, frame, type, step_change, step, tid, out, capacity, &pos, &fi);
    } else {
      int overflow = 0;
      size_t body = 0;
      if ((type == WF_FRAME_I || step_change) && capacity - pos < STEP_BYTES) {
        overflow = 1;
      } else {
        if (type == WF_FRAME_I || step_change) {
          put_step(out + pos, step, klog);
          pos += STEP_BYTES;
        }
        body = ld_code_range(enc, frame, step, 0, nv, out + pos, capacity - pos, &overflow,
                             &fi, &fi.clipped);
      }
      if (overflow)
        st = WF_ERR_BUFFER_TOO_SMALL;
      wf_frame_write_header(out, WF_FRAME_PROFILE_LOWDELAY, type, enc->frame_counter,
                            enc->checksum16, tid);
      if (step_change)
        mark_step_change(out);
      fi.header_bits = (uint32_t)(8u * pos);
      pos += body;
      fi.slices = fi.slices_received = 1;
    }
    if (st) {
      /* Nothing was committed: the encoder keeps the table the decoder has. */
      ld->enc_k = klog0;
      return st;
    }
  }
  fi.type = type;
  fi.bytes = pos;

  /* Commit (ld->enc_k is the table's already; a failed I-frame leaves the
   * next one to send its table again). */
  enc->ld_delta = step;
  enc->ld_table_id = tid;
  enc->ld_has_table = 1;
  float *t = enc->recon;
  enc->recon = enc->scratch;
  enc->scratch = t;
  enc->has_prev = 1;
  enc->clipped += fi.clipped;
  enc->frame_counter = (enc->frame_counter + 1u) & 0xFFFFu;
  if (type != WF_FRAME_EMPTY)
    enc->ld_step_now = 0;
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

/* ------------------------------------------------------------ decoder */

static void commit_ld(WfDecoder *dec, int table, float step, unsigned klog,
                      uint32_t tid, float *out)
{
  if (dec->dry)
    return; /* wf_decoder_check: decoded, nothing committed */
  if (table) {
    dec->ld_delta = step;
    dec->ld->dec_k = klog;
    dec->ld_table_id = tid;
    dec->ld_has_table = 1;
    dec->has_table = 0; /* the other profiles' P-frames need their own table */
  }
  wf_frame_commit_frame(dec);
  memcpy(out, dec->cur, 3u * (size_t)dec->scene->num_vertices * sizeof(float));
}

static int ld_decode_unsliced(WfDecoder *dec, const uint8_t *data, size_t size, float *out,
                              WfFrameInfo *fi)
{
  const uint32_t nv = dec->scene->num_vertices;
  const WfFrameType type = fi->type;
  const uint32_t tid = data[5];
  /* I-frames and step-change P-frames (version 2) carry their table. */
  const int table = type == WF_FRAME_I || (data[0] >> 4) == WF_FRAME_VERSION_STEP;
  fi->slices = 1;
  if (type != WF_FRAME_I && (!dec->has_state || !dec->ld_has_table ||
                             (!table && dec->ld_table_id != tid)))
    return WF_ERR_NO_REFERENCE;
  if (type == WF_FRAME_EMPTY) {
    if (size != WF_FRAME_HEADER_SIZE)
      return WF_ERR_CORRUPT;
    if (dec->dry)
      return WF_OK;
    memcpy(dec->prev, dec->cur, 3u * (size_t)nv * sizeof(float));
    memcpy(out, dec->cur, 3u * (size_t)nv * sizeof(float));
    fi->header_bits = 8u * WF_FRAME_HEADER_SIZE;
    fi->slices_received = 1;
    return WF_OK;
  }
  size_t pos = WF_FRAME_HEADER_SIZE;
  float step = dec->ld_delta;
  unsigned klog = dec->ld->dec_k;
  if (table) {
    if (size - pos < STEP_BYTES || get_step(data + pos, &step, &klog))
      return WF_ERR_CORRUPT;
    pos += STEP_BYTES;
  }
  base_grid(dec->ld, type == WF_FRAME_I ? dec->ref : dec->cur, 3u * (size_t)nv, step, klog);
  int st = ld_decode_range(dec, step, klog, 0, nv, data + pos, size - pos, fi);
  if (st)
    return st;
  fi->header_bits = (uint32_t)(8u * pos);
  fi->slices_received = 1;
  commit_ld(dec, table, step, klog, tid, out);
  return WF_OK;
}

static int ld_decode_sliced(WfDecoder *dec, const uint8_t *data, size_t size, float *out,
                            WfFrameInfo *fi)
{
  const uint32_t nv = dec->scene->num_vertices;
  SliceHeader first, h;
  uint32_t received = 0;
  uint64_t covered = 0;
  int st0 = wf_frame_slices_walk(dec, data, size, STEP_BYTES, &first, &received, &covered);
  if (st0)
    return st0;
  const WfFrameType type = first.type;
  const int table = type == WF_FRAME_I || first.version == WF_FRAME_VERSION_STEP;
  fi->type = type;
  fi->slices = first.count;
  if (type == WF_FRAME_P && (!dec->has_state || !dec->ld_has_table ||
                             (!table && dec->ld_table_id != first.table_id)))
    return WF_ERR_NO_REFERENCE;
  float step = dec->ld_delta;
  unsigned klog = dec->ld->dec_k;
  if (table && get_step(data + WF_SLICE_HEADER_SIZE, &step, &klog))
    return WF_ERR_CORRUPT;
  if (covered != nv)
    wf_frame_conceal_range(dec, dec->conceal, dec->scratch, 0, nv);
  base_grid(dec->ld, type == WF_FRAME_I ? dec->ref : dec->cur, 3u * (size_t)nv, step, klog);
  uint32_t vertices = 0, header_bytes = 0, decoded = 0;
  for (size_t pos = 0; pos < size; pos += h.size) {
    wf_frame_slice_header_parse(data + pos, size - pos, &h);
    const uint8_t *p = data + pos;
    size_t tp = WF_SLICE_HEADER_SIZE;
    if (table) {
      float s;
      unsigned k;
      if (get_step(p + tp, &s, &k) || memcmp(&s, &step, sizeof(float)) || k != klog)
        return WF_ERR_CORRUPT; /* the slices of one frame share the table */
      tp += STEP_BYTES;
    }
    int st = ld_decode_range(dec, step, klog, h.first, h.first + h.num, p + tp, h.size - tp, fi);
    if (st)
      return st;
    header_bytes += (uint32_t)tp;
    vertices += h.num;
    decoded++;
  }
  fi->header_bits = 8u * header_bytes;
  fi->slices_received = decoded;
  fi->vertices_concealed = nv - vertices;
  commit_ld(dec, table, step, klog, first.table_id, out);
  return WF_OK;
}

int wf_ld_decode(WfDecoder *dec, const uint8_t *data, size_t size, float *out,
                 WfFrameInfo *fi)
{
  if ((data[0] & 3u) == WF_FRAME_TYPE_SLICE)
    return ld_decode_sliced(dec, data, size, out, fi);
  return ld_decode_unsliced(dec, data, size, out, fi);
}
