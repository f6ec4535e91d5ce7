/*
 * profile_study: ideal code lengths of candidate coding schemes, to choose a
 * second profile (docs/profile-study.md).
 *
 *   profile_study [DATA_DIR]     (default: $WF_DATA_DIR, else ../shared/data)
 *
 * For the talking head and every DATA_DIR/<name>/{mesh.obj,anim.pc2}, at 256
 * and 64 levels, runs the paper's quantiser (sequence ranges, one table) in a
 * closed loop with several temporal predictors, and measures for each the
 * ideal code length (sum of -log2 p under adaptive models that restart every
 * frame, with the adaptation rules of codec/rangecoder.h) of several ways to
 * code the symbols. The scheme "T1 paper" reproduces the paper profile's accounting (codec/paper.c, quant.c)
 * (wfcodec bench), which checks the harness.
 *
 * Temporal predictors (P-frames; I-frames always predict from the reference):
 *   T1   ŝ_{k-1}                          (the paper)
 *   T2   ŝ_{k-1} + (ŝ_{k-1} - ŝ_{k-2})
 *   T2h  ŝ_{k-1} + (ŝ_{k-1} - ŝ_{k-2}) / 2
 *   Tsel per node and frame, T1 or T2h, whichever gives the smaller
 *        sum log2(1+|q|) (one more NodeMask-like bit per coded node)
 * Symbol coders (flags, combined):
 *   paper  the paper profile's models (codec/paper.c)
 *   S      spatial prediction of q: pred = round(mean q of the node's
 *          already coded lower-index neighbours on the axis); the mask says
 *          q != 0, the value codes q - pred (zero allowed: one more class)
 *   N      neighbour contexts: mask bit | how many lower-index neighbours
 *          have the mask bit; class | mean magnitude of the neighbours'
 *          coded values
 *   M      mask bit | the vertex moved on the axis last frame (decoder:
 *          cur != prev); NOT robust to loss (see the document)
 */
#include "wireframe.h"
#include "wfmeshio.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NUM_CLASSES 18u
#define NCTX 6u
static uint32_t h_threshold = 2u; /* H: subtract when |pred| >= this */

/* ------------------------------------------------ cost-only models */

static double lg[8194];

typedef struct {
  uint16_t p;
} Bit;
typedef struct {
  uint32_t n, total;
  uint16_t f[32];
} Sym;

static void bit_init(Bit *b, size_t n)
{
  for (size_t i = 0; i < n; i++)
    b[i].p = 2048;
}
static void sym_init(Sym *s, size_t count, uint32_t n)
{
  for (size_t j = 0; j < count; j++) {
    s[j].n = n;
    s[j].total = n;
    for (uint32_t i = 0; i < n; i++)
      s[j].f[i] = 1;
  }
}
static double bit_cost(Bit *b, unsigned bit)
{
  uint32_t p = b->p;
  double c;
  if (!bit) {
    c = 12.0 - lg[p];
    b->p = (uint16_t)(p + ((4096u - p) >> 4));
  } else {
    c = 12.0 - lg[4096u - p];
    b->p = (uint16_t)(p - (p >> 4));
  }
  return c;
}
static double sym_cost(Sym *m, uint32_t s)
{
  double c = lg[m->total] - lg[m->f[s]];
  m->f[s] = (uint16_t)(m->f[s] + 24u);
  m->total += 24u;
  if (m->total > 8192u) {
    uint32_t t = 0;
    for (uint32_t i = 0; i < m->n; i++) {
      m->f[i] = (uint16_t)((m->f[i] + 1u) >> 1);
      t += m->f[i];
    }
    m->total = t;
  }
  return c;
}

static unsigned mclass(uint32_t m)
{
  return 31u - (unsigned)__builtin_clz(m);
}

typedef struct Models {
  Bit node[2], order[2];
  Bit vmask[3][8][4][2]; /* [axis][paper ctx][neighbour ctx][moved] */
  Sym cls[3][NCTX], zcls[3][NCTX];
  Bit hi1[3][NUM_CLASSES], hi2[3][NUM_CLASSES][2], sign[3][3][3];
} Models;

