/* Mesh files: the own OBJ reader (groups -> nodes), the OBJ writers and the
 * format dispatch of wf_mesh_read. */
#include "meshio_private.h"

#include <ctype.h>
#include <errno.h>
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Text is read and written in the C locale whatever the application set, so
 * that "1.5" never becomes "1,5". uselocale() only affects this thread. */
typedef struct CLocale {
  locale_t c;
  locale_t old;
} CLocale;

static void c_locale_push(CLocale *l)
{
  l->c = newlocale(LC_ALL_MASK, "C", (locale_t)0);
  l->old = l->c ? uselocale(l->c) : (locale_t)0;
}

static void c_locale_pop(CLocale *l)
{
  if (l->c) {
    uselocale(l->old);
    freelocale(l->c);
  }
}

/* Growable array of uint32 or float; doubling, so amortised O(1). */
typedef struct Vec {
  void *data;
  size_t len, cap, elem;
} Vec;

static int vec_push(Vec *v, const void *x)
{
  if (v->len == v->cap) {
    size_t cap = v->cap ? v->cap * 2u : 256u;
    void *d = realloc(v->data, cap * v->elem);
    if (!d)
      return WF_ERR_NOMEM;
    v->data = d;
    v->cap = cap;
  }
  memcpy((char *)v->data + v->len * v->elem, x, v->elem);
  v->len++;
  return WF_OK;
}

/* ---------------------------------------------------------- OBJ reading */

typedef struct Group {
  char name[WF_NAME_MAX];
  uint32_t faces;
  uint32_t vertices;
  uint32_t first_face;
  uint32_t min_index;
  int run_done; /* its vertex run has ended (rule a) */
  uint32_t run_start;
} Group;

#define MAX_GROUPS 4096u

typedef struct ObjParse {
  const char *path;
  Vec pos;        /* float */
  Vec vgroup;     /* uint32, group at each v line */
  Vec face_start; /* uint32 */
  Vec face_index; /* uint32, 0-based */
  Vec fgroup;     /* uint32 */
  Group *groups;
  uint32_t num_groups;
  uint32_t cur;
} ObjParse;

static int obj_group(ObjParse *p, const char *name, size_t len)
{
  while (len && isspace((unsigned char)name[len - 1]))
    len--;
  if (len >= WF_NAME_MAX)
    len = WF_NAME_MAX - 1;
  for (uint32_t g = 0; g < p->num_groups; g++)
    if (strlen(p->groups[g].name) == len && memcmp(p->groups[g].name, name, len) == 0) {
      p->cur = g;
      return WF_OK;
    }
  if (p->num_groups == MAX_GROUPS) {
    p->cur = 0; /* too many to be nodes; everything merges anyway */
    return WF_OK;
  }
  Group *g = &p->groups[p->num_groups];
  memset(g, 0, sizeof(*g));
  memcpy(g->name, name, len);
  g->name[len] = '\0';
  p->cur = p->num_groups++;
  return WF_OK;
}

/* One coordinate: a finite number ending at whitespace, a comment or the
 * end of the line ("3abc" is not 3). */
static int parse_float(const char **s, float *out)
{
  char *end;
  errno = 0;
  float v = strtof(*s, &end);
  if (end == *s || !isfinite(v))
    return 0;
  if (*end && *end != ' ' && *end != '\t' && *end != '\r' && *end != '\n' && *end != '#')
    return 0;
  *s = end;
  *out = v;
  return 1;
}

