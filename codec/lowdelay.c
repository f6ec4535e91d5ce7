/*
 * Profile low-delay (FORMAT.md "Profile: low-delay"): quality-driven
 * coding of one frame per access unit.
 *
 * One step for every sample, step = 1.6 * max_error (a symbol moves
 * toward zero while its point stays within the bound): the error bound is
 * the target, not a consequence of each node's range. Reconstructions live
 * on a fine grid of step / K (K = 2^k, k <= 4, chosen so that the model
 * fits), so prediction is exact integer arithmetic. A closed-loop DPCM in
 * space and time: each sample is predicted from its base (I-frame: the
 * reference model; P-frame: the previous decoded frame), the mean
 * displacement or motion of its face neighbours already decoded in this
 * frame and, in P-frames, the previous motion (the decoder's last two
 * outputs): per block of 64 vertices the encoder picks a space weight beta
 * and a time weight alpha (signalled) by an estimate of the cost. The
 * error is quantised with the step (q = round((s - pred) / step), moved
 * toward zero while |s - s'| <= max_error) and range coded with binary
 * models (a zero flag, a unary class, the bits under the leading one, the
 * sign) whose contexts come from the neighbours' symbols only, so a loss
 * costs drift, never a desynchronised
 * decoder. docs/profile-study.md says what was measured.
 */
#include "frame_internal.h"
#include "bytes.h"

#include <float.h>
#include <stddef.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* |g| <= GRID_MAX: (float)g is exact and grid(fl(g * step)) == g (the
 * product's rounding moves it by at most |g| 2^-24 < 1/2 step). */
#define GRID_MAX ((1 << 23) - 1)
/* |d|, |p| and the |q| kept for contexts are limited to D_MAX in the
 * decoder (only hostile streams reach it), so that sums over PRED_MAX
 * neighbours fit 32 bits. */
#define D_MAX ((int64_t)1 << 26)
/* Residual classes: floor(log2 |q|) for q != 0; |q| < 2^27. */
#define LD_KMAX 26u
#define LD_NCTX 9u
#define PRED_MAX 16u
#define LD_UNARY 8u /* unary models per context; the last serves the rest */
/* Blocks of 2^BLOCK_LOG2 vertices (by vertex index) share a mode. */
#define BLOCK_LOG2 6u
#define LD_MODES 16u
/* The encoder estimates a block's mode costs on every CHOOSE_STRIDE-th
 * vertex (docs/profile-study.md: 2 costs 0.5 % of the size, 4 up to 2.5 %). */
#define CHOOSE_STRIDE 2u
#define MODE_PLAIN 2u /* alpha 0, beta 1: the prediction of I-frames */
/* The encoder's step is STEP_PER_ERROR * max_error: the nearest grid point
 * is within 0.8 max_error, and a symbol moves toward zero while its point
 * stays within max_error (a dead zone, the bound kept; docs/profile-study.md:
 * 2.0, no choice, costs 3-11 % more at equal KG). */
#define STEP_PER_ERROR 1.6

/* What the prediction and contexts read of a vertex coded in this frame
 * (d, q, |q|) and of the previous frame (m), packed in one cache line; the
 * fourth lanes stay 0 (4-wide sums). */
typedef struct LdVertex {
  int32_t d[4]; /* displacement (I) or motion (P) in fine units */
  int32_t q[4]; /* coded symbols, limited to +-D_MAX */
  int32_t a[4]; /* |q| */
  int32_t m[4]; /* P-frames: the previous motion, fine units */
} LdVertex;

struct WfLowDelay {
  uint32_t nv;
  uint32_t *nb_start, *nb_list; /* prediction neighbours u < v */
  LdVertex *vx;                 /* nv + 1 */
  int32_t *base;                /* 3 * nv: grid of the base frame */
  unsigned enc_k, dec_k;        /* log2 of the sub-grid factor: encoder, decoder table */
  const uint32_t *offset;       /* first vertex of each node (the coder's) */
  uint32_t num_nodes;
  uint8_t *still;     /* encoder, per node: every sample within the bound of
                                      its base value */
  uint8_t *mode;      /* encoder, per block: the mode chosen */
  float *prevf;       /* encoder: the output before the last one */
  float *prevf_spare; /* encoder: commit fills it, then swaps it with prevf */
  int last_p;         /* encoder: the last coded frame was a P-frame */
  int32_t *base_prev; /* encoder: the base grid of the last committed frame */
  int prev_grid;      /* that frame was a P-frame: base_prev = g(prevf) */
  float prev_step;    /* ... on the grid of this step and sub-grid */
  unsigned prev_k;
  int alpha, beta; /* the current block's weights, in quarters */
  /* encoder: what commit changes, as enc_keep found it */
  struct {
    float *prevf, *prevf_spare;
    int32_t *base, *base_prev;
    int last_p, prev_grid;
    float prev_step;
    unsigned prev_k, enc_k;
  } kept;
};