static void models_init(Models *m, unsigned zero_ok)
{
  bit_init(m->node, 2);
  bit_init(m->order, 2);
  bit_init(&m->vmask[0][0][0][0], sizeof(m->vmask) / sizeof(Bit));
  sym_init(&m->cls[0][0], 3 * NCTX, zero_ok ? NUM_CLASSES : NUM_CLASSES - 1u);
  sym_init(&m->zcls[0][0], 3 * NCTX, NUM_CLASSES);
  bit_init(&m->hi1[0][0], sizeof(m->hi1) / sizeof(Bit));
  bit_init(&m->hi2[0][0][0], sizeof(m->hi2) / sizeof(Bit));
  bit_init(&m->sign[0][0][0], sizeof(m->sign) / sizeof(Bit));
}

/* Cost of a value v (v != 0 unless zero_ok). */
static double value_cost(Models *m, unsigned i, Sym *cls, int32_t v, unsigned zero_ok,
                         unsigned psign, unsigned *prev_sign)
{
  uint32_t mag = (uint32_t)(v < 0 ? -v : v);
  if (zero_ok && mag == 0)
    return sym_cost(cls, 0);
  unsigned k = mclass(mag);
  double c = sym_cost(cls, k + (zero_ok ? 1u : 0u));
  if (k >= 1) {
    unsigned b1 = (mag >> (k - 1u)) & 1u;
    c += bit_cost(&m->hi1[i][k], b1);
    if (k >= 2) {
      c += bit_cost(&m->hi2[i][k][b1], (mag >> (k - 2u)) & 1u);
      c += k - 2u;
    }
  }
  unsigned s = v < 0;
  c += bit_cost(&m->sign[i][psign][*prev_sign], s);
  *prev_sign = 1u + s;
  return c;
}

/* ------------------------------------------------ inputs */

typedef struct Input {
  WfSequence seq; /* wf_sequence_load */
  char name[128];
  const WfScene *scene;
  const float *frames;
  uint32_t nframes;
  uint32_t *off;           /* node offsets */
  uint32_t *nb_start, *nb; /* lower-index neighbours (global vertex ids), CSR */
} Input;

static int cmp_u32(const void *a, const void *b)
{
  uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
  return (x > y) - (x < y);
}

/* Lower-index neighbours of every vertex from the face edges, node-local. */
static int build_neighbours(Input *in)
{
  const WfScene *s = in->scene;
  size_t cap = 0;
  for (uint32_t n = 0; n < s->num_nodes; n++)
    cap += s->nodes[n].face_start ? s->nodes[n].face_start[s->nodes[n].num_faces] : 0;
  uint32_t(*pairs)[2] = malloc((cap + 1) * sizeof *pairs);
  in->off = malloc((s->num_nodes + 1) * sizeof(uint32_t));
  if (!pairs || !in->off)
    return -1;
  size_t np = 0;
  uint32_t acc = 0;
  for (uint32_t n = 0; n < s->num_nodes; n++) {
    const WfNode *nd = &s->nodes[n];
    in->off[n] = acc;
    for (uint32_t f = 0; f < nd->num_faces; f++) {
      uint32_t a = nd->face_start[f], b = nd->face_start[f + 1];
      for (uint32_t j = a; j < b; j++) {
        uint32_t u = nd->face_index[j], w = nd->face_index[j + 1 < b ? j + 1 : a];
        if (u == w)
          continue;
        uint32_t hi = u > w ? u : w, lo = u > w ? w : u;
        pairs[np][0] = acc + hi;
        pairs[np][1] = acc + lo;
        np++;
      }
    }
    acc += nd->num_vertices;
  }
  in->off[s->num_nodes] = acc;
  qsort(pairs, np, sizeof *pairs,
        cmp_u32); /* by the first word only: then dedupe per vertex */
  in->nb_start = calloc(s->num_vertices + 1, sizeof(uint32_t));
  in->nb = malloc((np + 1) * sizeof(uint32_t));
  if (!in->nb_start || !in->nb)
    return -1;
  size_t j = 0, out = 0;
  for (uint32_t v = 0; v < s->num_vertices; v++) {
    in->nb_start[v] = (uint32_t)out;
    size_t first = out;
    for (; j < np && pairs[j][0] == v; j++) {
      int dup = 0;
      for (size_t t = first; t < out; t++)
        if (in->nb[t] == pairs[j][1])
          dup = 1;
      if (!dup)
        in->nb[out++] = pairs[j][1];
    }
  }
  in->nb_start[s->num_vertices] = (uint32_t)out;
  free(pairs);
  return 0;
}

