/* The cloth and sphere sources of synth.c, and the mesh builder every
 * source uses. */
#include "synth_internal.h"
#include "wf_random.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------ meshes */

int wf_synth_mesh_init(Mesh *m, uint32_t cap_v, uint32_t cap_f, uint32_t cap_i)
{
  memset(m, 0, sizeof *m);
  m->cap_v = cap_v;
  m->cap_f = cap_f;
  m->cap_i = cap_i;
  m->pos = malloc((size_t)cap_v * 3 * sizeof(float));
  m->start = malloc(((size_t)cap_f + 1) * sizeof(uint32_t));
  m->index = malloc((size_t)cap_i * sizeof(uint32_t));
  if (!m->pos || !m->start || !m->index)
    return WF_ERR_NOMEM;
  m->start[0] = 0;
  return WF_OK;
}

void wf_synth_mesh_clear(Mesh *m)
{
  free(m->pos);
  free(m->start);
  free(m->index);
  memset(m, 0, sizeof *m);
}

uint32_t wf_synth_mesh_vertex(Mesh *m, const double p[3])
{
  if (m->nv >= m->cap_v) {
    m->overflow = 1;
    return 0;
  }
  float *d = m->pos + 3 * (size_t)m->nv;
  d[0] = (float)p[0];
  d[1] = (float)p[1];
  d[2] = (float)p[2];
  return m->nv++;
}

void wf_synth_mesh_face(Mesh *m, int count, const uint32_t *v)
{
  if (m->nf >= m->cap_f || m->ni + (uint32_t)count > m->cap_i) {
    m->overflow = 1;
    return;
  }
  for (int k = 0; k < count; k++)
    m->index[m->ni++] = v[k];
  m->start[++m->nf] = m->ni;
}

void wf_synth_quad(Mesh *m, uint32_t a, uint32_t b, uint32_t c, uint32_t d)
{
  const uint32_t v[4] = {a, b, c, d};
  wf_synth_mesh_face(m, 4, v);
}

void wf_synth_tri(Mesh *m, uint32_t a, uint32_t b, uint32_t c)
{
  const uint32_t v[3] = {a, b, c};
  wf_synth_mesh_face(m, 3, v);
}

int wf_synth_mesh_commit(WfScene *scene, const char *name, Mesh *m)
{
  if (m->overflow)
    return WF_ERR_BAD_ARG;
  return wf_scene_add_node(scene, name, m->nv, m->pos, m->nf, m->start, m->index);
}

/* --------------------------------------------------------------- cloth */

int wf_synth_build_cloth(WfScene *scene, WfSynthShape *s, uint32_t size, uint64_t *rs)
{
  uint32_t n = (uint32_t)floor(sqrt((double)size) + 0.5);
  if (n < 2)
    n = 2;
  while ((uint64_t)n * n > WF_MAX_VERTICES)
    n--;
  s->nx = s->ny = n;
  const uint32_t nv = n * n, nf = (n - 1) * (n - 1);
  Mesh m;
  int rc = wf_synth_mesh_init(&m, nv, nf, 4 * nf);
  if (rc == WF_OK) {
    for (uint32_t j = 0; j < n; j++) {
      for (uint32_t i = 0; i < n; i++) {
        const double p[3] = {-1.0 + 2.0 * i / (n - 1), 1.0 - 2.0 * j / (n - 1), 0.0};
        wf_synth_mesh_vertex(&m, p);
      }
    }
    for (uint32_t j = 0; j + 1 < n; j++)
      for (uint32_t i = 0; i + 1 < n; i++)
        wf_synth_quad(&m, j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i);
    rc = wf_synth_mesh_commit(scene, "Cloth", &m);
  }
  wf_synth_mesh_clear(&m);
  if (rc != WF_OK)
    return rc;
  /* Two travelling waves: one along the cloth, one oblique; the seed sets
   * their phases and the oblique direction. */
  for (int k = 0; k < 4; k++)
    s->phase[k] = 2.0 * M_PI * wf_splitmix64_unit(rs);
  s->dir = 0.3 + 0.6 * wf_splitmix64_unit(rs);
  /* Per column: amplitude envelope, sin/cos of the oblique wave's column
   * phase; per row: sin/cos of its row phase. */
  s->tab = malloc((size_t)(3 * n + 2 * n) * sizeof(double));
  if (!s->tab)
    return WF_ERR_NOMEM;
  const double k2 = 2.0 * M_PI * 1.3;
  for (uint32_t i = 0; i < n; i++) {
    const double u = (double)i / (n - 1);
    s->tab[i] = pow(u, 1.3); /* 0 at the pinned edge */
    s->tab[n + i] = sin(k2 * u * cos(s->dir));
    s->tab[2 * n + i] = cos(k2 * u * cos(s->dir));
  }
  for (uint32_t j = 0; j < n; j++) {
    const double v = (double)j / (n - 1);
    s->tab[3 * n + j] = sin(k2 * v * sin(s->dir));
    s->tab[4 * n + j] = cos(k2 * v * sin(s->dir));
  }
  return WF_OK;
}

