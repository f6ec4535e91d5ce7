/*
 * The segment mode (FORMAT.md "Segment mode", docs/segment-mode.md): a
 * basis per segment, carried over from segment to segment, and the
 * low-delay profile for the basis shapes and the per-frame residual.
 */
#include "wireframe.h"
#include "frame_internal.h"
#include "bytes.h"
#include "pca.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SEG_PROFILE 3u
#define SEG_VERSION 1u
#define NVEC (2u * WF_SEGMENT_MAX_COMPONENTS)
#define BASIS_FIXED 16u /* header, flags, prev id, K, U, F, coefficient step */
#define FLAG_KEY 1u
#define UPDATE_FIXED 5u /* slot, size */
#define VARINT_MAX 5u
#define COEF_LIMIT (1 << 30) /* |coefficient symbol| */
#define PRED_LIMIT 1e37      /* |prediction| a decoder accepts */

/* Shape amplitude (max |b|) as a fraction of the model's largest extent. */
#define SHAPE_AMP 0.25f
/* Error budgets as fractions of max_error: a shape's quantisation error
 * times the root of the sum of its squared coefficients over the segment
 * (SHAPE_BUDGET), and a coefficient's times the amplitude (COEF_BUDGET).
 * Both land in the residual, which the low-delay coder takes to max_error;
 * chosen by measurement (docs/segment-mode.md). */
#define SHAPE_BUDGET 0.6
#define COEF_BUDGET 0.1

/* The encoder's search (code_segment, docs/segment-mode.md "Speed"): the
 * numbers of new components it tries, each estimated on ESTIMATE_FRAMES
 * of the segment's frames in ESTIMATE_BLOCKS runs spread over it (trial);
 * the low-delay profile alone is coded in full beside the choice when its
 * estimate is within FALLBACK_MARGIN of the choice's. Chosen by
 * measurement. */
#define ESTIMATE_BLOCKS 3u
#define ESTIMATE_FRAMES 9u
#define FALLBACK_MARGIN 1.25

static const uint32_t candidates[] = {0, 1, 2, 3, 4, 6, 8, 11, 16, 22, 28, 45, 64};

typedef struct Queue {
  uint8_t *buf;
  size_t size, cap;
  uint32_t n;
  size_t off[WF_SEGMENT_MAX_FRAMES + 2];
  WfSegmentUnit unit[WF_SEGMENT_MAX_FRAMES + 1];
  /* the basis this trial ends with: src[s] < 0 keeps slot s, else the
   * cached new shape src[s] */
  int src[WF_SEGMENT_MAX_COMPONENTS];
  uint32_t k;
} Queue;

struct WfSegmentEncoder {
  const WfScene *scene;
  WfSegmentParams p;
  size_t n3;
  uint32_t checksum16;
  float *ref;
  float amp, err, min_err;
  WfEncoder *res, *shape;
  size_t ld_bound;
  uint8_t *ldbuf;
  float *frames, *resid, *target;
  double *pred;
  uint32_t held;
  uint32_t segments, number;
  uint8_t basis_id;
  int has_basis;
  float *slot[WF_SEGMENT_MAX_COMPONENTS];
  uint32_t k;
  /* per segment */
  double *gram, *evec, *eval, *coef;
  double energy[WF_SEGMENT_MAX_COMPONENTS];
  float *cshape[WF_SEGMENT_MAX_COMPONENTS];
  float *bshape[WF_SEGMENT_MAX_COMPONENTS]; /* new shapes of the best trial */
  uint8_t *cbytes[WF_SEGMENT_MAX_COMPONENTS];
  size_t csize[WF_SEGMENT_MAX_COMPONENTS];
  int cvalid[WF_SEGMENT_MAX_COMPONENTS];
  Queue q[2];
  double sse, bytes; /* of the last trial */
  double est0;       /* the estimated cost of no basis */
  unsigned qcur;
  uint32_t qnext;
  double m[WF_SEGMENT_MAX_COMPONENTS * WF_SEGMENT_MAX_COMPONENTS];
  /* per search: the dot products of its vectors (NVEC: the k0 slots, then
   * the new shapes) with each other and with the held frames'
   * displacements, computed once; valid when the flag is set */
  double *vdot, *fdot;
  uint8_t *vvalid, *fvalid;
  int force_key; /* the next segment coded is a key unit */
  /* wf_segment_encoder_recode: the basis size and key request before the
   * segment whose units are pending was coded */
  uint32_t undo_k;
  int undo_force_key, can_undo;
};

struct WfSegmentDecoder {
  const WfScene *scene;
  size_t n3;
  uint32_t checksum16;
  float *ref, *last, *resbuf, *shapebuf;
  float *prev;    /* the output before last, for extrapolating a loss */
  int has_output; /* a frame was output (or concealed) since the reset */
  double *pred;
  WfDecoder *res, *shape;
  float *slot[WF_SEGMENT_MAX_COMPONENTS];
  float *stage[WF_SEGMENT_MAX_COMPONENTS];
  uint32_t k;
  int has_basis;
  uint8_t basis_id;
  float coef_step;
};

/* ------------------------------------------------------------- shared */

void wf_segment_params_default(WfSegmentParams *params)
{
  if (!params)
    return;
  memset(params, 0, sizeof(*params));
  params->frames = 30;
  params->max_components = 32;
  params->key_segments = 10;
}

static void write_header(uint8_t *p, unsigned type, uint32_t number, uint32_t checksum16,
                         uint32_t id)
{
  p[0] = (uint8_t)((SEG_VERSION << 4) | (SEG_PROFILE << 2) | type);
  wf_put_le16(p + 1, number & 0xFFFFu);
  wf_put_le16(p + 3, checksum16);
  p[5] = (uint8_t)id;
}

int wf_segment_unit_peek(const uint8_t *data, size_t size, WfSegmentUnit *unit)
{
  if (!data)
    return WF_ERR_BAD_ARG;
  if (size < WF_FRAME_HEADER_SIZE)
    return WF_ERR_CORRUPT;
  if (data[0] >> 4 != SEG_VERSION || ((data[0] >> 2) & 3u) != SEG_PROFILE)
    return WF_ERR_VERSION;
  unsigned type = data[0] & 3u;
  if (type > WF_SEGMENT_UNIT_FRAME)
    return WF_ERR_CORRUPT;
  WfSegmentUnit u;
  memset(&u, 0, sizeof(u));
  u.type = (WfSegmentUnitType)type;
  u.number = wf_get_le16(data + 1);
  u.basis_id = data[5];
  u.bytes = size;
  if (type == WF_SEGMENT_UNIT_BASIS) {
    if (size < BASIS_FIXED)
      return WF_ERR_CORRUPT;
    if (data[6] & ~FLAG_KEY)
      return WF_ERR_CORRUPT;
    u.key = data[6] & FLAG_KEY;
    u.components = data[8];
    u.updated = data[9];
    u.frames = wf_get_le16(data + 10);
    if (u.components > WF_SEGMENT_MAX_COMPONENTS || u.updated > u.components ||
        u.frames == 0 || u.frames > WF_SEGMENT_MAX_FRAMES ||
        (u.key && u.updated != u.components))
      return WF_ERR_CORRUPT;
  } else {
    if (size < WF_FRAME_HEADER_SIZE + 1u)
      return WF_ERR_CORRUPT;
    u.components = data[6];
    if (u.components > WF_SEGMENT_MAX_COMPONENTS)
      return WF_ERR_CORRUPT;
  }
  if (unit)
    *unit = u;
  return WF_OK;
}