static int obj_parse_text(ObjParse *p, char *text)
{
  unsigned line = 0;
  char *s = text;
  int rc = WF_OK;
  while (*s && rc == WF_OK) {
    line++;
    char *eol = strchr(s, '\n');
    char *next = eol ? eol + 1 : s + strlen(s);
    if (eol)
      *eol = '\0';
    while (*s == ' ' || *s == '\t')
      s++;
    if (s[0] == 'v' && (s[1] == ' ' || s[1] == '\t')) {
      const char *t = s + 2;
      float xyz[3];
      for (int a = 0; a < 3; a++)
        if (!parse_float(&t, &xyz[a]))
          return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: bad or non-finite vertex coordinate",
                           p->path, line);
      if (p->vgroup.len >= WF_MAX_VERTICES)
        return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: more than %u vertices", p->path,
                         (unsigned)WF_MAX_VERTICES);
      for (int a = 0; a < 3 && rc == WF_OK; a++)
        rc = vec_push(&p->pos, &xyz[a]);
      if (rc == WF_OK)
        rc = vec_push(&p->vgroup, &p->cur);
      if (rc == WF_OK)
        p->groups[p->cur].vertices++;
    } else if (s[0] == 'f' && (s[1] == ' ' || s[1] == '\t' || s[1] == '\0' || s[1] == '\r')) {
      /* "f" alone is an empty face, refused as "f " is */
      const char *t = s[1] ? s + 2 : s + 1;
      uint32_t count = 0;
      for (;;) {
        while (*t == ' ' || *t == '\t' || *t == '\r')
          t++;
        if (!*t)
          break;
        char *end;
        errno = 0;
        long idx = strtol(t, &end, 10);
        if (end == t || errno || idx == 0)
          return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: bad face vertex index", p->path,
                           line);
        /* skip /vt/vn */
        while (*end && *end != ' ' && *end != '\t' && *end != '\r') {
          if (*end != '/' && !isdigit((unsigned char)*end) && *end != '-')
            return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: bad face vertex", p->path, line);
          end++;
        }
        t = end;
        long nv = (long)p->vgroup.len;
        long v = idx < 0 ? nv + idx : idx - 1;
        if (v < 0 || v >= (long)WF_MAX_VERTICES)
          return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: face index %ld out of range", p->path,
                           line, idx);
        if (p->face_index.len >= WF_MAX_FACE_INDICES)
          return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: more than %u face indices", p->path,
                           (unsigned)WF_MAX_FACE_INDICES);
        uint32_t u = (uint32_t)v;
        if ((rc = vec_push(&p->face_index, &u)))
          return wfio_fail(rc, "%s: out of memory", p->path);
        count++;
      }
      if (count < 3)
        return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: face with fewer than 3 vertices",
                         p->path, line);
      uint32_t end_idx = (uint32_t)p->face_index.len;
      Group *g = &p->groups[p->cur];
      if (g->faces == 0)
        g->first_face = (uint32_t)p->fgroup.len;
      g->faces++;
      rc = vec_push(&p->face_start, &end_idx);
      if (rc == WF_OK)
        rc = vec_push(&p->fgroup, &p->cur);
    } else if ((s[0] == 'o' || s[0] == 'g') &&
               (s[1] == ' ' || s[1] == '\t' || s[1] == '\0' || s[1] == '\r')) {
      const char *t = s + 1;
      while (*t == ' ' || *t == '\t')
        t++;
      rc = obj_group(p, t, strlen(t));
    }
    /* vt, vn, l, s, usemtl, mtllib, comments: ignored */
    s = next;
  }
  if (rc == WF_ERR_NOMEM)
    return wfio_fail(rc, "%s: out of memory", p->path);
  return rc;
}

static void obj_parse_free(ObjParse *p)
{
  free(p->pos.data);
  free(p->vgroup.data);
  free(p->face_start.data);
  free(p->face_index.data);
  free(p->fgroup.data);
  free(p->groups);
}

/* A node: vertex range [first, first + count) and the groups whose faces it
 * takes (faces of group g go to node node_of_group[g]). */
typedef struct NodePlan {
  uint32_t group;
  uint32_t first;
  uint32_t count;
} NodePlan;