/* The talking head (dir NULL) or DATA_DIR/<name>/{mesh.obj,anim.pc2}. */
static int load(Input *in, const char *dir, const char *name)
{
  char mesh[4096], anim[4096];
  WfSequenceSpec spec = {.pattern = WF_PATTERN_TALKING_HEAD};
  if (dir) {
    snprintf(mesh, sizeof mesh, "%s/%s/mesh.obj", dir, name);
    snprintf(anim, sizeof anim, "%s/%s/anim.pc2", dir, name);
    spec.mesh = mesh;
    spec.animation = anim;
  }
  int st = wf_sequence_load(&spec, &in->seq, NULL, NULL);
  if (st)
    return st;
  in->scene = in->seq.scene;
  in->frames = in->seq.frames;
  in->nframes = in->seq.num_frames;
  snprintf(in->name, sizeof in->name, "%s", dir ? name : in->seq.name);
  return build_neighbours(in);
}

/* ------------------------------------------------ quantiser (codec/quant.c rules) */

typedef struct Q {
  float delta;
  int32_t lo, hi;
} Q;

static void build_table(const Input *in, uint32_t levels, Q *t)
{
  const WfScene *s = in->scene;
  size_t nf = 3u * (size_t)s->num_vertices;
  float *ref = malloc(nf * sizeof(float));
  wf_scene_reference_frame(s, ref);
  for (uint32_t n = 0; n < s->num_nodes; n++) {
    float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    for (uint32_t f = 0; f < in->nframes; f++)
      for (uint32_t j = 3u * in->off[n]; j < 3u * in->off[n + 1]; j++) {
        float d = in->frames[nf * f + j] - ref[j];
        unsigned i = j % 3u;
        if (d < lo[i])
          lo[i] = d;
        if (d > hi[i])
          hi[i] = d;
      }
    for (unsigned i = 0; i < 3; i++) {
      Q *q = &t[3u * n + i];
      double r = (double)hi[i] - (double)lo[i];
      float delta = (float)(r / (double)(levels - 1u));
      q->delta = 0.0f;
      q->lo = q->hi = 0;
      if (!(r > 0.0) || !(delta > 0.0f))
        continue;
      double lv = levels, ql = floor(lo[i] / delta + 0.5), qh = floor(hi[i] / delta + 0.5);
      ql = ql < -lv ? -lv : ql;
      qh = qh > lv ? lv : qh;
      if (qh - ql > lv) {
        if (-ql > qh)
          ql = qh - lv;
        else
          qh = ql + lv;
      }
      q->delta = delta;
      q->lo = (int32_t)ql;
      q->hi = (int32_t)qh;
    }
  }
  free(ref);
}

/* ------------------------------------------------ one scheme's frame cost */

enum {
  F_S = 1,
  F_N = 2,
  F_M = 4,
  F_C = 8,
  F_H = 16
};

typedef struct Acc {
  double bits[3];  /* mask + value per axis */
  double hdr_bits; /* node mask (+ order bits) */
  double bytes;    /* ideal frame bytes: header, table, body, 4 B termination */
  uint64_t coded[3];
} Acc;

static inline unsigned nctx_of(uint32_t sum, uint32_t n)
{
  if (n == 0)
    return 0;
  uint32_t a = (2u * sum + n / 2u) / n; /* 2 x mean magnitude, rounded */
  unsigned k = mclass(a + 1u);
  return 1u + (k < 4u ? k : 4u);
}

/* q: 3V symbols of the frame (0 for axes not animated); moved: per sample
 * whether the decoder saw it move last frame; sel: per node the predictor
 * choice (or NULL); d: scratch for the spatial residuals. */