void wf_synth_cloth_frame(const WfSynthShape *s, double t, float *f)
{
  const uint32_t n = s->nx;
  const double *env = s->tab, *sa = s->tab + n, *ca = s->tab + 2 * n;
  const double *sb = s->tab + 3 * n, *cb = s->tab + 4 * n;
  const double k1 = 2.0 * M_PI * 1.6, w1 = 2.0 * M_PI * 0.9, w2 = 2.0 * M_PI * 0.55;
  const double c2 = w2 * t - s->phase[1];
  const double cc = cos(c2), sc = sin(c2);
  const double wy = 2.0 * M_PI * 0.3 * t + s->phase[2];
  for (uint32_t i = 0; i < n; i++) {
    const double e = env[i];
    if (e == 0.0)
      continue; /* the pinned edge */
    const double u = (double)i / (n - 1);
    const double ph1 = k1 * u - w1 * t + s->phase[0];
    const double wave1 = 0.12 * sin(ph1);
    const double shrink = -0.04 * (1.0 - cos(ph1));
    for (uint32_t j = 0; j < n; j++) {
      /* sin(a_i + b_j - c2) from the tables */
      const double sab = sa[i] * cb[j] + ca[i] * sb[j];
      const double cab = ca[i] * cb[j] - sa[i] * sb[j];
      const double wave2 = 0.05 * (sab * cc - cab * sc);
      float *p = f + 3 * ((size_t)j * n + i);
      p[0] += (float)(e * shrink);
      p[1] += (float)(e * 0.02 * sin(wy + 3.0 * u));
      p[2] += (float)(e * (wave1 + wave2));
    }
  }
}

/* -------------------------------------------------------------- sphere */

int wf_synth_build_sphere(WfScene *scene, WfSynthShape *s, uint32_t size, uint64_t *rs)
{
  double want = size > 2 ? (size - 2) / 2.0 : 0.0;
  uint32_t nr = (uint32_t)floor(sqrt(want) + 0.5);
  if (nr < 2)
    nr = 2;
  while (2ull * nr * nr + 2 > WF_MAX_VERTICES)
    nr--;
  const uint32_t ns = 2 * nr;
  s->nx = ns;
  s->ny = nr;
  const uint32_t nv = nr * ns + 2, nf = 2 * ns + (nr - 1) * ns;
  Mesh m;
  int rc = wf_synth_mesh_init(&m, nv, nf, 4 * nf);
  if (rc == WF_OK) {
    const double top[3] = {0, 1, 0}, bot[3] = {0, -1, 0};
    wf_synth_mesh_vertex(&m, top);
    for (uint32_t i = 1; i <= nr; i++) {
      const double th = M_PI * i / (nr + 1);
      for (uint32_t j = 0; j < ns; j++) {
        const double ph = 2.0 * M_PI * j / ns;
        const double p[3] = {sin(th) * sin(ph), cos(th), sin(th) * cos(ph)};
        wf_synth_mesh_vertex(&m, p);
      }
    }
    wf_synth_mesh_vertex(&m, bot);
#define SV(i, j) (1u + ((i)-1) * ns + ((j) % ns))
    for (uint32_t j = 0; j < ns; j++)
      wf_synth_tri(&m, 0, SV(1, j + 1), SV(1, j));
    for (uint32_t i = 1; i < nr; i++)
      for (uint32_t j = 0; j < ns; j++)
        wf_synth_quad(&m, SV(i, j), SV(i, j + 1), SV(i + 1, j + 1), SV(i + 1, j));
    for (uint32_t j = 0; j < ns; j++)
      wf_synth_tri(&m, nv - 1, SV(nr, j), SV(nr, j + 1));
#undef SV
    rc = wf_synth_mesh_commit(scene, "Sphere", &m);
  }
  wf_synth_mesh_clear(&m);
  if (rc != WF_OK)
    return rc;
  for (int k = 0; k < 4; k++)
    s->phase[k] = 2.0 * M_PI * wf_splitmix64_unit(rs);
  /* per segment: sin/cos of 3 phi; per ring: sin^2 theta, theta */
  s->tab = malloc((size_t)(2 * ns + 2 * nr) * sizeof(double));
  if (!s->tab)
    return WF_ERR_NOMEM;
  for (uint32_t j = 0; j < ns; j++) {
    const double ph = 2.0 * M_PI * j / ns;
    s->tab[j] = sin(3.0 * ph);
    s->tab[ns + j] = cos(3.0 * ph);
  }
  for (uint32_t i = 0; i < nr; i++) {
    const double th = M_PI * (i + 1) / (nr + 1);
    s->tab[2 * ns + i] = sin(th) * sin(th);
    s->tab[2 * ns + nr + i] = th;
  }
  return WF_OK;
}

void wf_synth_sphere_frame(const WfSynthShape *s, double t, float *f)
{
  const uint32_t ns = s->nx, nr = s->ny;
  const double *s3 = s->tab, *c3 = s->tab + ns;
  const double *sin2 = s->tab + 2 * ns, *theta = s->tab + 2 * ns + nr;
  const double pulse = 0.05 * sin(2.0 * M_PI * 0.5 * t + s->phase[0]);
  const double c = 2.0 * M_PI * 0.4 * t + s->phase[1];
  const double cc = cos(c), sc = sin(c);
  const double w2 = 2.0 * M_PI * 0.7 * t + s->phase[2];
  /* poles: only the phi-independent terms */
  const double rp = 1.0 + pulse + 0.02 * sin(-w2);
  const double rq = 1.0 + pulse + 0.02 * sin(4.0 * M_PI - w2);
  f[1] *= (float)rp;
  f[3 * (size_t)(nr * ns + 1) + 1] *= (float)rq;
  for (uint32_t i = 0; i < nr; i++) {
    const double ring = 1.0 + pulse + 0.02 * sin(4.0 * theta[i] - w2);
    const double amp = 0.035 * sin2[i];
    float *p = f + 3 * (1 + (size_t)i * ns);
    for (uint32_t j = 0; j < ns; j++, p += 3) {
      /* a wave travelling round the equator: sin(3 phi - c) */
      const double r = ring + amp * (s3[j] * cc - c3[j] * sc);
      p[0] *= (float)r;
      p[1] *= (float)r;
      p[2] *= (float)r;
    }
  }
}
