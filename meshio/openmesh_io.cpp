// OpenMesh behind a C interface: OFF, PLY, STL, OM (and OBJ on request).
// Nothing of OpenMesh leaves this file, and no exception crosses it.
// GCC 12 reports -Wmaybe-uninitialized inside libstdc++ for OpenMesh's
// PropertyT<VectorT>::push_back (a default-constructed vector); not ours.
#pragma GCC diagnostic push
#ifndef __clang__
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#pragma GCC diagnostic pop

#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "meshio_private.h"

namespace {

typedef OpenMesh::PolyMesh_ArrayKernelT<> Mesh;

// OpenMesh leaves what it cannot parse uninitialised (an OFF coordinate
// "abc" becomes stack bytes) and drops faces it cannot represent (bad
// indices, fewer than 3 vertices, non-manifold) without a word, or splits
// vertices to add them. So the text formats are checked line by line first
// (file:line: reason), and after loading the counts must be those the
// header declared.
struct Declared {
  long vertices = -1, faces = -1; // -1: the header does not say
};

// Whitespace-separated tokens of one line (comments after '#' dropped).
std::vector<std::string> tokens(const char *line)
{
  std::vector<std::string> out;
  const char *p = line;
  while (*p && *p != '#') {
    while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')
      p++;
    if (!*p || *p == '#')
      break;
    const char *b = p;
    while (*p && *p != ' ' && *p != '\t' && *p != '\r' && *p != '\n' && *p != '#')
      p++;
    out.emplace_back(b, p);
  }
  return out;
}

bool finite_number(const std::string &t)
{
  char *end = nullptr;
  errno = 0;
  double v = std::strtod(t.c_str(), &end);
  return end != t.c_str() && *end == '\0' && std::isfinite(v) && std::fabs(v) <= FLT_MAX;
}

bool integer(const std::string &t, long *v)
{
  char *end = nullptr;
  errno = 0;
  long x = std::strtol(t.c_str(), &end, 10);
  if (end == t.c_str() || *end != '\0' || errno)
    return false;
  *v = x;
  return true;
}

struct LineReader {
  std::FILE *f = nullptr;
  char *buf = nullptr;
  size_t cap = 0;
  unsigned line = 0;
  ~LineReader()
  {
    std::free(buf);
    if (f)
      std::fclose(f);
  }
  // The next line with tokens; false at the end.
  bool next(std::vector<std::string> &t)
  {
    while (getline(&buf, &cap, f) >= 0) {
      line++;
      t = tokens(buf);
      if (!t.empty())
        return true;
    }
    return false;
  }
};

// A vertex line: its first three tokens are finite numbers.
int check_vertex(const char *path, const LineReader &r, const std::vector<std::string> &t,
                 size_t first)
{
  if (t.size() < first + 3)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: a vertex needs 3 coordinates", path,
                     r.line);
  for (size_t a = first; a < first + 3; a++)
    if (!finite_number(t[a]))
      return wfio_fail(WF_MESHIO_ERR_FORMAT,
                       "%s:%u: vertex coordinate \"%s\" is not a finite number", path, r.line,
                       t[a].c_str());
  return WF_OK;
}

// A face line "n i1 .. in ...": n >= 3 and every index in [0, nv).
int check_face(const char *path, const LineReader &r, const std::vector<std::string> &t,
               long nv)
{
  long n = 0;
  if (!integer(t[0], &n))
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: face size \"%s\" is not an integer", path,
                     r.line, t[0].c_str());
  if (n < 3)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: face with %ld vertices (at least 3 needed)",
                     path, r.line, n);
  if ((long)t.size() - 1 < n)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: face of %ld vertices lists %zu", path,
                     r.line, n, t.size() - 1);
  for (long k = 1; k <= n; k++) {
    long idx;
    if (!integer(t[k], &idx))
      return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: face index \"%s\" is not an integer",
                       path, r.line, t[k].c_str());
    if (idx < 0 || idx >= nv)
      return wfio_fail(WF_MESHIO_ERR_FORMAT,
                       "%s:%u: face index %ld out of range (%ld vertices)", path, r.line, idx,
                       nv);
  }
  return WF_OK;
}