static size_t put_varint(uint8_t *p, int32_t v)
{
  uint32_t z = v < 0 ? ((uint32_t)(-(int64_t)v) << 1) - 1u : (uint32_t)v << 1;
  size_t n = 0;
  while (z >= 0x80u) {
    p[n++] = (uint8_t)(z | 0x80u);
    z >>= 7;
  }
  p[n++] = (uint8_t)z;
  return n;
}

/* A zigzag LEB128 value of at most 5 bytes within +-COEF_LIMIT. */
static int get_varint(const uint8_t *p, size_t size, size_t *pos, int32_t *v)
{
  uint32_t z = 0;
  for (unsigned i = 0; i < VARINT_MAX; i++) {
    if (*pos >= size)
      return WF_ERR_CORRUPT;
    uint8_t b = p[(*pos)++];
    z |= (uint32_t)(b & 0x7Fu) << (7 * i);
    if (!(b & 0x80u)) {
      if (i == VARINT_MAX - 1 && b > 0x0Fu)
        return WF_ERR_CORRUPT;
      int64_t x = (z & 1u) ? -(int64_t)(z >> 1) - 1 : (int64_t)(z >> 1);
      if (x > COEF_LIMIT || x < -COEF_LIMIT)
        return WF_ERR_CORRUPT;
      *v = (int32_t)x;
      return WF_OK;
    }
  }
  return WF_ERR_CORRUPT;
}

/* The prediction (a displacement) of FORMAT.md "Segment mode": binary64,
 * components in slot order, product then sum. */
static void predict(const float *const *b, uint32_t k, const int32_t *sym, float step,
                    size_t n3, double *pred)
{
  /* sample by sample (the same operations in the same order as slot by
   * slot, without streaming pred once per slot) */
  const float *bj[WF_SEGMENT_MAX_COMPONENTS];
  double c[WF_SEGMENT_MAX_COMPONENTS];
  uint32_t nz = 0;
  for (uint32_t j = 0; j < k; j++)
    if (sym[j] != 0) {
      c[nz] = (double)sym[j] * (double)step;
      bj[nz++] = b[j];
    }
  for (size_t i = 0; i < n3; i++) {
    double p = 0.0;
    for (uint32_t j = 0; j < nz; j++) {
      double t = c[j] * (double)bj[j][i];
      p = p + t;
    }
    pred[i] = p;
  }
}

static float model_extent(const WfScene *scene)
{
  float lo[3], hi[3], ext = 0.0f;
  wf_scene_bounds(scene, lo, hi);
  for (unsigned i = 0; i < 3; i++)
    ext = hi[i] - lo[i] > ext ? hi[i] - lo[i] : ext;
  return ext > 0.0f ? ext : 1.0f;
}

/* ------------------------------------------------------------ encoder */

static int queue_reserve(Queue *q, size_t more)
{
  if (q->size + more <= q->cap)
    return WF_OK;
  size_t cap = q->cap ? q->cap : 65536;
  while (cap < q->size + more)
    cap *= 2;
  uint8_t *b = realloc(q->buf, cap);
  if (!b)
    return WF_ERR_NOMEM;
  q->buf = b;
  q->cap = cap;
  return WF_OK;
}

void wf_segment_encoder_free(WfSegmentEncoder *enc)
{
  if (!enc)
    return;
  wf_encoder_free(enc->res);
  wf_encoder_free(enc->shape);
  free(enc->ref);
  free(enc->ldbuf);
  free(enc->frames);
  free(enc->resid);
  free(enc->target);
  free(enc->pred);
  free(enc->gram);
  free(enc->evec);
  free(enc->eval);
  free(enc->coef);
  for (unsigned j = 0; j < WF_SEGMENT_MAX_COMPONENTS; j++) {
    free(enc->slot[j]);
    free(enc->cshape[j]);
    free(enc->bshape[j]);
    free(enc->cbytes[j]);
  }
  free(enc->vdot);
  free(enc->fdot);
  free(enc->vvalid);
  free(enc->fvalid);
  free(enc->q[0].buf);
  free(enc->q[1].buf);
  free(enc);
}

WfSegmentEncoder *wf_segment_encoder_new(const WfScene *scene, const WfSegmentParams *params,
                                         int *status)
{
  int st = WF_ERR_BAD_ARG;
  WfSegmentEncoder *e = NULL;
  if (!scene || !params || scene->num_vertices == 0 || params->frames == 0 ||
      params->frames > WF_SEGMENT_MAX_FRAMES ||
      params->max_components > WF_SEGMENT_MAX_COMPONENTS ||
      !(params->max_error == 0.0f ||
        (params->max_error >= WF_MAX_ERROR_MIN && params->max_error <= WF_MAX_ERROR_MAX)))
    goto fail;
  st = WF_ERR_NOMEM;
  e = calloc(1, sizeof(*e));
  if (!e)
    goto fail;
  e->scene = scene;
  e->p = *params;
  e->n3 = 3u * (size_t)scene->num_vertices;
  e->checksum16 = wf_scene_checksum(scene) & 0xFFFFu;
  float ext = model_extent(scene);
  e->amp = SHAPE_AMP * ext;
  e->err = params->max_error > 0.0f ? params->max_error : ext / 4096.0f;
  e->min_err = wf_ld_min_error(scene);
  if (e->err < e->min_err)
    e->err = e->min_err;
  WfEncoderParams lp;
  wf_encoder_params_default(&lp);
  lp.profile = WF_PROFILE_LOWDELAY;
  lp.range_mode = WF_RANGE_FIXED;
  lp.max_error = e->err;
  e->res = wf_encoder_new(scene, &lp, &st);
  if (!e->res)
    goto fail;
  e->shape = wf_encoder_new(scene, &lp, &st);
  if (!e->shape)
    goto fail;
  st = WF_ERR_NOMEM;
  e->ld_bound = wf_encoder_frame_bound(e->res);
  const size_t F = params->frames;
  e->ref = malloc(e->n3 * sizeof(float));
  e->ldbuf = malloc(e->ld_bound);
  e->frames = malloc(F * e->n3 * sizeof(float));
  e->resid = malloc(F * e->n3 * sizeof(float));
  e->target = malloc(e->n3 * sizeof(float));
  e->pred = malloc(e->n3 * sizeof(double));
  e->gram = malloc(F * F * sizeof(double));
  e->evec = malloc(F * F * sizeof(double));
  e->eval = malloc(F * sizeof(double));
  e->coef = malloc(F * WF_SEGMENT_MAX_COMPONENTS * sizeof(double));
  e->vdot = malloc(NVEC * NVEC * sizeof(double));
  e->fdot = malloc(NVEC * F * sizeof(double));
  e->vvalid = malloc(NVEC * NVEC);
  e->fvalid = malloc(NVEC * F);
  if (!e->ref || !e->ldbuf || !e->frames || !e->resid || !e->target || !e->pred || !e->gram ||
      !e->evec || !e->eval || !e->coef || !e->vdot || !e->fdot || !e->vvalid || !e->fvalid)
    goto fail;
  for (uint32_t j = 0; j < params->max_components; j++) {
    e->slot[j] = malloc(e->n3 * sizeof(float));
    e->cshape[j] = malloc(e->n3 * sizeof(float));
    e->bshape[j] = malloc(e->n3 * sizeof(float));
    e->cbytes[j] = malloc(e->ld_bound);
    if (!e->slot[j] || !e->cshape[j] || !e->bshape[j] || !e->cbytes[j])
      goto fail;
  }
  wf_scene_reference_frame(scene, e->ref);
  if (status)
    *status = WF_OK;
  return e;
fail:
  wf_segment_encoder_free(e);
  if (status)
    *status = st;
  return NULL;
}

