/*
 * Internal: what the synthetic sources share (synth.c: the talking head
 * and the API; synth_shapes.c: cloth, sphere and the mesh builder). Not
 * part of the public API.
 */
#ifndef WF_SYNTH_INTERNAL_H
#define WF_SYNTH_INTERNAL_H

#include "wireframe.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define WF_SYNTH_CLOTH_DEFAULT 4096u
#define WF_SYNTH_SPHERE_DEFAULT 4096u

/* A node under construction, with fixed capacity. */
typedef struct Mesh {
  uint32_t nv, nf, ni;
  uint32_t cap_v, cap_f, cap_i;
  float *pos;
  uint32_t *start;
  uint32_t *index;
  int overflow;
} Mesh;

int wf_synth_mesh_init(Mesh *m, uint32_t cap_v, uint32_t cap_f, uint32_t cap_i);
void wf_synth_mesh_clear(Mesh *m);
uint32_t wf_synth_mesh_vertex(Mesh *m, const double p[3]);
void wf_synth_mesh_face(Mesh *m, int count, const uint32_t *v);
void wf_synth_quad(Mesh *m, uint32_t a, uint32_t b, uint32_t c, uint32_t d);
void wf_synth_tri(Mesh *m, uint32_t a, uint32_t b, uint32_t c);
/* Adds m as a node of scene; WF_ERR_BAD_ARG when m overflowed. */
int wf_synth_mesh_commit(WfScene *scene, const char *name, Mesh *m);

/* Cloth and sphere: their size and the tables of their motion. */
typedef struct WfSynthShape {
  uint32_t nx, ny; /* cloth columns/rows; sphere segments/rings */
  double *tab;     /* per-column and per-row tables */
  double phase[4];
  double dir; /* cloth: direction of the oblique wave */
} WfSynthShape;

/* Adds the shape's node of about size vertices to scene and fills s (the
 * seed state rs drawn from); frame functions add the motion at time t to
 * f, which holds the reference. */
int wf_synth_build_cloth(WfScene *scene, WfSynthShape *s, uint32_t size, uint64_t *rs);
void wf_synth_cloth_frame(const WfSynthShape *s, double t, float *f);
int wf_synth_build_sphere(WfScene *scene, WfSynthShape *s, uint32_t size, uint64_t *rs);
void wf_synth_sphere_frame(const WfSynthShape *s, double t, float *f);

#endif /* WF_SYNTH_INTERNAL_H */
