// Software wireframe rasteriser behind wfraster.h.
//
// Per frame: every vertex is transformed once into clip space and, when in
// front of the near plane, to pixel coordinates; every unique edge is then
// clipped (near plane in clip space, viewport in screen space) and drawn as a
// Xiaolin Wu line with subpixel endpoints into a float coverage buffer.
// Coverage combines as 1 - (1 - a)(1 - b), which is order independent, so the
// image does not depend on edge order and dense regions saturate smoothly to
// the line colour. A last pass maps coverage to the output format.

#include "wfraster.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace {

// Guard band around the coverage buffer, so that the two-pixel footprint of
// a Wu line clipped to [-1, W] x [-1, H] never needs a bounds check.
constexpr int kGuard = 2;

struct Vertex {
  float cx, cy, cw; // clip space (z is not needed: no depth buffer)
  float sx, sy;     // Wu coordinates (pixel centres on integers)
  int state;        // 0 non-finite, 1 in front of the near plane, 2 behind
};

struct Edge {
  uint32_t a, b;
};

// floor() for the small range the clipped coordinates live in; cheaper than
// std::floor in the inner loop.
inline int ifloor(float v)
{
  int i = (int)v;
  return i - (v < (float)i);
}
inline float fpart(float v)
{
  return v - (float)ifloor(v);
}
inline float rfpart(float v)
{
  return 1.0f - fpart(v);
}

void fill_row(uint8_t *out, int n, uint32_t word)
{
  for (int i = 0; i < n; i++)
    std::memcpy(out + 4 * (size_t)i, &word, 4);
}

bool valid_size(int w, int h)
{
  return w >= 1 && h >= 1 && w <= WF_RASTER_MAX_SIZE && h <= WF_RASTER_MAX_SIZE;
}

} // namespace

struct WfRaster {
  int width = 0, height = 0;
  uint32_t num_vertices = 0;
  std::vector<Edge> edges;
  std::vector<uint32_t> triangles; // fan-triangulated faces, for hidden lines
  std::vector<float> depth;        // width * height inverse depths (0 = empty)
  bool hidden = false;
  float depth_tolerance = 1.0f; // a line pixel hides behind z_surface * this
  std::vector<float> reference; // 3 * num_vertices
  std::vector<Vertex> verts;    // num_vertices
  std::vector<float> cover;     // (width + 2G) * (height + 2G)
  int cover_stride = 0;

  // camera
  double azimuth = WF_RASTER_DEFAULT_AZIMUTH;
  double elevation = WF_RASTER_DEFAULT_ELEVATION;
  double distance = WF_RASTER_DEFAULT_DISTANCE;
  double fov = WF_RASTER_DEFAULT_FOV;
  glm::dvec3 center{0.0};
  double radius = 1.0;
  // derived, updated by update_camera()
  glm::mat4 mvp{1.0f};
  float near_w = 0.01f;
  float cue_near = 0.0f, cue_scale = 0.0f; // intensity = 1 - (w - near) * scale
  double depth_cue = WF_RASTER_DEFAULT_DEPTH_CUE;
  float min_intensity = 0.0f;

  // colours
  uint8_t line[4] = {255, 255, 255, 255};
  uint8_t bg[4] = {0, 0, 0, 255};
  uint8_t lut[4][256]; // output byte per channel (R, G, B, A) per coverage

  size_t drawn = 0;
  // Cover cells touched by the current frame (Wu coordinates, guard band
  // included); only these are composed and cleared again.
  int box_x0 = 0, box_y0 = 0, box_x1 = -1, box_y1 = -1;

  void update_camera();
  void update_lut();
  void plot(int x, int y, float a, float z)
  {
    // Hidden lines: skip the pixel when a surface is clearly nearer.
    if (hidden && (unsigned)x < (unsigned)width && (unsigned)y < (unsigned)height &&
        z < depth[(size_t)y * (size_t)width + (size_t)x] * depth_tolerance)
      return;
    float &p = cover[(size_t)(y + kGuard) * cover_stride + (size_t)(x + kGuard)];
    p += a * (1.0f - p);
  }
  void wu_line(float x0, float y0, float i0, float z0, float x1, float y1, float i1, float z1);
  void fill_depth();
  void draw_edge(const Vertex &p, const Vertex &q);
  float intensity(float w) const
  {
    float i = 1.0f - (w - cue_near) * cue_scale;
    return std::min(1.0f, std::max(min_intensity, i));
  }
  void to_screen(float cx, float cy, float cw, float *sx, float *sy) const
  {
    float inv = 1.0f / cw;
    *sx = (cx * inv * 0.5f + 0.5f) * (float)width - 0.5f;
    *sy = (0.5f - cy * inv * 0.5f) * (float)height - 0.5f;
  }
};