int scan_off(const char *path, LineReader &r, Declared *d)
{
  std::vector<std::string> t;
  if (!r.next(t))
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: empty file", path);
  std::string magic = t[0];
  if (magic.size() < 3 || magic.compare(magic.size() - 3, 3, "OFF") != 0)
    return WF_OK; // not ours to judge: OpenMesh says
  if (magic.find_first_of("4n") != std::string::npos || (t.size() > 1 && t[1] == "BINARY"))
    return WF_OK; // homogeneous, n-dimensional or binary OFF: counts only
  // OpenMesh reads uninitialised counts (and reserves by them) when they
  // are on the OFF line or after a comment: refused rather than read
  if (t.size() != 1)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: counts on the %s line are not supported",
                     path, r.line, magic.c_str());
  if (std::strchr(r.buf, '#'))
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: comments are not supported in OFF files",
                     path, r.line);
  // the counts on the next line
  size_t at = 0;
  unsigned magic_line = r.line;
  if (!r.next(t))
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: no vertex and face counts", path, r.line);
  if (r.line != magic_line + 1 || std::strchr(r.buf, '#'))
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: comments are not supported in OFF files",
                     path, r.line);
  long nv, nf;
  if (t.size() < at + 2 || !integer(t[at], &nv) || !integer(t[at + 1], &nf) || nv < 0 ||
      nf < 0)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: bad vertex and face counts", path, r.line);
  if (nv > (long)WF_MAX_VERTICES)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %ld vertices, more than %u", path, nv,
                     unsigned(WF_MAX_VERTICES));
  d->vertices = nv;
  d->faces = nf;
  for (long v = 0; v < nv; v++) {
    if (!r.next(t))
      return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %ld vertices declared, %ld found", path, nv,
                       v);
    if (std::strchr(r.buf, '#'))
      return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: comments are not supported in OFF files",
                       path, r.line);
    if (int rc = check_vertex(path, r, t, 0))
      return rc;
  }
  for (long f = 0; f < nf; f++) {
    if (!r.next(t))
      return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %ld faces declared, %ld found", path, nf, f);
    if (std::strchr(r.buf, '#'))
      return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: comments are not supported in OFF files",
                       path, r.line);
    if (int rc = check_face(path, r, t, nv))
      return rc;
  }
  return WF_OK;
}

int scan_ply(const char *path, LineReader &r, Declared *d)
{
  std::vector<std::string> t;
  if (!r.next(t) || t[0] != "ply")
    return WF_OK;
  bool ascii = false;
  // elements in order: name, count, and for the vertex element the
  // positions of x, y, z; for the face element whether its first
  // property is the index list
  struct Element {
    std::string name;
    long count = 0;
    int props = 0, x = -1, y = -1, z = -1;
    bool list_first = false;
  };
  std::vector<Element> el;
  // OpenMesh loops for ever (and grows) on some broken headers, e.g. one
  // that ends after "element": the header must be complete and well formed
  static const char *const types[] = {
      "char", "uchar", "short", "ushort", "int",   "uint",   "float",   "double",
      "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
  auto is_type = [](const std::string &x) {
    for (const char *ty : types)
      if (x == ty)
        return true;
    return false;
  };
  bool ended = false, has_format = false;
  while (r.next(t)) {
    if (t[0] == "end_header" && t.size() == 1) {
      ended = true;
      break;
    }
    if (t[0] == "comment" || t[0] == "obj_info")
      continue;
    if (t[0] == "format" && t.size() == 3 && !has_format &&
        (t[1] == "ascii" || t[1] == "binary_little_endian" || t[1] == "binary_big_endian")) {
      ascii = t[1] == "ascii";
      has_format = true;
    } else if (t[0] == "element" && t.size() == 3) {
      Element e;
      e.name = t[1];
      if (!integer(t[2], &e.count) || e.count < 0)
        return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: bad element count", path, r.line);
      el.push_back(e);
    } else if (t[0] == "property" && !el.empty() &&
               ((t.size() == 3 && is_type(t[1])) ||
                (t.size() == 5 && t[1] == "list" && is_type(t[2]) && is_type(t[3])))) {
      Element &e = el.back();
      const std::string &name = t.back();
      if (e.props == 0 && t[1] == "list")
        e.list_first = true;
      if (name == "x")
        e.x = e.props;
      else if (name == "y")
        e.y = e.props;
      else if (name == "z")
        e.z = e.props;
      e.props++;
    } else {
      return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: bad PLY header line \"%s\"", path, r.line,
                       t[0].c_str());
    }
  }
  if (!ended || !has_format)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: the PLY header has no %s", path, r.line,
                     has_format ? "end_header" : "format line");
  long nv = -1;
  for (const Element &e : el) {
    if (e.name == "vertex")
      nv = d->vertices = e.count;
    else if (e.name == "face")
      d->faces = e.count;
  }
  if (nv > (long)WF_MAX_VERTICES)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %ld vertices, more than %u", path, nv,
                     unsigned(WF_MAX_VERTICES));
  if (!ascii)
    return WF_OK; // binary: the counts are checked after loading
  for (const Element &e : el) {
    for (long k = 0; k < e.count; k++) {
      if (!r.next(t))
        return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %ld %s elements declared, %ld found", path,
                         e.count, e.name.c_str(), k);
      if (e.name == "vertex" && e.x >= 0 && e.y >= 0 && e.z >= 0) {
        for (int a : {e.x, e.y, e.z}) {
          if ((size_t)a >= t.size())
            return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s:%u: a vertex needs %d values", path,
                             r.line, e.props);
          if (!finite_number(t[(size_t)a]))
            return wfio_fail(WF_MESHIO_ERR_FORMAT,
                             "%s:%u: vertex coordinate \"%s\" is not a finite number", path,
                             r.line, t[(size_t)a].c_str());
        }
      } else if (e.name == "face" && e.list_first) {
        if (int rc = check_face(path, r, t, nv))
          return rc;
      }
    }
  }
  return WF_OK;
}

