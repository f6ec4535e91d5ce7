/* Scene (node table) and its model serialisation: FORMAT.md "Model". */
#include "wireframe.h"
#include "rangecoder.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MODEL_MAGIC0 'W'
#define MODEL_MAGIC1 'F'
#define MODEL_MAGIC2 'M'
#define MODEL_VERSION_1 1u /* parsed, no longer written */
#define MODEL_VERSION 2u   /* written by wf_scene_serialize */
#define MODEL_FLAG_TRIANGLES 0x01u
/* Smallest possible node record: name length, vertex count, face count,
 * flags. Used to bound the node count by the bytes left before allocating. */
#define MODEL_MIN_NODE_BYTES 4u

/* ------------------------------------------------------------ CRC-32 */

/* Reflected polynomial 0xEDB88320, four bits at a time: a 16-entry table
 * keeps the code short and is fast enough for models. */
static const uint32_t crc_nibble[16] = {
    0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u,
    0x4DB26158u, 0x5005713Cu, 0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
    0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu,
};

uint32_t wf_crc32(uint32_t crc, const uint8_t *data, size_t size)
{
  if (!data)
    return crc;
  crc = ~crc;
  for (size_t i = 0; i < size; i++) {
    crc ^= data[i];
    crc = (crc >> 4) ^ crc_nibble[crc & 15u];
    crc = (crc >> 4) ^ crc_nibble[crc & 15u];
  }
  return ~crc;
}

/* ------------------------------------------------------------ scene */

WfScene *wf_scene_new(void)
{
  return calloc(1, sizeof(WfScene));
}

static void node_clear(WfNode *n)
{
  free(n->positions);
  free(n->face_start);
  free(n->face_index);
  memset(n, 0, sizeof(*n));
}

void wf_scene_free(WfScene *scene)
{
  if (!scene)
    return;
  for (uint32_t i = 0; i < scene->num_nodes; i++)
    node_clear(&scene->nodes[i]);
  free(scene->nodes);
  free(scene);
}

static int all_finite(const float *p, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (!isfinite(p[i]))
      return 0;
  return 1;
}

static int reserve_node(WfScene *scene)
{
  if (scene->num_nodes < scene->capacity)
    return WF_OK;
  uint32_t cap = scene->capacity ? scene->capacity * 2u : 4u;
  if (cap > WF_MAX_NODES)
    cap = WF_MAX_NODES;
  WfNode *nodes = realloc(scene->nodes, (size_t)cap * sizeof(WfNode));
  if (!nodes)
    return WF_ERR_NOMEM;
  scene->nodes = nodes;
  scene->capacity = cap;
  return WF_OK;
}

static uint32_t scene_face_indices(const WfScene *scene)
{
  uint32_t total = 0;
  for (uint32_t i = 0; i < scene->num_nodes; i++)
    total += scene->nodes[i].face_start[scene->nodes[i].num_faces];
  return total;
}

int wf_scene_add_node(WfScene *scene, const char *name, uint32_t num_vertices,
                      const float *positions, uint32_t num_faces, const uint32_t *face_start,
                      const uint32_t *face_index)
{
  if (!scene || scene->num_nodes >= WF_MAX_NODES)
    return WF_ERR_BAD_ARG;
  if (num_vertices > WF_MAX_VERTICES - scene->num_vertices)
    return WF_ERR_BAD_ARG;
  if (num_vertices && !positions)
    return WF_ERR_BAD_ARG;
  if (num_faces && !face_index)
    return WF_ERR_BAD_ARG;
  if (num_faces > WF_MAX_FACE_INDICES / 3u)
    return WF_ERR_BAD_ARG;

  uint32_t total;
  if (face_start) {
    if (face_start[0] != 0)
      return WF_ERR_BAD_ARG;
    for (uint32_t f = 0; f < num_faces; f++)
      if (face_start[f + 1] < face_start[f] || face_start[f + 1] - face_start[f] < 3u)
        return WF_ERR_BAD_ARG;
    total = face_start[num_faces];
  } else {
    total = 3u * num_faces;
  }
  if (total > WF_MAX_FACE_INDICES - scene_face_indices(scene))
    return WF_ERR_BAD_ARG;
  for (uint32_t i = 0; i < total; i++)
    if (face_index[i] >= num_vertices)
      return WF_ERR_BAD_ARG;
  if (num_vertices && !all_finite(positions, 3u * (size_t)num_vertices))
    return WF_ERR_BAD_ARG;

  int rc = reserve_node(scene);
  if (rc)
    return rc;

  WfNode node;
  memset(&node, 0, sizeof(node));
  if (name) {
    size_t len = strnlen(name, WF_NAME_MAX - 1u);
    memcpy(node.name, name, len);
  } else {
    snprintf(node.name, sizeof(node.name), "node%u", (unsigned)scene->num_nodes);
  }
  node.num_vertices = num_vertices;
  node.num_faces = num_faces;
  node.positions = malloc((num_vertices ? 3u * (size_t)num_vertices : 1u) * sizeof(float));
  node.face_start = malloc(((size_t)num_faces + 1u) * sizeof(uint32_t));
  node.face_index = malloc((total ? (size_t)total : 1u) * sizeof(uint32_t));
  if (!node.positions || !node.face_start || !node.face_index) {
    node_clear(&node);
    return WF_ERR_NOMEM;
  }
  if (num_vertices)
    memcpy(node.positions, positions, 3u * (size_t)num_vertices * sizeof(float));
  if (face_start) {
    memcpy(node.face_start, face_start, ((size_t)num_faces + 1u) * sizeof(uint32_t));
  } else {
    for (uint32_t f = 0; f <= num_faces; f++)
      node.face_start[f] = 3u * f;
  }
  if (total)
    memcpy(node.face_index, face_index, (size_t)total * sizeof(uint32_t));

  scene->nodes[scene->num_nodes++] = node;
  scene->num_vertices += num_vertices;
  return WF_OK;
}