void WfRaster::update_camera()
{
  const double deg = 3.14159265358979323846 / 180.0;
  double half = 0.5 * fov * deg;
  // The bounding sphere just fits the narrower of the two fields of view.
  double fit = radius / std::sin(half);
  double d = fit * distance;
  double az = azimuth * deg, el = elevation * deg;
  glm::dvec3 dir(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));
  glm::dvec3 eye = center + d * dir;
  double aspect = (double)width / (double)height;
  double fovy = 2.0 * half;
  if (aspect < 1.0)
    fovy = 2.0 * std::atan(std::tan(half) / aspect);
  double znear = std::max(d * 1e-3, d - 4.0 * radius);
  double zfar = d + 4.0 * radius;
  glm::dmat4 view = glm::lookAt(eye, center, glm::dvec3(0.0, 1.0, 0.0));
  glm::dmat4 proj = glm::perspective(fovy, aspect, znear, zfar);
  mvp = glm::mat4(proj * view);
  near_w = (float)znear;
  // Depth cueing spans the bounding sphere: w runs from d - r to d + r.
  double cn = std::max(znear, d - radius);
  double cf = d + radius;
  cue_near = (float)cn;
  // A line pixel counts as hidden only when a surface is nearer by more than
  // 2% of the model's radius: edges lie on their own faces.
  depth_tolerance = (float)(1.0 / (1.0 + 0.02 * radius / std::max(d, 1e-12)));
  cue_scale = (float)(depth_cue / std::max(cf - cn, 1e-12));
  min_intensity = (float)(1.0 - depth_cue);
}

void WfRaster::update_lut()
{
  float la = line[3] / 255.0f;
  for (int q = 0; q < 256; q++) {
    float c = (q / 255.0f) * la;
    for (int ch = 0; ch < 3; ch++) {
      float v = bg[ch] + ((float)line[ch] - (float)bg[ch]) * c;
      lut[ch][q] = (uint8_t)std::lround(std::min(255.0f, std::max(0.0f, v)));
    }
    float a = bg[3] + (255.0f - (float)bg[3]) * c;
    lut[3][q] = (uint8_t)std::lround(std::min(255.0f, std::max(0.0f, a)));
  }
}