/* Mode c of a block: beta = 1 (c < 8) or 1/2, alpha = (c mod 8 - 2) / 4. */
static const float mode_alpha[LD_MODES] = {-0.5f, -0.25f, 0.0f,  0.25f,  0.5f, 0.75f,
                                           1.0f,  1.25f,  -0.5f, -0.25f, 0.0f, 0.25f,
                                           0.5f,  0.75f,  1.0f,  1.25f};
static const float mode_beta[LD_MODES] = {1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f,
                                          0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f};

static inline void set_mode(WfLowDelay *ld, unsigned code)
{
  ld->alpha = (int)(code & 7u) - 2;
  ld->beta = code & 8u ? 2 : 4;
}

/* A binary model of this profile (FORMAT.md "Profile: low-delay", models):
 * two estimates of the probability of a 0 in units of 2^-16, one adapting
 * fast (shift up to LD_FAST), one slowly (up to LD_SLOW), both with shift
 * n + 1 at the model's n-th update (from 0) while that is smaller, so that
 * a fresh model learns fast; the coder uses the mean of the two in units
 * of 2^-12, which stays within [2, 4093]. */
#define LD_FAST 3u
#define LD_SLOW 6u
/* One decision costs at most log2(4096 / 2) bits; a sample at most the
 * zero flag, LD_KMAX unary decisions, hi1, hi2, the sign and LD_KMAX - 2
 * direct bits; a vertex three samples and, at most, a block's mode symbol
 * (the frame bound, wf_encoder_frame_bound). */
#define LD_BIT_MAX_BITS 11u
#define LD_SAMPLE_MAX_BITS ((LD_KMAX + 4u) * LD_BIT_MAX_BITS + LD_KMAX - 2u)
#define LD_VERTEX_MAX_BITS (3u * LD_SAMPLE_MAX_BITS + WF_RC_SYM_MAX_BITS)
typedef struct LdBit {
  uint16_t f, s;
  uint16_t n;
} LdBit;

static inline uint32_t ld_bit_p(const LdBit *m)
{
  return ((uint32_t)m->f + m->s) >> 5;
}

static inline void ld_bit_update(LdBit *m, unsigned bit)
{
  uint32_t f = m->f, s = m->s, n = m->n;
  unsigned sf = n < LD_FAST ? n + 1u : LD_FAST, ss = n < LD_SLOW ? n + 1u : LD_SLOW;
  if (!bit) {
    f += (65536u - f) >> sf;
    s += (65536u - s) >> ss;
  } else {
    f -= f >> sf;
    s -= s >> ss;
  }
  m->f = (uint16_t)f;
  m->s = (uint16_t)s;
  m->n = (uint16_t)(n < LD_SLOW ? n + 1u : n);
}

static inline void ld_enc_bit(WfRcEncoder *e, LdBit *m, unsigned bit, double *bits)
{
  uint32_t p = ld_bit_p(m);
  *bits += wf_rc_p_bits(e->log2, p, bit);
  wf_rc_enc_p(e, p, bit);
  ld_bit_update(m, bit);
}

static inline unsigned ld_dec_bit(WfRcDecoder *d, LdBit *m, double *bits)
{
  uint32_t p = ld_bit_p(m);
  unsigned bit = wf_rc_dec_p(d, p);
  *bits += wf_rc_p_bits(d->log2, p, bit);
  ld_bit_update(m, bit);
  return bit;
}

typedef struct LdModels {
  LdBit zero[3][LD_NCTX];
  LdBit unary[3][LD_NCTX][LD_UNARY];
  LdBit hi1[3][LD_KMAX + 1];
  LdBit hi2[3][LD_KMAX + 1][2];
  LdBit sign[3][3];
  LdBit node[2];
  WfSymModel mode;
} LdModels;

static void ld_models_init(LdModels *m)
{
  LdBit *b = &m->zero[0][0];
  for (size_t i = 0; i < offsetof(LdModels, mode) / sizeof(LdBit); i++) {
    b[i].f = b[i].s = 32768u;
    b[i].n = 0;
  }
  wf_rc_sym_init(&m->mode, LD_MODES);
}

/* ------------------------------------------------------------ tables */

static void wf_ld_free(WfLowDelay *ld)
{
  if (!ld)
    return;
  free(ld->nb_start);
  free(ld->nb_list);
  free(ld->vx);
  free(ld->base);
  free(ld->base_prev);
  free(ld->still);
  free(ld->mode);
  free(ld->prevf);
  free(ld->prevf_spare);
  free(ld);
}

typedef struct Pair {
  uint32_t a, b;
} Pair;

/* Stable counting sort of n pairs by their b (by_b) or a, every key < nv,
 * from src to dst; count has nv + 1 entries. */
