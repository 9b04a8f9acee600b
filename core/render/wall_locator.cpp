#include "core/render/wall_locator.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/errors.hpp"
#include "core/render/flat_band.hpp"
#include "core/render/scene_index.hpp"

namespace colonflat::render {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

Vector3d vertex(const FlatMesh& m, int v) { return m.positions.row(v).cast<double>().transpose(); }
Vector2d vertex_uv(const FlatMesh& m, int v) { return m.uv.row(v).cast<double>().transpose(); }

// Closest point of triangle abc to p, as barycentric weights (Ericson, Real-Time Collision
// Detection, 5.1.5): exact, including the edges and corners.
Vector3d closest_barycentric(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                             const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double t = d1 / (d1 - d3);
    return {1 - t, t, 0};
  }
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double t = d2 / (d2 - d6);
    return {1 - t, 0, t};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - t, t};
  }
  const double denom = 1 / (va + vb + vc);
  return {1 - (vb + vc) * denom, vb * denom, vc * denom};
}

// Face lists per cell of a uniform grid over the mesh's 3D bounding box (CSR).
class PointGrid {
 public:
  explicit PointGrid(const FlatMesh& m) {
    lo_ = m.positions.colwise().minCoeff().cast<double>().transpose();
    const Vector3d hi = m.positions.colwise().maxCoeff().cast<double>().transpose();
    double edge = 0;
    const int nf = int(m.faces.rows());
    for (int f = 0; f < nf; f += std::max(1, nf / 1000))
      edge += (vertex(m, m.faces(f, 0)) - vertex(m, m.faces(f, 1))).norm();
    edge /= std::ceil(double(nf) / std::max(1, nf / 1000));
    const Vector3d extent = (hi - lo_).cwiseMax(1e-6);
    // About one face per cell for a surface: cells of a few edges, capped at 2^24 cells.
    cell_ = std::max({2.0 * edge, std::cbrt(extent.prod() / double(1 << 24)), 1e-6});
    for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, int(std::ceil(extent[k] / cell_)));
    fill(m);
  }

  // Calls visit(face) for the faces of the cells at Chebyshev distance `ring` from `center`.
  template <class Visit>
  void ring(const Eigen::Vector3i& center, int ring, Visit&& visit) const {
    for (int i = center.x() - ring; i <= center.x() + ring; ++i)
      for (int j = center.y() - ring; j <= center.y() + ring; ++j)
        for (int k = center.z() - ring; k <= center.z() + ring; ++k) {
          if (std::max({std::abs(i - center.x()), std::abs(j - center.y()),
                        std::abs(k - center.z())}) != ring)
            continue;
          if (i < 0 || j < 0 || k < 0 || i >= dims_[0] || j >= dims_[1] || k >= dims_[2]) continue;
          const size_t c = index(i, j, k);
          for (uint32_t s = start_[c]; s < start_[c + 1]; ++s) visit(int(faces_[s]));
        }
  }

  [[nodiscard]] Eigen::Vector3i cell_of(const Vector3d& p) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k)
      c[k] = std::clamp(int(std::floor((p[k] - lo_[k]) / cell_)), 0, dims_[k] - 1);
    return c;
  }
  [[nodiscard]] double cell() const { return cell_; }
  [[nodiscard]] int max_ring() const { return std::max({dims_[0], dims_[1], dims_[2]}); }

 private:
  [[nodiscard]] size_t index(int i, int j, int k) const {
    return (size_t(k) * size_t(dims_[1]) + size_t(j)) * size_t(dims_[0]) + size_t(i);
  }

  template <class Each>
  void for_each_cell(const FlatMesh& m, int f, Each&& each) const {
    Vector3d lo = vertex(m, m.faces(f, 0)), hi = lo;
    for (int c = 1; c < 3; ++c) {
      lo = lo.cwiseMin(vertex(m, m.faces(f, c)));
      hi = hi.cwiseMax(vertex(m, m.faces(f, c)));
    }
    const Eigen::Vector3i a = cell_of(lo), b = cell_of(hi);
    for (int k = a.z(); k <= b.z(); ++k)
      for (int j = a.y(); j <= b.y(); ++j)
        for (int i = a.x(); i <= b.x(); ++i) each(index(i, j, k));
  }

  void fill(const FlatMesh& m) {
    start_.assign(size_t(dims_[0]) * dims_[1] * dims_[2] + 1, 0);
    const int nf = int(m.faces.rows());
    for (int f = 0; f < nf; ++f) for_each_cell(m, f, [&](size_t c) { ++start_[c + 1]; });
    for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    faces_.resize(start_.back());
    std::vector<uint32_t> next(start_.begin(), start_.end() - 1);
    for (int f = 0; f < nf; ++f)
      for_each_cell(m, f, [&](size_t c) { faces_[next[c]++] = uint32_t(f); });
  }

  Vector3d lo_;
  double cell_ = 1;
  int dims_[3] = {1, 1, 1};
  std::vector<uint32_t> start_, faces_;
};

}  // namespace