// Xiaolin Wu's line with subpixel endpoints; intensity and inverse depth
// (z, linear in screen space) interpolated along the major axis. Endpoints
// must lie in [-1, W] x [-1, H].
void WfRaster::wu_line(float x0, float y0, float i0, float z0, float x1, float y1, float i1,
                       float z1)
{
  bool steep = std::fabs(y1 - y0) > std::fabs(x1 - x0);
  if (steep) {
    std::swap(x0, y0);
    std::swap(x1, y1);
  }
  if (x0 > x1) {
    std::swap(x0, x1);
    std::swap(y0, y1);
    std::swap(i0, i1);
    std::swap(z0, z1);
  }
  float dx = x1 - x0, dy = y1 - y0;
  float grad = dx > 1e-6f ? dy / dx : 0.0f;
  // Wu coverage sums to 1 per column; a diagonal line is sqrt(2) longer per
  // column, so scale it up to keep all directions equally bright.
  float boost = std::sqrt(1.0f + grad * grad);
  float di = dx > 1e-6f ? (i1 - i0) / dx : 0.0f;
  float dz = dx > 1e-6f ? (z1 - z0) / dx : 0.0f;

  float xend = (float)ifloor(x0 + 0.5f);
  float yend = y0 + grad * (xend - x0);
  float xgap = rfpart(x0 + 0.5f);
  int xp1 = (int)xend;
  int yp1 = ifloor(yend);
  float ia = std::min(1.0f, i0 * boost);
  if (steep) {
    plot(yp1, xp1, rfpart(yend) * xgap * ia, z0);
    plot(yp1 + 1, xp1, fpart(yend) * xgap * ia, z0);
  } else {
    plot(xp1, yp1, rfpart(yend) * xgap * ia, z0);
    plot(xp1, yp1 + 1, fpart(yend) * xgap * ia, z0);
  }
  float intery = yend + grad;

  xend = (float)ifloor(x1 + 0.5f);
  yend = y1 + grad * (xend - x1);
  xgap = fpart(x1 + 0.5f);
  int xp2 = (int)xend;
  int yp2 = ifloor(yend);
  float ib = std::min(1.0f, i1 * boost);
  if (steep) {
    plot(yp2, xp2, rfpart(yend) * xgap * ib, z1);
    plot(yp2 + 1, xp2, fpart(yend) * xgap * ib, z1);
  } else {
    plot(xp2, yp2, rfpart(yend) * xgap * ib, z1);
    plot(xp2, yp2 + 1, fpart(yend) * xgap * ib, z1);
  }

  float in = (i0 + di * ((float)xp1 + 1.0f - x0)) * boost;
  float dib = di * boost;
  float z = z0 + dz * ((float)xp1 + 1.0f - x0);
  if (steep) {
    for (int x = xp1 + 1; x < xp2; x++) {
      int y = ifloor(intery);
      float f = intery - (float)y, a = std::min(1.0f, in);
      plot(y, x, (1.0f - f) * a, z);
      plot(y + 1, x, f * a, z);
      intery += grad;
      in += dib;
      z += dz;
    }
  } else {
    for (int x = xp1 + 1; x < xp2; x++) {
      int y = ifloor(intery);
      float f = intery - (float)y, a = std::min(1.0f, in);
      plot(x, y, (1.0f - f) * a, z);
      plot(x, y + 1, f * a, z);
      intery += grad;
      in += dib;
      z += dz;
    }
  }
}

// Rasterises every triangle in front of the near plane into the inverse
// depth buffer (nearest wins), sampling at pixel centres.
void WfRaster::fill_depth()
{
  std::fill(depth.begin(), depth.end(), 0.0f);
  const size_t n = triangles.size() / 3;
  for (size_t t = 0; t < n; t++) {
    const Vertex &a = verts[triangles[3 * t]], &b = verts[triangles[3 * t + 1]],
                 &c = verts[triangles[3 * t + 2]];
    if (a.state != 1 || b.state != 1 || c.state != 1)
      continue;
    float area = (b.sx - a.sx) * (c.sy - a.sy) - (b.sy - a.sy) * (c.sx - a.sx);
    if (!(std::fabs(area) > 1e-12f))
      continue;
    float x0 = std::min(a.sx, std::min(b.sx, c.sx));
    float x1 = std::max(a.sx, std::max(b.sx, c.sx));
    float y0 = std::min(a.sy, std::min(b.sy, c.sy));
    float y1 = std::max(a.sy, std::max(b.sy, c.sy));
    if (x1 < 0.0f || y1 < 0.0f || x0 > (float)(width - 1) || y0 > (float)(height - 1))
      continue;
    int ix0 = std::max(0, ifloor(x0) + 1), ix1 = std::min(width - 1, ifloor(x1));
    int iy0 = std::max(0, ifloor(y0) + 1), iy1 = std::min(height - 1, ifloor(y1));
    if (x0 == (float)ifloor(x0))
      ix0 = std::max(0, ifloor(x0));
    if (y0 == (float)ifloor(y0))
      iy0 = std::max(0, ifloor(y0));
    float inv = 1.0f / area;
    float za = 1.0f / a.cw, zb = 1.0f / b.cw, zc = 1.0f / c.cw;
    for (int y = iy0; y <= iy1; y++) {
      float py = (float)y;
      float *row = &depth[(size_t)y * (size_t)width];
      for (int x = ix0; x <= ix1; x++) {
        float px = (float)x;
        float l0 = ((b.sx - px) * (c.sy - py) - (b.sy - py) * (c.sx - px)) * inv;
        float l1 = ((c.sx - px) * (a.sy - py) - (c.sy - py) * (a.sx - px)) * inv;
        float l2 = 1.0f - l0 - l1;
        if (l0 < 0.0f || l1 < 0.0f || l2 < 0.0f)
          continue;
        float z = l0 * za + l1 * zb + l2 * zc;
        if (z > row[x])
          row[x] = z;
      }
    }
  }
}