static void frame_cost(const Input *in, const Q *tab, int is_i, const int32_t *q,
                       const uint8_t *moved, const uint8_t *sel, unsigned flags, int32_t *d,
                       Acc *acc)
{
  const WfScene *s = in->scene;
  static Models m;
  models_init(&m, flags & F_S);
  double body = 0.0;
  unsigned prev_node = 0, any_node = 0;
  for (uint32_t n = 0; n < s->num_nodes; n++) {
    const Q *aq = tab + 3u * n;
    unsigned anim = (aq[0].delta > 0) | ((aq[1].delta > 0) << 1) | ((aq[2].delta > 0) << 2);
    uint32_t first = in->off[n], count = s->nodes[n].num_vertices;
    if (!anim || !count)
      continue;
    unsigned flag = 0;
    for (uint32_t j = 3u * first; j < 3u * (first + count); j++)
      flag |= q[j] != 0;
    double c = bit_cost(&m.node[prev_node], flag);
    prev_node = flag;
    acc->hdr_bits += c;
    body += c;
    if (!flag)
      continue;
    any_node = 1;
    if (sel) {
      c = bit_cost(&m.order[0], sel[n]);
      acc->hdr_bits += c;
      body += c;
    }
    /* masks */
    unsigned pm[3] = {0, 0, 0};
    for (uint32_t v = first; v < first + count; v++) {
      unsigned bits = 0;
      for (unsigned i = 0; i < 3; i++) {
        if (!(anim & (1u << i)))
          continue;
        unsigned b = q[3u * v + i] != 0;
        unsigned pctx = pm[i] | ((bits & ((1u << i) - 1u)) << 1);
        unsigned nc = 0;
        if (flags & F_N) {
          uint32_t set = 0, nn = in->nb_start[v + 1] - in->nb_start[v];
          for (uint32_t t = in->nb_start[v]; t < in->nb_start[v + 1]; t++)
            set += q[3u * in->nb[t] + i] != 0;
          nc = nn == 0 ? 0 : set == 0 ? 1 : 2u * set < nn ? 2 : 3;
        }
        unsigned mv = (flags & F_M) ? moved[3u * v + i] : 0;
        c = bit_cost(&m.vmask[i][pctx][nc][mv], b);
        acc->bits[i] += c;
        body += c;
        pm[i] = b;
        bits |= b << i;
      }
    }
    /* values */
    for (unsigned i = 0; i < 3; i++) {
      if (!(anim & (1u << i)))
        continue;
      unsigned ps = 0;
      for (uint32_t v = first; v < first + count; v++) {
        int32_t x = q[3u * v + i];
        uint32_t nn = 0, msum = 0;
        int64_t qsum = 0;
        for (uint32_t t = in->nb_start[v]; t < in->nb_start[v + 1]; t++) {
          uint32_t u = in->nb[t];
          nn++;
          qsum += q[3u * u + i];
          msum += (uint32_t)abs((flags & F_S) ? d[3u * u + i] : q[3u * u + i]);
        }
        int32_t pred = 0;
        if ((flags & (F_S | F_C | F_H)) && nn)
          pred = (int32_t)floor((double)qsum / nn + 0.5);
        uint32_t ap = (uint32_t)abs(pred);
        unsigned sub = (flags & F_S) || ((flags & F_H) && ap >= h_threshold);
        d[3u * v + i] = x ? x - (sub ? pred : 0) : 0;
        if (!x)
          continue;
        unsigned ctx = (flags & F_N) ? nctx_of(msum, nn) : 0;
        unsigned psign = 0;
        Sym *cls = &m.cls[i][ctx];
        if (sub) {
          if (flags & F_H)
            cls = &m.zcls[i][(flags & F_N) ? ctx : 0];
        } else if (flags & (F_C | F_H)) {
          cls = &m.cls[i][ap == 0 ? 0 : 1u + (mclass(ap) < 4u ? mclass(ap) : 4u)];
          psign = pred > 0 ? 1u : pred < 0 ? 2u : 0u;
        }
        c = value_cost(&m, i, cls, sub ? x - pred : x, sub, psign, &ps);
        acc->bits[i] += c;
        body += c;
        acc->coded[i]++;
      }
    }
  }
  size_t table = 0;
  if (is_i)
    for (uint32_t n = 0; n < s->num_nodes; n++) {
      table++;
      for (unsigned i = 0; i < 3; i++)
        if (tab[3u * n + i].delta > 0)
          table += 4 + 2;
    }
  if (!is_i && !any_node)
    acc->bytes += 6;
  else
    acc->bytes += 6 + table + ceil(body / 8.0) + 4;
}

/* ------------------------------------------------ closed loop */

enum {
  T1,
  T2,
  T2H,
  TSEL,
  NUM_T
};
static const char *tnames[NUM_T] = {"T1", "T2", "T2h", "Tsel"};
static const unsigned schemes[] = {0,         F_N, F_S,       F_S | F_N, F_C,
                                   F_C | F_N, F_H, F_H | F_N, F_N | F_M, F_H | F_N | F_M};