/* Rule (a): vertices belong to the group active at their v line. */
static uint32_t plan_by_declaration(const ObjParse *p, NodePlan *plan, uint32_t *node_of)
{
  const uint32_t *vg = p->vgroup.data;
  const uint32_t nv = (uint32_t)p->vgroup.len;
  uint32_t nodes = 0;
  for (uint32_t g = 0; g < p->num_groups; g++)
    node_of[g] = UINT32_MAX;
  for (uint32_t v = 0; v < nv; v++) {
    if (v > 0 && vg[v] == vg[v - 1]) {
      plan[nodes - 1].count++;
      continue;
    }
    if (node_of[vg[v]] != UINT32_MAX || nodes == WF_MAX_NODES)
      return 0; /* the group's vertices are not one run */
    node_of[vg[v]] = nodes;
    plan[nodes].group = vg[v];
    plan[nodes].first = v;
    plan[nodes].count = 1;
    nodes++;
  }
  const uint32_t *fs = p->face_start.data, *fi = p->face_index.data, *fg = p->fgroup.data;
  for (size_t f = 0; f < p->fgroup.len; f++) {
    uint32_t n = node_of[fg[f]];
    if (n == UINT32_MAX)
      return 0; /* faces in a group without vertices */
    for (uint32_t k = f ? fs[f - 1] : 0; k < fs[f]; k++)
      if (fi[k] >= nv || vg[fi[k]] != fg[f])
        return 0;
  }
  return nodes;
}

/* Rule (b): groups with faces, in order of first face, own contiguous ranges
 * starting at the smallest index their faces use. */
static uint32_t plan_by_use(const ObjParse *p, NodePlan *plan, uint32_t *node_of)
{
  const uint32_t nv = (uint32_t)p->vgroup.len;
  const uint32_t *fs = p->face_start.data, *fi = p->face_index.data, *fg = p->fgroup.data;
  uint32_t nodes = 0;
  for (uint32_t g = 0; g < p->num_groups; g++) {
    node_of[g] = UINT32_MAX;
    p->groups[g].min_index = UINT32_MAX;
  }
  for (size_t f = 0; f < p->fgroup.len; f++) {
    Group *g = &p->groups[fg[f]];
    if (node_of[fg[f]] == UINT32_MAX) {
      if (nodes == WF_MAX_NODES)
        return 0;
      node_of[fg[f]] = nodes;
      plan[nodes++].group = fg[f];
    }
    for (uint32_t k = f ? fs[f - 1] : 0; k < fs[f]; k++)
      if (fi[k] < g->min_index)
        g->min_index = fi[k];
  }
  for (uint32_t n = 0; n < nodes; n++) {
    plan[n].first = n == 0 ? 0 : p->groups[plan[n].group].min_index;
    if (n > 0 && plan[n].first <= plan[n - 1].first)
      return 0;
  }
  for (uint32_t n = 0; n < nodes; n++)
    plan[n].count = (n + 1 < nodes ? plan[n + 1].first : nv) - plan[n].first;
  for (size_t f = 0; f < p->fgroup.len; f++) {
    const NodePlan *np = &plan[node_of[fg[f]]];
    for (uint32_t k = f ? fs[f - 1] : 0; k < fs[f]; k++)
      if (fi[k] < np->first || fi[k] >= np->first + np->count)
        return 0;
  }
  return nodes;
}

static int build_scene(const ObjParse *p, const NodePlan *plan, uint32_t nodes,
                       const uint32_t *node_of, const char *single_name, WfScene **out)
{
  const uint32_t *fs = p->face_start.data, *fi = p->face_index.data, *fg = p->fgroup.data;
  const float *pos = p->pos.data;
  WfScene *scene = wf_scene_new();
  uint32_t *starts = malloc((p->fgroup.len + 1u) * sizeof(uint32_t));
  uint32_t *idx = malloc((p->face_index.len + 1u) * sizeof(uint32_t));
  int rc = (!scene || !starts || !idx) ? WF_ERR_NOMEM : WF_OK;
  for (uint32_t n = 0; n < nodes && rc == WF_OK; n++) {
    uint32_t nf = 0, ni = 0;
    starts[0] = 0;
    for (size_t f = 0; f < p->fgroup.len; f++) {
      if (nodes > 1 && node_of[fg[f]] != n)
        continue;
      for (uint32_t k = f ? fs[f - 1] : 0; k < fs[f]; k++)
        idx[ni++] = fi[k] - plan[n].first;
      starts[++nf] = ni;
    }
    const char *name = nodes > 1 ? p->groups[plan[n].group].name : single_name;
    if (!name[0])
      name = single_name; /* vertices before any o/g statement */
    rc = wf_scene_add_node(scene, name, plan[n].count,
                           pos ? pos + 3u * (size_t)plan[n].first : NULL, nf, starts, idx);
    if (rc == WF_ERR_BAD_ARG)
      rc = wfio_fail(WF_MESHIO_ERR_FORMAT,
                     "%s: a face index is out of range or a limit is exceeded", p->path);
  }
  free(starts);
  free(idx);
  if (rc == WF_ERR_NOMEM)
    rc = wfio_fail(rc, "%s: out of memory", p->path);
  if (rc) {
    wf_scene_free(scene);
    return rc;
  }
  *out = scene;
  return WF_OK;
}