// ASCII STL: every "vertex" line has 3 finite numbers; the facets are
// counted (binary STL: the count in its header).
int scan_stl(const char *path, LineReader &r, Declared *d)
{
  std::vector<std::string> t;
  if (!r.next(t))
    return WF_OK;
  if (t[0] != "solid") {
    unsigned char hdr[84];
    std::rewind(r.f);
    if (std::fread(hdr, 1, 84, r.f) == 84)
      d->faces = (long)((uint32_t)hdr[80] | (uint32_t)hdr[81] << 8 | (uint32_t)hdr[82] << 16 |
                        (uint32_t)hdr[83] << 24);
    return WF_OK;
  }
  long facets = 0;
  bool binary = false;
  while (r.next(t)) {
    if (t[0] == "facet")
      facets++;
    else if (t[0] == "vertex") {
      if (int rc = check_vertex(path, r, t, 1))
        return rc;
    } else if (t[0] != "outer" && t[0] != "endloop" && t[0] != "endfacet" &&
               t[0] != "endsolid" && t[0] != "solid") {
      binary = true; // a binary STL whose header starts with "solid"
      break;
    }
  }
  if (!binary)
    d->faces = facets;
  return WF_OK;
}

int prescan(const char *path, Declared *d)
{
  LineReader r;
  r.f = std::fopen(path, "rb");
  if (!r.f)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot open: %s", path, std::strerror(errno));
  if (wfio_has_ext(path, ".off"))
    return scan_off(path, r, d);
  if (wfio_has_ext(path, ".ply"))
    return scan_ply(path, r, d);
  if (wfio_has_ext(path, ".stl"))
    return scan_stl(path, r, d);
  return WF_OK;
}

// OpenMesh reports a missing file and a bad file alike; tell them apart here.
int check_readable(const char *path)
{
  std::FILE *f = std::fopen(path, "rb");
  if (!f)
    return wfio_fail(WF_MESHIO_ERR_IO, "%s: cannot open: %s", path, std::strerror(errno));
  std::fclose(f);
  return WF_OK;
}

