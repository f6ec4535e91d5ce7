/* Built-in synthetic sources: the talking head ("Telly"-like, 8 nodes), a
 * waving cloth and a pulsing sphere. Everything a frame needs is computed
 * in wf_synth_new; wf_synth_frame allocates nothing. See
 * docs/talking-head.md for the head's nodes, schedule and extension rule. */
#include "wireframe.h"
#include "wf_random.h"
#include "synth_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------ utilities */

/* Smooth bump with compact support: 1 at 0, 0 for |x| >= 1. */
static double fall(double x)
{
  x = fabs(x);
  if (x >= 1.0)
    return 0.0;
  const double u = 1.0 - x * x;
  return u * u;
}

static double smoothstep(double e0, double e1, double x)
{
  double t = (x - e0) / (e1 - e0);
  if (t <= 0.0)
    return 0.0;
  if (t >= 1.0)
    return 1.0;
  return t * t * (3.0 - 2.0 * t);
}

/* Raised cosine over [o, o + d]: 0 outside, 1 at the middle. */
static double rcos(double t, double o, double d)
{
  if (t <= o || t >= o + d)
    return 0.0;
  return 0.5 * (1.0 - cos(2.0 * M_PI * (t - o) / d));
}

static void rotate_x(const double pivot[3], double angle, float *p)
{
  const double c = cos(angle), s = sin(angle);
  const double y = p[1] - pivot[1], z = p[2] - pivot[2];
  p[1] = (float)(pivot[1] + y * c - z * s);
  p[2] = (float)(pivot[2] + y * s + z * c);
}

/* --------------------------------------------------- talking-head model */

/* The 30 Hz schedule: T0 = 189/30 s is the time of the last of the 190
 * frames; the mirrored extension plays it back and forth with period
 * 2 T0 (378 frames at 30 Hz). */
#define HEAD_FPS 30.0
#define HEAD_T0 ((WF_TALKING_HEAD_FRAMES - 1u) / HEAD_FPS)
#define HEAD_PERIOD (2.0 * HEAD_T0)
/* Syllable slots: onsets on the grid n * I for n = 1..HEAD_LAST_SLOT, each
 * lasting one or two slots; silence before the first, the smile after. */
#define HEAD_LAST_SLOT 17u
#define HEAD_MAX_SYL 17u
#define HEAD_SMILE_START 5.2
#define HEAD_SMILE_RISE 0.7
#define HEAD_BLINKS 3u
#define HEAD_BLINK_DUR 0.2
#define HEAD_NOD_DUR 0.6

/* Skin: a UV ellipsoid with two poles and HEAD_RINGS x HEAD_SEGS vertices;
 * the mouth is a slit between rings MOUTH_RING and MOUTH_RING + 1 where the
 * quads of the MOUTH_QUADS front segments are left out. */
#define HEAD_RINGS 18
#define HEAD_SEGS 26
#define MOUTH_RING 13
#define SEG_STEP (2.0 * M_PI / HEAD_SEGS)
#define MOUTH_HALF (1.5 * SEG_STEP) /* mouth corners, in azimuth */
#define MOUTH_GAP 0.012             /* half height of the closed slit, in polar angle */
#define RING_THETA(i) (M_PI * (double)(i) / (HEAD_RINGS + 1))
#define MOUTH_THETA (0.5 * (RING_THETA(MOUTH_RING) + RING_THETA(MOUTH_RING + 1)))
#define EYE_THETA (0.445 * M_PI)
#define EYE_PHI 0.40
#define BROW_THETA (0.375 * M_PI)
#define NOSTRIL_THETA (0.59 * M_PI)
#define NOSTRIL_PHI 0.085
#define JAW_REACH 1.9 /* azimuth the jaw's pull reaches round the face */

static const double jaw_pivot[3] = {0.0, -0.12, -0.18};
static const double nod_pivot[3] = {0.0, -0.95, -0.10};
#define JAW_MAX 0.21 /* rad at amplitude 1 */
#define NOD_MAX 0.06

static double seg_phi(int j)
{
  return ((double)j - 0.5 * (HEAD_SEGS - 1)) * SEG_STEP;
}

/* The neutral head surface at polar angle th (0 = top) and azimuth ph
 * (0 = the face, +z). y is up, x to the head's left. */
static void head_point(double th, double ph, double out[3])
{
  const double s = sin(th), c = cos(th);
  double x = 0.75 * s * sin(ph);
  double y = 1.0 * c;
  double z = 0.85 * s * cos(ph);
  if (c < 0.0) { /* narrower jaw and chin */
    x *= 1.0 - 0.22 * c * c;
    z *= 1.0 - 0.08 * c * c;
  }
  const double sq = ph * ph;
  z += 0.20 * exp(-sq / (0.17 * 0.17) - pow((th - 0.555 * M_PI) / 0.085, 2));
  z += 0.03 * exp(-sq / 0.49 - pow((th - BROW_THETA) / 0.05, 2));
  z += 0.05 * exp(-sq / 0.09 - pow((th - 0.80 * M_PI) / 0.06, 2));
  for (int side = -1; side <= 1; side += 2)
    z -= 0.06 * exp(-pow((ph - side * EYE_PHI) / 0.16, 2) - pow((th - EYE_THETA) / 0.06, 2));
  out[0] = x;
  out[1] = y;
  out[2] = z;
}