Vector3d camera_at(const RenderScene& scene, double s_mm) {
  const auto& path = scene.camera_path;
  const double last = double(path.rows() - 1);
  const double s = std::clamp(s_mm, 0.0, last);
  const int i = std::min(int(std::floor(s)), int(path.rows()) - 1);
  const int j = std::min(i + 1, int(path.rows()) - 1);
  const double t = s - i;
  return ((1 - t) * path.row(i).cast<double>() + t * path.row(j).cast<double>()).transpose();
}

struct WallLocator::Impl {
  std::shared_ptr<const RenderScene> scene;
  detail::UvGrid uv_grid;
  std::unique_ptr<PointGrid> point_grid;

  [[nodiscard]] WallPoint point_in(int f, const Vector3d& w) const {
    const FlatMesh& m = scene->mesh;
    WallPoint p;
    p.face = f;
    const Vector3d a = vertex(m, m.faces(f, 0)), b = vertex(m, m.faces(f, 1)),
                   c = vertex(m, m.faces(f, 2));
    p.position_lps = w[0] * a + w[1] * b + w[2] * c;
    p.uv = w[0] * vertex_uv(m, m.faces(f, 0)) + w[1] * vertex_uv(m, m.faces(f, 1)) +
           w[2] * vertex_uv(m, m.faces(f, 2));
    const Vector3d n = (b - a).cross(c - a);
    p.normal_lps = n.norm() > 0 ? Vector3d(n.normalized()) : Vector3d(0, 0, 1);
    p.camera_s_mm = w[0] * m.camera_s[m.faces(f, 0)] + w[1] * m.camera_s[m.faces(f, 1)] +
                    w[2] * m.camera_s[m.faces(f, 2)];
    p.camera_lps = camera_at(*scene, p.camera_s_mm);
    return p;
  }
};

WallLocator::WallLocator(std::shared_ptr<const RenderScene> scene)
    : impl_(std::make_unique<Impl>()) {
  if (!scene) throw InvalidInputError("wall locator: no scene");
  validate_scene(*scene);
  impl_->scene = std::move(scene);
  impl_->uv_grid = detail::UvGrid(impl_->scene->mesh);
  impl_->point_grid = std::make_unique<PointGrid>(impl_->scene->mesh);
}

WallLocator::~WallLocator() = default;
WallLocator::WallLocator(WallLocator&&) noexcept = default;
WallLocator& WallLocator::operator=(WallLocator&&) noexcept = default;

const RenderScene& WallLocator::scene() const { return *impl_->scene; }

std::optional<WallPoint> WallLocator::at_uv(double u, double v) const {
  const FlatMesh& m = impl_->scene->mesh;
  const double band = flat_band_mm(m.width_mm);
  if (!std::isfinite(u) || !std::isfinite(v) || u < -band || v < 0 || u > m.width_mm + band ||
      v > m.height_mm)
    throw InvalidInputError("(u, v) = (" + std::to_string(u) + ", " + std::to_string(v) +
                            ") mm is outside the rectangle and its overlap band [" +
                            std::to_string(-band) + ", " + std::to_string(m.width_mm + band) +
                            "] x [0, " + std::to_string(m.height_mm) + "]");
  u = flat_wrap_u(u, m.width_mm);  // the band repeats the wall across the cut
  // The face the flattened image shows at (u, v): the same point location as the renderers'.
  uint32_t face = 0;
  Vector3d weights;
  if (!impl_->uv_grid.locate(m, u, v, face, weights)) return std::nullopt;
  return impl_->point_in(int(face), weights.cwiseMax(0.0) / weights.cwiseMax(0.0).sum());
}

WallPoint WallLocator::nearest(const Vector3d& lps) const {
  if (!lps.allFinite()) throw InvalidInputError("nearest wall point: the point is not finite");
  const FlatMesh& m = impl_->scene->mesh;
  const PointGrid& grid = *impl_->point_grid;
  const Eigen::Vector3i center = grid.cell_of(lps);
  double best = std::numeric_limits<double>::infinity();
  int best_face = -1;
  Vector3d best_w;
  for (int r = 0; r <= grid.max_ring(); ++r) {
    if (best_face >= 0 && double(r - 1) * grid.cell() > best) break;
    grid.ring(center, r, [&](int f) {
      const Vector3d a = vertex(m, m.faces(f, 0)), b = vertex(m, m.faces(f, 1)),
                     c = vertex(m, m.faces(f, 2));
      const Vector3d w = closest_barycentric(lps, a, b, c);
      const double d = (w[0] * a + w[1] * b + w[2] * c - lps).norm();
      if (d < best) {
        best = d;
        best_face = f;
        best_w = w;
      }
    });
  }
  WallPoint p = impl_->point_in(best_face, best_w);
  p.distance_mm = best;
  return p;
}

}  // namespace colonflat::render