uint32_t wf_scene_node_offset(const WfScene *scene, uint32_t node)
{
  if (!scene)
    return 0;
  uint32_t off = 0;
  for (uint32_t i = 0; i < node && i < scene->num_nodes; i++)
    off += scene->nodes[i].num_vertices;
  return off;
}

void wf_scene_reference_frame(const WfScene *scene, float *frame)
{
  if (!scene || !frame)
    return;
  size_t off = 0;
  for (uint32_t i = 0; i < scene->num_nodes; i++) {
    const WfNode *n = &scene->nodes[i];
    memcpy(frame + off, n->positions, 3u * (size_t)n->num_vertices * sizeof(float));
    off += 3u * (size_t)n->num_vertices;
  }
}

void wf_scene_bounds(const WfScene *scene, float min[3], float max[3])
{
  int any = 0;
  for (int a = 0; a < 3; a++)
    min[a] = max[a] = 0.0f;
  if (!scene)
    return;
  for (uint32_t i = 0; i < scene->num_nodes; i++) {
    const WfNode *n = &scene->nodes[i];
    for (uint32_t v = 0; v < n->num_vertices; v++) {
      for (int a = 0; a < 3; a++) {
        float x = n->positions[3u * v + (unsigned)a];
        if (!any || x < min[a])
          min[a] = x;
        if (!any || x > max[a])
          max[a] = x;
      }
      any = 1;
    }
  }
}

/* ------------------------------------------------------ serialisation */

/* Header writer for two uses: counting (buf NULL) and writing, so that size
 * and bytes can never disagree. */
typedef struct Sink {
  uint8_t *buf;
  size_t cap;
  size_t pos;
} Sink;

static void sink_put(Sink *s, const void *data, size_t n)
{
  if (s->buf && s->pos + n <= s->cap)
    memcpy(s->buf + s->pos, data, n);
  s->pos += n;
}

static void sink_u8(Sink *s, uint32_t v)
{
  uint8_t b = (uint8_t)v;
  sink_put(s, &b, 1);
}

static void sink_varint(Sink *s, uint32_t v)
{
  uint8_t b[5];
  size_t n = 0;
  do {
    b[n] = (uint8_t)(v & 0x7Fu);
    v >>= 7;
    if (v)
      b[n] |= 0x80u;
    n++;
  } while (v);
  sink_put(s, b, n);
}

static unsigned index_width(uint32_t num_vertices)
{
  if (num_vertices <= 0x100u)
    return 1;
  if (num_vertices <= 0x10000u)
    return 2;
  return 3; /* WF_MAX_VERTICES fits 24 bits */
}

static int node_all_triangles(const WfNode *n)
{
  return n->face_start[n->num_faces] == 3u * n->num_faces;
}

/* ---------------------------------------------- version 2: coded body */

/* Every value of the body is a residual coded with a ResModel: its bit
 * length (0..32) down a 6-level binary tree of adaptive decisions, the two
 * bits under the leading one adaptively (context: the length), the rest as
 * direct bits. At least V2_RES_DECISIONS adaptive decisions per residual. */
#define V2_RES_DECISIONS 6u
#define V2_LEN_LEVELS 6u
#define V2_MAX_LEN 32u
#define V2_MANT_MODELLED 2u

typedef struct ResModel {
  WfBitModel len[1u << V2_LEN_LEVELS];
  WfBitModel mant[V2_MAX_LEN + 1u][3];
} ResModel;

/* Position predictors, also the context of the position residuals. */
enum {
  PRED_PARALLELOGRAM = 0,
  PRED_EDGE = 1,
  PRED_NEIGHBOUR = 2,
  PRED_PREVIOUS = 3,
  PRED_TYPES = 4
};
/* Corner classes of the index coder: first, second, later corners. */
#define V2_CORNER_CLASSES 3u

typedef struct V2Models {
  ResModel pos[PRED_TYPES][3];
  WfBitModel fresh[V2_CORNER_CLASSES];
  ResModel index[V2_CORNER_CLASSES];
  ResModel size;
} V2Models;

typedef struct V2Coder {
  const float *log2; /* wf_rc_log2() */
  V2Models m;
} V2Coder;

/* Decisions the coder can take per byte of body at most, over-estimated:
 * a binary decision shrinks the range by at most 4081/4096 (+ rounding,
 * < 2^-12 of it while range >= 2^24), 0.00494 bits, so a body of n bytes
 * holds fewer than 1619 * n decisions. Checked against the counts a header
 * declares before anything is allocated. */
#define V2_DECISIONS_PER_BYTE 2048u
/* Corners looked at when predicting a vertex: of the vertex, and of its
 * neighbour when looking for the triangle across an edge. Bounds the work
 * per vertex whatever the valence. */
#define V2_PRED_SCAN 8u

static V2Coder *v2_coder_new(void)
{
  V2Coder *c = malloc(sizeof(*c));
  if (!c)
    return NULL;
  c->log2 = wf_rc_log2();
  ResModel *all[PRED_TYPES * 3 + V2_CORNER_CLASSES + 1];
  size_t n = 0;
  for (unsigned t = 0; t < PRED_TYPES; t++)
    for (unsigned a = 0; a < 3; a++)
      all[n++] = &c->m.pos[t][a];
  for (unsigned k = 0; k < V2_CORNER_CLASSES; k++)
    all[n++] = &c->m.index[k];
  all[n++] = &c->m.size;
  for (size_t i = 0; i < n; i++) {
    wf_rc_bit_init(all[i]->len, 1u << V2_LEN_LEVELS);
    wf_rc_bit_init(&all[i]->mant[0][0], (V2_MAX_LEN + 1u) * 3u);
  }
  wf_rc_bit_init(c->m.fresh, V2_CORNER_CLASSES);
  return c;
}

