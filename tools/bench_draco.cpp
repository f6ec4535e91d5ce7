/*
 * bench_draco: the Draco peer of the peer benchmark (tools/bench_rd.py; the
 * common options and the JSON line in bench_peer.h), through the library
 * API of Draco 1.5 (libdraco-dev).
 *
 *   bench_draco --mesh mesh.obj --animation anim.pc2 --qp B [--cl 10]
 *               [--box frame|sequence]
 *
 * Every frame is one Draco mesh (the model's faces, fan-triangulated, and
 * the frame's positions), coded on its own as the draco_encoder CLI does
 * with -qp B -cl C (edgebreaker, speed options 10 - C): the positions on a
 * B-bit grid over the largest side of the frame's own bounding box, or with
 * --box sequence over the sequence's (the same grid for every frame, that
 * of bench_xz --bits B). The bytes and the
 * times are those of these plain streams. Draco reorders the vertices, so
 * the error is measured on a second encode of each frame (not timed) whose
 * mesh carries each vertex's original index as an extra integer attribute:
 * its decoded positions are put back in the original order through that
 * index, and they must be exactly the positions the plain stream decodes to
 * (the same multiset) and each coordinate within half a step of the
 * original, or the program fails. Draco codes the connectivity in every
 * frame; its cost, the size of the same mesh with every position at the
 * origin (the prediction residuals all zero), is subtracted from every frame
 * ("bytes"; "params" has the connectivity bytes per frame and the whole).
 */
#include <draco/compression/decode.h>
#include <draco/compression/expert_encode.h>
#include <draco/mesh/mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "bench_peer.h"

namespace {

struct Peer {
  draco::Mesh mesh;
  int pos = -1;
  int qp = 11;
  int speed = 0;
  float origin[3] = {0, 0, 0};
  float range = 1;
  bool frame_box = true; /* Draco's own box of the frame, else origin and range */
};

void set_positions(Peer &p, const float *frame, uint32_t nv)
{
  draco::PointAttribute *att = p.mesh.attribute(p.pos);
  for (uint32_t v = 0; v < nv; v++)
    att->SetAttributeValue(draco::AttributeValueIndex(v), frame + 3 * (size_t)v);
}

bool encode(Peer &p, draco::EncoderBuffer &buf)
{
  draco::ExpertEncoder enc(p.mesh);
  enc.SetSpeedOptions(p.speed, p.speed);
  if (p.frame_box)
    enc.SetAttributeQuantization(p.pos, p.qp);
  else
    enc.SetAttributeExplicitQuantization(p.pos, p.qp, 3, p.origin, p.range);
  buf.Clear();
  draco::Status st = enc.EncodeToBuffer(&buf);
  if (!st.ok())
    std::fprintf(stderr, "bench_draco: %s\n", st.error_msg());
  return st.ok();
}

std::unique_ptr<draco::Mesh> decode(const char *data, size_t size)
{
  draco::DecoderBuffer db;
  db.Init(data, size);
  draco::Decoder dec;
  auto res = dec.DecodeMeshFromBuffer(&db);
  if (!res.ok()) {
    std::fprintf(stderr, "bench_draco: %s\n", res.status().error_msg());
    return nullptr;
  }
  return std::move(res).value();
}

} // namespace

