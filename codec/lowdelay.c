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
 * decoder's float output, so concealment after a loss (decoder.c) needs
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
  uint32_t *nb_start, *nb_list; /* prediction neighbours u < v */
  int32_t *d;                   /* 3 * nv: displacement or motion */
  int32_t *qs;                  /* 3 * nv: coded symbols */
  uint32_t *mag;                /* 3 * nv: |residual| */
  int32_t *base;                /* 3 * nv: grid of the base frame */
  unsigned enc_k, dec_k;        /* log2 of the sub-grid factor: encoder, decoder table */
  const uint32_t *offset;       /* first vertex of each node (the coder's) */
  uint32_t num_nodes;
  uint8_t *still; /* encoder, per node: every sample within the bound of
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

static void wf_ld_free(WfLowDelay *ld)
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

static WfLowDelay *wf_ld_new(const WfScene *scene, const uint32_t *offset)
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
static size_t code_range(WfEncoder *enc, const WfEncodeCtx *c, const float *frame, uint32_t n0,
                         uint32_t v0, uint32_t v1, uint8_t *out, size_t capacity,
                         int *overflow, WfFrameInfo *fi, double *nbits)
{
  (void)nbits; /* the node flags count in no figure of this profile */
  WfLowDelay *ld = enc->ld;
  uint32_t *clipped = &fi->clipped;
  const int64_t K = (int64_t)1 << c->klog;
  const float fine = c->step / (float)K;
  const double inv = 1.0 / (double)fine, invk = 1.0 / (double)K;
  LdModels m;
  ld_models_init(&m);
  WfRcEncoder rc;
  wf_rc_enc_init(&rc, out, capacity, enc->log2);
  double bits[3] = {0, 0, 0}, node_bits = 0.0;
  unsigned prev_flag = 0;
  for (uint32_t n = n0; n < ld->num_nodes && ld->offset[n] < v1; n++) {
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
  size_t bytes = wf_rc_enc_finish(&rc, overflow);
  return *overflow ? rc.pos : bytes;
}

/* Decodes vertices [v0, v1) against ld->base into dec->scratch;
 * WF_ERR_CORRUPT when the stream is not exactly consumed. */
