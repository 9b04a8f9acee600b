#include "core/coverage/triangle_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/errors.hpp"

namespace colonflat::coverage {
using Eigen::Vector3d;
using Eigen::Vector3i;

namespace {

constexpr double kMaxCells = double(1 << 24);
// A ray through the edge two faces share must not slip between them through rounding (the wall
// has no cracks to see through): each face reaches this far (barycentric) beyond its edges.
constexpr double kEdge = 1e-7;

// Möller–Trumbore: the parameter t of the ray origin + t · direction where it meets triangle
// (a, b, c), if it does at 0 < t < t_max.
bool hits(const Vector3d& origin, const Vector3d& direction, const Vector3d& a, const Vector3d& b,
          const Vector3d& c, double t_max) {
  const Vector3d e1 = b - a, e2 = c - a, p = direction.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-14) return false;  // parallel to the face
  const double inv = 1.0 / det;
  const Vector3d s = origin - a;
  const double u = s.dot(p) * inv;
  if (u < -kEdge || u > 1 + kEdge) return false;
  const Vector3d q = s.cross(e1);
  const double v = direction.dot(q) * inv;
  if (v < -kEdge || u + v > 1 + kEdge) return false;
  const double t = e2.dot(q) * inv;
  return t > 1e-9 && t < t_max;
}

}  // namespace

TriangleGrid::TriangleGrid(const std::vector<Eigen::Vector3f>& positions,
                           const std::vector<std::array<int32_t, 3>>& triangles, double cell_mm)
    : positions_(positions), triangles_(triangles), cell_mm_(cell_mm) {
  if (triangles_.empty()) throw InvalidInputError("a triangle grid needs at least one face");
  if (!(cell_mm > 0)) throw InvalidInputError("a triangle grid's cell must be positive");
  Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& t : triangles_)
    for (int32_t i : t) {
      if (i < 0 || size_t(i) >= positions_.size())
        throw InvalidInputError("face index " + std::to_string(i) + " is not one of the " +
                                std::to_string(positions_.size()) + " positions");
      const Vector3d p = positions_[size_t(i)].cast<double>();
      if (!p.allFinite())
        throw InvalidInputError("position " + std::to_string(i) + " is not finite");
      lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    }
  const Vector3d extent = (hi - lo).cwiseMax(1e-6);
  auto dims_for = [&](double cell) {
    return Vector3i(int(std::ceil(extent.x() / cell)) + 1, int(std::ceil(extent.y() / cell)) + 1,
                    int(std::ceil(extent.z() / cell)) + 1);
  };
  dims_ = dims_for(cell_mm_);
  while (double(dims_.x()) * dims_.y() * dims_.z() > kMaxCells) dims_ = dims_for(cell_mm_ *= 1.26);
  origin_ = lo - Vector3d::Constant(0.5 * cell_mm_);

  const size_t cells = size_t(dims_.x()) * size_t(dims_.y()) * size_t(dims_.z());
  auto cell_range = [&](const std::array<int32_t, 3>& t) {
    Vector3d a = positions_[size_t(t[0])].cast<double>(), b = a;
    for (int32_t i : t) {
      a = a.cwiseMin(positions_[size_t(i)].cast<double>());
      b = b.cwiseMax(positions_[size_t(i)].cast<double>());
    }
    const Vector3i first = ((a - origin_) / cell_mm_).array().floor().cast<int>().matrix();
    const Vector3i last = ((b - origin_) / cell_mm_).array().floor().cast<int>().matrix();
    return std::pair<Vector3i, Vector3i>(first.cwiseMax(0),
                                         last.cwiseMin(dims_ - Vector3i::Ones()));
  };
  auto for_each_cell = [&](const std::array<int32_t, 3>& t, auto&& visit) {
    const auto [first, last] = cell_range(t);
    for (int z = first.z(); z <= last.z(); ++z)
      for (int y = first.y(); y <= last.y(); ++y)
        for (int x = first.x(); x <= last.x(); ++x)
          visit((size_t(z) * size_t(dims_.y()) + size_t(y)) * size_t(dims_.x()) + size_t(x));
  };
  cell_start_.assign(cells + 1, 0);
  for (const auto& t : triangles_) for_each_cell(t, [&](size_t c) { ++cell_start_[c + 1]; });
  for (size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_faces_.resize(cell_start_.back());
  std::vector<uint32_t> filled(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t f = 0; f < triangles_.size(); ++f)
    for_each_cell(triangles_[f], [&](size_t c) { cell_faces_[filled[c]++] = uint32_t(f); });
}

bool TriangleGrid::cell_blocks(size_t cell, const Vector3d& origin, const Vector3d& direction,
                               double t_max) const {
  for (uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
    const auto& t = triangles_[cell_faces_[k]];
    if (hits(origin, direction, positions_[size_t(t[0])].cast<double>(),
             positions_[size_t(t[1])].cast<double>(), positions_[size_t(t[2])].cast<double>(),
             t_max))
      return true;
  }
  return false;
}

bool TriangleGrid::blocked(const Vector3d& from, const Vector3d& to, double clearance_mm) const {
  const Vector3d d = to - from;
  const double length = d.norm();
  if (!(length > clearance_mm)) return false;
  const double t_max = (length - clearance_mm) / length;  // along d: 0 at `from`, 1 at `to`

  // Clip [0, t_max] to the grid's box (slabs): outside it there are no faces.
  double t0 = 0, t1 = t_max;
  const Vector3d box_hi = origin_ + dims_.cast<double>() * cell_mm_;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (from[a] < origin_[a] || from[a] > box_hi[a]) return false;
      continue;
    }
    double ta = (origin_[a] - from[a]) / d[a], tb = (box_hi[a] - from[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  // Walk the cells from t0 (3D DDA).
  const Vector3d start = (from + t0 * d - origin_) / cell_mm_;
  Vector3i cell =
      start.array().floor().cast<int>().matrix().cwiseMax(0).cwiseMin(dims_ - Vector3i::Ones());
  Vector3i step;
  Vector3d t_next, t_delta;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0) {
      step[a] = 1;
      t_delta[a] = cell_mm_ / d[a];
      t_next[a] = t0 + ((cell[a] + 1) * cell_mm_ + origin_[a] - (from[a] + t0 * d[a])) / d[a];
    } else if (d[a] < 0) {
      step[a] = -1;
      t_delta[a] = -cell_mm_ / d[a];
      t_next[a] = t0 + (cell[a] * cell_mm_ + origin_[a] - (from[a] + t0 * d[a])) / d[a];
    } else {
      step[a] = 0;
      t_delta[a] = t_next[a] = std::numeric_limits<double>::infinity();
    }
  }
  while (true) {
    const size_t index =
        (size_t(cell.z()) * size_t(dims_.y()) + size_t(cell.y())) * size_t(dims_.x()) +
        size_t(cell.x());
    if (cell_blocks(index, from, d, t_max)) return true;
    int a = 0;
    if (t_next[1] < t_next[a]) a = 1;
    if (t_next[2] < t_next[a]) a = 2;
    if (t_next[a] > t1) return false;
    cell[a] += step[a];
    if (cell[a] < 0 || cell[a] >= dims_[a]) return false;
    t_next[a] += t_delta[a];
  }
}

}  // namespace colonflat::coverage