size_t wf_segment_encoder_pending(const WfSegmentEncoder *enc)
{
  return enc ? enc->q[enc->qcur].n - enc->qnext : 0;
}

size_t wf_segment_encoder_next_size(const WfSegmentEncoder *enc)
{
  if (!wf_segment_encoder_pending(enc))
    return 0;
  const Queue *q = &enc->q[enc->qcur];
  return q->off[enc->qnext + 1] - q->off[enc->qnext];
}

int wf_segment_encoder_next(WfSegmentEncoder *enc, uint8_t *out, size_t capacity,
                            size_t *written, WfSegmentUnit *unit)
{
  if (written)
    *written = 0;
  if (!wf_segment_encoder_pending(enc) || (!out && capacity))
    return WF_ERR_BAD_ARG;
  const Queue *q = &enc->q[enc->qcur];
  size_t n = q->off[enc->qnext + 1] - q->off[enc->qnext];
  if (n > capacity)
    return WF_ERR_BUFFER_TOO_SMALL;
  memcpy(out, q->buf + q->off[enc->qnext], n);
  if (unit)
    *unit = q->unit[enc->qnext];
  if (written)
    *written = n;
  enc->qnext++;
  return WF_OK;
}

static double dot(const float *a, const float *b, size_t n)
{
  double s = 0.0;
  for (size_t x = 0; x < n; x++)
    s += (double)a[x] * (double)b[x];
  return s;
}

/* Least squares on the k vectors b (search vector numbers v): e->m gets
 * the Cholesky factor of B^T B; a vector (numerically) dependent on the
 * ones before it gets a zero row and the coefficient 0. */
static void ls_setup(WfSegmentEncoder *e, const float *const *b, const uint32_t *v, uint32_t k)
{
  double *m = e->m;
  for (uint32_t i = 0; i < k; i++)
    for (uint32_t j = 0; j <= i; j++) {
      size_t x = (size_t)v[i] * NVEC + v[j];
      if (!e->vvalid[x]) {
        e->vdot[x] = e->vdot[(size_t)v[j] * NVEC + v[i]] = dot(b[i], b[j], e->n3);
        e->vvalid[x] = e->vvalid[(size_t)v[j] * NVEC + v[i]] = 1;
      }
      m[i * k + j] = m[j * k + i] = e->vdot[x];
    }
  for (uint32_t j = 0; j < k; j++) {
    double d = m[j * k + j], d0 = d;
    for (uint32_t x = 0; x < j; x++)
      d -= m[j * k + x] * m[j * k + x];
    if (!(d > 1e-8 * d0) || d0 <= 0.0) {
      for (uint32_t i = j; i < k; i++)
        m[i * k + j] = 0.0;
      continue;
    }
    d = sqrt(d);
    m[j * k + j] = d;
    for (uint32_t i = j + 1; i < k; i++) {
      double s = m[i * k + j];
      for (uint32_t x = 0; x < j; x++)
        s -= m[i * k + x] * m[j * k + x];
      m[i * k + j] = s / d;
    }
  }
}

/* Solves (B^T B) c = c in place with the factor of ls_setup. */
static void chol_solve(const double *m, uint32_t k, double *c)
{
  for (uint32_t i = 0; i < k; i++) {
    double s = c[i];
    for (uint32_t x = 0; x < i; x++)
      s -= m[i * k + x] * c[x];
    c[i] = m[i * k + i] != 0.0 ? s / m[i * k + i] : 0.0;
  }
  for (uint32_t i = k; i-- > 0;) {
    double s = c[i];
    for (uint32_t x = i + 1; x < k; x++)
      s -= m[x * k + i] * c[x];
    c[i] = m[i * k + i] != 0.0 ? s / m[i * k + i] : 0.0;
  }
}

/* The coefficients c (k) of held frame t, displacement d, on the basis of
 * ls_setup. */
static void ls_solve(WfSegmentEncoder *e, const float *const *b, const uint32_t *v, uint32_t k,
                     uint32_t t, const float *d, double *c)
{
  for (uint32_t j = 0; j < k; j++) {
    size_t x = (size_t)v[j] * e->p.frames + t;
    if (!e->fvalid[x]) {
      e->fdot[x] = dot(b[j], d, e->n3);
      e->fvalid[x] = 1;
    }
    c[j] = e->fdot[x];
  }
  chol_solve(e->m, k, c);
}

/* Codes eigencomponent j of the residual as a shape (once per segment). */
static int code_shape(WfSegmentEncoder *e, uint32_t j, uint32_t F)
{
  if (e->cvalid[j])
    return WF_OK;
  const size_t n3 = e->n3;
  double *v = e->pred, vmax = 0.0, usq = 0.0;
  for (size_t i = 0; i < n3; i++)
    v[i] = 0.0;
  for (uint32_t t = 0; t < F; t++) {
    double u = e->evec[t * F + j];
    usq += u * u;
    const float *r = e->resid + t * n3;
    for (size_t i = 0; i < n3; i++)
      v[i] += u * (double)r[i];
  }
  for (size_t i = 0; i < n3; i++)
    vmax = fabs(v[i]) > vmax ? fabs(v[i]) : vmax;
  double scale = vmax > 0.0 ? (double)e->amp / vmax : 0.0;
  for (size_t i = 0; i < n3; i++)
    e->target[i] = (float)((double)e->ref[i] + v[i] * scale);
  /* The shape's coefficients in this segment are u_t vmax / amp: its
   * error q adds q^2 sum_t c_t^2 to the segment's squared error, and
   * bits ~ -log2 q per sample, so the slope of the residual's quantiser
   * (lambda_of) is met at q proportional to max_error / sqrt(sum c_t^2):
   * against a budget by its largest coefficient, a shape that few frames
   * use is coded coarser, one that every frame uses finer. */
  double cnorm = sqrt(usq) * vmax / (double)e->amp;
  double eb = cnorm > 0.0 ? SHAPE_BUDGET * (double)e->err / cnorm : (double)e->amp;
  if (eb < (double)e->min_err)
    eb = e->min_err;
  if (eb > (double)e->amp)
    eb = e->amp;
  wf_encoder_reset(e->shape);
  int st = wf_encoder_set_max_error(e->shape, (float)eb);
  if (!st)
    st = wf_encoder_encode(e->shape, e->target, e->cbytes[j], e->ld_bound, &e->csize[j], NULL);
  if (st)
    return st;
  const float *rec = wf_encoder_reconstruction(e->shape);
  for (size_t i = 0; i < n3; i++)
    e->cshape[j][i] = rec[i] - e->ref[i];
  e->cvalid[j] = 1;
  return WF_OK;
}