static void normalize3(double v[3])
{
  const double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (n > 0.0) {
    v[0] /= n;
    v[1] /= n;
    v[2] /= n;
  }
}

/* Outward normal and the unit tangent pointing down (growing th). */
static void head_frame(double th, double ph, double p[3], double n[3], double down[3])
{
  const double h = 1e-4;
  double a[3], b[3], c[3], d[3];
  head_point(th, ph, p);
  head_point(th + h, ph, a);
  head_point(th - h, ph, b);
  head_point(th, ph + h, c);
  head_point(th, ph - h, d);
  double dt[3], dp[3];
  for (int k = 0; k < 3; k++) {
    dt[k] = a[k] - b[k];
    dp[k] = c[k] - d[k];
  }
  n[0] = dt[1] * dp[2] - dt[2] * dp[1];
  n[1] = dt[2] * dp[0] - dt[0] * dp[2];
  n[2] = dt[0] * dp[1] - dt[1] * dp[0];
  if (n[0] * p[0] + n[1] * p[1] + n[2] * p[2] < 0.0)
    for (int k = 0; k < 3; k++)
      n[k] = -n[k];
  normalize3(n);
  for (int k = 0; k < 3; k++)
    down[k] = dt[k];
  normalize3(down);
}

/* Polar angle of skin vertex (ring i, azimuth ph): the rings at the mouth
 * are drawn together into a closed slit. */
static double skin_theta(int i, double ph)
{
  const double th = RING_THETA(i);
  const double g = 1.0 - smoothstep(MOUTH_HALF, MOUTH_HALF + 0.3, fabs(ph));
  if (i == MOUTH_RING)
    return th + (MOUTH_THETA - MOUTH_GAP - th) * g;
  if (i == MOUTH_RING + 1)
    return th + (MOUTH_THETA + MOUTH_GAP - th) * g;
  return th;
}

/* Per-vertex displacement at amplitude 1 of one blend shape, only for the
 * vertices it moves (compact support), so that the others stay bitwise at
 * the reference. */
typedef struct Blend {
  uint32_t n, cap;
  uint32_t *index;
  float *delta;
} Blend;

typedef struct Syllable {
  double onset, dur; /* seconds of the 30 Hz schedule */
  double amp;        /* jaw opening, 0..1 */
  double shape;      /* -1 spread ("ee") .. +1 rounded ("oo") */
  int stress;
} Syllable;

enum {
  BL_UPPER,
  BL_ROUND,
  BL_SMILE,
  BL_BROW,
  BL_BLINK,
  BL_FLARE,
  BL_COUNT
};

typedef struct Head {
  uint32_t nsyl;
  Syllable syl[HEAD_MAX_SYL];
  double blink[HEAD_BLINKS];
  uint32_t nnod;
  double nod[2];
  /* weighted jaw rotation */
  uint32_t jaw_n;
  uint32_t *jaw_index;
  float *jaw_weight;
  Blend blend[BL_COUNT];
} Head;

/* ---------------------------------------------------------- the object */

struct WfSynth {
  WfPattern pattern;
  double fps;
  WfScene *scene;
  float *reference; /* 3 * num_vertices */
  Head head;
  WfSynthShape shape; /* cloth and sphere */
};

static int blend_init(Blend *b, uint32_t cap)
{
  b->n = 0;
  b->cap = cap;
  b->index = malloc((size_t)cap * sizeof(uint32_t));
  b->delta = malloc((size_t)cap * 3 * sizeof(float));
  return (b->index && b->delta) ? WF_OK : WF_ERR_NOMEM;
}

static void blend_add(Blend *b, uint32_t v, double dx, double dy, double dz)
{
  if (dx == 0.0 && dy == 0.0 && dz == 0.0)
    return;
  /* merge with the previous entry of the same vertex */
  if (b->n && b->index[b->n - 1] == v) {
    float *d = b->delta + 3 * (size_t)(b->n - 1);
    d[0] += (float)dx;
    d[1] += (float)dy;
    d[2] += (float)dz;
    return;
  }
  if (b->n >= b->cap)
    return; /* cannot happen: cap is the vertex count */
  b->index[b->n] = v;
  float *d = b->delta + 3 * (size_t)b->n;
  d[0] = (float)dx;
  d[1] = (float)dy;
  d[2] = (float)dz;
  b->n++;
}

static void jaw_add(Head *h, uint32_t v, double w)
{
  if (w <= 0.0)
    return;
  h->jaw_index[h->jaw_n] = v;
  h->jaw_weight[h->jaw_n] = (float)w;
  h->jaw_n++;
}

/* Jaw weight of a skin vertex of ring i at azimuth ph. Below the slit the
 * chin follows fully (less at the corners, where the lips stretch); above
 * it only the cheeks beside the corners are pulled a little. */