#define NUM_SCHEMES (sizeof schemes / sizeof schemes[0])

static const char *scheme_name(unsigned f, char *buf)
{
  if (!f)
    return "paper";
  buf[0] = 0;
  if (f & F_S)
    strcat(buf, "S");
  if (f & F_N)
    strcat(buf, "N");
  if (f & F_C)
    strcat(buf, "C");
  if (f & F_H)
    strcat(buf, "H");
  if (f & F_M)
    strcat(buf, "M");
  return buf;
}

static inline float predict(float r1, float r2, int t)
{
  if (t == T1)
    return r1;
  float v = r1 - r2;
  if (t == T2H)
    v = 0.5f * v;
  float p = r1 + v;
  return fabsf(p) <= FLT_MAX ? p : r1;
}

/* Quantises node n against predictor t; returns the proxy cost. */
static double quantise(const Input *in, const Q *tab, uint32_t n, int is_i, int t,
                       const float *s, const float *ref, const float *r1, const float *r2,
                       int32_t *q, float *rec, uint32_t *clipped)
{
  double proxy = 0.0;
  for (unsigned i = 0; i < 3; i++) {
    const Q *aq = &tab[3u * n + i];
    int32_t lo = aq->lo, hi = aq->hi;
    if (!is_i) {
      hi = aq->hi - aq->lo + 1;
      lo = -hi;
      if (t != T1) {
        hi *= 2;
        lo *= 2;
      }
    }
    for (uint32_t v = in->off[n]; v < in->off[n + 1]; v++) {
      size_t j = 3u * v + i;
      if (!(aq->delta > 0)) {
        q[j] = 0;
        rec[j] = is_i ? ref[j] : r1[j];
        continue;
      }
      float base = is_i ? ref[j] : predict(r1[j], r2[j], t);
      double x = ((double)s[j] - (double)base) / (double)aq->delta;
      x = x < lo - 1.0 ? lo - 1.0 : x > hi + 1.0 ? hi + 1.0 : x;
      int32_t qq = (int32_t)(x + (x >= 0 ? 0.5 : -0.5));
      if (qq < lo || qq > hi) {
        qq = qq < lo ? lo : hi;
        (*clipped)++;
      }
      q[j] = qq;
      /* The paper keeps base when q == 0 (T1: r1, bit-exact); the order-2
       * predictors move even when q == 0. */
      float step = (float)qq * aq->delta;
      rec[j] = base + step;
      proxy += log2(1.0 + abs(qq));
    }
  }
  return proxy;
}

typedef struct Result {
  Acc acc[NUM_SCHEMES];
  uint32_t clipped;
  double max_err_over_half;
} Result;

static void run(const Input *in, uint32_t levels, int t, uint32_t key_int, Result *res)
{
  const WfScene *s = in->scene;
  size_t nf = 3u * (size_t)s->num_vertices;
  Q *tab = calloc(3u * s->num_nodes, sizeof(Q));
  build_table(in, levels, tab);
  float *ref = malloc(nf * sizeof(float)), *r1 = malloc(nf * sizeof(float)),
        *r2 = malloc(nf * sizeof(float)), *rec = malloc(nf * sizeof(float)),
        *rec_b = malloc(nf * sizeof(float));
  int32_t *q = malloc(nf * sizeof(int32_t)), *qb = malloc(nf * sizeof(int32_t)),
          *d = malloc(nf * sizeof(int32_t));
  uint8_t *moved = malloc(nf), *sel = calloc(s->num_nodes, 1);
  wf_scene_reference_frame(s, ref);
  memcpy(r1, ref, nf * sizeof(float));
  memcpy(r2, ref, nf * sizeof(float));
  memset(res, 0, sizeof *res);
  for (uint32_t k = 0; k < in->nframes; k++) {
    const float *fr = in->frames + nf * k;
    int is_i = k == 0 || (key_int && k % key_int == 0);
    for (size_t j = 0; j < nf; j++)
      moved[j] = r1[j] != r2[j];
    for (uint32_t n = 0; n < s->num_nodes; n++) {
      if (is_i || t != TSEL) {
        quantise(in, tab, n, is_i, is_i ? T1 : t, fr, ref, r1, r2, q, rec, &res->clipped);
        continue;
      }
      uint32_t c1 = 0, c2 = 0;
      double p1 = quantise(in, tab, n, 0, T1, fr, ref, r1, r2, q, rec, &c1);
      double p2 = quantise(in, tab, n, 0, T2H, fr, ref, r1, r2, qb, rec_b, &c2);
      sel[n] = p2 < p1;
      if (sel[n]) {
        size_t a = 3u * in->off[n], b = 3u * in->off[n + 1];
        memcpy(q + a, qb + a, (b - a) * sizeof(int32_t));
        memcpy(rec + a, rec_b + a, (b - a) * sizeof(float));
        res->clipped += c2;
      } else {
        res->clipped += c1;
      }
    }
    for (uint32_t n = 0; n < s->num_nodes; n++)
      for (unsigned i = 0; i < 3; i++) {
        float delta = tab[3u * n + i].delta;
        if (!(delta > 0))
          continue;
        for (uint32_t v = in->off[n]; v < in->off[n + 1]; v++) {
          double e = fabs((double)rec[3u * v + i] - fr[3u * v + i]) / (0.5 * delta);
          if (e > res->max_err_over_half)
            res->max_err_over_half = e;
        }
      }
    for (unsigned sc = 0; sc < NUM_SCHEMES; sc++)
      frame_cost(in, tab, is_i, q, moved, (t == TSEL && !is_i) ? sel : NULL, schemes[sc], d,
                 &res->acc[sc]);
    float *tmp = r2;
    r2 = r1;
    r1 = rec;
    rec = tmp;
  }
  free(tab);
  free(ref);
  free(r1);
  free(r2);
  free(rec);
  free(rec_b);
  free(q);
  free(qb);
  free(d);
  free(moved);
  free(sel);
}