int main(int argc, char **argv)
{
  WfPeerInput in;
  int st = wf_peer_open(&in, argc, argv, "bench_draco",
                        "--qp 1..30 [--cl 0..10] [--box frame|sequence]");
  if (st)
    return st;
  Peer p;
  p.qp = std::atoi(wf_peer_option(argc, argv, "--qp", "11"));
  int cl = std::atoi(wf_peer_option(argc, argv, "--cl", "10"));
  std::string box = wf_peer_option(argc, argv, "--box", "frame");
  p.frame_box = box == "frame";
  if (p.qp < 1 || p.qp > 30 || cl < 0 || cl > 10 || (box != "frame" && box != "sequence")) {
    std::fprintf(stderr, "bench_draco: --qp 1..30, --cl 0..10, --box frame or sequence\n");
    return 2;
  }
  p.speed = 10 - cl;
  const uint32_t nv = in.nv, nfr = in.nfr;
  const size_t nf = in.nf;
  for (unsigned i = 0; i < 3; i++)
    p.origin[i] = in.lo[i];
  p.range = in.extent > 0 ? (float)in.extent : 1.0f;
  /* Draco's quantiser: range / (2^qp - 1) per step (float rounding aside). */
  /* Half of Draco's step, range / (2^qp - 1), with room for float rounding. */
  auto half_step = [&](const float *frame) {
    double r = p.range;
    if (p.frame_box) {
      r = 0;
      for (unsigned i = 0; i < 3; i++) {
        float lo = frame[i], hi = frame[i];
        for (size_t j = i; j < nf; j += 3) {
          lo = std::min(lo, frame[j]);
          hi = std::max(hi, frame[j]);
        }
        r = std::max(r, (double)hi - lo);
      }
    }
    return 0.5 * r / (std::ldexp(1.0, p.qp) - 1.0) * 1.0001 + 1e-6 * r;
  };

  p.mesh.set_num_points(nv);
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false,
          sizeof(float) * 3, 0);
  p.pos = p.mesh.AddAttribute(ga, true, nv);
  const WfScene *scene = in.seq.scene;
  for (uint32_t n = 0, base = 0; n < scene->num_nodes;
       base += scene->nodes[n].num_vertices, n++) {
    const WfNode *node = &scene->nodes[n];
    for (uint32_t f = 0; f < node->num_faces; f++) {
      uint32_t s = node->face_start ? node->face_start[f] : 3 * f;
      uint32_t e = node->face_start ? node->face_start[f + 1] : 3 * f + 3;
      for (uint32_t c = s + 1; c + 1 < e; c++)
        p.mesh.AddFace({draco::PointIndex(base + node->face_index[s]),
                        draco::PointIndex(base + node->face_index[c]),
                        draco::PointIndex(base + node->face_index[c + 1])});
    }
  }
  if (p.mesh.num_faces() == 0) {
    std::fprintf(stderr, "bench_draco: the model has no faces\n");
    return 1;
  }
  draco::EncoderBuffer buf;

  /* The connectivity alone: every position at the origin. */
  std::vector<float> zero(nf);
  for (size_t j = 0; j < nf; j++)
    zero[j] = p.origin[j % 3];
  set_positions(p, zero.data(), nv);
  bool frame_box = p.frame_box;
  p.frame_box = false; /* a box of size 0 is not one */
  if (!encode(p, buf))
    return 1;
  p.frame_box = frame_box;
  const size_t conn_bytes = buf.size();

  /* The same mesh with each point's original index as an extra integer
   * attribute (coded losslessly): the decoded frames are read through it. */
  Peer idx;
  idx.mesh.Copy(p.mesh);
  idx.pos = p.pos;
  idx.qp = p.qp;
  idx.speed = p.speed;
  std::copy(p.origin, p.origin + 3, idx.origin);
  idx.range = p.range;
  idx.frame_box = p.frame_box;
  {
    draco::GeometryAttribute gi;
    gi.Init(draco::GeometryAttribute::GENERIC, nullptr, 1, draco::DT_UINT32, false,
            sizeof(uint32_t), 0);
    int ia = idx.mesh.AddAttribute(gi, true, nv);
    for (uint32_t v = 0; v < nv; v++)
      idx.mesh.attribute(ia)->SetAttributeValue(draco::AttributeValueIndex(v), &v);
  }

  std::vector<std::vector<char>> coded(nfr);
  std::vector<std::vector<float>> plain(nfr); /* decoded, in Draco's order */
  std::vector<double> et((size_t)in.runs), dt((size_t)in.runs);
  double total = 0;
  for (int run = 0; run < in.runs; run++) {
    double t0 = wf_tool_cpu_seconds();
    total = 0;
    for (uint32_t k = 0; k < nfr; k++) {
      set_positions(p, in.seq.frames + nf * k, nv);
      if (!encode(p, buf))
        return 1;
      coded[k].assign(buf.data(), buf.data() + buf.size());
      total += (double)buf.size();
    }
    et[(size_t)run] = wf_tool_cpu_seconds() - t0;
  }
  for (int run = 0; run < in.runs; run++) {
    double t0 = wf_tool_cpu_seconds();
    for (uint32_t k = 0; k < nfr; k++) {
      auto m = decode(coded[k].data(), coded[k].size());
      if (!m)
        return 1;
      const draco::PointAttribute *att =
          m->GetNamedAttribute(draco::GeometryAttribute::POSITION);
      plain[k].resize(3 * (size_t)m->num_points());
      for (uint32_t i = 0; i < m->num_points(); i++)
        att->GetMappedValue(draco::PointIndex(i), plain[k].data() + 3 * (size_t)i);
    }
    dt[(size_t)run] = wf_tool_cpu_seconds() - t0;
  }

  /* The frames in the original order, through the index attribute; the
   * positions must be those of the plain stream (the same multiset) and
   * within half a step of the originals. */
  std::vector<float> out(nf * nfr);
  std::vector<char> seen(nv);
  for (uint32_t k = 0; k < nfr; k++) {
    set_positions(idx, in.seq.frames + nf * k, nv);
    if (!encode(idx, buf))
      return 1;
    auto m = decode(buf.data(), buf.size());
    if (!m)
      return 1;
    const draco::PointAttribute *pa = m->GetNamedAttribute(draco::GeometryAttribute::POSITION);
    const draco::PointAttribute *ia = m->GetNamedAttribute(draco::GeometryAttribute::GENERIC);
    if (!pa || !ia || 3 * (size_t)m->num_points() != plain[k].size()) {
      std::fprintf(stderr, "bench_draco: frame %u: the indexed stream has other points\n", k);
      return 1;
    }
    std::fill(seen.begin(), seen.end(), 0);
    std::vector<std::array<float, 3>> a(m->num_points()), b(m->num_points());
    for (uint32_t i = 0; i < m->num_points(); i++) {
      uint32_t v = 0;
      ia->GetMappedValue(draco::PointIndex(i), &v);
      if (v >= nv) {
        std::fprintf(stderr, "bench_draco: decoded index %u out of range\n", v);
        return 1;
      }
      pa->GetMappedValue(draco::PointIndex(i), a[i].data());
      std::copy(a[i].begin(), a[i].end(), out.data() + nf * k + 3 * (size_t)v);
      std::copy(plain[k].data() + 3 * (size_t)i, plain[k].data() + 3 * (size_t)i + 3,
                b[i].begin());
      seen[v] = 1;
    }
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    if (a != b) {
      std::fprintf(stderr,
                   "bench_draco: frame %u: the indexed stream decodes to other "
                   "positions than the plain one\n",
                   k);
      return 1;
    }
    if (std::count(seen.begin(), seen.end(), 0)) {
      std::fprintf(stderr, "bench_draco: %ld vertices not in any face: Draco drops them\n",
                   (long)std::count(seen.begin(), seen.end(), 0));
      return 1;
    }
  }
  for (uint32_t k = 0; k < nfr; k++) {
    const float *f = in.seq.frames + nf * k;
    double h = half_step(f);
    for (size_t j = 0; j < nf; j++)
      if (!(std::fabs((double)out[nf * k + j] - f[j]) <= h)) {
        std::fprintf(stderr,
                     "bench_draco: frame %u, vertex %zu: error %g beyond half a step (%g)\n",
                     k, j / 3, std::fabs((double)out[nf * k + j] - f[j]), h);
        return 1;
      }
  }
  WfMetricsSummary sum;
  if (wf_peer_quality(&in, out.data(), &sum))
    return 1;
  std::string params = "\"qp\": " + std::to_string(p.qp) + ", \"cl\": " + std::to_string(cl) +
                       ", \"box\": \"" + box + "\"" +
                       ", \"connectivity_bytes_per_frame\": " + std::to_string(conn_bytes) +
                       ", \"bytes_with_connectivity\": " + std::to_string((long long)total);
  wf_peer_print(&in, "draco", params.c_str(), total - (double)conn_bytes * nfr, &sum,
                wf_tool_median(et.data(), et.size()), wf_tool_median(dt.data(), dt.size()));
  wf_peer_close(&in);
  return 0;
}
