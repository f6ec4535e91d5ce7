/*
 * bench_pca: the whole-sequence PCA baseline of the peer benchmark
 * (tools/bench_rd.py; the common options and the JSON line in bench_peer.h).
 *
 *   bench_pca --mesh mesh.obj --animation anim.pc2 --k 4,8,16 --bits 8,10,12 [--window N]
 *
 * The trajectories of the V vertices (3F numbers each: x, y, z of every
 * frame) minus their mean are the rows of a V x 3F matrix X; its thin SVD
 * (Eigen's BDCSVD) gives the orthonormal basis W (3F x r) and the singular
 * values s. For each k and B it keeps k components (all of them when k is
 * larger than the rank) and codes
 *   - the mean trajectory on a step d / sqrt(V), d = E / 2^B (E the largest
 *     side of the sequence's bounding box),
 *   - basis column j on the step d / s_j (its errors are scaled by s_j in
 *     the reconstruction: equal slope with the coefficients),
 *   - the coefficients, the least-squares projection of X on the quantised
 *     basis (so the coefficients make up for its errors), on the step d;
 * the integers, zigzag-mapped, as four byte planes of one xz stream
 * (liblzma, preset 6: its 8 MiB window holds the whole stream). The bytes counted are the xz stream plus a header
 * (V, F, k, B, d and the k steps as float32). The decoder multiplies the
 * coefficients by the basis and adds the mean. One JSON line per (k, B);
 * the encode time is the SVD plus that point's quantisation and xz, the
 * decode time xz plus the product, each the median of --runs runs.
 * --window N codes the sequence as windows of N frames, each on its own
 * (its SVD, mean, basis, coefficients and xz stream; the same step d): what
 * the whole-sequence baseline gains from amortising its basis over all
 * the frames (docs/segment-mode.md).
 */
#include <Eigen/Dense>
#include <Eigen/SVD>
#include <lzma.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench_peer.h"