/* One way of coding the held segment: n new components (0..), into q;
 * with nf < F only nf of the frames (in ESTIMATE_BLOCKS runs), e->sse and
 * e->bytes then the estimates for the whole segment (q is no stream). */
static int trial(WfSegmentEncoder *e, int key, uint32_t k0, uint32_t n, uint32_t nf, Queue *q)
{
  const uint32_t F = e->held, kmax = e->p.max_components;
  const size_t n3 = e->n3;
  uint32_t d = k0 + n > kmax ? k0 + n - kmax : 0;
  uint8_t dropped[WF_SEGMENT_MAX_COMPONENTS] = {0};
  for (uint32_t x = 0; x < d; x++) { /* the old slots least used */
    uint32_t best = kmax;
    for (uint32_t s = 0; s < k0; s++)
      if (!dropped[s] && (best == kmax || e->energy[s] < e->energy[best]))
        best = s;
    dropped[best] = 1;
  }
  uint32_t k1 = k0 + n - d, next = 0;
  for (uint32_t s = 0; s < k1; s++)
    q->src[s] = (s < k0 && !dropped[s]) ? -1 : (int)next++;
  q->k = k1;
  const float *b[WF_SEGMENT_MAX_COMPONENTS];
  uint32_t vec[WF_SEGMENT_MAX_COMPONENTS];
  int st;
  for (uint32_t s = 0; s < k1; s++) {
    if (q->src[s] >= 0 && (st = code_shape(e, (uint32_t)q->src[s], F)))
      return st;
    b[s] = q->src[s] < 0 ? e->slot[s] : e->cshape[q->src[s]];
    vec[s] = q->src[s] < 0 ? s : k0 + (uint32_t)q->src[s];
  }
  const uint8_t id = (uint8_t)(e->basis_id + (e->segments ? 1u : 0u));
  const float step = (float)(2.0 * COEF_BUDGET * (double)e->err / (double)e->amp);
  q->size = 0;
  q->n = 0;
  /* the basis unit */
  size_t need = BASIS_FIXED;
  for (uint32_t s = 0; s < k1; s++)
    if (q->src[s] >= 0)
      need += UPDATE_FIXED + e->csize[q->src[s]];
  if ((st = queue_reserve(q, need)))
    return st;
  uint8_t *p = q->buf;
  write_header(p, WF_SEGMENT_UNIT_BASIS, e->number, e->checksum16, id);
  p[6] = key ? FLAG_KEY : 0u;
  p[7] = e->basis_id;
  p[8] = (uint8_t)k1;
  p[9] = (uint8_t)n;
  wf_put_le16(p + 10, F);
  wf_put_lef32(p + 12, step);
  size_t pos = BASIS_FIXED;
  for (uint32_t s = 0; s < k1; s++)
    if (q->src[s] >= 0) {
      size_t cs = e->csize[q->src[s]];
      p[pos] = (uint8_t)s;
      wf_put_le32(p + pos + 1, (uint32_t)cs);
      memcpy(p + pos + UPDATE_FIXED, e->cbytes[q->src[s]], cs);
      pos += UPDATE_FIXED + cs;
    }
  memset(&q->unit[0], 0, sizeof(q->unit[0]));
  q->unit[0].type = WF_SEGMENT_UNIT_BASIS;
  q->unit[0].key = key;
  q->unit[0].number = e->number & 0xFFFFu;
  q->unit[0].basis_id = id;
  q->unit[0].components = k1;
  q->unit[0].updated = n;
  q->unit[0].frames = F;
  q->unit[0].bytes = pos;
  q->off[0] = 0;
  q->off[1] = q->size = pos;
  q->n = 1;
  /* the frames */
  ls_setup(e, b, vec, k1);
  wf_encoder_reset(e->res);
  e->sse = 0.0;
  int32_t sym[WF_SEGMENT_MAX_COMPONENTS];
  double c[WF_SEGMENT_MAX_COMPONENTS];
  /* an estimate codes ESTIMATE_BLOCKS runs of frames spread over the
   * segment, each from an I-frame; the first frame counts once, the later
   * runs' I-frames not at all, the other frames for the segment's */
  const uint32_t nblk = nf < F ? ESTIMATE_BLOCKS : 1u,
                 blen = nf < F ? nf / ESTIMATE_BLOCKS : F;
  double sse0 = 0.0, sse_skip = 0.0, bytes_skip = 0.0;
  uint32_t counted = 0;
  for (uint32_t bk = 0; bk < nblk; bk++) {
    const uint32_t start = nblk > 1 ? (uint32_t)((uint64_t)(F - blen) * bk / (nblk - 1)) : 0u;
    if (bk)
      wf_encoder_reset(e->res);
    for (uint32_t t = start; t < start + blen; t++) {
      const double sse_before = e->sse;
      const size_t size_before = q->size;
      const float *x = e->frames + t * n3;
      float *dsp = e->target;
      for (size_t i = 0; i < n3; i++)
        dsp[i] = x[i] - e->ref[i];
      ls_solve(e, b, vec, k1, t, dsp, c);
      for (uint32_t j = 0; j < k1; j++) {
        double v = c[j] / (double)step;
        v = v > COEF_LIMIT ? COEF_LIMIT : v < -COEF_LIMIT ? -COEF_LIMIT : v;
        sym[j] = (int32_t)lround(v);
      }
      predict(b, k1, sym, step, n3, e->pred);
      for (size_t i = 0; i < n3; i++)
        e->target[i] = (float)((double)x[i] - e->pred[i]);
      size_t rn = 0;
      if ((st = wf_encoder_encode(e->res, e->target, e->ldbuf, e->ld_bound, &rn, NULL)))
        return st;
      const float *rec = wf_encoder_reconstruction(e->res);
      for (size_t i = 0; i < n3; i++) {
        double o = (double)(float)(e->pred[i] + (double)rec[i]) - (double)x[i];
        e->sse += o * o;
      }
      if ((st = queue_reserve(q, WF_FRAME_HEADER_SIZE + 1u + VARINT_MAX * k1 + 4u + rn)))
        return st;
      p = q->buf + q->size;
      write_header(p, WF_SEGMENT_UNIT_FRAME, e->number + t, e->checksum16, id);
      p[6] = (uint8_t)k1;
      pos = 7;
      for (uint32_t j = 0; j < k1; j++)
        pos += put_varint(p + pos, sym[j]);
      wf_put_le32(p + pos, (uint32_t)rn);
      memcpy(p + pos + 4, e->ldbuf, rn);
      pos += 4 + rn;
      WfSegmentUnit *u = &q->unit[q->n];
      memset(u, 0, sizeof(*u));
      u->type = WF_SEGMENT_UNIT_FRAME;
      u->number = (e->number + t) & 0xFFFFu;
      u->basis_id = id;
      u->components = k1;
      u->bytes = pos;
      q->size += pos;
      q->n++;
      q->off[q->n] = q->size;
      if (t == 0) {
        sse0 = e->sse;
      } else if (t == start) {
        sse_skip += e->sse - sse_before;
        bytes_skip += (double)(q->size - size_before);
      } else {
        counted++;
      }
    }
  }
  const double scale = counted ? (double)(F - 1) / (double)counted : 1.0;
  e->sse = sse0 + (e->sse - sse0 - sse_skip) * scale;
  e->bytes = (double)q->off[2] + ((double)(q->size - q->off[2]) - bytes_skip) * scale;
  return WF_OK;
}