static inline uint32_t zigzag(uint32_t d)
{
  return (d << 1) ^ (0u - (d >> 31));
}

static inline uint32_t unzigzag(uint32_t z)
{
  return (z >> 1) ^ (0u - (z & 1u));
}

/* Float bit pattern <-> an unsigned integer in the floats' numeric order,
 * so that close values have close integers. */
static inline uint32_t float_to_ordered(uint32_t bits)
{
  return (bits & 0x80000000u) ? ~bits : (bits | 0x80000000u);
}

static inline uint32_t ordered_to_float(uint32_t u)
{
  return (u & 0x80000000u) ? (u & 0x7FFFFFFFu) : ~u;
}

static inline void res_encode_body(WfRcEncoder *e, ResModel *m, uint32_t z)
{
  unsigned nb = 0;
  for (uint32_t t = z; t; t >>= 1)
    nb++;
  unsigned node = 1;
  for (int i = (int)V2_LEN_LEVELS - 1; i >= 0; i--) {
    unsigned b = (nb >> (unsigned)i) & 1u;
    wf_rc_enc_bit_fast(e, &m->len[node], b);
    node = 2u * node + b;
  }
  if (nb < 2)
    return;
  unsigned rest = nb - 1u; /* bits under the leading one */
  unsigned modelled = rest < V2_MANT_MODELLED ? rest : V2_MANT_MODELLED;
  unsigned ctx = 0;
  for (unsigned i = 0; i < modelled; i++) {
    rest--;
    unsigned b = (z >> rest) & 1u;
    wf_rc_enc_bit_fast(e, &m->mant[nb][ctx], b);
    ctx = 1u + b;
  }
  if (rest > 24u) {
    rest -= 24u;
    wf_rc_enc_direct_fast(e, (z >> rest) & 0xFFFFFFu, 24u);
  }
  if (rest)
    wf_rc_enc_direct_fast(e, z & ((1u << rest) - 1u), rest);
}

/* The coder state in a local: what the compiler keeps in registers. */
static void res_encode(WfRcEncoder *e, ResModel *m, uint32_t z)
{
  WfRcEncoder r = *e;
  res_encode_body(&r, m, z);
  *e = r;
}

/* 0 and d->error set on a length above 32. */
static inline uint32_t res_decode_body(WfRcDecoder *d, ResModel *m)
{
  unsigned node = 1;
  for (unsigned i = 0; i < V2_LEN_LEVELS; i++)
    node = 2u * node + wf_rc_dec_bit_fast(d, &m->len[node]);
  unsigned nb = node - (1u << V2_LEN_LEVELS);
  if (nb > V2_MAX_LEN) {
    d->error = 1;
    return 0;
  }
  if (nb < 2)
    return nb;
  uint32_t z = 1;
  unsigned rest = nb - 1u;
  unsigned modelled = rest < V2_MANT_MODELLED ? rest : V2_MANT_MODELLED;
  unsigned ctx = 0;
  for (unsigned i = 0; i < modelled; i++) {
    unsigned b = wf_rc_dec_bit_fast(d, &m->mant[nb][ctx]);
    z = (z << 1) | b;
    ctx = 1u + b;
    rest--;
  }
  if (rest > 24u) {
    z = (z << 24) | wf_rc_dec_direct_fast(d, 24u);
    rest -= 24u;
  }
  if (rest)
    z = (z << rest) | wf_rc_dec_direct_fast(d, rest);
  return z;
}

static uint32_t res_decode(WfRcDecoder *d, ResModel *m)
{
  WfRcDecoder r = *d;
  uint32_t z = res_decode_body(&r, m);
  *d = r;
  return z;
}

/* Connectivity of one node as the position predictor walks it: the corners
 * (positions in face_index) of every vertex, in corner order. */
typedef struct Topo {
  uint32_t num_vertices, num_faces;
  const uint32_t *face_start, *face_index;
  int triangles;
  uint32_t *vc_start; /* num_vertices + 1 */
  uint32_t *vc;       /* face_start[num_faces] corners */
} Topo;

static void topo_free(Topo *t)
{
  free(t->vc_start);
  free(t->vc);
  t->vc_start = t->vc = NULL;
}

static int topo_init(Topo *t, uint32_t nv, uint32_t nf, const uint32_t *face_start,
                     const uint32_t *face_index)
{
  uint32_t ni = face_start[nf];
  t->num_vertices = nv;
  t->num_faces = nf;
  t->face_start = face_start;
  t->face_index = face_index;
  t->triangles = ni == 3u * nf;
  t->vc_start = calloc((size_t)nv + 1u, sizeof(uint32_t));
  t->vc = malloc((ni ? (size_t)ni : 1u) * sizeof(uint32_t));
  if (!t->vc_start || !t->vc) {
    topo_free(t);
    return WF_ERR_NOMEM;
  }
  for (uint32_t k = 0; k < ni; k++)
    t->vc_start[face_index[k] + 1u]++;
  for (uint32_t v = 0; v < nv; v++)
    t->vc_start[v + 1u] += t->vc_start[v];
  /* Fill with vc_start[v] as the cursor, then shift back. */
  for (uint32_t k = 0; k < ni; k++)
    t->vc[t->vc_start[face_index[k]]++] = k;
  for (uint32_t v = nv; v > 0; v--)
    t->vc_start[v] = t->vc_start[v - 1u];
  t->vc_start[0] = 0;
  return WF_OK;
}