namespace {

using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic>;
using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1>;

std::vector<int> parse_list(const char *s)
{
  std::vector<int> v;
  while (s && *s) {
    char *end;
    long x = std::strtol(s, &end, 10);
    if (end == s)
      return {};
    v.push_back((int)x);
    s = *end == ',' ? end + 1 : end;
    if (*end && *end != ',')
      return {};
  }
  return v;
}

uint32_t zigzag(int64_t v)
{
  return v >= 0 ? (uint32_t)(v << 1) : (uint32_t)(((-(v + 1)) << 1) | 1);
}

int64_t unzigzag(uint32_t u)
{
  return (u & 1u) ? -(int64_t)(u >> 1) - 1 : (int64_t)(u >> 1);
}

/* Rounds m / step to integers appended to ints; false when one does not fit. */
bool quantise(const Matrix &m, const Vector &step, std::vector<int64_t> &ints)
{
  for (Eigen::Index j = 0; j < m.cols(); j++)
    for (Eigen::Index i = 0; i < m.rows(); i++) {
      double x = std::floor(m(i, j) / step(j) + 0.5);
      if (!(std::fabs(x) < 1e9))
        return false;
      ints.push_back((int64_t)x);
    }
  return true;
}

struct Coded {
  std::vector<uint8_t> xz;
  size_t header = 0;
};

struct Layout {
  Eigen::Index v, t, k; /* vertices, 3F, components */
};

bool encode(const Matrix &x, const Matrix &basis, const Vector &sv, int k, double d,
            Coded &out)
{
  const Eigen::Index nv = x.rows(), nt = x.cols();
  std::vector<int64_t> ints;
  ints.reserve((size_t)(nt + nt * k + nv * k));
  Vector mstep = Vector::Constant(1, d / std::sqrt((double)nv));
  Matrix mean = x.colwise().mean().transpose();
  if (!quantise(mean, mstep, ints))
    return false;
  Matrix qmean =
      Eigen::Map<Eigen::Matrix<int64_t, Eigen::Dynamic, 1>>(ints.data(), nt).cast<double>() *
      mstep(0);
  Vector bstep(k);
  for (int j = 0; j < k; j++)
    bstep(j) = (float)(d / sv(j)); /* as the header stores it */
  size_t b0 = ints.size();
  if (!quantise(basis.leftCols(k), bstep, ints))
    return false;
  Matrix qbasis(nt, k);
  for (int j = 0; j < k; j++)
    for (Eigen::Index i = 0; i < nt; i++)
      qbasis(i, j) = (double)ints[b0 + (size_t)(j * nt + i)] * bstep(j);
  Matrix xc = x.rowwise() - qmean.col(0).transpose();
  Matrix coef =
      (qbasis.transpose() * qbasis).ldlt().solve(qbasis.transpose() * xc.transpose());
  if (!quantise(coef.transpose(), Vector::Constant(k, d), ints))
    return false;
  size_t n = ints.size();
  std::vector<uint8_t> planes(4 * n);
  for (size_t i = 0; i < n; i++) {
    uint32_t u = zigzag(ints[i]);
    for (unsigned p = 0; p < 4; p++)
      planes[p * n + i] = (uint8_t)(u >> (8 * p));
  }
  out.xz.resize(lzma_stream_buffer_bound(planes.size()));
  size_t size = 0;
  if (lzma_easy_buffer_encode(6, LZMA_CHECK_CRC32, nullptr, planes.data(), planes.size(),
                              out.xz.data(), &size, out.xz.size()) != LZMA_OK)
    return false;
  out.xz.resize(size);
  out.header = 4 * 4 + 8 + 4 * (size_t)k; /* V, F, k, B; d; the basis steps */
  return true;
}

/* The decoder: from the xz stream and the header's figures. */
bool decode(const Coded &c, const Layout &l, double d, const Vector &bstep, Matrix &xhat)
{
  size_t n = (size_t)(l.t + l.t * l.k + l.v * l.k);
  std::vector<uint8_t> planes(4 * n);
  uint64_t memlimit = UINT64_MAX;
  size_t in_pos = 0, out_pos = 0;
  if (lzma_stream_buffer_decode(&memlimit, 0, nullptr, c.xz.data(), &in_pos, c.xz.size(),
                                planes.data(), &out_pos, planes.size()) != LZMA_OK ||
      out_pos != planes.size())
    return false;
  auto at = [&](size_t i) {
    uint32_t u = 0;
    for (unsigned p = 0; p < 4; p++)
      u |= (uint32_t)planes[p * n + i] << (8 * p);
    return (double)unzigzag(u);
  };
  double mstep = d / std::sqrt((double)l.v);
  Vector mean(l.t);
  for (Eigen::Index i = 0; i < l.t; i++)
    mean(i) = at((size_t)i) * mstep;
  Matrix basis(l.t, l.k), coef(l.v, l.k);
  size_t o = (size_t)l.t;
  for (Eigen::Index j = 0; j < l.k; j++)
    for (Eigen::Index i = 0; i < l.t; i++)
      basis(i, j) = at(o++) * bstep(j);
  for (Eigen::Index j = 0; j < l.k; j++)
    for (Eigen::Index i = 0; i < l.v; i++)
      coef(i, j) = at(o++) * d;
  xhat.noalias() = coef * basis.transpose();
  xhat.rowwise() += mean.transpose();
  return true;
}

} // namespace