static double skin_jaw_weight(int i, double ph)
{
  const double a = fabs(ph);
  const double reach = fall(a / JAW_REACH);
  if (i > MOUTH_RING) {
    static const double ring_w[] = {1.0, 1.0, 1.0, 0.5, 0.15}; /* rings 14..18 */
    const double corner = 1.0 - 0.4 * smoothstep(0.3 * MOUTH_HALF, MOUTH_HALF, a);
    return reach * ring_w[i - MOUTH_RING - 1] * corner;
  }
  static const double cheek_w[] = {0.08, 0.2, 0.4}; /* rings 11..13 */
  if (i < MOUTH_RING - 2)
    return 0.0;
  return reach * cheek_w[i - (MOUTH_RING - 2)] * smoothstep(MOUTH_HALF, MOUTH_HALF + 0.4, a);
}

/* Weight of the lip-area blend shapes for skin ring i at azimuth ph. */
static double skin_upper_weight(int i, double ph)
{
  static const double w[] = {0.2, 0.5, 1.0}; /* rings 11..13 */
  if (i < MOUTH_RING - 2 || i > MOUTH_RING)
    return 0.0;
  return w[i - (MOUTH_RING - 2)] * fall(ph / 0.9);
}

static double skin_round_weight(int i, double ph)
{
  static const double w[] = {0.4, 1.0, 1.0, 0.4}; /* rings 12..15 */
  if (i < MOUTH_RING - 1 || i > MOUTH_RING + 2)
    return 0.0;
  return w[i - (MOUTH_RING - 1)] * fall(ph / 1.0);
}

static double dist3(const double a[3], const double b[3])
{
  const double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
  return sqrt(x * x + y * y + z * z);
}

/* The schedule, a pure function of the seed: syllable onsets on the slot
 * grid (never varied by the seed), amplitude, shape, stress, duration of
 * one or two slots; blinks; nods on stressed syllables. */
static void head_schedule(Head *h, uint32_t seed)
{
  uint64_t rs = 0x5eed0fa11ce5ull ^ ((uint64_t)seed << 17) ^ seed;
  h->nsyl = 0;
  uint32_t n = 1;
  while (n <= HEAD_LAST_SLOT && h->nsyl < HEAD_MAX_SYL) {
    Syllable *s = &h->syl[h->nsyl++];
    uint32_t slots = (wf_splitmix64_unit(&rs) < 0.25) ? 2u : 1u;
    if (n + slots > HEAD_LAST_SLOT + 1u)
      slots = 1;
    s->onset = n * WF_SYNTH_SYLLABLE_INTERVAL;
    s->dur = slots * WF_SYNTH_SYLLABLE_INTERVAL;
    s->amp = 0.45 + 0.55 * wf_splitmix64_unit(&rs);
    s->shape = 2.0 * wf_splitmix64_unit(&rs) - 1.0;
    s->stress = wf_splitmix64_unit(&rs) < 0.3;
    if (s->stress && s->amp < 0.8)
      s->amp = 0.8 + 0.2 * wf_splitmix64_unit(&rs);
    n += slots;
  }
  /* at least one stressed syllable: the strongest */
  uint32_t best = 0, stressed = 0;
  for (uint32_t k = 0; k < h->nsyl; k++) {
    stressed += (uint32_t)h->syl[k].stress;
    if (h->syl[k].amp > h->syl[best].amp)
      best = k;
  }
  if (!stressed)
    h->syl[best].stress = 1;
  /* nods on the first stressed syllable and on the last one at least 1.5 s
   * later */
  h->nnod = 0;
  for (uint32_t k = 0; k < h->nsyl; k++) {
    if (!h->syl[k].stress)
      continue;
    if (h->nnod == 0) {
      h->nod[h->nnod++] = h->syl[k].onset;
    } else if (h->syl[k].onset >= h->nod[0] + 1.5) {
      h->nod[1] = h->syl[k].onset;
      h->nnod = 2;
    }
  }
  static const double blink_base[HEAD_BLINKS] = {1.2, 3.0, 4.7};
  for (uint32_t k = 0; k < HEAD_BLINKS; k++)
    h->blink[k] = blink_base[k] + 0.6 * wf_splitmix64_unit(&rs) - 0.3;
}

/* Envelopes at schedule time t (seconds, 0..T0). */
typedef struct Envelopes {
  double open, round, brow, blink, flare, smile, nod;
} Envelopes;

static void head_envelopes(const Head *h, double t, Envelopes *e)
{
  memset(e, 0, sizeof *e);
  for (uint32_t k = 0; k < h->nsyl; k++) {
    const Syllable *s = &h->syl[k];
    const double o = rcos(t, s->onset, s->dur);
    e->open += s->amp * o;
    e->round += s->amp * s->shape * o;
    if (s->stress)
      e->brow += rcos(t, s->onset - 0.1, s->dur + 0.3);
  }
  for (uint32_t k = 0; k < HEAD_BLINKS; k++)
    e->blink += rcos(t, h->blink[k], HEAD_BLINK_DUR);
  for (uint32_t k = 0; k < h->nnod; k++)
    e->nod += rcos(t, h->nod[k], HEAD_NOD_DUR);
  if (t > HEAD_SMILE_START)
    e->smile = t >= HEAD_SMILE_START + HEAD_SMILE_RISE
                   ? 1.0
                   : 0.5 * (1.0 - cos(M_PI * (t - HEAD_SMILE_START) / HEAD_SMILE_RISE));
  e->flare = 0.6 * e->brow + 0.8 * rcos(t, 5.5, 0.7);
}