/* Reads an OBJ; merge forces a single node. */
static int obj_read(const char *path, int merge, WfScene **out)
{
  char *text = NULL;
  size_t size = 0;
  int rc = wfio_read_file(path, &text, &size);
  if (rc)
    return rc;
  ObjParse p;
  memset(&p, 0, sizeof(p));
  p.path = path;
  p.pos.elem = sizeof(float);
  p.vgroup.elem = p.face_start.elem = p.face_index.elem = p.fgroup.elem = sizeof(uint32_t);
  p.groups = calloc(MAX_GROUPS, sizeof(Group));
  NodePlan *plan = NULL;
  uint32_t *node_of = NULL;
  if (!p.groups) {
    rc = wfio_fail(WF_ERR_NOMEM, "%s: out of memory", path);
    goto done;
  }
  p.num_groups = 1; /* group 0: before any o/g, unnamed */

  CLocale loc;
  c_locale_push(&loc);
  rc = obj_parse_text(&p, text);
  c_locale_pop(&loc);
  if (rc)
    goto done;

  const uint32_t nv = (uint32_t)p.vgroup.len;
  const uint32_t *fi = p.face_index.data;
  for (size_t k = 0; k < p.face_index.len; k++)
    if (fi[k] >= nv) {
      rc = wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: face index %u beyond the %u vertices", path,
                     fi[k] + 1u, nv);
      goto done;
    }

  uint32_t face_groups = 0, named = UINT32_MAX;
  for (uint32_t g = 0; g < p.num_groups; g++)
    if (p.groups[g].faces) {
      face_groups++;
      named = g;
    }
  plan = calloc(WF_MAX_NODES + 1u, sizeof(NodePlan));
  node_of = malloc(MAX_GROUPS * sizeof(uint32_t));
  if (!plan || !node_of) {
    rc = wfio_fail(WF_ERR_NOMEM, "%s: out of memory", path);
    goto done;
  }
  uint32_t nodes = 0;
  if (!merge && face_groups >= 2) {
    nodes = plan_by_declaration(&p, plan, node_of);
    if (nodes < 2)
      nodes = plan_by_use(&p, plan, node_of);
    if (nodes < 2)
      nodes = 0;
  }
  char single[WF_NAME_MAX];
  if (face_groups == 1 && p.groups[named].name[0])
    snprintf(single, sizeof(single), "%s", p.groups[named].name);
  else
    wfio_base_name(path, single, sizeof(single));
  if (nodes == 0) {
    nodes = 1;
    plan[0].group = 0;
    plan[0].first = 0;
    plan[0].count = nv;
  }
  rc = build_scene(&p, plan, nodes, node_of, single, out);
done:
  free(plan);
  free(node_of);
  obj_parse_free(&p);
  free(text);
  return rc;
}