void WfRaster::draw_edge(const Vertex &p, const Vertex &q)
{
  float x0, y0, w0, x1, y1, w1;
  if (p.state == 1 && q.state == 1) {
    x0 = p.sx;
    y0 = p.sy;
    w0 = p.cw;
    x1 = q.sx;
    y1 = q.sy;
    w1 = q.cw;
  } else {
    if (p.state == 2 && q.state == 2)
      return;
    // One end behind the near plane w = near_w: cut it there (w is linear
    // along the segment in clip space).
    float pcx = p.cx, pcy = p.cy, pcw = p.cw;
    float qcx = q.cx, qcy = q.cy, qcw = q.cw;
    float t = (near_w - pcw) / (qcw - pcw);
    if (p.state == 2) {
      pcx += t * (qcx - pcx);
      pcy += t * (qcy - pcy);
      pcw = near_w;
    } else {
      qcx = pcx + t * (qcx - pcx);
      qcy = pcy + t * (qcy - pcy);
      qcw = near_w;
    }
    to_screen(pcx, pcy, pcw, &x0, &y0);
    to_screen(qcx, qcy, qcw, &x1, &y1);
    w0 = pcw;
    w1 = qcw;
  }

  // Liang-Barsky against the guarded viewport [-1, W] x [-1, H].
  float t0 = 0.0f, t1 = 1.0f;
  const float dx = x1 - x0, dy = y1 - y0;
  const float pv[4] = {-dx, dx, -dy, dy};
  const float qv[4] = {x0 + 1.0f, (float)width - x0, y0 + 1.0f, (float)height - y0};
  for (int k = 0; k < 4; k++) {
    if (pv[k] == 0.0f) {
      if (qv[k] < 0.0f)
        return;
    } else {
      float r = qv[k] / pv[k];
      if (pv[k] < 0.0f) {
        if (r > t1)
          return;
        if (r > t0)
          t0 = r;
      } else {
        if (r < t0)
          return;
        if (r < t1)
          t1 = r;
      }
    }
  }
  if (!(t0 <= t1))
    return; // NaN from a degenerate projection ends here too
  float ax = x0 + t0 * dx, ay = y0 + t0 * dy;
  float bx = x0 + t1 * dx, by = y0 + t1 * dy;
  // Clamp against float rounding so the guard band is never overrun.
  ax = std::min((float)width, std::max(-1.0f, ax));
  bx = std::min((float)width, std::max(-1.0f, bx));
  ay = std::min((float)height, std::max(-1.0f, ay));
  by = std::min((float)height, std::max(-1.0f, by));
  // Depth is interpolated in screen space: exact enough for a cue.
  float wa = w0 + t0 * (w1 - w0), wb = w0 + t1 * (w1 - w0);
  // 1/w is what varies linearly on the screen; t0/t1 are screen fractions.
  float za = 1.0f / w0 + t0 * (1.0f / w1 - 1.0f / w0);
  float zb = 1.0f / w0 + t1 * (1.0f / w1 - 1.0f / w0);
  wu_line(ax, ay, intensity(wa), za, bx, by, intensity(wb), zb);
  drawn++;
  // Wu touches floor(v) and floor(v) + 1 around each coordinate.
  box_x0 = std::min(box_x0, ifloor(std::min(ax, bx)) - 1);
  box_y0 = std::min(box_y0, ifloor(std::min(ay, by)) - 1);
  box_x1 = std::max(box_x1, ifloor(std::max(ax, bx)) + 2);
  box_y1 = std::max(box_y1, ifloor(std::max(ay, by)) + 2);
}

