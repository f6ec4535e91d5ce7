/* Scene (node table) and its model serialisation: FORMAT.md "Model". */
#include "wireframe.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MODEL_MAGIC0 'W'
#define MODEL_MAGIC1 'F'
#define MODEL_MAGIC2 'M'
#define MODEL_VERSION 1u
#define MODEL_FLAG_TRIANGLES 0x01u
/* Smallest possible node record: name length, vertex count, face count,
 * flags. Used to bound the node count by the bytes left before allocating. */
#define MODEL_MIN_NODE_BYTES 4u

/* ------------------------------------------------------------ CRC-32 */

/* Reflected polynomial 0xEDB88320, four bits at a time: a 16-entry table
 * keeps the code short and is fast enough for models. */
static const uint32_t crc_nibble[16] = {
  0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu,
  0x76DC4190u, 0x6B6B51F4u, 0x4DB26158u, 0x5005713Cu,
  0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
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
                      const float *positions, uint32_t num_faces,
                      const uint32_t *face_start, const uint32_t *face_index)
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

/* One writer for three uses: counting (buf NULL), writing, and feeding the
 * CRC, so that size, bytes and checksum can never disagree. */
typedef struct Sink {
  uint8_t *buf;
  size_t cap;
  size_t pos;
  int crc_mode;
  uint32_t crc;
} Sink;

static void sink_put(Sink *s, const void *data, size_t n)
{
  if (s->crc_mode)
    s->crc = wf_crc32(s->crc, data, n);
  else if (s->buf && s->pos + n <= s->cap)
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

static void sink_uint(Sink *s, uint32_t v, unsigned width)
{
  uint8_t b[4];
  for (unsigned i = 0; i < width; i++)
    b[i] = (uint8_t)(v >> (8u * i));
  sink_put(s, b, width);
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

static void serialize_to(const WfScene *scene, Sink *s)
{
  const uint8_t magic[4] = {MODEL_MAGIC0, MODEL_MAGIC1, MODEL_MAGIC2, MODEL_VERSION};
  sink_put(s, magic, 4);
  sink_varint(s, scene->num_nodes);
  for (uint32_t i = 0; i < scene->num_nodes; i++) {
    const WfNode *n = &scene->nodes[i];
    size_t len = strnlen(n->name, WF_NAME_MAX - 1u);
    sink_u8(s, (uint32_t)len);
    sink_put(s, n->name, len);
    sink_varint(s, n->num_vertices);
    for (size_t k = 0; k < 3u * (size_t)n->num_vertices; k++) {
      uint32_t bits;
      memcpy(&bits, &n->positions[k], 4);
      sink_uint(s, bits, 4);
    }
    sink_varint(s, n->num_faces);
    int tri = node_all_triangles(n);
    sink_u8(s, tri ? MODEL_FLAG_TRIANGLES : 0u);
    if (!tri)
      for (uint32_t f = 0; f < n->num_faces; f++)
        sink_varint(s, n->face_start[f + 1] - n->face_start[f] - 3u);
    unsigned w = index_width(n->num_vertices);
    uint32_t total = n->face_start[n->num_faces];
    for (uint32_t k = 0; k < total; k++)
      sink_uint(s, n->face_index[k], w);
  }
}

size_t wf_scene_serialized_size(const WfScene *scene)
{
  if (!scene)
    return 0;
  Sink s = {0};
  serialize_to(scene, &s);
  return s.pos;
}

int wf_scene_serialize(const WfScene *scene, uint8_t *out, size_t capacity,
                       size_t *written)
{
  if (written)
    *written = 0;
  if (!scene || (!out && capacity))
    return WF_ERR_BAD_ARG;
  size_t need = wf_scene_serialized_size(scene);
  if (need > capacity)
    return WF_ERR_BUFFER_TOO_SMALL;
  Sink s = {out, capacity, 0, 0, 0};
  serialize_to(scene, &s);
  if (written)
    *written = s.pos;
  return WF_OK;
}

uint32_t wf_scene_checksum(const WfScene *scene)
{
  if (!scene)
    return 0;
  Sink s = {NULL, 0, 0, 1, 0};
  serialize_to(scene, &s);
  return s.crc;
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

static uint32_t ld_uint(const uint8_t *p, unsigned width)
{
  uint32_t v = 0;
  for (unsigned i = 0; i < width; i++)
    v |= (uint32_t)p[i] << (8u * i);
  return v;
}

static int parse_node(Reader *r, WfScene *scene, uint32_t nodes_after)
{
  uint32_t len, nv, nf, flags;
  char name[WF_NAME_MAX];
  int rc;

  if ((rc = rd_u8(r, &len)))
    return rc;
  if (len >= WF_NAME_MAX || len > r->left)
    return WF_ERR_CORRUPT;
  memcpy(name, r->p, len);
  name[len] = '\0';
  if (memchr(name, '\0', len))
    return WF_ERR_CORRUPT;
  r->p += len;
  r->left -= len;

  if ((rc = rd_varint(r, &nv)))
    return rc;
  if (nv > WF_MAX_VERTICES - scene->num_vertices)
    return WF_ERR_CORRUPT;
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

int wf_scene_parse(const uint8_t *data, size_t size, WfScene **out)
{
  if (!out)
    return WF_ERR_BAD_ARG;
  *out = NULL;
  if (!data && size)
    return WF_ERR_BAD_ARG;
  if (size < 4 || data[0] != MODEL_MAGIC0 || data[1] != MODEL_MAGIC1 ||
      data[2] != MODEL_MAGIC2)
    return WF_ERR_CORRUPT;
  if (data[3] != MODEL_VERSION)
    return WF_ERR_VERSION;

  Reader r = {data + 4, size - 4};
  uint32_t num_nodes;
  int rc = rd_varint(&r, &num_nodes);
  if (rc)
    return rc;
  if (num_nodes > WF_MAX_NODES || (uint64_t)num_nodes * MODEL_MIN_NODE_BYTES > r.left)
    return WF_ERR_CORRUPT;

  WfScene *scene = wf_scene_new();
  if (!scene)
    return WF_ERR_NOMEM;
  for (uint32_t i = 0; i < num_nodes && rc == WF_OK; i++)
    rc = parse_node(&r, scene, num_nodes - 1u - i);
  if (rc == WF_OK && r.left != 0)
    rc = WF_ERR_CORRUPT; /* trailing bytes */
  if (rc) {
    wf_scene_free(scene);
    return rc;
  }
  *out = scene;
  return WF_OK;
}