static int decode_range(WfDecoder *dec, const WfDecodeCtx *c, uint32_t n0, uint32_t v0,
                        uint32_t v1, const uint8_t *data, size_t size, WfFrameInfo *fi,
                        double *nbits)
{
  (void)nbits; /* the node flags count in no figure of this profile */
  WfLowDelay *ld = dec->ld;
  const int64_t K = (int64_t)1 << c->klog;
  const float fine = c->step / (float)K;
  LdModels m;
  ld_models_init(&m);
  WfRcDecoder rc;
  wf_rc_dec_init(&rc, data, size, dec->log2);
  double bits[3] = {0, 0, 0}, node_bits = 0.0;
  unsigned prev_flag = 0;
  for (uint32_t n = n0; n < ld->num_nodes && ld->offset[n] < v1; n++) {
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
          q = wf_rc_dec_bit(&rc, &m.sign[i][sign_context(p[i])][sc[i]], &bits[i])
                  ? -(int64_t)mag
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

/* The fine-grid points of base (the reference or the last output) into
 * ld->base. */
static void base_grid(WfLowDelay *ld, const float *base, size_t nf, float step, unsigned klog)
{
  const double inv = 1.0 / (double)(step / (float)(1u << klog));
  for (size_t j = 0; j < nf; j++)
    ld->base[j] = grid_of(base[j], inv, NULL);
}

/* ------------------------------------------------------------ encoder */

static int prepare(WfEncoder *enc, const float *frame, WfEncodeCtx *c, WfFrameInfo *fi)
{
  (void)fi;
  WfLowDelay *ld = enc->ld;
  const uint32_t nv = enc->scene->num_vertices;
  const size_t nf = 3u * (size_t)nv;
  WfFrameType type = c->type;
  float step = enc->ld_delta;
  unsigned klog = ld->enc_k;
  uint32_t tid = enc->ld_table_id;
  /* A P-frame with a new step carries it (version 2, "Step change"). */
  int step_change = 0;
  if (type == WF_FRAME_I || enc->ld_step_now) {
    unsigned k;
    float s = ld_step(enc, &k);
    if (!enc->has_table || s != step || k != klog) {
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
      double cv = 0.0;
      for (unsigned i = 0; i < 3; i++) {
        size_t j = 3u * (size_t)v + i;
        double e = fabs((double)frame[j] - (double)basef[j]);
        moved |= e > half;
        cv += 1.0 + log2(1.0 + e * istep);
      }
      enc->cost[v + 1u] = enc->cost[v] + cv;
    }
  } else {
    for (size_t j = 0; j < nf && !moved; j++)
      moved = fabs((double)frame[j] - (double)basef[j]) > half;
  }

  if (!moved) {
    /* Within the new bound of the last output: the step waits for the
     * next frame that codes something. */
    c->type = WF_FRAME_EMPTY;
    c->step = enc->ld_delta;
    c->klog = ld->enc_k;
    c->table_id = enc->ld_table_id;
    c->table = 0;
    c->version = WF_FRAME_VERSION;
    memcpy(enc->scratch, enc->recon, nf * sizeof(float));
    return WF_OK;
  }
  base_grid(ld, basef, nf, step, klog);
  const float fine = step / (float)(1u << klog);
  for (uint32_t n = 0; n < ld->num_nodes; n++) {
    int still = 1;
    for (size_t j = 3u * (size_t)ld->offset[n]; still && j < 3u * (size_t)ld->offset[n + 1u];
         j++)
      still = fabs((double)frame[j] - (double)grid_value(ld->base[j], fine)) <= half;
    ld->still[n] = (uint8_t)still;
  }
  c->type = type;
  c->step = step;
  c->klog = klog;
  c->table_id = tid;
  /* or repeats the current one (the same id and step) */
  const int repeat = type == WF_FRAME_P && !step_change && enc->ld_repeat;
  c->table = type == WF_FRAME_I || step_change || repeat;
  c->version = step_change || repeat ? WF_FRAME_VERSION_STEP : WF_FRAME_VERSION;
  return WF_OK;
}

/* The table of a frame, and of each of its slices: the step. */
static size_t table_size(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t n0, uint32_t n1)
{
  (void)enc;
  (void)c;
  (void)n0;
  (void)n1;
  return STEP_BYTES;
}

static void table_write(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t n0, uint32_t n1,
                        uint8_t *out)
{
  (void)enc;
  (void)n0;
  (void)n1;
  put_step(out, c->step, c->klog);
}

/* Vertex ranges chosen on the estimate enc->cost, corrected by the ratio
 * measured on the previous slice: the largest end whose cost fits. */
static uint32_t plan_slice(const WfEncoder *enc, const WfEncodeCtx *c, uint32_t pos,
                           size_t budget, double ratio)
{
  const uint32_t nv = enc->scene->num_vertices;
  const size_t head = WF_SLICE_HEADER_SIZE + (c->table ? STEP_BYTES : 0u);
  const double *cost = enc->cost;
  if (head + WF_RC_FLUSH_BYTES + 1u >= budget)
    return 0;
  double room = 8.0 * ((double)budget - (double)head - WF_RC_FLUSH_BYTES - 2.0) /
                (ratio > 0.0 ? ratio : 1.0);
  uint32_t lo = pos + 1u, hi = nv; /* the largest end with cost <= room */
  if (cost[nv] - cost[pos] <= room)
    return nv;
  while (hi - lo > 1u) {
    uint32_t mid = lo + (hi - lo) / 2u;
    if (cost[mid] - cost[pos] <= room)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

/* ld->enc_k is the table's; a failed I-frame leaves the next one to send
 * its table again. */
static void commit(WfEncoder *enc, const WfEncodeCtx *c)
{
  if (c->type != WF_FRAME_EMPTY) {
    enc->ld->enc_k = c->klog;
    enc->ld_step_now = 0;
  }
  enc->ld_delta = c->step;
  enc->ld_table_id = c->table_id;
  enc->has_table = 1;
}

static int enc_init(WfEncoder *enc)
{
  enc->max_error = enc->params.max_error;
  enc->ld_table_id = 0xFFu; /* the first grid gets id 0 */
  enc->ld = wf_ld_new(enc->scene, enc->offset);
  return enc->ld ? WF_OK : WF_ERR_NOMEM;
}

static void enc_free(WfEncoder *enc)
{
  wf_ld_free(enc->ld);
  enc->ld = NULL;
}

/* ------------------------------------------------------------ decoder */

/* The step of the frame (its own, or that of the last table) and the grid
 * of its base. */
static int dec_begin(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *data, size_t size,
                     int sliced)
{
  c->step = dec->ld_delta;
  c->klog = dec->ld->dec_k;
  if (c->table) {
    size_t pos = sliced ? WF_SLICE_HEADER_SIZE : WF_FRAME_HEADER_SIZE;
    if (size - pos < STEP_BYTES || get_step(data + pos, &c->step, &c->klog))
      return WF_ERR_CORRUPT;
  }
  if (c->type != WF_FRAME_EMPTY)
    base_grid(dec->ld, c->base, 3u * (size_t)dec->scene->num_vertices, c->step, c->klog);
  return WF_OK;
}

/* The slices of one frame share the table. */
static int dec_table(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *p, size_t size,
                     size_t *pos, uint32_t n0, uint32_t n1)
{
  (void)dec;
  (void)n0;
  (void)n1;
  float s;
  unsigned k;
  if (size - *pos < STEP_BYTES || get_step(p + *pos, &s, &k) ||
      memcmp(&s, &c->step, sizeof(float)) || k != c->klog)
    return WF_ERR_CORRUPT;
  *pos += STEP_BYTES;
  return WF_OK;
}

/* Every node has the frame's one step. */
static int dec_usable(const WfDecoder *dec, const WfDecodeCtx *c, uint32_t n0, uint32_t n1)
{
  (void)dec;
  (void)c;
  (void)n0;
  (void)n1;
  return 1;
}

static void dec_commit(WfDecoder *dec, const WfDecodeCtx *c)
{
  dec->ld_delta = c->step;
  dec->ld->dec_k = c->klog;
}

static int dec_init(WfDecoder *dec)
{
  dec->ld = wf_ld_new(dec->scene, dec->offset);
  return dec->ld ? WF_OK : WF_ERR_NOMEM;
}

static void dec_free(WfDecoder *dec)
{
  wf_ld_free(dec->ld);
  dec->ld = NULL;
}

const WfProfileOps wf_profile_lowdelay = {
    .profile = WF_PROFILE_LOWDELAY,
    .id = WF_FRAME_PROFILE_LOWDELAY,
    .table_family = WF_TABLE_STEP,
    .step_version = 1,
    .max_error = 1,
    .slice_table_min = STEP_BYTES,
    .enc_init = enc_init,
    .enc_free = enc_free,
    .dec_init = dec_init,
    .dec_free = dec_free,
    .prepare = prepare,
    .table_size = table_size,
    .table_write = table_write,
    .plan_slice = plan_slice,
    .code_range = code_range,
    .commit = commit,
    .dec_begin = dec_begin,
    .dec_table = dec_table,
    .dec_usable = dec_usable,
    .dec_range = decode_range,
    .dec_commit = dec_commit,
};