extern "C" {

WfRaster *wf_raster_new(const WfScene *scene, int width, int height, int *status)
{
  int st = WF_OK;
  WfRaster *r = nullptr;
  if (!scene || !valid_size(width, height) || (scene->num_nodes > 0 && !scene->nodes) ||
      scene->num_vertices > WF_MAX_VERTICES) {
    st = WF_ERR_BAD_ARG;
    goto fail;
  }
  r = new (std::nothrow) WfRaster;
  if (!r) {
    st = WF_ERR_NOMEM;
    goto fail;
  }
  try {
    r->num_vertices = scene->num_vertices;
    r->reference.resize((size_t)scene->num_vertices * 3);
    r->verts.resize(scene->num_vertices);
    std::vector<uint64_t> keys;
    uint64_t offset = 0, total_indices = 0;
    for (uint32_t n = 0; n < scene->num_nodes; n++) {
      const WfNode &node = scene->nodes[n];
      if (offset + node.num_vertices > scene->num_vertices ||
          (node.num_vertices && !node.positions) ||
          (node.num_faces && (!node.face_start || !node.face_index))) {
        st = WF_ERR_BAD_ARG;
        goto fail;
      }
      std::memcpy(&r->reference[offset * 3], node.positions,
                  sizeof(float) * 3 * node.num_vertices);
      if (node.num_faces) {
        if (node.face_start[0] != 0) {
          st = WF_ERR_BAD_ARG;
          goto fail;
        }
        total_indices += node.face_start[node.num_faces];
        if (total_indices > WF_MAX_FACE_INDICES) {
          st = WF_ERR_BAD_ARG;
          goto fail;
        }
        keys.reserve(keys.size() + node.face_start[node.num_faces]);
      }
      for (uint32_t f = 0; f < node.num_faces; f++) {
        uint32_t s = node.face_start[f], e = node.face_start[f + 1];
        if (e < s || e > node.face_start[node.num_faces]) {
          st = WF_ERR_BAD_ARG;
          goto fail;
        }
        uint32_t count = e - s;
        if (count < 2)
          continue;
        for (uint32_t k = 1; k + 1 < count; k++) {
          uint32_t t[3] = {node.face_index[s], node.face_index[s + k],
                           node.face_index[s + k + 1]};
          if (t[0] < node.num_vertices && t[1] < node.num_vertices && t[2] < node.num_vertices)
            for (uint32_t v : t)
              r->triangles.push_back((uint32_t)(offset + v));
        }
        // A 2-vertex "face" is one edge, not a closed loop of two.
        uint32_t loops = count == 2 ? 1 : count;
        for (uint32_t k = 0; k < loops; k++) {
          uint32_t a = node.face_index[s + k];
          uint32_t b = node.face_index[s + (k + 1) % count];
          if (a >= node.num_vertices || b >= node.num_vertices) {
            st = WF_ERR_BAD_ARG;
            goto fail;
          }
          if (a == b)
            continue;
          uint64_t ga = offset + a, gb = offset + b;
          if (ga > gb)
            std::swap(ga, gb);
          keys.push_back((ga << 32) | gb);
        }
      }
      offset += node.num_vertices;
    }
    if (offset != scene->num_vertices) {
      st = WF_ERR_BAD_ARG;
      goto fail;
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    r->edges.resize(keys.size());
    for (size_t i = 0; i < keys.size(); i++)
      r->edges[i] = Edge{(uint32_t)(keys[i] >> 32), (uint32_t)keys[i]};
  } catch (const std::bad_alloc &) {
    st = WF_ERR_NOMEM;
    goto fail;
  }
  st = wf_raster_set_size(r, width, height);
  if (st != WF_OK)
    goto fail;
  if (wf_raster_fit(r, nullptr) != WF_OK) {
    // No finite vertex (or none at all): a unit sphere at the origin.
    r->center = glm::dvec3(0.0);
    r->radius = 1.0;
    r->update_camera();
  }
  r->update_lut();
  if (status)
    *status = WF_OK;
  return r;

fail:
  delete r;
  if (status)
    *status = st;
  return nullptr;
}

void wf_raster_free(WfRaster *r)
{
  delete r;
}

int wf_raster_set_size(WfRaster *r, int width, int height)
{
  if (!r || !valid_size(width, height))
    return WF_ERR_BAD_ARG;
  size_t stride = (size_t)width + 2 * kGuard;
  size_t rows = (size_t)height + 2 * kGuard;
  try {
    std::vector<float> cover(stride * rows, 0.0f);
    std::vector<float> depth((size_t)width * (size_t)height, 0.0f);
    r->cover.swap(cover);
    r->depth.swap(depth);
  } catch (const std::bad_alloc &) {
    return WF_ERR_NOMEM;
  }
  r->cover_stride = (int)stride;
  r->width = width;
  r->height = height;
  r->update_camera();
  return WF_OK;
}

int wf_raster_set_camera(WfRaster *r, double azimuth, double elevation, double distance,
                         double fov)
{
  if (!r || !std::isfinite(azimuth) || !(elevation >= -89.9 && elevation <= 89.9) ||
      !(distance >= 0.01 && distance <= 100.0) || !(fov >= 1.0 && fov <= 170.0))
    return WF_ERR_BAD_ARG;
  r->azimuth = std::fmod(azimuth, 360.0);
  r->elevation = elevation;
  r->distance = distance;
  r->fov = fov;
  r->update_camera();
  return WF_OK;
}

int wf_raster_fit(WfRaster *r, const float *frame)
{
  if (!r)
    return WF_ERR_BAD_ARG;
  const float *v = frame ? frame : r->reference.data();
  double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL};
  double hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  uint32_t finite = 0;
  for (uint32_t i = 0; i < r->num_vertices; i++) {
    const float *p = v + 3 * (size_t)i;
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      continue;
    finite++;
    for (int k = 0; k < 3; k++) {
      lo[k] = std::min(lo[k], (double)p[k]);
      hi[k] = std::max(hi[k], (double)p[k]);
    }
  }
  if (!finite)
    return WF_ERR_BAD_ARG;
  glm::dvec3 a(lo[0], lo[1], lo[2]), b(hi[0], hi[1], hi[2]);
  r->center = 0.5 * (a + b);
  double rad = 0.5 * glm::length(b - a);
  if (!(rad > 1e-9 * std::max(1.0, glm::length(r->center))))
    rad = std::max(1.0, glm::length(r->center)) * 1e-3; // a single point
  r->radius = rad;
  r->update_camera();
  return WF_OK;
}

void wf_raster_set_colors(WfRaster *r, const uint8_t line[4], const uint8_t background[4])
{
  if (!r)
    return;
  if (line)
    std::memcpy(r->line, line, 4);
  if (background)
    std::memcpy(r->bg, background, 4);
  r->update_lut();
}

int wf_raster_set_depth_cue(WfRaster *r, double strength)
{
  if (!r || !(strength >= 0.0 && strength <= 1.0))
    return WF_ERR_BAD_ARG;
  r->depth_cue = strength;
  r->update_camera();
  return WF_OK;
}

int wf_raster_draw(WfRaster *r, const float *frame, uint8_t *pixels, int stride,
                   WfRasterFormat format)
{
  if (!r || !pixels || stride < 4 * r->width ||
      (format != WF_RASTER_RGBA && format != WF_RASTER_BGRX))
    return WF_ERR_BAD_ARG;
  const float *v = frame ? frame : r->reference.data();
  const glm::mat4 &m = r->mvp;

  for (uint32_t i = 0; i < r->num_vertices; i++) {
    const float *p = v + 3 * (size_t)i;
    Vertex &o = r->verts[i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      o.state = 0;
      continue;
    }
    // Row x of the clip-space result; glm is column-major: m[col][row].
    o.cx = m[0][0] * p[0] + m[1][0] * p[1] + m[2][0] * p[2] + m[3][0];
    o.cy = m[0][1] * p[0] + m[1][1] * p[1] + m[2][1] * p[2] + m[3][1];
    o.cw = m[0][3] * p[0] + m[1][3] * p[1] + m[2][3] * p[2] + m[3][3];
    if (!std::isfinite(o.cx) || !std::isfinite(o.cy) || !std::isfinite(o.cw)) {
      o.state = 0;
    } else if (o.cw >= r->near_w) {
      o.state = 1;
      r->to_screen(o.cx, o.cy, o.cw, &o.sx, &o.sy);
    } else {
      o.state = 2;
    }
  }

  // The cover is all zero here: every draw clears what it touched.
  r->drawn = 0;
  r->box_x0 = r->width;
  r->box_y0 = r->height;
  r->box_x1 = -1;
  r->box_y1 = -1;
  if (r->hidden)
    r->fill_depth();
  for (const Edge &e : r->edges) {
    const Vertex &a = r->verts[e.a], &b = r->verts[e.b];
    if (a.state == 0 || b.state == 0)
      continue;
    r->draw_edge(a, b);
  }

  // Coverage to pixels through the per-channel tables.
  const uint8_t(*lut)[256] = r->lut;
  const int W = r->width;
  int ir = 0, ig = 1, ib = 2;
  if (format == WF_RASTER_BGRX) {
    ir = 2;
    ib = 0;
  }
  const bool rgba = format == WF_RASTER_RGBA;
  uint8_t bgpx[4];
  bgpx[ir] = lut[0][0];
  bgpx[ig] = lut[1][0];
  bgpx[ib] = lut[2][0];
  bgpx[3] = rgba ? lut[3][0] : 255;
  uint32_t bgword;
  std::memcpy(&bgword, bgpx, 4);
  const int H = r->height;
  const int bx0 = std::max(0, r->box_x0), bx1 = std::min(W - 1, r->box_x1);
  const int by0 = std::max(0, r->box_y0), by1 = std::min(H - 1, r->box_y1);
  for (int y = 0; y < H; y++) {
    uint8_t *row = pixels + (size_t)y * (size_t)stride;
    if (y < by0 || y > by1 || bx0 > bx1) {
      fill_row(row, W, bgword);
      continue;
    }
    fill_row(row, bx0, bgword);
    const float *c = &r->cover[(size_t)(y + kGuard) * r->cover_stride + kGuard];
    uint8_t *out = row + 4 * (size_t)bx0;
    for (int x = bx0; x <= bx1; x++, out += 4) {
      float cv = c[x];
      if (cv <= 0.0f) {
        std::memcpy(out, &bgword, 4);
        continue;
      }
      int q = (int)(cv * 255.0f + 0.5f);
      if (q > 255)
        q = 255;
      out[ir] = lut[0][q];
      out[ig] = lut[1][q];
      out[ib] = lut[2][q];
      out[3] = rgba ? lut[3][q] : 255;
    }
    fill_row(row + 4 * (size_t)(bx1 + 1), W - 1 - bx1, bgword);
  }

  // Leave the cover all zero for the next frame, guard band included.
  if (r->box_x0 <= r->box_x1 && r->box_y0 <= r->box_y1) {
    int cx0 = std::max(-kGuard, r->box_x0), cx1 = std::min(W + kGuard - 1, r->box_x1);
    int cy0 = std::max(-kGuard, r->box_y0), cy1 = std::min(H + kGuard - 1, r->box_y1);
    for (int y = cy0; y <= cy1; y++)
      std::memset(&r->cover[(size_t)(y + kGuard) * r->cover_stride + (size_t)(cx0 + kGuard)],
                  0, sizeof(float) * (size_t)(cx1 - cx0 + 1));
  }
  return WF_OK;
}

void wf_raster_set_hidden_lines(WfRaster *r, int enable)
{
  if (r)
    r->hidden = enable != 0;
}

size_t wf_raster_num_edges(const WfRaster *r)
{
  return r ? r->edges.size() : 0;
}

size_t wf_raster_drawn_edges(const WfRaster *r)
{
  return r ? r->drawn : 0;
}

int wf_raster_project(const WfRaster *r, const float xyz[3], float *x, float *y, float *depth)
{
  if (!r || !xyz)
    return WF_ERR_BAD_ARG;
  glm::vec4 c = r->mvp * glm::vec4(xyz[0], xyz[1], xyz[2], 1.0f);
  if (!(c.w >= r->near_w))
    return WF_ERR_BAD_ARG;
  float sx, sy;
  r->to_screen(c.x, c.y, c.w, &sx, &sy);
  if (x)
    *x = sx + 0.5f;
  if (y)
    *y = sy + 0.5f;
  if (depth)
    *depth = c.w;
  return WF_OK;
}

} // extern "C"
