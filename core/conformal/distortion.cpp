// Per face: the Jacobian of the affine map from the triangle's own 2D frame to (u, v), its
// singular values in closed form, the signed image area; then area-weighted statistics.
#include "core/conformal/distortion.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/errors.hpp"
#include "core/conformal/parallel.hpp"

namespace colonflat::conformal {

// An image this much smaller than its share of the rectangle counts as collapsed, whatever its
// sign: on a colon's rectangle that is below a square micrometre, invisible at any zoom, and below
// what the float coordinates of flat-<id>.ply resolve. Such faces are the tips of fingers (the
// stubs of cut strands, deep pockets), where a conformal map shrinks exponentially.
constexpr double kDegenerateRatio = 1e-6;

struct FaceMeasure {
  double area3d = 0, area2d = 0;  ///< area2d signed: > 0 where orientation is kept
  double k = 1;                   ///< σmax / σmin
};

FaceMeasure measure_face(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                         const Eigen::Vector3d& p2, const Eigen::Vector2d& w0,
                         const Eigen::Vector2d& w1, const Eigen::Vector2d& w2) {
  const Eigen::Vector3d e1 = p1 - p0, e2 = p2 - p0;
  const double l1 = e1.norm();
  const double cross = e1.cross(e2).norm();
  Eigen::Matrix2d q;  // the triangle's edges in its own frame (x along e1)
  q << l1, e1.dot(e2) / l1, 0, cross / l1;
  Eigen::Matrix2d w;
  w.col(0) = w1 - w0;
  w.col(1) = w2 - w0;
  FaceMeasure m;
  m.area3d = 0.5 * cross;
  m.area2d = 0.5 * w.determinant();
  const Eigen::Matrix2d j = w * q.inverse();
  const double f = j.squaredNorm(), d = std::abs(j.determinant());
  const double sum = std::sqrt(std::max(0.0, f + 2 * d)),
               diff = std::sqrt(std::max(0.0, f - 2 * d));
  const double smin = 0.5 * (sum - diff);
  m.k = smin > 0 ? (sum + diff) / (sum - diff) : std::numeric_limits<double>::infinity();
  return m;
}

namespace {

// The value below which `fraction` of the total weight lies: a weighted quickselect, linear
// time (sorting two million faces would cost more than the rest of the metrics).
double weighted_percentile(std::vector<std::pair<double, double>>& value_weight, double fraction) {
  if (value_weight.empty()) return 0;
  double total = 0;
  for (const auto& [v, w] : value_weight) total += w;
  double target = fraction * total;
  auto first = value_weight.begin(), last = value_weight.end();
  while (last - first > 1) {
    auto middle = first + (last - first) / 2;
    std::nth_element(first, middle, last);
    double below = 0;
    for (auto it = first; it != middle; ++it) below += it->second;
    if (below >= target) {
      last = middle;
    } else if (below + middle->second >= target) {
      return middle->first;
    } else {
      target -= below + middle->second;
      first = middle + 1;
    }
  }
  return first != value_weight.end() ? first->first : value_weight.back().first;
}

// Per vertex: K and the log area factor of its faces, weighted by 3D area; collapsed faces count
// as K = 1e6 and log factor −30, so an overlay shows them.
VertexDistortion spread_to_vertices(const std::vector<FaceMeasure>& faces,
                                    const std::vector<Triangle>& triangles, size_t vertices,
                                    double a2, double a3) {
  constexpr double kCollapsedK = 1e6, kCollapsedLog = -30;
  std::vector<double> k(vertices, 0), log_area(vertices, 0), weight(vertices, 0);
  for (size_t f = 0; f < faces.size(); ++f) {
    const FaceMeasure& m = faces[f];
    const double ratio = (m.area2d / a2) / (m.area3d / a3);
    const bool collapsed = !(ratio > kDegenerateRatio);
    for (int c = 0; c < 3; ++c) {
      const size_t j = size_t(triangles[f][size_t(c)]);
      k[j] += m.area3d * (collapsed ? kCollapsedK : std::min(m.k, kCollapsedK));
      log_area[j] += m.area3d * (collapsed ? kCollapsedLog : std::log(ratio));
      weight[j] += m.area3d;
    }
  }
  VertexDistortion out{std::vector<float>(vertices, 1.0f), std::vector<float>(vertices, 0.0f)};
  for (size_t j = 0; j < vertices; ++j)
    if (weight[j] > 0) {
      out.qc[j] = float(k[j] / weight[j]);
      out.log_area[j] = float(log_area[j] / weight[j]);
    }
  return out;
}

}  // namespace

DistortionReport measure_distortion(const std::vector<Eigen::Vector3d>& points,
                                    const std::vector<Triangle>& triangles,
                                    const std::vector<Eigen::Vector2d>& uv, double width,
                                    double height, VertexDistortion* local) {
  std::vector<FaceMeasure> faces(triangles.size());
#pragma omp parallel for schedule(static) if (long(triangles.size()) > kParallelItems)
  for (long f = 0; f < long(triangles.size()); ++f) {
    const Triangle& t = triangles[size_t(f)];
    faces[size_t(f)] =
        measure_face(points[size_t(t[0])], points[size_t(t[1])], points[size_t(t[2])],
                     uv[size_t(t[0])], uv[size_t(t[1])], uv[size_t(t[2])]);
  }
  DistortionReport r;
  double a3 = 0, a2 = 0, a2_abs = 0;
  for (const FaceMeasure& m : faces) a3 += m.area3d, a2 += m.area2d, a2_abs += std::abs(m.area2d);
  std::vector<std::pair<double, double>> k_weight, log_weight;
  k_weight.reserve(faces.size());
  log_weight.reserve(faces.size());
  double k_sum = 0, log_sum = 0, log_area = 0;
  for (const FaceMeasure& m : faces) {
    const double ratio = (std::abs(m.area2d) / a2) / (m.area3d / a3);
    if (!(ratio > kDegenerateRatio)) {
      ++r.degenerate_faces;
      continue;
    }
    if (m.area2d < 0) ++r.flipped_faces;
    r.qc_max = std::max(r.qc_max, m.k);
    k_sum += m.k * m.area3d;
    k_weight.emplace_back(m.k, m.area3d);
    log_sum += std::log(ratio) * m.area3d;
    log_area += m.area3d;
    log_weight.emplace_back(std::log(ratio), m.area3d);
  }
  r.qc_mean = log_area > 0 ? k_sum / log_area : 0;
  r.qc_p95 = weighted_percentile(k_weight, 0.95);
  r.area_log_mean = log_area > 0 ? log_sum / log_area : 0;
  r.area_log_p5 = weighted_percentile(log_weight, 0.05);
  r.area_log_p95 = weighted_percentile(log_weight, 0.95);
  r.modulus = height > 0 ? width / height : 0;
  r.coverage = width * height > 0 ? a2_abs / (width * height) : 0;
  if (local) *local = spread_to_vertices(faces, triangles, points.size(), a2, a3);
  return r;
}

std::vector<char> folded_faces(const TriMesh& mesh, const HarmonicPair& pair) {
  const size_t nf = mesh.triangles.size();
  std::vector<double> area2(nf);
  double total2 = 0;
  for (size_t f = 0; f < nf; ++f) {
    const Triangle& t = mesh.triangles[f];
    auto image = [&](int k) {
      const double psi = pair.psi[t[size_t(k)]] - pair.psi[t[0]];
      return Eigen::Vector2d(psi - pair.period * std::round(psi / pair.period),
                             pair.phi[t[size_t(k)]] - pair.phi[t[0]]);
    };
    const Eigen::Vector2d a = image(1), b = image(2);
    area2[f] = 0.5 * (a.x() * b.y() - a.y() * b.x());
    total2 += area2[f];
  }
  // Turned-over images of visible size, and exactly collapsed ones (three corners on one
  // boundary). Not the tiny images at the tips of fingers: refinement cannot change the conformal
  // factor there.
  double total3 = 0;
  std::vector<double> area3(nf);
  for (size_t f = 0; f < nf; ++f) {
    const Triangle& t = mesh.triangles[f];
    area3[f] = 0.5 * (mesh.points[size_t(t[1])] - mesh.points[size_t(t[0])])
                         .cross(mesh.points[size_t(t[2])] - mesh.points[size_t(t[0])])
                         .norm();
    total3 += area3[f];
  }
  std::vector<char> folded(nf, 0);
  for (size_t f = 0; f < nf; ++f) {
    const double ratio = (std::abs(area2[f]) / total2) / (area3[f] / total3);
    folded[f] =
        area2[f] == 0 || !std::isfinite(ratio) || (area2[f] < 0 && ratio > kDegenerateRatio);
  }
  return folded;
}

}  // namespace colonflat::conformal

namespace colonflat {

DistortionReport measure_distortion(const SurfaceMesh& mesh, const std::vector<Eigen::Vector2d>& uv,
                                    double width, double height) {
  const conformal::TriMesh arrays = conformal::tri_mesh_from(mesh);
  // tri_mesh_from renumbers vertices in order of first use; uv is indexed by mesh vertex.
  std::vector<Eigen::Vector2d> compact_uv(arrays.points.size());
  for (size_t v = 0; v < compact_uv.size(); ++v)
    compact_uv[v] = uv[size_t(arrays.source_vertex[v])];
  return conformal::measure_distortion(arrays.points, arrays.triangles, compact_uv, width, height);
}

}  // namespace colonflat