static void count_sort(Pair *src, Pair *dst, size_t n, uint32_t nv, size_t *count, int by_b)
{
  memset(count, 0, ((size_t)nv + 1u) * sizeof(size_t));
  for (size_t k = 0; k < n; k++)
    count[(by_b ? src[k].b : src[k].a) + 1u]++;
  for (uint32_t v = 0; v < nv; v++)
    count[v + 1u] += count[v];
  for (size_t k = 0; k < n; k++)
    dst[count[by_b ? src[k].b : src[k].a]++] = src[k];
}

/* The prediction neighbours of every vertex v: the distinct vertices u < v
 * of its node joined to it by a face edge, ascending, at most PRED_MAX (the
 * smallest). */
static int build_neighbours(WfLowDelay *ld, const WfScene *scene, const uint32_t *offset)
{
  size_t total = 0;
  for (uint32_t n = 0; n < scene->num_nodes; n++)
    total += scene->nodes[n].face_start[scene->nodes[n].num_faces];
  Pair *e = malloc((total + 1u) * sizeof(Pair));
  Pair *tmp = malloc((total + 1u) * sizeof(Pair));
  size_t *count = malloc(((size_t)ld->nv + 1u) * sizeof(size_t));
  ld->nb_start = calloc((size_t)ld->nv + 1u, sizeof(uint32_t));
  ld->nb_list = malloc((total + 1u) * sizeof(uint32_t));
  if (!e || !tmp || !count || !ld->nb_start || !ld->nb_list) {
    free(e);
    free(tmp);
    free(count);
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
  /* by (a, b): by b, then stably by a (linear in the edges, whatever the
   * vertex degrees) */
  count_sort(e, tmp, ne, ld->nv, count, 1);
  count_sort(tmp, e, ne, ld->nv, count, 0);
  free(tmp);
  free(count);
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

/* The state of one side; the encoder's also holds what only it needs. */
static WfLowDelay *wf_ld_new(const WfScene *scene, const uint32_t *offset, int encoder)
{
  WfLowDelay *ld = calloc(1, sizeof(*ld));
  if (!ld)
    return NULL;
  ld->nv = scene->num_vertices;
  size_t nf = 3u * (size_t)ld->nv + 1u;
  ld->vx = aligned_alloc(64, ((size_t)ld->nv + 1u) * sizeof(LdVertex));
  if (ld->vx)
    memset(ld->vx, 0, ((size_t)ld->nv + 1u) * sizeof(LdVertex));
  ld->offset = offset;
  ld->num_nodes = scene->num_nodes;
  ld->base = malloc(nf * sizeof(int32_t));
  int ok = ld->vx && ld->base;
  if (encoder) {
    ld->still = calloc((size_t)scene->num_nodes + 1u, 1);
    ld->mode = calloc(((size_t)ld->nv >> BLOCK_LOG2) + 2u, 1);
    ld->prevf = calloc(nf, sizeof(float));
    ld->prevf_spare = calloc(nf, sizeof(float));
    ld->base_prev = malloc(nf * sizeof(int32_t));
    ok = ok && ld->still && ld->mode && ld->prevf && ld->prevf_spare && ld->base_prev;
  }
  if (!ok || build_neighbours(ld, scene, offset)) {
    wf_ld_free(ld);
    return NULL;
  }
  return ld;
}

/* ------------------------------------------------------------ coding */

/* The table of I-frames and step changes: the step (float32 LE) and a byte
 * LD_REVISION | log2 of the sub-grid factor K (0..SUB_MAX_LOG2).
 * Reconstructions live on the fine grid of step / K. */
#define STEP_BYTES 5u
#define SUB_MAX_LOG2 4u
#define LD_REVISION 0x10u /* this body; the first (no mode symbols): 0 */

/* The fine-grid point of x: floor(x * inv + 1/2) in double precision (inv =
 * 1 / fine step), limited to +-GRID_MAX (counted in *clipped if non-NULL).
 * For an x = fl(g * fine) with |g| <= GRID_MAX it returns g exactly. x is
 * finite. */
static inline int32_t grid_of(float x, double inv, uint32_t *clipped)
{
  double t = (double)x * inv + 0.5;
  if (t < -(double)GRID_MAX || t >= (double)GRID_MAX + 1.0) {
    if (clipped)
      (*clipped)++;
    return t > 0 ? GRID_MAX : -GRID_MAX;
  }
  int32_t g = (int32_t)t; /* toward zero, then down: floor */
  return (double)g > t ? g - 1 : g;
}

/* The output sample of fine-grid point g: the product rounded to binary32. */
static inline float grid_value(int64_t g, float fine)
{
  float t = (float)g * fine;
  return t;
}

/* floor(x / n) for 0 < n <= PRED_MAX, |x| < 2^50: the binary64 estimate is
 * within 1 of it, then corrected. */
static inline int64_t div_small(int64_t x, uint32_t n)
{
  static const double recip[PRED_MAX + 1] = {
      0.0,     1.0,      1.0 / 2,  1.0 / 3,  1.0 / 4,  1.0 / 5,  1.0 / 6,  1.0 / 7, 1.0 / 8,
      1.0 / 9, 1.0 / 10, 1.0 / 11, 1.0 / 12, 1.0 / 13, 1.0 / 14, 1.0 / 15, 1.0 / 16};
  int64_t q = (int64_t)((double)x * recip[n]);
  int64_t r = x - q * (int64_t)n;
  return r < 0 ? q - 1 : r >= (int64_t)n ? q + 1 : q;
}

/* 0 when n = 0; else from A = floor((4 msum + floor(n / 2)) / n): 1 when
 * A = 0, 8 when A >= 64, else 2 + floor(log2 A). */
static inline unsigned nb_context(uint64_t msum, uint32_t n)
{
  if (n == 0)
    return 0;
  uint64_t x = 4u * msum + n / 2u;
  if (x < n)
    return 1;
  /* the largest k with x >= n 2^k, i.e. floor(log2 A) */
  int k = (63 - __builtin_clzll(x)) - (31 - __builtin_clz(n));
  if (x < ((uint64_t)n << k))
    k--;
  return k >= 6 ? 8u : 2u + (unsigned)k;
}

static inline unsigned mag_class(uint32_t m)
{
  return 31u - (unsigned)__builtin_clz(m);
}

static inline int64_t clamp_d(int64_t x)
{
  return x > D_MAX ? D_MAX : x < -D_MAX ? -D_MAX : x;
}

/* Prediction and contexts of vertex v from its neighbours in the coded range
 * [v0, v) (else from vertex v - 1 if coded): p[3] the predicted d (fine
 * units), ctx[3] the magnitude contexts, sc[3] the sign contexts (the sign
 * of the neighbours' summed symbols). With D, M the sums of the counted
 * neighbours' d and m and n their number, beta = B / 4, alpha = A / 4:
 * p = floor((4 B D + A (4 n m_v - B M) + 8 n) / (16 n)), i.e. the rounded
 * beta mean(d) + alpha (m_v - beta mean(m)); with n = 0: A m_v / 4 rounded. */
static inline void predict(const WfLowDelay *ld, uint32_t v, uint32_t v0, int32_t p[3],
                           unsigned ctx[3], unsigned sc[3])
{
  int32_t D[4] = {0, 0, 0, 0}, Z[4] = {0, 0, 0, 0}, M[4] = {0, 0, 0, 0}, A[4] = {0, 0, 0, 0};
  uint32_t nn = 0;
  const LdVertex *vx = ld->vx;
  for (uint32_t t = ld->nb_start[v]; t < ld->nb_start[v + 1]; t++) {
    uint32_t u = ld->nb_list[t];
    if (u < v0)
      continue;
    const LdVertex *x = vx + u;
    for (unsigned i = 0; i < 4; i++) {
      D[i] += x->d[i];
      Z[i] += x->q[i];
      A[i] += x->a[i];
      M[i] += x->m[i];
    }
    nn++;
  }
  if (nn == 0 && v > v0) {
    /* No neighbour (a vertex in no face): the vertex before. */
    const LdVertex *x = vx + v - 1u;
    for (unsigned i = 0; i < 4; i++) {
      D[i] = x->d[i];
      Z[i] = x->q[i];
      A[i] = x->a[i];
      M[i] = x->m[i];
    }
    nn = 1;
  }
  const int64_t a = ld->alpha, b = ld->beta;
  const int32_t *mv = vx[v].m;
  for (unsigned i = 0; i < 3; i++) {
    int64_t pi;
    /* floor(x / 2^s) is x >> s (arithmetic shift) */
    if (nn == 0)
      pi = (a * mv[i] + 2) >> 2;
    else if (a == 0 && b == 4)
      pi = nn == 1 ? D[i] : div_small((2 * (int64_t)D[i] + nn) >> 1, nn);
    else
      pi = div_small(
          (4 * b * D[i] + a * (4 * (int64_t)nn * mv[i] - b * M[i]) + 8 * (int64_t)nn) >> 4,
          nn);
    p[i] = (int32_t)clamp_d(pi);
    sc[i] = Z[i] > 0 ? 1u : Z[i] < 0 ? 2u : 0u;
    ctx[i] = nb_context((uint32_t)A[i], nn);
  }
}


/* A node (part) not coded: d = 0, its samples at their base grid points. */
static void skip_node(WfLowDelay *ld, uint32_t a, uint32_t e, float fine, float *out)
{
  for (uint32_t v = a; v < e; v++)
    for (unsigned i = 0; i < 3; i++) {
      ld->vx[v].d[i] = 0;
      ld->vx[v].q[i] = 0;
      ld->vx[v].a[i] = 0;
      out[3u * (size_t)v + i] = grid_value(ld->base[3u * (size_t)v + i], fine);
    }
}

/* Quantises and codes vertices [v0, v1) of frame against ld->base as one
 * range-coder stream; the reconstruction goes to enc->scratch. */
static size_t code_range(WfEncoder *enc, const WfEncodeCtx *c, const float *frame, uint32_t n0,
                         uint32_t v0, uint32_t v1, uint8_t *out, size_t capacity,
                         int *overflow, WfFrameInfo *fi, double *nbits)
{
  (void)nbits; /* the node flags and modes count in no figure of this profile */
  WfLowDelay *ld = enc->ld;
  uint32_t *clipped = &fi->clipped;
  const int64_t K = (int64_t)1 << c->klog;
  const float fine = c->step / (float)K;
  const double inv = 1.0 / (double)fine, invk = 1.0 / (double)K;
  const int pframe = c->type == WF_FRAME_P;
  /* max_error in fine units, less a margin for the rounding of the step */
  const double tolf = (double)c->step / STEP_PER_ERROR * inv * (1.0 - 1e-6);
  LdModels m;
  ld_models_init(&m);
  WfRcEncoder rc;
  wf_rc_enc_init(&rc, out, capacity, enc->log2);
  double bits[3] = {0, 0, 0}, side_bits = 0.0;
  unsigned prev_flag = 0;
  uint32_t blk = UINT32_MAX;
  set_mode(ld, MODE_PLAIN);
  for (uint32_t n = n0; n < ld->num_nodes && ld->offset[n] < v1; n++) {
    const uint32_t a = ld->offset[n] > v0 ? ld->offset[n] : v0;
    const uint32_t e = ld->offset[n + 1u] < v1 ? ld->offset[n + 1u] : v1;
    if (a >= e)
      continue;
    const unsigned flag = !ld->still[n];
    ld_enc_bit(&rc, &m.node[prev_flag], flag, &side_bits);
    prev_flag = flag;
    if (!flag) {
      skip_node(ld, a, e, fine, enc->scratch);
      continue;
    }
    for (uint32_t v = a; v < e; v++) {
      int32_t p[3];
      unsigned ctx[3], sc[3];
      if (pframe && v >> BLOCK_LOG2 != blk) {
        blk = v >> BLOCK_LOG2;
        wf_rc_enc_sym(&rc, &m.mode, ld->mode[blk], &side_bits);
        set_mode(ld, ld->mode[blk]);
      }
      predict(ld, v, v0, p, ctx, sc);
      LdVertex *x = ld->vx + v;
      for (unsigned i = 0; i < 3; i++) {
        const size_t j = 3u * (size_t)v + i;
        const int64_t b = (int64_t)ld->base[j] + p[i];
        /* The nearest point of b + K Z to x / fine, kept on the grid. */
        double t = ((double)frame[j] * inv - (double)b) * invk + 0.5;
        /* floor(x / K) is x >> klog */
        int64_t qhi = (GRID_MAX - b) >> c->klog, qlo = -((GRID_MAX + b) >> c->klog);
        int64_t q;
        if (t >= (double)qhi + 1.0) {
          q = qhi;
          (*clipped)++;
        } else if (t < (double)qlo) {
          q = qlo;
          (*clipped)++;
        } else {
          q = (int64_t)t; /* toward zero, then down: floor(t) */
          q -= (double)q > t;
          /* the smallest |q| within the bound */
          double r = (double)frame[j] * inv - (double)b;
          while (q != 0) {
            int64_t q1 = q > 0 ? q - 1 : q + 1;
            if (fabs(r - (double)(K * q1)) <= tolf)
              q = q1;
            else
              break;
          }
        }
        uint32_t mag = (uint32_t)(q < 0 ? -q : q);
        ld_enc_bit(&rc, &m.zero[i][ctx[i]], mag != 0, &bits[i]);
        if (mag) {
          unsigned k = mag_class(mag);
          LdBit *un = m.unary[i][ctx[i]];
          for (unsigned l = 0; l <= k && l < LD_KMAX; l++)
            ld_enc_bit(&rc, &un[l < LD_UNARY ? l : LD_UNARY - 1u], l < k, &bits[i]);
          if (k >= 1) {
            unsigned b1 = (mag >> (k - 1u)) & 1u;
            ld_enc_bit(&rc, &m.hi1[i][k], b1, &bits[i]);
            if (k >= 2) {
              ld_enc_bit(&rc, &m.hi2[i][k][b1], (mag >> (k - 2u)) & 1u, &bits[i]);
              if (k >= 3)
                wf_rc_enc_direct(&rc, mag & ((1u << (k - 2u)) - 1u), k - 2u, &bits[i]);
            }
          }
          ld_enc_bit(&rc, &m.sign[i][sc[i]], q < 0, &bits[i]);
        }
        int64_t g = b + K * q;
        x->d[i] = (int32_t)(g - ld->base[j]);
        x->q[i] = (int32_t)q;
        x->a[i] = (int32_t)mag;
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
  (void)nbits; /* the node flags and modes count in no figure of this profile */
  WfLowDelay *ld = dec->ld;
  const int64_t K = (int64_t)1 << c->klog;
  const float fine = c->step / (float)K;
  const int pframe = c->type == WF_FRAME_P;
  LdModels m;
  ld_models_init(&m);
  WfRcDecoder rc;
  wf_rc_dec_init(&rc, data, size, dec->log2);
  double bits[3] = {0, 0, 0}, side_bits = 0.0;
  unsigned prev_flag = 0;
  uint32_t blk = UINT32_MAX;
  set_mode(ld, MODE_PLAIN);
  for (uint32_t n = n0; n < ld->num_nodes && ld->offset[n] < v1; n++) {
    const uint32_t a = ld->offset[n] > v0 ? ld->offset[n] : v0;
    const uint32_t e = ld->offset[n + 1u] < v1 ? ld->offset[n + 1u] : v1;
    if (a >= e)
      continue;
    const unsigned flag = ld_dec_bit(&rc, &m.node[prev_flag], &side_bits);
    prev_flag = flag;
    if (!flag) {
      skip_node(ld, a, e, fine, dec->scratch);
      continue;
    }
    for (uint32_t v = a; v < e; v++) {
      int32_t p[3];
      unsigned ctx[3], sc[3];
      if (pframe && v >> BLOCK_LOG2 != blk) {
        blk = v >> BLOCK_LOG2;
        set_mode(ld, wf_rc_dec_sym(&rc, &m.mode, &side_bits));
      }
      predict(ld, v, v0, p, ctx, sc);
      LdVertex *xv = ld->vx + v;
      for (unsigned i = 0; i < 3; i++) {
        const size_t j = 3u * (size_t)v + i;
        int64_t q = 0;
        if (ld_dec_bit(&rc, &m.zero[i][ctx[i]], &bits[i])) {
          LdBit *un = m.unary[i][ctx[i]];
          unsigned k = 0;
          while (k < LD_KMAX &&
                 ld_dec_bit(&rc, &un[k < LD_UNARY ? k : LD_UNARY - 1u], &bits[i]))
            k++;
          uint32_t mag = 1u << k;
          if (k >= 1) {
            unsigned b1 = ld_dec_bit(&rc, &m.hi1[i][k], &bits[i]);
            mag |= b1 << (k - 1u);
            if (k >= 2) {
              mag |= ld_dec_bit(&rc, &m.hi2[i][k][b1], &bits[i]) << (k - 2u);
              if (k >= 3)
                mag |= wf_rc_dec_direct(&rc, k - 2u, &bits[i]);
            }
          }
          q = ld_dec_bit(&rc, &m.sign[i][sc[i]], &bits[i]) ? -(int64_t)mag : (int64_t)mag;
        }
        /* The encoder keeps |g| <= GRID_MAX; a decoder whose base drifted
         * after a loss may leave the grid: held at its edge, not
         * rejected. */
        int64_t x = clamp_d((int64_t)p[i] + K * q);
        int64_t g = (int64_t)ld->base[j] + x;
        g = g > GRID_MAX ? GRID_MAX : g < -GRID_MAX ? -GRID_MAX : g;
        xv->d[i] = (int32_t)x;
        xv->q[i] = (int32_t)clamp_d(q);
        xv->a[i] = (int32_t)(q < 0 ? -clamp_d(q) : clamp_d(q));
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
  float step = (float)(STEP_PER_ERROR * e);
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
  p[4] = (uint8_t)(LD_REVISION | klog);
}

/* A table as coded: the step positive, finite and at most FLT_MAX / 2^23
 * (every grid point's value is finite), the factor's log2 <= SUB_MAX_LOG2,
 * the fine step (step / 2^log2) at least FLT_MIN (its inverse, which maps
 * samples to grid points, finite; a subnormal step would make it infinite
 * and 0 x it NaN); a table of the first revision (byte 4 <= SUB_MAX_LOG2)
 * is WF_ERR_VERSION. */
static int get_step(const uint8_t *p, float *step, unsigned *klog)
{
  float s = wf_get_lef32(p);
  const unsigned k = p[4] & 0x0Fu;
  if (p[4] <= SUB_MAX_LOG2)
    return WF_ERR_VERSION;
  if (!(s > 0.0f && s <= FLT_MAX / 8388608.0f) || (p[4] & ~0x0Fu) != LD_REVISION ||
      k > SUB_MAX_LOG2 || !(s / (float)(1u << k) >= FLT_MIN))
    return WF_ERR_CORRUPT;
  *step = s;
  *klog = k;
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

/* The previous motion m = base - g(prev) of every sample (prev: the output
 * before the base). */
static void prev_motion(WfLowDelay *ld, const float *prev, float step, unsigned klog)
{
  const double inv = 1.0 / (double)(step / (float)(1u << klog));
  for (uint32_t v = 0; v < ld->nv; v++)
    for (unsigned i = 0; i < 3; i++) {
      size_t j = 3u * (size_t)v + i;
      ld->vx[v].m[i] = ld->base[j] - grid_of(prev[j], inv, NULL);
    }
}

/* Per block, the mode whose open-loop prediction (from the original
 * frame's neighbours) has the smallest estimated cost; only the modes with
 * alpha = 0 when time is not usable. */
static void choose_modes(WfLowDelay *ld, const float *frame, float fine, unsigned K, int time)
{
  const double inv = 1.0 / (double)fine;
  const float ik = 1.0f / (float)K;
  for (uint32_t b0 = 0; b0 < ld->nv; b0 += 1u << BLOCK_LOG2) {
    uint32_t b1 = b0 + (1u << BLOCK_LOG2) < ld->nv ? b0 + (1u << BLOCK_LOG2) : ld->nv;
    float cost[LD_MODES] = {0};
    for (uint32_t v = b0; v < b1; v += CHOOSE_STRIDE) {
      uint32_t t0 = ld->nb_start[v], t1 = ld->nb_start[v + 1];
      if (t0 == t1)
        continue;
      double sd[3] = {0, 0, 0};
      int64_t sm[3] = {0, 0, 0};
      for (uint32_t t = t0; t < t1; t++) {
        uint32_t u = ld->nb_list[t];
        for (unsigned i = 0; i < 3; i++) {
          sd[i] +=
              (double)frame[3u * (size_t)u + i] * inv - (double)ld->base[3u * (size_t)u + i];
          sm[i] += ld->vx[u].m[i];
        }
      }
      const float in = ik / (float)(t1 - t0);
      for (unsigned i = 0; i < 3; i++) {
        size_t j = 3u * (size_t)v + i;
        float R = (float)((double)frame[j] * inv - (double)ld->base[j]) * ik;
        float D = (float)sd[i] * in, T = (float)ld->vx[v].m[i] * ik, M = (float)sm[i] * in;
        /* about 2 log2(e) + 3 bits for e >= 1/2 steps */
        for (unsigned a = 0; a < LD_MODES; a++) {
          float e = fabsf(R - mode_beta[a] * D - mode_alpha[a] * (T - mode_beta[a] * M));
          cost[a] += (e >= 0.5f ? 3.0f : 0.0f) + (e >= 1.5f ? 2.0f : 0.0f) +
                     (e >= 3.5f ? 2.0f : 0.0f) + (e >= 7.5f ? 2.0f : 0.0f) +
                     (e >= 15.5f ? 2.0f : 0.0f) + (e >= 31.5f ? 10.0f : 0.0f);
        }
      }
    }
    unsigned best = MODE_PLAIN;
    for (unsigned a = 0; a < LD_MODES; a++)
      if ((time || mode_alpha[a] == 0.0f) && cost[a] < cost[best])
        best = a;
    ld->mode[b0 >> BLOCK_LOG2] = (uint8_t)best;
  }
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
  const double tol = (double)step / STEP_PER_ERROR, istep = 1.0 / (double)step;
  int moved = type == WF_FRAME_I;
  if (enc->max_slice) {
    enc->cost[0] = 0.0;
    for (uint32_t v = 0; v < nv; v++) {
      double cv = 0.0;
      for (unsigned i = 0; i < 3; i++) {
        size_t j = 3u * (size_t)v + i;
        double e = fabs((double)frame[j] - (double)basef[j]);
        moved |= e > tol;
        cv += 1.0 + log2(1.0 + e * istep);
      }
      enc->cost[v + 1u] = enc->cost[v] + cv;
    }
  } else {
    for (size_t j = 0; j < nf && !moved; j++)
      moved = fabs((double)frame[j] - (double)basef[j]) > tol;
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
  if (type == WF_FRAME_P) {
    /* The previous motion only after a P-frame: a decoder that starts at
     * an I-frame has no output before it. */
    if (ld->last_p && ld->prev_grid && ld->prev_step == step && ld->prev_k == klog) {
      /* g(prevf) on this grid is the last frame's base: no regridding */
      for (uint32_t v = 0; v < ld->nv; v++)
        for (unsigned i = 0; i < 3; i++)
          ld->vx[v].m[i] = ld->base[3u * (size_t)v + i] - ld->base_prev[3u * (size_t)v + i];
    } else if (ld->last_p) {
      prev_motion(ld, ld->prevf, step, klog);
    }
    choose_modes(ld, frame, step / (float)(1u << klog), 1u << klog, ld->last_p);
  }
  const float fine = step / (float)(1u << klog);
  for (uint32_t n = 0; n < ld->num_nodes; n++) {
    int still = 1;
    for (size_t j = 3u * (size_t)ld->offset[n]; still && j < 3u * (size_t)ld->offset[n + 1u];
         j++)
      still = fabs((double)frame[j] - (double)grid_value(ld->base[j], fine)) <= tol;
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
  /* The decoder's output before its last one (FORMAT.md): after an EMPTY
   * frame the last one itself. */
  WfLowDelay *ld = enc->ld;
  float *f = ld->prevf_spare;
  memcpy(f, enc->recon, 3u * (size_t)ld->nv * sizeof(float));
  ld->prevf_spare = ld->prevf;
  ld->prevf = f;
  ld->prev_grid = 0;
  if (c->type != WF_FRAME_EMPTY) {
    ld->enc_k = c->klog;
    enc->ld_step_now = 0;
    ld->last_p = c->type == WF_FRAME_P;
    /* A P-frame's base is g(its base frame), which prevf now holds. */
    int32_t *t = ld->base_prev;
    ld->base_prev = ld->base;
    ld->base = t;
    ld->prev_grid = c->type == WF_FRAME_P;
    ld->prev_step = c->step;
    ld->prev_k = c->klog;
  }
  enc->ld_delta = c->step;
  enc->ld_table_id = c->table_id;
  enc->has_table = 1;
}

/* Commit only swaps buffers (prepare writes ld->base, which commit then
 * swaps away), so keeping the pointers and flags keeps the state. */
static void enc_keep(WfEncoder *enc)
{
  WfLowDelay *ld = enc->ld;
  ld->kept.prevf = ld->prevf;
  ld->kept.prevf_spare = ld->prevf_spare;
  ld->kept.base = ld->base;
  ld->kept.base_prev = ld->base_prev;
  ld->kept.last_p = ld->last_p;
  ld->kept.prev_grid = ld->prev_grid;
  ld->kept.prev_step = ld->prev_step;
  ld->kept.prev_k = ld->prev_k;
  ld->kept.enc_k = ld->enc_k;
}

static void enc_rewind(WfEncoder *enc)
{
  WfLowDelay *ld = enc->ld;
  ld->prevf = ld->kept.prevf;
  ld->prevf_spare = ld->kept.prevf_spare;
  ld->base = ld->kept.base;
  ld->base_prev = ld->kept.base_prev;
  ld->last_p = ld->kept.last_p;
  ld->prev_grid = ld->kept.prev_grid;
  ld->prev_step = ld->kept.prev_step;
  ld->prev_k = ld->kept.prev_k;
  ld->enc_k = ld->kept.enc_k;
}

static int enc_init(WfEncoder *enc)
{
  enc->max_error = enc->params.max_error;
  enc->ld_table_id = 0xFFu; /* the first grid gets id 0 */
  enc->ld = wf_ld_new(enc->scene, enc->offset, 1);
  return enc->ld ? WF_OK : WF_ERR_NOMEM;
}

static void enc_free(WfEncoder *enc)
{
  wf_ld_free(enc->ld);
  enc->ld = NULL;
}

/* ------------------------------------------------------------ decoder */

/* The step of the frame (its own, or that of the last table) and the grid
 * of its base; the profile's state is built with the first low-delay frame
 * (a decoder that never meets one spends nothing on it). */
static int dec_begin(WfDecoder *dec, WfDecodeCtx *c, const uint8_t *data, size_t size,
                     int sliced)
{
  if (!dec->ld && !(dec->ld = wf_ld_new(dec->scene, dec->offset, 0)))
    return WF_ERR_NOMEM;
  c->step = dec->ld_delta;
  c->klog = dec->ld->dec_k;
  if (c->table) {
    size_t pos = sliced ? WF_SLICE_HEADER_SIZE : WF_FRAME_HEADER_SIZE;
    if (size - pos < STEP_BYTES)
      return WF_ERR_CORRUPT;
    int st = get_step(data + pos, &c->step, &c->klog);
    if (st)
      return st;
  }
  if (c->type != WF_FRAME_EMPTY)
    base_grid(dec->ld, c->base, 3u * (size_t)dec->scene->num_vertices, c->step, c->klog);
  /* The previous motion: from the decoder's last two outputs. */
  if (c->type == WF_FRAME_P)
    prev_motion(dec->ld, dec->prev, c->step, c->klog);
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
  if (size - *pos < STEP_BYTES)
    return WF_ERR_CORRUPT;
  int st = get_step(p + *pos, &s, &k);
  if (st)
    return st;
  if (memcmp(&s, &c->step, sizeof(float)) || k != c->klog)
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
    .node_max_bits = LD_BIT_MAX_BITS,
    .vertex_max_bits = LD_VERTEX_MAX_BITS,
    .enc_init = enc_init,
    .enc_free = enc_free,
    .dec_init = NULL, /* the state comes with the first low-delay frame */
    .dec_free = dec_free,
    .prepare = prepare,
    .table_size = table_size,
    .table_write = table_write,
    .plan_slice = plan_slice,
    .code_range = code_range,
    .commit = commit,
    .enc_keep = enc_keep,
    .enc_rewind = enc_rewind,
    .dec_begin = dec_begin,
    .dec_table = dec_table,
    .dec_usable = dec_usable,
    .dec_range = decode_range,
    .dec_commit = dec_commit,
};