/* The Lagrangian of the rate-distortion cost SSE + lambda * bits: the
 * slope of a uniform quantiser of step 2 max_error (2 ln 2 step^2 / 12 per
 * bit). */
static double lambda_of(const WfSegmentEncoder *e)
{
  return 2.0 * log(2.0) * 4.0 * (double)e->err * (double)e->err / 12.0;
}

/* The residual of the held frames on the first k0 slots (what dropping
 * each slot would cost in e->energy) and its PCA (e->eval, e->evec); the
 * search's caches emptied. */
static void residual_pca(WfSegmentEncoder *e, uint32_t k0)
{
  const uint32_t F = e->held;
  const size_t n3 = e->n3;
  const float *b[WF_SEGMENT_MAX_COMPONENTS];
  uint32_t vec[WF_SEGMENT_MAX_COMPONENTS];
  memset(e->vvalid, 0, NVEC * NVEC);
  memset(e->fvalid, 0, NVEC * (size_t)e->p.frames);
  for (uint32_t s = 0; s < k0; s++) {
    b[s] = e->slot[s];
    vec[s] = s;
    e->energy[s] = 0.0;
  }
  if (k0)
    ls_setup(e, b, vec, k0);
  for (uint32_t t = 0; t < F; t++) {
    float *r = e->resid + t * n3;
    const float *x = e->frames + t * n3;
    for (size_t i = 0; i < n3; i++)
      r[i] = x[i] - e->ref[i];
    if (!k0)
      continue;
    double *c = e->coef + t * WF_SEGMENT_MAX_COMPONENTS;
    ls_solve(e, b, vec, k0, t, r, c);
    for (uint32_t s = 0; s < k0; s++) {
      e->energy[s] += c[s] * c[s];
      for (size_t i = 0; i < n3; i++)
        r[i] -= (float)(c[s] * (double)b[s][i]);
    }
  }
  /* what dropping slot s would add to the squared error of the least
   * squares fit: sum of c_s^2 over the frames / (B^T B)^-1_ss */
  for (uint32_t s = 0; s < k0; s++) {
    double u[WF_SEGMENT_MAX_COMPONENTS] = {0};
    u[s] = 1.0;
    chol_solve(e->m, k0, u);
    e->energy[s] = u[s] > 0.0 ? e->energy[s] / u[s] : 0.0;
  }
  /* its PCA: the Gram matrix of the F residual frames */
  for (uint32_t s = 0; s < F; s++)
    for (uint32_t t = 0; t <= s; t++) {
      double g = 0.0;
      const float *a = e->resid + s * n3, *c = e->resid + t * n3;
      for (size_t i = 0; i < n3; i++)
        g += (double)a[i] * (double)c[i];
      e->gram[s * F + t] = e->gram[t * F + s] = g;
    }
  wf_pca_jacobi(e->gram, F, e->eval, e->evec);
  for (unsigned j = 0; j < WF_SEGMENT_MAX_COMPONENTS; j++)
    e->cvalid[j] = 0;
}

/* The residual of the held frames on the first k0 slots, its PCA, and the
 * trials of cand[0..ncand-1] new components on it (nf as in trial).
 * A trial better than *best_cost so far sets *best_n and, coded in full
 * (nf = F), becomes the queue *best (its new shapes copied to
 * e->bshape). Every candidate is tried: the cost is not convex in it
 * (stopping after two in a row that cost more lost 27 % on horse-gallop). */
static int search(WfSegmentEncoder *e, int key, uint32_t k0, uint32_t nf, int reuse,
                  const uint32_t *cand, size_t ncand, unsigned *best, double *best_cost,
                  uint32_t *best_n)
{
  const uint32_t F = e->held, kmax = e->p.max_components;
  const size_t n3 = e->n3;
  if (!reuse)
    residual_pca(e, k0);
  uint32_t nmax = 0;
  while (nmax < F && nmax < kmax && e->eval[nmax] > 1e-18 * (e->eval[0] > 0 ? e->eval[0] : 1))
    nmax++;
  /* the number of new components by measurement: the least
   * rate-distortion cost SSE + lambda * bits */
  const double lambda = lambda_of(e);
  int st;
  unsigned trying = *best ^ 1u;
  for (size_t ci = 0; ci < ncand; ci++) {
    if (cand[ci] > nmax)
      break;
    if ((st = trial(e, key, k0, cand[ci], nf, &e->q[trying])))
      return st;
    double cost = e->sse + lambda * 8.0 * e->bytes;
    if (!k0 && !cand[ci])
      e->est0 = cost;
    if (cost < *best_cost) {
      *best_cost = cost;
      *best_n = cand[ci];
      if (nf < F)
        continue;
      *best = trying;
      const Queue *q = &e->q[trying];
      for (uint32_t s = 0; s < q->k; s++)
        if (q->src[s] >= 0)
          memcpy(e->bshape[s], e->cshape[q->src[s]], n3 * sizeof(float));
      trying ^= 1u; /* both queues are free: the last segment's was taken */
    }
  }
  return WF_OK;
}