int wfio_obj_positions(const char *path, float *frame, uint32_t num_vertices, uint32_t *count,
                       char **line, size_t *line_cap)
{
  FILE *f = fopen(path, "r");
  if (!f)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  CLocale loc;
  c_locale_push(&loc);
  uint32_t n = 0;
  unsigned lineno = 0;
  int rc = WF_OK;
  while (rc == WF_OK && getline(line, line_cap, f) >= 0) {
    lineno++;
    const char *s = *line;
    while (*s == ' ' || *s == '\t')
      s++;
    if (s[0] != 'v' || (s[1] != ' ' && s[1] != '\t'))
      continue;
    s += 2;
    float xyz[3];
    for (int a = 0; a < 3 && rc == WF_OK; a++)
      if (!parse_float(&s, &xyz[a]))
        rc = wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: bad or non-finite vertex coordinate",
                       path, lineno);
    if (rc)
      break;
    if (frame) {
      if (n >= num_vertices) {
        rc = wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: more than the scene's %u vertices", path,
                       num_vertices);
        break;
      }
      memcpy(frame + 3u * (size_t)n, xyz, sizeof(xyz));
    }
    if (n == UINT32_MAX) {
      rc = wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: too many vertices", path);
      break;
    }
    n++;
  }
  if (rc == WF_OK && ferror(f))
    rc = wfio_fail(WF_MESHIO_ERR_IO, "%s: read error", path);
  c_locale_pop(&loc);
  fclose(f);
  if (rc == WF_OK && frame && n != num_vertices)
    rc = wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %u vertices, the scene has %u", path, n,
                   num_vertices);
  if (count)
    *count = n;
  return rc;
}

/* ------------------------------------------------------------ dispatch */

static int is_openmesh_ext(const char *path)
{
  return wfio_has_ext(path, ".off") || wfio_has_ext(path, ".ply") ||
         wfio_has_ext(path, ".stl") || wfio_has_ext(path, ".om") || wfio_has_ext(path, ".obj");
}

static int openmesh_scene(const char *path, WfScene **out)
{
  WfioMesh m;
  memset(&m, 0, sizeof(m));
  int rc = wfio_openmesh_read(path, &m);
  if (rc)
    return rc;
  char name[WF_NAME_MAX];
  wfio_base_name(path, name, sizeof(name));
  WfScene *s = wf_scene_new();
  if (!s) {
    wfio_mesh_clear(&m);
    return wfio_fail(WF_ERR_NOMEM, "%s: out of memory", path);
  }
  rc = wf_scene_add_node(s, name, m.num_vertices, m.positions, m.num_faces, m.face_start,
                         m.face_index);
  wfio_mesh_clear(&m);
  if (rc) {
    wf_scene_free(s);
    return wfio_fail(rc == WF_ERR_NOMEM ? rc : WF_MESHIO_ERR_FORMAT,
                     "%s: mesh rejected (limit exceeded, bad face or non-finite vertex)",
                     path);
  }
  *out = s;
  return WF_OK;
}

static int read_one(const char *path, int merge, WfScene **out)
{
  if (!path || !out)
    return wfio_fail(WF_ERR_BAD_ARG, "no path given");
  *out = NULL;
  wfio_clear_error();
  if (wfio_scene_file(path))
    return wfio_scene_read(path, out);
  if (wfio_has_ext(path, ".obj"))
    return obj_read(path, merge, out);
  if (is_openmesh_ext(path))
    return openmesh_scene(path, out);
  return wfio_fail(WF_ERR_UNSUPPORTED,
                   "%s: unknown mesh format (use .obj, .off, .ply, .stl, .om, .gltf, .glb, "
                   ".fbx or .dae)",
                   path);
}

int wf_mesh_read(const char *path, WfScene **out)
{
  return read_one(path, 0, out);
}

int wf_mesh_read_openmesh(const char *path, WfScene **out)
{
  if (!path || !out)
    return wfio_fail(WF_ERR_BAD_ARG, "no path given");
  *out = NULL;
  wfio_clear_error();
  return openmesh_scene(path, out);
}

int wf_mesh_read_nodes(const char *const *paths, size_t n, WfScene **out)
{
  if (!out || (!paths && n))
    return wfio_fail(WF_ERR_BAD_ARG, "no paths given");
  *out = NULL;
  if (n > WF_MAX_NODES)
    return wfio_fail(WF_ERR_BAD_ARG, "%zu node files: more than %u nodes", n,
                     (unsigned)WF_MAX_NODES);
  WfScene *scene = wf_scene_new();
  if (!scene)
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  for (size_t i = 0; i < n; i++) {
    WfScene *one = NULL;
    int rc = read_one(paths[i], 1, &one);
    if (rc == WF_OK) {
      const WfNode *nd = &one->nodes[0];
      char name[WF_NAME_MAX];
      wfio_base_name(paths[i], name, sizeof(name));
      rc = wf_scene_add_node(scene, name, nd->num_vertices, nd->positions, nd->num_faces,
                             nd->face_start, nd->face_index);
      if (rc)
        rc = wfio_fail(rc == WF_ERR_NOMEM ? rc : WF_MESHIO_ERR_FORMAT,
                       "%s: node exceeds the scene limits of wireframe.h", paths[i]);
      wf_scene_free(one);
    }
    if (rc) {
      wf_scene_free(scene);
      return rc;
    }
  }
  *out = scene;
  return WF_OK;
}