int load(const char *path, Mesh &mesh)
{
  int rc = check_readable(path);
  if (rc)
    return rc;
  Declared d;
  if ((rc = prescan(path, &d)))
    return rc;
  OpenMesh::IO::Options opt;
  if (!OpenMesh::IO::read_mesh(mesh, path, opt))
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: OpenMesh cannot read this file", path);
  if (mesh.n_vertices() > WF_MAX_VERTICES)
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %zu vertices, more than %u", path,
                     static_cast<size_t>(mesh.n_vertices()), unsigned(WF_MAX_VERTICES));
  // STL has no shared vertices (OpenMesh merges equal points), so only
  // its faces are counted
  if (d.vertices >= 0 && (long)mesh.n_vertices() != d.vertices)
    return wfio_fail(WF_MESHIO_ERR_FORMAT,
                     "%s: %ld vertices declared, %zu loaded (faces that cannot be represented "
                     "were split off: non-manifold?)",
                     path, d.vertices, static_cast<size_t>(mesh.n_vertices()));
  if (d.faces >= 0 && (long)mesh.n_faces() != d.faces)
    return wfio_fail(WF_MESHIO_ERR_FORMAT,
                     "%s: %ld faces declared, %zu loaded (the others have bad indices, "
                     "repeated vertices or are non-manifold)",
                     path, d.faces, static_cast<size_t>(mesh.n_faces()));
  return WF_OK;
}

int copy_points(const char *path, const Mesh &mesh, float *out)
{
  for (auto vh : mesh.vertices()) {
    const Mesh::Point &p = mesh.point(vh);
    for (int a = 0; a < 3; a++) {
      if (!std::isfinite(p[a]))
        return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: vertex %d has a non-finite coordinate",
                         path, vh.idx());
      out[3 * static_cast<size_t>(vh.idx()) + a] = p[a];
    }
  }
  return WF_OK;
}

} // namespace

extern "C" int wfio_openmesh_read(const char *path, WfioMesh *out)
{
  std::memset(out, 0, sizeof(*out));
  try {
    Mesh mesh;
    int rc = load(path, mesh);
    if (rc)
      return rc;
    const size_t nv = mesh.n_vertices(), nf = mesh.n_faces();
    size_t total = 0;
    for (auto fh : mesh.faces())
      total += mesh.valence(fh);
    if (total > WF_MAX_FACE_INDICES)
      return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %zu face indices, more than %u", path, total,
                       unsigned(WF_MAX_FACE_INDICES));
    out->positions = static_cast<float *>(std::malloc((nv ? 3 * nv : 1) * sizeof(float)));
    out->face_start = static_cast<uint32_t *>(std::malloc((nf + 1) * sizeof(uint32_t)));
    out->face_index =
        static_cast<uint32_t *>(std::malloc((total ? total : 1) * sizeof(uint32_t)));
    if (!out->positions || !out->face_start || !out->face_index) {
      wfio_mesh_clear(out);
      return wfio_fail(WF_ERR_NOMEM, "%s: out of memory", path);
    }
    out->num_vertices = static_cast<uint32_t>(nv);
    out->num_faces = static_cast<uint32_t>(nf);
    rc = copy_points(path, mesh, out->positions);
    if (rc) {
      wfio_mesh_clear(out);
      return rc;
    }
    uint32_t k = 0, f = 0;
    out->face_start[0] = 0;
    for (auto fh : mesh.faces()) {
      for (auto vh : mesh.fv_range(fh))
        out->face_index[k++] = static_cast<uint32_t>(vh.idx());
      out->face_start[++f] = k;
    }
    return WF_OK;
  } catch (const std::bad_alloc &) {
    wfio_mesh_clear(out);
    return wfio_fail(WF_ERR_NOMEM, "%s: out of memory", path);
  } catch (const std::exception &e) {
    wfio_mesh_clear(out);
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: OpenMesh failed: %s", path, e.what());
  } catch (...) {
    wfio_mesh_clear(out);
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: OpenMesh failed", path);
  }
}

extern "C" int wfio_openmesh_positions(const char *path, float *frame, uint32_t num_vertices,
                                       uint32_t *count)
{
  try {
    Mesh mesh;
    int rc = load(path, mesh);
    if (rc)
      return rc;
    const uint32_t nv = static_cast<uint32_t>(mesh.n_vertices());
    if (count)
      *count = nv;
    if (!frame)
      return WF_OK;
    if (nv != num_vertices)
      return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: %u vertices, the scene has %u", path, nv,
                       num_vertices);
    return copy_points(path, mesh, frame);
  } catch (const std::bad_alloc &) {
    return wfio_fail(WF_ERR_NOMEM, "%s: out of memory", path);
  } catch (const std::exception &e) {
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: OpenMesh failed: %s", path, e.what());
  } catch (...) {
    return wfio_fail(WF_MESHIO_ERR_FORMAT, "%s: OpenMesh failed", path);
  }
}