static int code_segment(WfSegmentEncoder *e)
{
  const int key = e->segments == 0 || e->force_key ||
                  (e->p.key_segments && e->segments % e->p.key_segments == 0);
  unsigned best = e->qcur;
  double best_cost = HUGE_VAL, est = HUGE_VAL;
  e->est0 = HUGE_VAL;
  const size_t ncand = sizeof(candidates) / sizeof(candidates[0]);
  /* a fresh basis (a key unit), and unless one is due the basis carried
   * over with new components, each estimated on ESTIMATE_FRAMES frames;
   * the best of them coded in full */
  uint32_t n = 0, nf = e->held > ESTIMATE_FRAMES ? ESTIMATE_FRAMES : e->held;
  int fresh = 1;
  int st = search(e, 1, 0, nf, 0, candidates, ncand, &best, &est, &n);
  if (!st && !key && e->k) {
    double before = est;
    st = search(e, 0, e->k, nf, 0, candidates, ncand, &best, &est, &n);
    fresh = est >= before;
  }
  /* the last search's PCA and shapes are still there */
  if (!st && nf < e->held) {
    uint32_t chosen = n;
    st = search(e, fresh, fresh ? 0 : e->k, e->held, fresh == (key || !e->k), &chosen, 1,
                &best, &best_cost, &n);
    /* and the low-delay profile alone, coded in full, when that was not
     * the choice: the estimate is least sure between the two */
    if (!st &&
        (best_cost == HUGE_VAL || ((chosen || !fresh) && e->est0 < FALLBACK_MARGIN * est))) {
      unsigned other = best ^ 1u;
      if (!(st = trial(e, 1, 0, 0, e->held, &e->q[other])) &&
          e->sse + lambda_of(e) * 8.0 * e->bytes < best_cost)
        best = other;
    }
  }
  if (st)
    return st;
  /* commit the chosen basis */
  Queue *q = &e->q[best];
  for (uint32_t s = 0; s < q->k; s++)
    if (q->src[s] >= 0) {
      float *t = e->slot[s];
      e->slot[s] = e->bshape[s];
      e->bshape[s] = t;
    }
  e->k = q->k;
  e->force_key = 0;
  if (e->segments)
    e->basis_id++;
  e->qcur = best;
  e->qnext = 0;
  e->segments++;
  e->number += e->held;
  e->held = 0;
  return WF_OK;
}

/* code_segment, keeping what wf_segment_encoder_recode needs to undo it */
static int code_segment_undoable(WfSegmentEncoder *e)
{
  e->undo_k = e->k;
  e->undo_force_key = e->force_key;
  int st = code_segment(e);
  e->can_undo = st == WF_OK;
  return st;
}

int wf_segment_encoder_push(WfSegmentEncoder *enc, const float *frame)
{
  if (!enc || !frame || wf_segment_encoder_pending(enc))
    return WF_ERR_BAD_ARG;
  for (size_t i = 0; i < enc->n3; i++)
    if (!isfinite(frame[i]))
      return WF_ERR_BAD_ARG;
  memcpy(enc->frames + enc->held * enc->n3, frame, enc->n3 * sizeof(float));
  enc->held++;
  if (enc->held < enc->p.frames)
    return WF_OK;
  int st = code_segment_undoable(enc);
  if (st)
    enc->held--; /* the frame was not taken */
  return st;
}

int wf_segment_encoder_flush(WfSegmentEncoder *enc)
{
  if (!enc || wf_segment_encoder_pending(enc))
    return WF_ERR_BAD_ARG;
  return enc->held ? code_segment_undoable(enc) : WF_OK;
}

/* ------------------------------------------------------------ decoder */

void wf_segment_decoder_free(WfSegmentDecoder *dec)
{
  if (!dec)
    return;
  wf_decoder_free(dec->res);
  wf_decoder_free(dec->shape);
  free(dec->ref);
  free(dec->last);
  free(dec->prev);
  free(dec->resbuf);
  free(dec->shapebuf);
  free(dec->pred);
  for (unsigned j = 0; j < WF_SEGMENT_MAX_COMPONENTS; j++) {
    free(dec->slot[j]);
    free(dec->stage[j]);
  }
  free(dec);
}

WfSegmentDecoder *wf_segment_decoder_new(const WfScene *scene, int *status)
{
  int st = WF_ERR_BAD_ARG;
  WfSegmentDecoder *d = NULL;
  if (!scene || scene->num_vertices == 0)
    goto fail;
  st = WF_ERR_NOMEM;
  if (!(d = calloc(1, sizeof(*d))))
    goto fail;
  d->scene = scene;
  d->n3 = 3u * (size_t)scene->num_vertices;
  d->checksum16 = wf_scene_checksum(scene) & 0xFFFFu;
  if (!(d->res = wf_decoder_new(scene, &st)) || !(d->shape = wf_decoder_new(scene, &st)))
    goto fail;
  st = WF_ERR_NOMEM;
  d->ref = malloc(d->n3 * sizeof(float));
  d->last = malloc(d->n3 * sizeof(float));
  d->prev = malloc(d->n3 * sizeof(float));
  d->resbuf = malloc(d->n3 * sizeof(float));
  d->shapebuf = malloc(d->n3 * sizeof(float));
  d->pred = malloc(d->n3 * sizeof(double));
  if (!d->ref || !d->last || !d->prev || !d->resbuf || !d->shapebuf || !d->pred)
    goto fail;
  wf_scene_reference_frame(scene, d->ref);
  memcpy(d->last, d->ref, d->n3 * sizeof(float));
  memcpy(d->prev, d->ref, d->n3 * sizeof(float));
  if (status)
    *status = WF_OK;
  return d;
fail:
  wf_segment_decoder_free(d);
  if (status)
    *status = st;
  return NULL;
}

void wf_segment_decoder_reset(WfSegmentDecoder *dec)
{
  if (!dec)
    return;
  dec->has_basis = 0;
  dec->k = 0;
  wf_decoder_reset(dec->res);
  memcpy(dec->last, dec->ref, dec->n3 * sizeof(float));
  memcpy(dec->prev, dec->ref, dec->n3 * sizeof(float));
  dec->has_output = 0;
}

/* A new last output was written: the one before is prev (the first output
 * has no motion yet). */
static void output_done(WfSegmentDecoder *d)
{
  if (!d->has_output)
    memcpy(d->prev, d->last, d->n3 * sizeof(float));
  d->has_output = 1;
}

int wf_segment_decoder_conceal(WfSegmentDecoder *dec, WfConcealment mode, float *out)
{
  if (!dec || !out || (mode != WF_CONCEAL_REPEAT && mode != WF_CONCEAL_EXTRAPOLATE))
    return WF_ERR_BAD_ARG;
  /* the residual stream drifts until the next segment's first frame; it
   * repeats in either mode (the residual is what the basis does not
   * predict, closer to noise than to motion) */
  wf_decoder_lost(dec->res, WF_CONCEAL_REPEAT, dec->resbuf);
  if (!dec->has_output) {
    memcpy(out, dec->last, dec->n3 * sizeof(float)); /* the reference */
    return WF_OK;
  }
  float *t = dec->prev;
  if (mode == WF_CONCEAL_EXTRAPOLATE)
    wf_conceal_extrapolate(dec->last, dec->prev, t, 0, dec->n3);
  else
    memcpy(t, dec->last, dec->n3 * sizeof(float));
  dec->prev = dec->last;
  dec->last = t;
  memcpy(out, dec->last, dec->n3 * sizeof(float));
  return WF_OK;
}

int wf_segment_decoder_lost(WfSegmentDecoder *dec, float *out)
{
  return wf_segment_decoder_conceal(dec, WF_CONCEAL_REPEAT, out);
}