/* Vertex counts of the nodes, in node order. */
#define SKIN_NV (2 + HEAD_RINGS * HEAD_SEGS)
#define LIP_PTS 12
#define TEETH_COLS 16
#define EYE_PTS 10
#define LASH_PTS 8
#define BROW_PTS 8
#define NOSTRIL_PTS 10

static int build_head(WfSynth *s)
{
  Head *h = &s->head;
  const uint32_t total = SKIN_NV + 4 * 2 * TEETH_COLS + 2 * 3 * LIP_PTS + 2 * 2 * EYE_PTS +
                         2 * 2 * LASH_PTS + 2 * 2 * BROW_PTS + 2 * 2 * NOSTRIL_PTS;
  int rc = WF_OK;
  h->jaw_index = malloc(total * sizeof(uint32_t));
  h->jaw_weight = malloc(total * sizeof(float));
  if (!h->jaw_index || !h->jaw_weight)
    return WF_ERR_NOMEM;
  for (int b = 0; b < BL_COUNT; b++)
    if ((rc = blend_init(&h->blend[b], total)) != WF_OK)
      return rc;
  Blend *bu = &h->blend[BL_UPPER], *br = &h->blend[BL_ROUND], *bs = &h->blend[BL_SMILE],
        *bb = &h->blend[BL_BROW], *bk = &h->blend[BL_BLINK], *bf = &h->blend[BL_FLARE];

  /* Feature anchors on the surface. */
  double corner[2][3], eye[2][3], brow[2][3], nostril[2][3];
  for (int side = 0; side < 2; side++) {
    const double sg = side ? 1.0 : -1.0;
    head_point(MOUTH_THETA, sg * MOUTH_HALF, corner[side]);
    head_point(EYE_THETA, sg * EYE_PHI, eye[side]);
    head_point(BROW_THETA, sg * EYE_PHI, brow[side]);
    head_point(NOSTRIL_THETA, sg * NOSTRIL_PHI, nostril[side]);
  }

  Mesh m;
  uint32_t base = 0;
  double p[3], nrm[3], down[3];

  /* ---- Skin */
  if ((rc = wf_synth_mesh_init(&m, SKIN_NV, 2 * HEAD_SEGS + HEAD_RINGS * HEAD_SEGS,
                               4 * (2 * HEAD_SEGS + HEAD_RINGS * HEAD_SEGS))) != WF_OK)
    goto out;
  head_point(0.0, 0.0, p);
  const uint32_t top = wf_synth_mesh_vertex(&m, p);
  for (int i = 1; i <= HEAD_RINGS; i++) {
    for (int j = 0; j < HEAD_SEGS; j++) {
      const double ph = seg_phi(j);
      head_point(skin_theta(i, ph), ph, p);
      const uint32_t v = base + wf_synth_mesh_vertex(&m, p);
      jaw_add(h, v, skin_jaw_weight(i, ph));
      const double wu = skin_upper_weight(i, ph);
      blend_add(bu, v, 0.0, 0.022 * wu, 0.004 * wu);
      const double wr = skin_round_weight(i, ph);
      blend_add(br, v, -0.10 * p[0] * wr, 0.0, 0.03 * wr);
      for (int side = 0; side < 2; side++) {
        const double sg = side ? 1.0 : -1.0;
        const double ws = fall(dist3(p, corner[side]) / 0.45);
        blend_add(bs, v, 0.03 * sg * ws, 0.035 * ws, 0.01 * ws);
        const double wb = fall(dist3(p, brow[side]) / 0.45);
        blend_add(bb, v, 0.0, 0.035 * wb, 0.0);
        const double we = (i < MOUTH_RING) ? fall(dist3(p, eye[side]) / 0.2) : 0.0;
        blend_add(bk, v, 0.0, -0.012 * we, 0.0);
        const double wf = fall(dist3(p, nostril[side]) / 0.16);
        blend_add(bf, v, 0.008 * sg * wf, 0.0, 0.003 * wf);
      }
    }
  }
  head_point(M_PI, 0.0, p);
  const uint32_t bottom = wf_synth_mesh_vertex(&m, p);
#define SKIN_V(i, j) \
  (1u + (uint32_t)((i)-1) * HEAD_SEGS + (uint32_t)(((j) + HEAD_SEGS) % HEAD_SEGS))
  for (int j = 0; j < HEAD_SEGS; j++)
    wf_synth_tri(&m, top, SKIN_V(1, j + 1), SKIN_V(1, j));
  for (int i = 1; i < HEAD_RINGS; i++) {
    for (int j = 0; j < HEAD_SEGS; j++) {
      const double mid = 0.5 * (seg_phi(j) + seg_phi(j + 1));
      if (i == MOUTH_RING && j + 1 < HEAD_SEGS && fabs(mid) < MOUTH_HALF)
        continue; /* the mouth */
      wf_synth_quad(&m, SKIN_V(i, j), SKIN_V(i, j + 1), SKIN_V(i + 1, j + 1),
                    SKIN_V(i + 1, j));
    }
  }
  for (int j = 0; j < HEAD_SEGS; j++)
    wf_synth_tri(&m, bottom, SKIN_V(HEAD_RINGS, j), SKIN_V(HEAD_RINGS, j + 1));
#undef SKIN_V
  if ((rc = wf_synth_mesh_commit(s->scene, "Skin", &m)) != WF_OK)
    goto out;
  base += m.nv;
  wf_synth_mesh_clear(&m);

  /* ---- Teeth: an upper and a lower row, each a closed box strip
   * (front-top, front-bottom, back-bottom, back-top) along an arc behind
   * the lips; the lower row rides on the jaw. */
  if ((rc = wf_synth_mesh_init(&m, 8 * TEETH_COLS, 2 * (4 * TEETH_COLS),
                               8 * 4 * TEETH_COLS)) != WF_OK)
    goto out;
  for (int row = 0; row < 2; row++) {
    const double sy = row ? -1.0 : 1.0;
    const uint32_t first = m.nv;
    for (int k = 0; k < TEETH_COLS; k++) {
      const double ph = -0.30 + 0.60 * k / (TEETH_COLS - 1);
      head_frame(MOUTH_THETA + sy * -MOUTH_GAP, ph, p, nrm, down);
      double q[3], v[3];
      for (int c = 0; c < 3; c++)
        q[c] = p[c] - 0.05 * nrm[c];
      const double height[4] = {0.042, 0.004, 0.004, 0.042};
      const double depth[4] = {0.0, 0.0, 0.035, 0.035};
      for (int c = 0; c < 4; c++) {
        v[0] = q[0] - depth[c] * nrm[0];
        v[1] = q[1] + sy * height[c];
        v[2] = q[2] - depth[c] * nrm[2];
        const uint32_t idx = base + wf_synth_mesh_vertex(&m, v);
        if (row)
          jaw_add(h, idx, 1.0);
      }
    }
    for (uint32_t k = 0; k + 1 < TEETH_COLS; k++)
      for (uint32_t c = 0; c < 4; c++)
        wf_synth_quad(&m, first + 4 * k + c, first + 4 * (k + 1) + c,
                      first + 4 * (k + 1) + (c + 1) % 4, first + 4 * k + (c + 1) % 4);
    wf_synth_quad(&m, first + 0, first + 1, first + 2, first + 3);
    const uint32_t last = first + 4 * (TEETH_COLS - 1);
    wf_synth_quad(&m, last + 3, last + 2, last + 1, last + 0);
  }
  if ((rc = wf_synth_mesh_commit(s->scene, "Teeth", &m)) != WF_OK)
    goto out;
  base += m.nv;
  wf_synth_mesh_clear(&m);

  /* ---- UpperLip, LowerLip: triangular tubes along the slit edges,
   * thickest in the middle. */
  for (int lip = 0; lip < 2; lip++) {
    const double sy = lip ? 1.0 : -1.0; /* +: towards the chin */
    if ((rc = wf_synth_mesh_init(&m, 3 * LIP_PTS, 3 * LIP_PTS, 4 * 3 * LIP_PTS)) != WF_OK)
      goto out;
    for (int k = 0; k < LIP_PTS; k++) {
      const double ph = -MOUTH_HALF + 2.0 * MOUTH_HALF * k / (LIP_PTS - 1);
      const double th = MOUTH_THETA + sy * MOUTH_GAP;
      head_frame(th, ph, p, nrm, down);
      const double thick = 0.45 + 0.55 * cos(0.5 * M_PI * ph / MOUTH_HALF);
      const double off_n[3] = {0.012, 0.03 * thick, -0.01};
      const double off_t[3] = {0.0, 0.035 * thick, 0.015 * thick};
      const double corner_w = (ph / MOUTH_HALF) * (ph / MOUTH_HALF);
      const double sg = ph < 0.0 ? -1.0 : 1.0;
      /* the lower lip follows the chin's weight at its azimuth */
      const double jw = lip ? skin_jaw_weight(MOUTH_RING + 1, ph) : 0.0;
      for (int c = 0; c < 3; c++) {
        double v[3];
        for (int a = 0; a < 3; a++)
          v[a] = p[a] + off_n[c] * nrm[a] + sy * off_t[c] * down[a];
        const uint32_t idx = base + wf_synth_mesh_vertex(&m, v);
        jaw_add(h, idx, jw);
        if (!lip) {
          const double wu = fall(ph / 0.9);
          blend_add(bu, idx, 0.0, 0.022 * wu, 0.004 * wu);
        }
        blend_add(br, idx, -0.12 * v[0], 0.0, 0.035);
        blend_add(bs, idx, 0.035 * sg * corner_w, 0.04 * corner_w, -0.008 * corner_w);
      }
    }
    for (uint32_t k = 0; k + 1 < LIP_PTS; k++)
      for (uint32_t c = 0; c < 3; c++)
        wf_synth_quad(&m, 3 * k + c, 3 * (k + 1) + c, 3 * (k + 1) + (c + 1) % 3,
                      3 * k + (c + 1) % 3);
    if ((rc = wf_synth_mesh_commit(s->scene, lip ? "LowerLip" : "UpperLip", &m)) != WF_OK)
      goto out;
    base += m.nv;
    wf_synth_mesh_clear(&m);
  }

  /* ---- EyeCorner: an almond outline strip (inner and outer loop) round
   * each eye; the upper arc is the lid line and closes in a blink. */
  if ((rc = wf_synth_mesh_init(&m, 4 * EYE_PTS, 2 * EYE_PTS, 8 * EYE_PTS)) != WF_OK)
    goto out;
  for (int side = 0; side < 2; side++) {
    const double sg = side ? 1.0 : -1.0;
    const uint32_t first = m.nv;
    for (int loop = 0; loop < 2; loop++) {
      const double grow = loop ? 1.25 : 1.0;
      for (int k = 0; k < EYE_PTS; k++) {
        const double a = 2.0 * M_PI * k / EYE_PTS;
        const double sa = sin(a);
        const double ph = sg * EYE_PHI + grow * 0.17 * cos(a);
        const double hgt = grow * 0.05 * pow(fabs(sa), 0.8);
        const double th = EYE_THETA - (sa > 0 ? hgt : -hgt);
        head_frame(th, ph, p, nrm, down);
        double v[3];
        for (int c = 0; c < 3; c++)
          v[c] = p[c] + 0.012 * nrm[c];
        const uint32_t idx = base + wf_synth_mesh_vertex(&m, v);
        if (sa > 1e-9) {
          /* lid closes down to just above the lower lid line */
          double pc[3];
          head_point(EYE_THETA + 0.8 * hgt, ph, pc);
          blend_add(bk, idx, pc[0] - p[0], pc[1] - p[1], pc[2] - p[2]);
          blend_add(bb, idx, 0.0, 0.008 * sa, 0.0);
        }
      }
    }
    for (uint32_t k = 0; k < EYE_PTS; k++)
      wf_synth_quad(&m, first + k, first + (k + 1) % EYE_PTS,
                    first + EYE_PTS + (k + 1) % EYE_PTS, first + EYE_PTS + k);
  }
  if ((rc = wf_synth_mesh_commit(s->scene, "EyeCorner", &m)) != WF_OK)
    goto out;
  base += m.nv;
  wf_synth_mesh_clear(&m);

  /* ---- EyeLash: a strip on each upper lid, base on the lid, tips up and
   * forward; in a blink the base follows the lid and the tips fold down. */
  if ((rc = wf_synth_mesh_init(&m, 4 * LASH_PTS, 2 * LASH_PTS, 8 * LASH_PTS)) != WF_OK)
    goto out;
  for (int side = 0; side < 2; side++) {
    const double sg = side ? 1.0 : -1.0;
    const uint32_t first = m.nv;
    for (int k = 0; k < LASH_PTS; k++) {
      const double a = M_PI * (k + 0.5) / LASH_PTS;
      const double sa = sin(a);
      const double ph = sg * EYE_PHI + 0.17 * cos(a);
      const double hgt = 0.05 * pow(sa, 0.8);
      head_frame(EYE_THETA - hgt, ph, p, nrm, down);
      double pc[3];
      head_point(EYE_THETA + 0.8 * hgt, ph, pc);
      const double len = 0.03 * (0.5 + 0.5 * sa);
      for (int tip = 0; tip < 2; tip++) {
        double v[3];
        for (int c = 0; c < 3; c++)
          v[c] = p[c] + 0.014 * nrm[c] + tip * len * (0.6 * nrm[c] - 0.8 * down[c]);
        const uint32_t idx = base + wf_synth_mesh_vertex(&m, v);
        /* closed: base at pc, tip folded down */
        double d[3];
        for (int c = 0; c < 3; c++)
          d[c] = (pc[c] - p[c]) + tip * len * (1.6 * down[c]);
        blend_add(bk, idx, d[0], d[1], d[2]);
        blend_add(bb, idx, 0.0, 0.008 * sa, 0.0);
      }
    }
    for (uint32_t k = 0; k + 1 < LASH_PTS; k++)
      wf_synth_quad(&m, first + 2 * k, first + 2 * (k + 1), first + 2 * (k + 1) + 1,
                    first + 2 * k + 1);
  }
  if ((rc = wf_synth_mesh_commit(s->scene, "EyeLash", &m)) != WF_OK)
    goto out;
  base += m.nv;
  wf_synth_mesh_clear(&m);

  /* ---- EyeBrow: an arched strip above each eye; lifts with stress. */
  if ((rc = wf_synth_mesh_init(&m, 4 * BROW_PTS, 2 * BROW_PTS, 8 * BROW_PTS)) != WF_OK)
    goto out;
  for (int side = 0; side < 2; side++) {
    const double sg = side ? 1.0 : -1.0;
    const uint32_t first = m.nv;
    for (int k = 0; k < BROW_PTS; k++) {
      const double u = (double)k / (BROW_PTS - 1) * 2.0 - 1.0; /* -1..1 */
      const double ph = sg * (EYE_PHI + 0.22 * u);
      const double arch = 0.025 * (1.0 - u * u);
      for (int row = 0; row < 2; row++) {
        head_frame(BROW_THETA - arch - row * 0.03 * (1.0 - 0.4 * u * u), ph, p, nrm, down);
        double v[3];
        for (int c = 0; c < 3; c++)
          v[c] = p[c] + 0.012 * nrm[c];
        const uint32_t idx = base + wf_synth_mesh_vertex(&m, v);
        const double lift = 0.7 + 0.3 * (1.0 - u * u);
        blend_add(bb, idx, 0.0, 0.05 * lift, 0.006);
      }
    }
    for (uint32_t k = 0; k + 1 < BROW_PTS; k++)
      wf_synth_quad(&m, first + 2 * k, first + 2 * (k + 1), first + 2 * (k + 1) + 1,
                    first + 2 * k + 1);
  }
  if ((rc = wf_synth_mesh_commit(s->scene, "EyeBrow", &m)) != WF_OK)
    goto out;
  base += m.nv;
  wf_synth_mesh_clear(&m);

  /* ---- Nostril: a small funnel (outer rim, inner ring) under the nose;
   * flares with stress and breath. */
  if ((rc = wf_synth_mesh_init(&m, 4 * NOSTRIL_PTS, 2 * NOSTRIL_PTS, 8 * NOSTRIL_PTS)) !=
      WF_OK)
    goto out;
  for (int side = 0; side < 2; side++) {
    const uint32_t first = m.nv;
    const double *c0 = nostril[side];
    for (int ring = 0; ring < 2; ring++) {
      const double rad = ring ? 0.02 : 0.035;
      for (int k = 0; k < NOSTRIL_PTS; k++) {
        const double a = 2.0 * M_PI * k / NOSTRIL_PTS;
        const double ca = cos(a), sa = sin(a);
        const double v[3] = {c0[0] + rad * ca, c0[1] + 0.012 * ring - 0.005,
                             c0[2] + 0.03 + 0.6 * rad * sa};
        const uint32_t idx = base + wf_synth_mesh_vertex(&m, v);
        const double fl = ring ? 0.006 : 0.011;
        blend_add(bf, idx, fl * ca, 0.0, 0.6 * fl * sa);
      }
    }
    for (uint32_t k = 0; k < NOSTRIL_PTS; k++)
      wf_synth_quad(&m, first + k, first + (k + 1) % NOSTRIL_PTS,
                    first + NOSTRIL_PTS + (k + 1) % NOSTRIL_PTS, first + NOSTRIL_PTS + k);
  }
  if ((rc = wf_synth_mesh_commit(s->scene, "Nostril", &m)) != WF_OK)
    goto out;
  base += m.nv;

out:
  wf_synth_mesh_clear(&m);
  if (rc == WF_OK && base != total)
    rc = WF_ERR_BAD_ARG; /* the counts above are out of step with the code */
  return rc;
}