int main(int argc, char **argv)
{
  for (int i = 1; i < 8194; i++)
    lg[i] = log2((double)i);
  const char *dir = argc > 1 ? argv[1] : getenv("WF_DATA_DIR");
  if (!dir || !*dir)
    dir = "../shared/data";
  uint32_t key_int = 0;
  if (getenv("STUDY_H"))
    h_threshold = (uint32_t)atoi(getenv("STUDY_H"));
  if (argc > 2)
    key_int = (uint32_t)atoi(argv[2]);
  static const char *names[] = {"horse-gallop", "chickenCrossing", "pcow"};
  printf(
      "key_int %u; bits per coded (non-zero) sample x/y/z, ideal bytes, ratio to T1 paper\n",
      key_int);
  for (int ii = -1; ii < 3; ii++) {
    Input in;
    memset(&in, 0, sizeof in);
    int st = load(&in, ii < 0 ? NULL : dir, ii < 0 ? NULL : names[ii]);
    if (st) {
      fprintf(stderr, "profile_study: %s: %s\n", ii < 0 ? "synth" : names[ii],
              *wf_meshio_last_error() ? wf_meshio_last_error() : wf_meshio_strerror(st));
      wf_sequence_clear(&in.seq);
      continue;
    }
    static const uint32_t lv[] = {256, 64};
    for (int l = 0; l < 2; l++) {
      double base_bytes = 0;
      printf("\n%s (%u frames x %u vertices), %u levels\n", in.name, in.nframes,
             in.scene->num_vertices, lv[l]);
      printf("%-5s %-6s %7s %7s %7s %10s %7s %8s %6s\n", "pred", "coder", "x", "y", "z",
             "bytes", "ratio", "clipped", "err/half");
      for (int t = 0; t < NUM_T; t++) {
        Result r;
        run(&in, lv[l], t, key_int, &r);
        for (unsigned sc = 0; sc < NUM_SCHEMES; sc++) {
          char buf[8];
          const Acc *a = &r.acc[sc];
          if (t == 0 && sc == 0)
            base_bytes = a->bytes;
          printf("%-5s %-6s %7.3f %7.3f %7.3f %10.0f %7.3f %8u %6.3f\n", tnames[t],
                 scheme_name(schemes[sc], buf), a->coded[0] ? a->bits[0] / a->coded[0] : 0,
                 a->coded[1] ? a->bits[1] / a->coded[1] : 0,
                 a->coded[2] ? a->bits[2] / a->coded[2] : 0, a->bytes, a->bytes / base_bytes,
                 r.clipped, r.max_err_over_half);
        }
      }
      fflush(stdout);
    }
    wf_sequence_clear(&in.seq);
    free(in.off);
    free(in.nb_start);
    free(in.nb);
  }
  return 0;
}