static int decode_basis(WfSegmentDecoder *d, const uint8_t *p, size_t size,
                        const WfSegmentUnit *u)
{
  if (!u->key && (!d->has_basis || p[7] != d->basis_id))
    return WF_ERR_NO_REFERENCE;
  float step = wf_get_lef32(p + 12);
  if (!isfinite(step) || !(step > 0.0f))
    return WF_ERR_CORRUPT;
  const uint32_t k1 = u->components, k0 = u->key ? 0 : d->k;
  uint8_t updated[WF_SEGMENT_MAX_COMPONENTS] = {0};
  size_t pos = BASIS_FIXED;
  int last = -1, st = WF_OK;
  for (uint32_t x = 0; x < u->updated; x++) {
    if (size - pos < UPDATE_FIXED)
      return WF_ERR_CORRUPT;
    unsigned s = p[pos];
    uint32_t len = wf_get_le32(p + pos + 1);
    pos += UPDATE_FIXED;
    if ((int)s <= last || s >= k1 || len < WF_FRAME_HEADER_SIZE || len > size - pos)
      return WF_ERR_CORRUPT;
    const uint8_t *f = p + pos;
    /* an unsliced low-delay I-frame */
    if ((f[0] & 3u) != WF_FRAME_I || ((f[0] >> 2) & 3u) != WF_FRAME_PROFILE_LOWDELAY)
      return WF_ERR_CORRUPT;
    if (!d->stage[s] && !(d->stage[s] = malloc(d->n3 * sizeof(float))))
      return WF_ERR_NOMEM;
    wf_decoder_reset(d->shape);
    if ((st = wf_decoder_decode(d->shape, f, len, d->shapebuf, NULL)))
      return st == WF_ERR_NO_REFERENCE ? WF_ERR_CORRUPT : st;
    float *b = d->stage[s];
    for (size_t i = 0; i < d->n3; i++) {
      b[i] = d->shapebuf[i] - d->ref[i];
      if (!isfinite(b[i]))
        return WF_ERR_CORRUPT;
    }
    updated[s] = 1;
    last = (int)s;
    pos += len;
  }
  if (pos != size)
    return WF_ERR_CORRUPT;
  for (uint32_t s = k0; s < k1; s++) /* new slots must come with their shape */
    if (!updated[s])
      return WF_ERR_CORRUPT;
  for (uint32_t s = 0; s < k1; s++)
    if (updated[s]) {
      float *t = d->slot[s];
      d->slot[s] = d->stage[s];
      d->stage[s] = t;
    }
  d->k = k1;
  d->has_basis = 1;
  d->basis_id = (uint8_t)u->basis_id;
  d->coef_step = step;
  /* the residual stream restarts with the segment's first frame */
  wf_decoder_reset(d->res);
  return WF_OK;
}

static int decode_frame(WfSegmentDecoder *d, const uint8_t *p, size_t size, float *out,
                        WfSegmentUnit *u)
{
  if (!d->has_basis || u->basis_id != d->basis_id)
    return WF_ERR_NO_REFERENCE;
  if (u->components != d->k)
    return WF_ERR_CORRUPT;
  int32_t sym[WF_SEGMENT_MAX_COMPONENTS];
  size_t pos = WF_FRAME_HEADER_SIZE + 1u;
  int st;
  for (uint32_t j = 0; j < d->k; j++)
    if ((st = get_varint(p, size, &pos, &sym[j])))
      return st;
  if (size - pos < 4u)
    return WF_ERR_CORRUPT;
  uint32_t len = wf_get_le32(p + pos);
  pos += 4;
  if (len != size - pos || len < WF_FRAME_HEADER_SIZE ||
      ((p[pos] >> 2) & 3u) != WF_FRAME_PROFILE_LOWDELAY)
    return WF_ERR_CORRUPT;
  predict((const float *const *)d->slot, d->k, sym, d->coef_step, d->n3, d->pred);
  for (size_t i = 0; i < d->n3; i++)
    if (!(fabs(d->pred[i]) <= PRED_LIMIT))
      return WF_ERR_CORRUPT;
  st = wf_decoder_decode(d->res, p + pos, len, d->resbuf, NULL);
  u->residual_missing = st == WF_ERR_NO_REFERENCE;
  if (st && !u->residual_missing)
    return st;
  const float *r = u->residual_missing ? d->ref : d->resbuf;
  float *t = d->prev; /* the last output becomes the one before */
  d->prev = d->last;
  d->last = t;
  for (size_t i = 0; i < d->n3; i++)
    d->last[i] = (float)(d->pred[i] + (double)r[i]);
  output_done(d);
  memcpy(out, d->last, d->n3 * sizeof(float));
  return WF_OK;
}

int wf_segment_decoder_decode(WfSegmentDecoder *dec, const uint8_t *data, size_t size,
                              float *out, WfSegmentUnit *unit)
{
  if (!dec || !data)
    return WF_ERR_BAD_ARG;
  WfSegmentUnit u;
  int st = wf_segment_unit_peek(data, size, &u);
  if (st)
    return st;
  if (wf_get_le16(data + 3) != dec->checksum16)
    return WF_ERR_MISMATCH;
  if (u.type == WF_SEGMENT_UNIT_BASIS)
    st = decode_basis(dec, data, size, &u);
  else if (!out)
    return WF_ERR_BAD_ARG;
  else
    st = decode_frame(dec, data, size, out, &u);
  if (!st && unit)
    *unit = u;
  return st;
}

/* ------------------------------------------------------- access units */

/* Bytes of the basis unit at p (peeked: at least BASIS_FIXED), walking its
 * U length-prefixed shapes. */
static int basis_extent(const uint8_t *p, size_t size, size_t *n)
{
  size_t pos = BASIS_FIXED;
  for (uint32_t x = 0; x < p[9]; x++) {
    if (size - pos < UPDATE_FIXED)
      return WF_ERR_CORRUPT;
    const uint32_t len = wf_get_le32(p + pos + 1);
    pos += UPDATE_FIXED;
    if (len > size - pos)
      return WF_ERR_CORRUPT;
    pos += len;
  }
  *n = pos;
  return WF_OK;
}

/* Bytes of the frame unit at p (peeked), walking its K coefficients and
 * the residual's length. */
static int frame_extent(const uint8_t *p, size_t size, size_t *n)
{
  size_t pos = WF_FRAME_HEADER_SIZE + 1u;
  int32_t v;
  for (uint32_t j = 0; j < p[6]; j++)
    if (get_varint(p, size, &pos, &v))
      return WF_ERR_CORRUPT;
  if (size - pos < 4u)
    return WF_ERR_CORRUPT;
  const uint32_t len = wf_get_le32(p + pos);
  pos += 4u;
  if (len < WF_FRAME_HEADER_SIZE || len > size - pos)
    return WF_ERR_CORRUPT;
  *n = pos + len;
  return WF_OK;
}