/* Schedule time (seconds, 0..T0) of frame k: time k/fps folded into the
 * back-and-forth extension. When a period holds a whole number of frames
 * the folding is done on integers, so that mirrored frames are bitwise
 * equal. */
static double head_time(const WfSynth *s, uint64_t k)
{
  const double per = s->fps * HEAD_PERIOD;
  const double nper = floor(per + 0.5);
  if (nper >= 2.0 && fabs(per - nper) < 1e-9 * per) {
    const uint64_t n = (uint64_t)nper;
    uint64_t r = k % n;
    if (2 * r > n)
      r = n - r;
    return (double)r / s->fps;
  }
  double t = fmod((double)k / s->fps, HEAD_PERIOD);
  if (t > HEAD_T0)
    t = HEAD_PERIOD - t;
  return t;
}

static void head_frame_at(const WfSynth *s, double t, float *f)
{
  const Head *h = &s->head;
  Envelopes e;
  head_envelopes(h, t, &e);
  const double amp[BL_COUNT] = {e.open, e.round, e.smile, e.brow, e.blink, e.flare};
  if (e.open > 0.0) {
    const double angle = JAW_MAX * e.open;
    for (uint32_t k = 0; k < h->jaw_n; k++)
      rotate_x(jaw_pivot, angle * h->jaw_weight[k], f + 3 * (size_t)h->jaw_index[k]);
  }
  for (int b = 0; b < BL_COUNT; b++) {
    if (amp[b] == 0.0)
      continue;
    const Blend *bl = &h->blend[b];
    const float a = (float)amp[b];
    for (uint32_t k = 0; k < bl->n; k++) {
      float *p = f + 3 * (size_t)bl->index[k];
      const float *d = bl->delta + 3 * (size_t)k;
      p[0] += a * d[0];
      p[1] += a * d[1];
      p[2] += a * d[2];
    }
  }
  if (e.nod > 0.0) {
    const double angle = NOD_MAX * e.nod;
    const uint32_t nv = s->scene->num_vertices;
    for (uint32_t v = 0; v < nv; v++)
      rotate_x(nod_pivot, angle, f + 3 * (size_t)v);
  }
}

