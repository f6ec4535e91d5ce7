// OpenMesh behind a C interface: OFF, PLY, STL, OM (and OBJ on request).
// Nothing of OpenMesh leaves this file, and no exception crosses it.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <vector>

#include "meshio_private.h"

namespace {

typedef OpenMesh::PolyMesh_ArrayKernelT<> Mesh;

// OpenMesh reports a missing file and a bad file alike; tell them apart here.
int check_readable(const char *path)
{
  std::FILE *f = std::fopen(path, "rb");
  if (!f)
    return wfio_fail(WF_ERR_IO, "%s: cannot open: %s", path, std::strerror(errno));
  std::fclose(f);
  return WF_OK;
}

int load(const char *path, Mesh &mesh)
{
  int rc = check_readable(path);
  if (rc)
    return rc;
  OpenMesh::IO::Options opt;
  if (!OpenMesh::IO::read_mesh(mesh, path, opt))
    return wfio_fail(WF_ERR_FORMAT, "%s: OpenMesh cannot read this file", path);
  if (mesh.n_vertices() > WF_MAX_VERTICES)
    return wfio_fail(WF_ERR_FORMAT, "%s: %zu vertices, more than %u", path,
                     static_cast<size_t>(mesh.n_vertices()), unsigned(WF_MAX_VERTICES));
  return WF_OK;
}

int copy_points(const char *path, const Mesh &mesh, float *out)
{
  for (auto vh : mesh.vertices()) {
    const Mesh::Point &p = mesh.point(vh);
    for (int a = 0; a < 3; a++) {
      if (!std::isfinite(p[a]))
        return wfio_fail(WF_ERR_FORMAT, "%s: vertex %d has a non-finite coordinate", path,
                         vh.idx());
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
      return wfio_fail(WF_ERR_FORMAT, "%s: %zu face indices, more than %u", path, total,
                       unsigned(WF_MAX_FACE_INDICES));
    out->positions = static_cast<float *>(std::malloc((nv ? 3 * nv : 1) * sizeof(float)));
    out->face_start = static_cast<uint32_t *>(std::malloc((nf + 1) * sizeof(uint32_t)));
    out->face_index = static_cast<uint32_t *>(std::malloc((total ? total : 1) * sizeof(uint32_t)));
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
    return wfio_fail(WF_ERR_FORMAT, "%s: OpenMesh failed: %s", path, e.what());
  } catch (...) {
    wfio_mesh_clear(out);
    return wfio_fail(WF_ERR_FORMAT, "%s: OpenMesh failed", path);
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
      return wfio_fail(WF_ERR_FORMAT, "%s: %u vertices, the scene has %u", path, nv,
                       num_vertices);
    return copy_points(path, mesh, frame);
  } catch (const std::bad_alloc &) {
    return wfio_fail(WF_ERR_NOMEM, "%s: out of memory", path);
  } catch (const std::exception &e) {
    return wfio_fail(WF_ERR_FORMAT, "%s: OpenMesh failed: %s", path, e.what());
  } catch (...) {
    return wfio_fail(WF_ERR_FORMAT, "%s: OpenMesh failed", path);
  }
}