int wf_segment_access_peek(const uint8_t *data, size_t size, WfSegmentAccess *au)
{
  WfSegmentUnit first, fu;
  int st = wf_segment_unit_peek(data, size, &first);
  if (st)
    return st;
  WfSegmentAccess a;
  memset(&a, 0, sizeof(a));
  const uint8_t *f = data;
  size_t fsize = size, n = 0;
  if (first.type == WF_SEGMENT_UNIT_BASIS) {
    if ((st = basis_extent(data, size, &n)))
      return st;
    if (n == size)
      return WF_ERR_CORRUPT; /* a basis unit alone is no access unit */
    a.key = first.key;
    a.basis_size = n;
    f = data + n;
    fsize = size - n;
  }
  if ((st = wf_segment_unit_peek(f, fsize, &fu)))
    return st == WF_ERR_VERSION && a.basis_size ? WF_ERR_CORRUPT : st;
  if (fu.type != WF_SEGMENT_UNIT_FRAME)
    return WF_ERR_CORRUPT;
  if (a.basis_size &&
      (fu.number != first.number || fu.basis_id != first.basis_id ||
       wf_get_le16(f + 3) != wf_get_le16(data + 3) || fu.components != first.components))
    return WF_ERR_CORRUPT;
  if ((st = frame_extent(f, fsize, &n)))
    return st;
  if (n != fsize)
    return WF_ERR_CORRUPT;
  a.number = fu.number;
  a.basis_id = fu.basis_id;
  a.tag = wf_get_le16(data + 3);
  if (au)
    *au = a;
  return WF_OK;
}

void wf_segment_encoder_force_key(WfSegmentEncoder *enc)
{
  if (enc)
    enc->force_key = 1;
}

uint32_t wf_segment_encoder_held(const WfSegmentEncoder *enc)
{
  return enc ? enc->held : 0;
}

size_t wf_segment_encoder_access_size(const WfSegmentEncoder *enc)
{
  if (!wf_segment_encoder_pending(enc))
    return 0;
  const Queue *q = &enc->q[enc->qcur];
  uint32_t i = enc->qnext;
  if (q->unit[i].type == WF_SEGMENT_UNIT_BASIS) {
    if (i + 1u >= q->n)
      return 0; /* cannot happen: a segment has at least one frame */
    i++;
  }
  return q->off[i + 1] - q->off[enc->qnext];
}

int wf_segment_encoder_next_access(WfSegmentEncoder *enc, uint8_t *out, size_t capacity,
                                   size_t *written, WfSegmentAccess *au)
{
  if (written)
    *written = 0;
  const size_t n = wf_segment_encoder_access_size(enc);
  if (!n || !out)
    return WF_ERR_BAD_ARG;
  if (n > capacity)
    return WF_ERR_BUFFER_TOO_SMALL;
  const Queue *q = &enc->q[enc->qcur];
  memcpy(out, q->buf + q->off[enc->qnext], n);
  WfSegmentAccess a;
  memset(&a, 0, sizeof(a));
  if (q->unit[enc->qnext].type == WF_SEGMENT_UNIT_BASIS) {
    a.key = q->unit[enc->qnext].key;
    a.basis_size = q->off[enc->qnext + 1] - q->off[enc->qnext];
    enc->qnext++;
  }
  a.number = q->unit[enc->qnext].number & 0xFFFFu;
  a.basis_id = q->unit[enc->qnext].basis_id;
  a.tag = enc->checksum16;
  enc->qnext++;
  if (au)
    *au = a;
  if (written)
    *written = n;
  return WF_OK;
}

/* An access unit's parts, and whether it is of the decoder's model. */
static int access_of(const WfSegmentDecoder *dec, const uint8_t *data, size_t size,
                     WfSegmentAccess *a)
{
  if (!dec || !data)
    return WF_ERR_BAD_ARG;
  int st = wf_segment_access_peek(data, size, a);
  if (st)
    return st;
  return a->tag == dec->checksum16 ? WF_OK : WF_ERR_MISMATCH;
}

int wf_segment_decoder_check(const WfSegmentDecoder *dec, const uint8_t *data, size_t size)
{
  WfSegmentAccess a;
  int st = access_of(dec, data, size, &a);
  if (st)
    return st;
  const uint8_t *f = data + a.basis_size;
  if (a.basis_size) {
    if (!a.key && (!dec->has_basis || data[7] != dec->basis_id))
      return WF_ERR_NO_REFERENCE;
    return WF_OK; /* the frame unit names the basis it brings */
  }
  if (!dec->has_basis || f[5] != dec->basis_id)
    return WF_ERR_NO_REFERENCE;
  return f[6] == dec->k ? WF_OK : WF_ERR_CORRUPT;
}

int wf_segment_decoder_decode_access(WfSegmentDecoder *dec, const uint8_t *data, size_t size,
                                     float *out, WfSegmentAccess *au, WfSegmentUnit *unit)
{
  if (!out)
    return WF_ERR_BAD_ARG;
  WfSegmentAccess a;
  int st = access_of(dec, data, size, &a);
  if (st)
    return st;
  if (a.basis_size && (st = wf_segment_decoder_decode(dec, data, a.basis_size, NULL, NULL)))
    return st;
  st = wf_segment_decoder_decode(dec, data + a.basis_size, size - a.basis_size, out, unit);
  if (!st && au)
    *au = a;
  return st;
}

/* ------------------------------------------------------ rate control */

int wf_segment_encoder_set_max_error(WfSegmentEncoder *enc, float max_error)
{
  if (!enc ||
      !(max_error == 0.0f || (max_error >= WF_MAX_ERROR_MIN && max_error <= WF_MAX_ERROR_MAX)))
    return WF_ERR_BAD_ARG;
  float e = max_error > 0.0f ? max_error : model_extent(enc->scene) / 4096.0f;
  if (e < enc->min_err)
    e = enc->min_err;
  /* the residual stream of every segment starts with an I-frame, which
   * takes the new step */
  int st = wf_encoder_set_max_error(enc->res, e);
  if (!st)
    enc->err = e;
  return st;
}

float wf_segment_encoder_get_max_error(const WfSegmentEncoder *enc)
{
  return enc ? enc->err : 0.0f;
}

size_t wf_segment_encoder_pending_bytes(const WfSegmentEncoder *enc)
{
  if (!wf_segment_encoder_pending(enc))
    return 0;
  const Queue *q = &enc->q[enc->qcur];
  return q->off[q->n] - q->off[enc->qnext];
}

int wf_segment_encoder_recode(WfSegmentEncoder *enc)
{
  if (!enc || !enc->can_undo || enc->qnext != 0 || !wf_segment_encoder_pending(enc))
    return WF_ERR_BAD_ARG;
  /* undo code_segment's commit: the slots it replaced are back (their
   * old shapes are where the swap put them), then the same frames again */
  Queue *q = &enc->q[enc->qcur];
  for (uint32_t s = 0; s < q->k; s++)
    if (q->src[s] >= 0) {
      float *t = enc->slot[s];
      enc->slot[s] = enc->bshape[s];
      enc->bshape[s] = t;
    }
  enc->k = enc->undo_k;
  enc->force_key = enc->force_key || enc->undo_force_key;
  enc->segments--;
  if (enc->segments)
    enc->basis_id--;
  enc->held = q->unit[0].frames;
  enc->number -= enc->held;
  q->n = 0;
  q->size = 0;
  enc->qnext = 0;
  int st = code_segment_undoable(enc);
  if (st) {
    enc->number += enc->held; /* the segment is dropped */
    enc->held = 0;
  }
  return st;
}