/* ------------------------------------------------------------- the API */

void wf_synth_free(WfSynth *s)
{
  if (!s)
    return;
  free(s->head.jaw_index);
  free(s->head.jaw_weight);
  for (int b = 0; b < BL_COUNT; b++) {
    free(s->head.blend[b].index);
    free(s->head.blend[b].delta);
  }
  free(s->shape.tab);
  free(s->reference);
  wf_scene_free(s->scene);
  free(s);
}

WfSynth *wf_synth_new(WfPattern pattern, uint32_t size, uint32_t seed, double fps, int *status)
{
  int rc = WF_OK;
  WfSynth *s = NULL;
  if ((pattern != WF_PATTERN_TALKING_HEAD && pattern != WF_PATTERN_CLOTH &&
       pattern != WF_PATTERN_SPHERE) ||
      !isfinite(fps) || fps <= 0.0 || fps > 1e6 || size > WF_MAX_VERTICES) {
    rc = WF_ERR_BAD_ARG;
    goto fail;
  }
  s = calloc(1, sizeof *s);
  if (!s || !(s->scene = wf_scene_new())) {
    rc = WF_ERR_NOMEM;
    goto fail;
  }
  s->pattern = pattern;
  s->fps = fps;
  uint64_t rs = 0xc0ffee ^ ((uint64_t)seed << 32) ^ seed;
  switch (pattern) {
  case WF_PATTERN_TALKING_HEAD:
    head_schedule(&s->head, seed);
    rc = build_head(s);
    break;
  case WF_PATTERN_CLOTH:
    rc = wf_synth_build_cloth(s->scene, &s->shape, size ? size : WF_SYNTH_CLOTH_DEFAULT, &rs);
    break;
  case WF_PATTERN_SPHERE:
    rc =
        wf_synth_build_sphere(s->scene, &s->shape, size ? size : WF_SYNTH_SPHERE_DEFAULT, &rs);
    break;
  }
  if (rc != WF_OK)
    goto fail;
  s->reference = malloc(3 * (size_t)s->scene->num_vertices * sizeof(float));
  if (!s->reference) {
    rc = WF_ERR_NOMEM;
    goto fail;
  }
  wf_scene_reference_frame(s->scene, s->reference);
  if (status)
    *status = WF_OK;
  return s;

fail:
  wf_synth_free(s);
  if (status)
    *status = rc;
  return NULL;
}