static uint32_t topo_face_of(const Topo *t, uint32_t corner)
{
  if (t->triangles)
    return corner / 3u;
  uint32_t lo = 0, hi = t->num_faces; /* face_start[lo] <= corner < face_start[hi] */
  while (hi - lo > 1u) {
    uint32_t mid = lo + (hi - lo) / 2u;
    if (t->face_start[mid] <= corner)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

/* The vertices before and after a corner in its face, and in a quad the
 * one opposite (NO_VERTEX otherwise). */
#define NO_VERTEX UINT32_MAX

static void topo_around(const Topo *t, uint32_t corner, uint32_t *face, uint32_t *prev,
                        uint32_t *next, uint32_t *across)
{
  uint32_t f = topo_face_of(t, corner);
  uint32_t fs = t->face_start[f], fe = t->face_start[f + 1u];
  *face = f;
  *prev = t->face_index[corner == fs ? fe - 1u : corner - 1u];
  *next = t->face_index[corner + 1u == fe ? fs : corner + 1u];
  *across = fe - fs == 4u ? t->face_index[fs + (corner - fs + 2u) % 4u] : NO_VERTEX;
}

/* A vertex x < v across edge (a, b) from face f: in another face, next to a
 * with b on its other side. */
static uint32_t topo_opposite(const Topo *t, uint32_t a, uint32_t b, uint32_t f, uint32_t v)
{
  uint32_t s = t->vc_start[a], e = t->vc_start[a + 1u];
  if (e - s > V2_PRED_SCAN)
    e = s + V2_PRED_SCAN;
  for (uint32_t i = s; i < e; i++) {
    uint32_t g, gp, gn, x, unused;
    topo_around(t, t->vc[i], &g, &gp, &gn, &unused);
    if (g == f)
      continue;
    if (gn == b)
      x = gp;
    else if (gp == b)
      x = gn;
    else
      continue;
    if (x < v && x != a && x != b)
      return x;
  }
  return NO_VERTEX;
}

/* The prediction of vertex v (ordered-integer xyz) from vertices < v: the
 * mean of the parallelograms p + n - x of the faces of v whose neighbours p
 * and n of v are known (x: the corner opposite v in a quad, else the
 * vertex across edge p-n in another face), else the middle of such an
 * edge, else a known neighbour, else vertex v - 1 (the origin for vertex
 * 0). Returns the predictor used. */
static unsigned predict_vertex(const Topo *t, const uint32_t *q, uint32_t v, uint32_t pred[3])
{
  uint32_t s = t->vc_start[v], e = t->vc_start[v + 1u];
  uint32_t one = NO_VERTEX, ea = NO_VERTEX, eb = NO_VERTEX;
  int64_t sum[3] = {0, 0, 0};
  int64_t count = 0;
  if (e - s > V2_PRED_SCAN)
    e = s + V2_PRED_SCAN;
  for (uint32_t i = s; i < e; i++) {
    uint32_t f, p, n, x;
    topo_around(t, t->vc[i], &f, &p, &n, &x);
    if (p < v && n < v && p != n) {
      if (x == NO_VERTEX || x >= v || x == p || x == n)
        x = topo_opposite(t, p, n, f, v);
      if (x != NO_VERTEX) {
        for (unsigned a = 0; a < 3; a++)
          sum[a] += (int64_t)q[3u * p + a] + (int64_t)q[3u * n + a] - (int64_t)q[3u * x + a];
        count++;
        continue;
      }
      if (ea == NO_VERTEX) {
        ea = p;
        eb = n;
      }
    } else if (one == NO_VERTEX && (p < v || n < v)) {
      one = p < v ? p : n;
    }
  }
  if (count) {
    /* Sums of at most V2_PRED_SCAN values in (-2^32, 2^33): no overflow. The
     * division truncates towards zero; the result is taken mod 2^32. */
    for (unsigned a = 0; a < 3; a++)
      pred[a] = (uint32_t)(uint64_t)(sum[a] / count);
    return PRED_PARALLELOGRAM;
  }
  if (ea != NO_VERTEX) {
    for (unsigned a = 0; a < 3; a++)
      pred[a] = (uint32_t)(((uint64_t)q[3u * ea + a] + q[3u * eb + a]) >> 1);
    return PRED_EDGE;
  }
  if (one != NO_VERTEX) {
    for (unsigned a = 0; a < 3; a++)
      pred[a] = q[3u * one + a];
    return PRED_NEIGHBOUR;
  }
  for (unsigned a = 0; a < 3; a++)
    pred[a] = v ? q[3u * (v - 1u) + a] : 0x80000000u; /* +0.0f */
  return PRED_PREVIOUS;
}

static inline unsigned corner_class(uint32_t k)
{
  return k < V2_CORNER_CLASSES - 1u ? k : V2_CORNER_CLASSES - 1u;
}

static int encode_node_body(V2Coder *c, WfRcEncoder *e, const WfNode *n)
{
  const uint32_t *fs = n->face_start, *fi = n->face_index;
  /* Face sizes of polygon nodes: 3 + extra, extra against the last face's. */
  if (!node_all_triangles(n)) {
    uint32_t last = 0;
    for (uint32_t f = 0; f < n->num_faces; f++) {
      uint32_t extra = fs[f + 1u] - fs[f] - 3u;
      res_encode(e, &c->m.size, zigzag(extra - last));
      last = extra;
    }
  }
  /* Indices: a fresh vertex (the lowest not used yet) is one decision;
   * others are a residual against the face's previous corner (the first
   * corner: against the previous face's first). */
  uint32_t fresh = 0, first = 0;
  for (uint32_t f = 0; f < n->num_faces; f++) {
    for (uint32_t k = fs[f]; k < fs[f + 1u]; k++) {
      unsigned cls = corner_class(k - fs[f]);
      uint32_t idx = fi[k];
      unsigned is_fresh = idx == fresh;
      wf_rc_enc_bit_fast(e, &c->m.fresh[cls], is_fresh);
      if (is_fresh) {
        fresh++;
        continue;
      }
      uint32_t pred = k > fs[f] ? fi[k - 1u] : first;
      res_encode(e, &c->m.index[cls], zigzag(idx - pred));
    }
    first = fi[fs[f]];
  }
  /* Positions, predicted from the faces. */
  if (!n->num_vertices)
    return WF_OK;
  Topo t;
  uint32_t *q = malloc(3u * (size_t)n->num_vertices * sizeof(uint32_t));
  if (!q || topo_init(&t, n->num_vertices, n->num_faces, fs, fi)) {
    free(q);
    return WF_ERR_NOMEM;
  }
  for (size_t k = 0; k < 3u * (size_t)n->num_vertices; k++) {
    uint32_t b;
    memcpy(&b, &n->positions[k], 4);
    q[k] = float_to_ordered(b);
  }
  for (uint32_t v = 0; v < n->num_vertices; v++) {
    uint32_t pred[3];
    unsigned type = predict_vertex(&t, q, v, pred);
    for (unsigned a = 0; a < 3; a++)
      res_encode(e, &c->m.pos[type][a], zigzag(q[3u * v + a] - pred[a]));
  }
  topo_free(&t);
  free(q);
  return WF_OK;
}

/* Writes (buf non-NULL, cap >= the size) or measures the version 2 model. */
static int encode_model(const WfScene *scene, uint8_t *buf, size_t cap, size_t *size)
{
  Sink s = {buf, cap, 0};
  const uint8_t magic[4] = {MODEL_MAGIC0, MODEL_MAGIC1, MODEL_MAGIC2, MODEL_VERSION};
  sink_put(&s, magic, 4);
  sink_varint(&s, scene->num_nodes);
  for (uint32_t i = 0; i < scene->num_nodes; i++) {
    const WfNode *n = &scene->nodes[i];
    size_t len = strnlen(n->name, WF_NAME_MAX - 1u);
    sink_u8(&s, (uint32_t)len);
    sink_put(&s, n->name, len);
    sink_varint(&s, n->num_vertices);
    sink_varint(&s, n->num_faces);
    int tri = node_all_triangles(n);
    sink_u8(&s, tri ? MODEL_FLAG_TRIANGLES : 0u);
    if (!tri)
      sink_varint(&s, n->face_start[n->num_faces]);
  }
  *size = s.pos;
  if (scene->num_vertices == 0)
    return WF_OK; /* nothing to code: no body */

  V2Coder *c = v2_coder_new();
  if (!c)
    return WF_ERR_NOMEM;
  WfRcEncoder e;
  int writing = buf && s.pos <= cap;
  wf_rc_enc_init(&e, writing ? buf + s.pos : NULL, writing ? cap - s.pos : 0, c->log2);
  int rc = WF_OK;
  for (uint32_t i = 0; i < scene->num_nodes && rc == WF_OK; i++)
    rc = encode_node_body(c, &e, &scene->nodes[i]);
  int overflow;
  wf_rc_enc_finish(&e, &overflow);
  *size = s.pos + e.pos;
  free(c);
  return rc;
}

size_t wf_scene_serialized_size(const WfScene *scene)
{
  size_t n = 0;
  if (!scene || encode_model(scene, NULL, 0, &n))
    return 0;
  return n;
}

int wf_scene_serialize(const WfScene *scene, uint8_t *out, size_t capacity, size_t *written)
{
  if (written)
    *written = 0;
  if (!scene || (!out && capacity))
    return WF_ERR_BAD_ARG;
  /* One pass: the coder writes what fits and counts the rest. */
  size_t n = 0;
  int rc = encode_model(scene, out, capacity, &n);
  if (rc)
    return rc;
  if (n > capacity)
    return WF_ERR_BUFFER_TOO_SMALL;
  if (written)
    *written = n;
  return WF_OK;
}

uint32_t wf_scene_checksum(const WfScene *scene)
{
  if (!scene)
    return 0;
  /* Serialised once into a buffer of a generous guess (models take 5-6
   * bytes per vertex), again at the exact size only when it did not fit. */
  uint64_t guess = 64u + 12u * (uint64_t)scene->num_vertices;
  for (uint32_t i = 0; i < scene->num_nodes; i++)
    guess += WF_NAME_MAX + 16u +
             2u * (uint64_t)scene->nodes[i].face_start[scene->nodes[i].num_faces];
  size_t cap = guess < ((size_t)1 << 28) ? (size_t)guess : ((size_t)1 << 28);
  uint32_t crc = 0;
  for (int attempt = 0; attempt < 2; attempt++) {
    uint8_t *buf = malloc(cap);
    size_t n = 0;
    int rc = buf ? encode_model(scene, buf, cap, &n) : WF_ERR_NOMEM;
    if (rc == WF_OK && n <= cap)
      crc = wf_crc32(0, buf, n);
    free(buf);
    if (rc != WF_OK || n <= cap)
      break;
    cap = n;
  }
  return crc;
}

/* ------------------------------------------------------------ parsing */

typedef struct Reader {
  const uint8_t *p;
  size_t left;
} Reader;

static int rd_u8(Reader *r, uint32_t *v)
{
  if (r->left < 1)
    return WF_ERR_CORRUPT;
  *v = r->p[0];
  r->p++;
  r->left--;
  return WF_OK;
}

/* LEB128, at most 5 bytes, minimal encoding only (so that a model has exactly
 * one serialisation and one checksum). */
static int rd_varint(Reader *r, uint32_t *v)
{
  uint64_t x = 0;
  for (unsigned i = 0; i < 5; i++) {
    if (r->left < 1)
      return WF_ERR_CORRUPT;
    uint8_t b = *r->p++;
    r->left--;
    x |= (uint64_t)(b & 0x7Fu) << (7u * i);
    if (!(b & 0x80u)) {
      if (i > 0 && b == 0)
        return WF_ERR_CORRUPT; /* overlong */
      if (x > 0xFFFFFFFFu)
        return WF_ERR_CORRUPT;
      *v = (uint32_t)x;
      return WF_OK;
    }
  }
  return WF_ERR_CORRUPT;
}

static int rd_name(Reader *r, char name[WF_NAME_MAX])
{
  uint32_t len;
  int rc = rd_u8(r, &len);
  if (rc)
    return rc;
  if (len >= WF_NAME_MAX || len > r->left)
    return WF_ERR_CORRUPT;
  memcpy(name, r->p, len);
  name[len] = '\0';
  if (memchr(name, '\0', len))
    return WF_ERR_CORRUPT;
  r->p += len;
  r->left -= len;
  return WF_OK;
}

static uint32_t ld_uint(const uint8_t *p, unsigned width)
{
  uint32_t v = 0;
  for (unsigned i = 0; i < width; i++)
    v |= (uint32_t)p[i] << (8u * i);
  return v;
}

/* Version 1 node record: float32 positions, fixed-width indices. */
/* The effective limits of a parse: the format's, tightened by the caller's. */
typedef struct ParseLimits {
  uint32_t vertices, face_indices;
} ParseLimits;

static int parse_node_v1(Reader *r, WfScene *scene, uint32_t nodes_after,
                         const ParseLimits *lim)
{
  uint32_t nv, nf, flags;
  char name[WF_NAME_MAX];
  int rc;

  if ((rc = rd_name(r, name)))
    return rc;
  if ((rc = rd_varint(r, &nv)))
    return rc;
  if (nv > WF_MAX_VERTICES - scene->num_vertices)
    return WF_ERR_CORRUPT;
  if (nv > lim->vertices - scene->num_vertices)
    return WF_ERR_LIMIT;
  /* Positions must be present in full before anything is allocated. */
  if ((uint64_t)nv * 12u > r->left)
    return WF_ERR_CORRUPT;
  const uint8_t *pos_bytes = r->p;
  r->p += (size_t)nv * 12u;
  r->left -= (size_t)nv * 12u;

  if ((rc = rd_varint(r, &nf)) || (rc = rd_u8(r, &flags)))
    return rc;
  if (flags & ~MODEL_FLAG_TRIANGLES)
    return WF_ERR_CORRUPT;
  unsigned w = index_width(nv);
  int tri = (flags & MODEL_FLAG_TRIANGLES) != 0;
  /* Each face costs at least 3 indices (and a size varint for polygons);
   * the nodes still to come need MODEL_MIN_NODE_BYTES each. */
  uint64_t min_face_bytes = 3u * (uint64_t)w + (tri ? 0u : 1u);
  uint64_t reserve = (uint64_t)nodes_after * MODEL_MIN_NODE_BYTES;
  if (reserve > r->left || (uint64_t)nf * min_face_bytes > r->left - reserve)
    return WF_ERR_CORRUPT;

  float *positions = malloc((nv ? 3u * (size_t)nv : 1u) * sizeof(float));
  uint32_t *face_start = malloc(((size_t)nf + 1u) * sizeof(uint32_t));
  uint32_t *face_index = NULL;
  if (!positions || !face_start) {
    rc = WF_ERR_NOMEM;
    goto out;
  }
  for (size_t k = 0; k < 3u * (size_t)nv; k++) {
    uint32_t bits = ld_uint(pos_bytes + 4u * k, 4);
    memcpy(&positions[k], &bits, 4);
    if (!isfinite(positions[k])) {
      rc = WF_ERR_CORRUPT;
      goto out;
    }
  }
  face_start[0] = 0;
  uint64_t total = 0;
  const uint32_t index_budget = WF_MAX_FACE_INDICES - scene_face_indices(scene);
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t extra = 0;
    if (!tri && (rc = rd_varint(r, &extra)))
      goto out;
    total += 3u + (uint64_t)extra;
    if (total > index_budget) {
      rc = WF_ERR_CORRUPT;
      goto out;
    }
    if (total + scene_face_indices(scene) > lim->face_indices) {
      rc = WF_ERR_LIMIT;
      goto out;
    }
    face_start[f + 1] = (uint32_t)total;
  }
  if (!tri && total == 3u * (uint64_t)nf) {
    rc = WF_ERR_CORRUPT; /* all triangles must use the flag: one encoding per scene */
    goto out;
  }
  if (total * w > r->left) {
    rc = WF_ERR_CORRUPT;
    goto out;
  }
  face_index = malloc((total ? (size_t)total : 1u) * sizeof(uint32_t));
  if (!face_index) {
    rc = WF_ERR_NOMEM;
    goto out;
  }
  for (size_t k = 0; k < total; k++) {
    face_index[k] = ld_uint(r->p + k * w, w);
    if (face_index[k] >= nv) {
      rc = WF_ERR_CORRUPT;
      goto out;
    }
  }
  r->p += (size_t)total * w;
  r->left -= (size_t)total * w;

  rc = wf_scene_add_node(scene, name, nv, positions, nf, face_start, face_index);
  if (rc == WF_ERR_BAD_ARG)
    rc = WF_ERR_CORRUPT;
out:
  free(positions);
  free(face_start);
  free(face_index);
  return rc;
}

static int parse_v1(Reader *r, WfScene *scene, uint32_t num_nodes, const ParseLimits *lim)
{
  if ((uint64_t)num_nodes * MODEL_MIN_NODE_BYTES > r->left)
    return WF_ERR_CORRUPT;
  int rc = WF_OK;
  for (uint32_t i = 0; i < num_nodes && rc == WF_OK; i++)
    rc = parse_node_v1(r, scene, num_nodes - 1u - i, lim);
  if (rc == WF_OK && r->left != 0)
    rc = WF_ERR_CORRUPT; /* trailing bytes */
  return rc;
}

/* A version 2 node header, validated before the body is decoded. */
typedef struct NodeHeader {
  char name[WF_NAME_MAX];
  uint32_t num_vertices, num_faces, num_indices;
  int triangles;
} NodeHeader;

static int decode_node_body(V2Coder *c, WfRcDecoder *d, const NodeHeader *h, WfScene *scene)
{
  const uint32_t nv = h->num_vertices, nf = h->num_faces, ni = h->num_indices;
  uint32_t *face_start = malloc(((size_t)nf + 1u) * sizeof(uint32_t));
  uint32_t *face_index = malloc((ni ? (size_t)ni : 1u) * sizeof(uint32_t));
  uint32_t *q = malloc((nv ? 3u * (size_t)nv : 1u) * sizeof(uint32_t));
  float *positions = malloc((nv ? 3u * (size_t)nv : 1u) * sizeof(float));
  Topo t = {0};
  int rc = WF_ERR_CORRUPT;
  if (!face_start || !face_index || !q || !positions) {
    rc = WF_ERR_NOMEM;
    goto out;
  }
  face_start[0] = 0;
  if (h->triangles) {
    for (uint32_t f = 0; f < nf; f++)
      face_start[f + 1u] = 3u * (f + 1u);
  } else {
    uint64_t total = 0;
    uint32_t last = 0;
    for (uint32_t f = 0; f < nf; f++) {
      uint32_t extra = last + unzigzag(res_decode(d, &c->m.size));
      /* The faces after this one need 3 indices each. */
      total += 3u + (uint64_t)extra;
      if (wf_rc_dec_failed(d) || total + 3u * (uint64_t)(nf - 1u - f) > ni)
        goto out;
      face_start[f + 1u] = (uint32_t)total;
      last = extra;
    }
    if (total != ni)
      goto out;
  }
  uint32_t fresh = 0, first = 0;
  for (uint32_t f = 0; f < nf; f++) {
    for (uint32_t k = face_start[f]; k < face_start[f + 1u]; k++) {
      unsigned cls = corner_class(k - face_start[f]);
      if (wf_rc_dec_bit_fast(d, &c->m.fresh[cls])) {
        if (fresh >= nv)
          goto out;
        face_index[k] = fresh++;
        continue;
      }
      uint32_t pred = k > face_start[f] ? face_index[k - 1u] : first;
      uint32_t idx = pred + unzigzag(res_decode(d, &c->m.index[cls]));
      if (idx >= nv || idx == fresh) /* fresh has its own code */
        goto out;
      face_index[k] = idx;
    }
    if (wf_rc_dec_failed(d))
      goto out;
    first = face_index[face_start[f]];
  }
  if (nv) {
    if ((rc = topo_init(&t, nv, nf, face_start, face_index)))
      goto out;
    rc = WF_ERR_CORRUPT;
    for (uint32_t v = 0; v < nv; v++) {
      uint32_t pred[3];
      unsigned type = predict_vertex(&t, q, v, pred);
      for (unsigned a = 0; a < 3; a++) {
        uint32_t u = pred[a] + unzigzag(res_decode(d, &c->m.pos[type][a]));
        uint32_t b = ordered_to_float(u);
        float x;
        memcpy(&x, &b, 4);
        if (!isfinite(x))
          goto out;
        q[3u * v + a] = u;
      }
      if (wf_rc_dec_failed(d))
        goto out;
    }
    for (size_t k = 0; k < 3u * (size_t)nv; k++) {
      uint32_t b = ordered_to_float(q[k]);
      memcpy(&positions[k], &b, 4);
    }
  }
  rc = wf_scene_add_node(scene, h->name, nv, positions, nf, face_start, face_index);
  if (rc == WF_ERR_BAD_ARG)
    rc = WF_ERR_CORRUPT;
out:
  topo_free(&t);
  free(face_start);
  free(face_index);
  free(q);
  free(positions);
  return rc;
}

/* Version 2: all node headers, then one range-coded body to the end. */
static int parse_v2(Reader *r, WfScene *scene, uint32_t num_nodes, const ParseLimits *lim)
{
  /* The smallest node header: name length, vertex and face counts, flags. */
  if ((uint64_t)num_nodes * MODEL_MIN_NODE_BYTES > r->left)
    return WF_ERR_CORRUPT;
  NodeHeader *hdr = malloc((num_nodes ? num_nodes : 1u) * sizeof(NodeHeader));
  if (!hdr)
    return WF_ERR_NOMEM;
  int rc = WF_OK;
  uint64_t vertices = 0, indices = 0, decisions = 0;
  for (uint32_t i = 0; i < num_nodes && rc == WF_OK; i++) {
    NodeHeader *h = &hdr[i];
    uint32_t flags;
    if ((rc = rd_name(r, h->name)) || (rc = rd_varint(r, &h->num_vertices)) ||
        (rc = rd_varint(r, &h->num_faces)) || (rc = rd_u8(r, &flags)))
      break;
    rc = WF_ERR_CORRUPT;
    if (flags & ~MODEL_FLAG_TRIANGLES)
      break;
    h->triangles = (flags & MODEL_FLAG_TRIANGLES) != 0;
    uint64_t ni = 3u * (uint64_t)h->num_faces;
    if (!h->triangles) {
      uint32_t n;
      if ((rc = rd_varint(r, &n)))
        break;
      rc = WF_ERR_CORRUPT;
      /* Polygons: more than 3 indices per face on average, or the node
       * must use the flag (one encoding per scene, also for 0 faces). */
      if (n <= ni || h->num_faces == 0)
        break;
      ni = n;
    }
    vertices += h->num_vertices;
    indices += ni;
    if (vertices > WF_MAX_VERTICES || indices > WF_MAX_FACE_INDICES ||
        (h->num_faces && !h->num_vertices))
      break;
    if (vertices > lim->vertices || indices > lim->face_indices) {
      rc = WF_ERR_LIMIT;
      break;
    }
    h->num_indices = (uint32_t)ni;
    decisions += V2_RES_DECISIONS * 3u * (uint64_t)h->num_vertices + ni +
                 (h->triangles ? 0u : V2_RES_DECISIONS * (uint64_t)h->num_faces);
    rc = WF_OK;
  }
  /* The body must be able to hold the decisions the counts imply: no
   * allocation below is larger than a fixed multiple of the input. */
  if (rc == WF_OK &&
      (vertices ? decisions > (uint64_t)V2_DECISIONS_PER_BYTE * r->left : r->left != 0))
    rc = WF_ERR_CORRUPT;
  V2Coder *c = NULL;
  if (rc == WF_OK && vertices) {
    c = v2_coder_new();
    if (!c)
      rc = WF_ERR_NOMEM;
  }
  WfRcDecoder d;
  memset(&d, 0, sizeof(d));
  if (c)
    wf_rc_dec_init(&d, r->p, r->left, c->log2);
  for (uint32_t i = 0; i < num_nodes && rc == WF_OK; i++) {
    if (c) {
      rc = decode_node_body(c, &d, &hdr[i], scene);
    } else { /* no vertex in the scene, so no face either: no body */
      rc = wf_scene_add_node(scene, hdr[i].name, 0, NULL, 0, NULL, NULL);
      if (rc == WF_ERR_BAD_ARG)
        rc = WF_ERR_CORRUPT;
    }
  }
  /* The body ends exactly at the end of the input, on the encoder's
   * termination (code 0): any other bytes decoding to the same values are
   * not this model's one serialisation. */
  if (rc == WF_OK && c && (!wf_rc_dec_finish(&d) || d.code != 0))
    rc = WF_ERR_CORRUPT;
  free(c);
  free(hdr);
  return rc;
}

void wf_limits_default(WfLimits *limits)
{
  if (!limits)
    return;
  limits->max_vertices = WF_LIMITS_DEFAULT_VERTICES;
  limits->max_face_indices = WF_LIMITS_DEFAULT_FACE_INDICES;
  limits->max_model_bytes = WF_LIMITS_DEFAULT_MODEL_BYTES;
  limits->max_fps = WF_LIMITS_DEFAULT_FPS;
  limits->max_gap_ms = WF_LIMITS_DEFAULT_GAP_MS;
  limits->max_vertex_rate = WF_LIMITS_DEFAULT_VERTEX_RATE;
}

int wf_limits_check_load(const WfLimits *limits, uint32_t num_vertices, uint32_t fps_n,
                         uint32_t fps_d)
{
  int st = wf_limits_check_rate(limits, fps_n, fps_d);
  if (st)
    return st;
  /* vertices * fps_n / fps_d > max: 64-bit products of 32-bit values */
  if (limits && limits->max_vertex_rate &&
      (uint64_t)num_vertices * fps_n > (uint64_t)limits->max_vertex_rate * fps_d)
    return WF_ERR_LIMIT;
  return WF_OK;
}

int wf_limits_check_rate(const WfLimits *limits, uint32_t fps_n, uint32_t fps_d)
{
  if (fps_n == 0 || fps_d == 0)
    return WF_ERR_BAD_ARG;
  if (limits && limits->max_fps && (uint64_t)fps_n > (uint64_t)limits->max_fps * fps_d)
    return WF_ERR_LIMIT;
  return WF_OK;
}

uint64_t wf_limits_gap_frames(const WfLimits *limits, uint32_t fps_n, uint32_t fps_d)
{
  if (fps_n == 0 || fps_d == 0)
    return 0;
  uint64_t ms = limits ? limits->max_gap_ms : WF_LIMITS_DEFAULT_GAP_MS;
  /* ms < 2^32 and fps_n < 2^32: the product fits 64 bits */
  uint64_t n = ms * fps_n / (1000u * (uint64_t)fps_d);
  return n ? n : 1u;
}

static int scene_parse(const uint8_t *data, size_t size, const WfLimits *limits, WfScene **out)
{
  if (!out)
    return WF_ERR_BAD_ARG;
  *out = NULL;
  if (!data && size)
    return WF_ERR_BAD_ARG;
  ParseLimits lim = {WF_MAX_VERTICES, WF_MAX_FACE_INDICES};
  if (limits) {
    if (limits->max_vertices && limits->max_vertices < lim.vertices)
      lim.vertices = limits->max_vertices;
    if (limits->max_face_indices && limits->max_face_indices < lim.face_indices)
      lim.face_indices = limits->max_face_indices;
    if (limits->max_model_bytes && size > limits->max_model_bytes)
      return WF_ERR_LIMIT;
  }
  if (size < 4 || data[0] != MODEL_MAGIC0 || data[1] != MODEL_MAGIC1 ||
      data[2] != MODEL_MAGIC2)
    return WF_ERR_CORRUPT;
  if (data[3] != MODEL_VERSION_1 && data[3] != MODEL_VERSION)
    return WF_ERR_VERSION;

  Reader r = {data + 4, size - 4};
  uint32_t num_nodes;
  int rc = rd_varint(&r, &num_nodes);
  if (rc)
    return rc;
  if (num_nodes > WF_MAX_NODES)
    return WF_ERR_CORRUPT;

  WfScene *scene = wf_scene_new();
  if (!scene)
    return WF_ERR_NOMEM;
  rc = data[3] == MODEL_VERSION_1 ? parse_v1(&r, scene, num_nodes, &lim)
                                  : parse_v2(&r, scene, num_nodes, &lim);
  if (rc) {
    wf_scene_free(scene);
    return rc;
  }
  *out = scene;
  return WF_OK;
}

int wf_scene_parse(const uint8_t *data, size_t size, WfScene **out)
{
  return scene_parse(data, size, NULL, out);
}

int wf_scene_parse_limited(const uint8_t *data, size_t size, const WfLimits *limits,
                           WfScene **out)
{
  return scene_parse(data, size, limits, out);
}