/* ---------------------------------------------------------- OBJ writing */

static void write_name(FILE *f, const WfNode *n, uint32_t i)
{
  if (!n->name[0]) {
    fprintf(f, "o node%u\n", (unsigned)i);
    return;
  }
  fputs("o ", f);
  for (const char *c = n->name; *c; c++)
    fputc((unsigned char)*c < 0x21 ? '_' : *c, f);
  fputc('\n', f);
}

int wf_mesh_write_obj(const char *path, const WfScene *scene, const float *frame)
{
  if (!path || !scene)
    return wfio_fail(WF_ERR_BAD_ARG, "no path or scene given");
  wfio_clear_error();
  FILE *f = fopen(path, "w");
  if (!f)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot create: %s", path, strerror(errno));
  CLocale loc;
  c_locale_push(&loc);
  fputs("# gst-wireframe\n", f);
  uint32_t base = 1;
  for (uint32_t i = 0; i < scene->num_nodes; i++) {
    const WfNode *n = &scene->nodes[i];
    const float *p = frame ? frame + 3u * (size_t)(base - 1u) : n->positions;
    write_name(f, n, i);
    for (uint32_t v = 0; v < n->num_vertices; v++)
      fprintf(f, "v %.9g %.9g %.9g\n", (double)p[3 * v], (double)p[3 * v + 1],
              (double)p[3 * v + 2]);
    for (uint32_t fc = 0; fc < n->num_faces; fc++) {
      fputc('f', f);
      for (uint32_t k = n->face_start[fc]; k < n->face_start[fc + 1]; k++)
        fprintf(f, " %u", (unsigned)(n->face_index[k] + base));
      fputc('\n', f);
    }
    base += n->num_vertices;
  }
  c_locale_pop(&loc);
  int bad = ferror(f);
  bad |= fclose(f) != 0;
  if (bad)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: write error", path);
  return WF_OK;
}

struct WfObjSeqWriter {
  WfioPattern pat;
  const WfScene *scene;
  uint32_t next;
  char *path;
};

int wf_objseq_writer_open(const char *pattern, const WfScene *scene, uint32_t first_index,
                          WfObjSeqWriter **out)
{
  if (!out || !pattern || !scene)
    return wfio_fail(WF_ERR_BAD_ARG, "no pattern or scene given");
  *out = NULL;
  wfio_clear_error();
  WfObjSeqWriter *w = calloc(1, sizeof(*w));
  if (!w)
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  int rc = wfio_pattern_parse(pattern, &w->pat);
  if (rc) {
    free(w);
    return rc;
  }
  w->path = malloc(w->pat.path_cap);
  if (!w->path) {
    wf_objseq_writer_close(w);
    return wfio_fail(WF_ERR_NOMEM, "out of memory");
  }
  w->scene = scene;
  w->next = first_index;
  *out = w;
  return WF_OK;
}

int wf_objseq_writer_write(WfObjSeqWriter *w, const float *frame)
{
  if (!w || !frame)
    return wfio_fail(WF_ERR_BAD_ARG, "no writer or frame given");
  wfio_pattern_format(&w->pat, w->next, w->path);
  int rc = wf_mesh_write_obj(w->path, w->scene, frame);
  if (rc == WF_OK)
    w->next++;
  return rc;
}

void wf_objseq_writer_close(WfObjSeqWriter *w)
{
  if (!w)
    return;
  wfio_pattern_clear(&w->pat);
  free(w->path);
  free(w);
}