const WfScene *wf_synth_scene(const WfSynth *s)
{
  return s ? s->scene : NULL;
}

void wf_synth_frame(const WfSynth *s, uint64_t k, float *frame)
{
  if (!s || !frame)
    return;
  memcpy(frame, s->reference, 3 * (size_t)s->scene->num_vertices * sizeof(float));
  switch (s->pattern) {
  case WF_PATTERN_TALKING_HEAD:
    head_frame_at(s, head_time(s, k), frame);
    break;
  case WF_PATTERN_CLOTH:
    wf_synth_cloth_frame(&s->shape, (double)k / s->fps, frame);
    break;
  case WF_PATTERN_SPHERE:
    wf_synth_sphere_frame(&s->shape, (double)k / s->fps, frame);
    break;
  }
}

uint32_t wf_synth_mouth_openings(const WfSynth *s, double duration, double *times,
                                 uint32_t max)
{
  if (!s || s->pattern != WF_PATTERN_TALKING_HEAD || !(duration > 0.0))
    return 0;
  if (!times)
    max = 0;
  const Head *h = &s->head;
  const uint32_t per_period = 2 * h->nsyl;
  /* Periods 0 .. full-1 lie wholly before duration; period full is cut. */
  const double full = floor(duration / HEAD_PERIOD);
  double count = 0.0;
  uint32_t written = 0;
  double m = 0.0;
  while (m <= full) {
    if (m < full && written >= max) {
      /* nothing more to list: count the whole periods */
      count += (full - m) * per_period;
      m = full;
      continue;
    }
    const double t0 = m * HEAD_PERIOD;
    /* forward onsets, then the backward ones: a syllable played backwards
     * starts where it ended, mirrored about T0 */
    for (uint32_t k = 0; k < per_period; k++) {
      const int back = k >= h->nsyl;
      const Syllable *sy = &h->syl[back ? per_period - 1 - k : k];
      const double t = back ? t0 + HEAD_PERIOD - sy->onset - sy->dur : t0 + sy->onset;
      if (t >= duration)
        break;
      count += 1.0;
      if (written < max)
        times[written++] = t;
    }
    m += 1.0;
  }
  return count >= (double)UINT32_MAX ? UINT32_MAX : (uint32_t)count;
}