int main(int argc, char **argv)
{
  WfPeerInput in;
  int st = wf_peer_open(&in, argc, argv, "bench_pca",
                        "--k K[,K...] --bits B[,B...] (4..24) [--window N]");
  if (st)
    return st;
  std::vector<int> ks = parse_list(wf_peer_option(argc, argv, "--k", "8"));
  std::vector<int> bits = parse_list(wf_peer_option(argc, argv, "--bits", "10"));
  bool ok = !ks.empty() && !bits.empty();
  for (int k : ks)
    ok = ok && k >= 1;
  for (int b : bits)
    ok = ok && b >= 4 && b <= 24;
  if (!ok) {
    std::fprintf(stderr, "bench_pca: --k 1,2,... and --bits 4..24,...\n");
    return 2;
  }
  const long window = std::strtol(wf_peer_option(argc, argv, "--window", "0"), nullptr, 10);
  if (window < 0) {
    std::fprintf(stderr, "bench_pca: --window N (frames, 0 = the whole sequence)\n");
    return 2;
  }
  const uint32_t wlen = window > 0 && (uint32_t)window < in.nfr ? (uint32_t)window : in.nfr;
  const Eigen::Index nv = in.nv;
  /* The windows (one: the whole sequence) and their SVDs, once per run. */
  struct Window {
    uint32_t f0, nfr;
    Matrix x, basis;
    Vector sv;
    int rank = 0;
  };
  std::vector<Window> win;
  for (uint32_t f0 = 0; f0 < in.nfr; f0 += wlen) {
    Window w;
    w.f0 = f0;
    w.nfr = std::min(wlen, in.nfr - f0);
    w.x.resize(nv, 3 * (Eigen::Index)w.nfr);
    for (uint32_t f = 0; f < w.nfr; f++)
      for (Eigen::Index v = 0; v < nv; v++)
        for (unsigned i = 0; i < 3; i++)
          w.x(v, 3 * f + i) = in.seq.frames[in.nf * (f0 + f) + 3 * (size_t)v + i];
    win.push_back(std::move(w));
  }
  std::vector<double> svd_s((size_t)in.runs);
  for (int run = 0; run < in.runs; run++) {
    double t0 = wf_tool_cpu_seconds();
    for (Window &w : win) {
      Matrix xc = w.x.rowwise() - w.x.colwise().mean();
      Eigen::BDCSVD<Matrix> svd(xc, Eigen::ComputeThinV);
      w.basis = svd.matrixV();
      w.sv = svd.singularValues();
    }
    svd_s[(size_t)run] = wf_tool_cpu_seconds() - t0;
  }
  double svd_t = wf_tool_median(svd_s.data(), svd_s.size());
  /* The components there are (singular values above rounding noise): a k
   * beyond them codes them all, once. */
  int rank = 0;
  for (Window &w : win) {
    w.rank = 0;
    while (w.rank < (int)w.sv.size() && w.sv(w.rank) > 1e-9 * w.sv(0))
      w.rank++;
    rank = std::max(rank, w.rank);
  }
  std::vector<float> out(in.nf * in.nfr);
  std::vector<double> et((size_t)in.runs), dt((size_t)in.runs);
  int last_k = 0;
  for (int k_asked : ks) {
    int k = std::min(k_asked, rank);
    if (k < 1 || k == last_k)
      continue;
    last_k = k;
    for (int b : bits) {
      double d = in.extent > 0 ? in.extent / std::ldexp(1.0, b) : 1.0;
      double bytes = 0.0;
      for (int run = 0; run < in.runs; run++) {
        double enc_t = 0.0, dec_t = 0.0;
        bytes = 0.0;
        for (const Window &w : win) {
          const int kw = std::min(k, w.rank);
          if (kw < 1)
            continue;
          Coded c;
          Matrix xhat;
          Vector bstep(kw);
          for (int j = 0; j < kw; j++)
            bstep(j) = (float)(d / w.sv(j));
          double t0 = wf_tool_cpu_seconds();
          if (!encode(w.x, w.basis, w.sv, kw, d, c)) {
            std::fprintf(stderr, "bench_pca: k %d, bits %d: cannot code\n", k, b);
            return 1;
          }
          enc_t += wf_tool_cpu_seconds() - t0;
          t0 = wf_tool_cpu_seconds();
          if (!decode(c, Layout{nv, w.x.cols(), kw}, d, bstep, xhat)) {
            std::fprintf(stderr, "bench_pca: xz decoding failed\n");
            return 1;
          }
          dec_t += wf_tool_cpu_seconds() - t0;
          bytes += (double)(c.xz.size() + c.header);
          for (uint32_t f = 0; f < w.nfr; f++)
            for (Eigen::Index v = 0; v < nv; v++)
              for (unsigned i = 0; i < 3; i++)
                out[in.nf * (w.f0 + f) + 3 * (size_t)v + i] = (float)xhat(v, 3 * f + i);
        }
        et[(size_t)run] = svd_t + enc_t;
        dt[(size_t)run] = dec_t;
      }
      WfMetricsSummary sum;
      if (wf_peer_quality(&in, out.data(), &sum))
        return 1;
      std::string params = "\"k\": " + std::to_string(k) + ", \"bits\": " + std::to_string(b);
      if (wlen < in.nfr)
        params += ", \"window\": " + std::to_string(wlen);
      wf_peer_print(&in, "pca+xz", params.c_str(), bytes, &sum,
                    wf_tool_median(et.data(), et.size()),
                    wf_tool_median(dt.data(), dt.size()));
    }
  }
  wf_peer_close(&in);
  return 0;
}
