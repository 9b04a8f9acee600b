#pragma once
// A uniform grid over a triangle mesh's faces: each cell lists the faces whose bounding box
// meets it, so that a segment walks only the cells it crosses (3D DDA, Amanatides and Woo) and
// tests only their faces (Möller–Trumbore). What the fly-through's visibility asks of the wall
// a million times: does anything lie between this camera and this wall point?
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

namespace colonflat::coverage {

class TriangleGrid {
 public:
  /// `positions` #V × 3 (mm), `triangles` #F × 3 indices into them; `cell_mm` the cells' edge
  /// (grown, if need be, to keep the grid within 2^24 cells). Throws InvalidInputError if the
  /// mesh has no face, an index is out of range, a position is not finite or cell_mm ≤ 0.
  TriangleGrid(const std::vector<Eigen::Vector3f>& positions,
               const std::vector<std::array<int32_t, 3>>& triangles, double cell_mm);

  /// True if the segment from `from` to `to` crosses a face more than `clearance_mm` before
  /// `to`: the faces at `to` itself (the wall point's own) do not hide it.
  [[nodiscard]] bool blocked(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                             double clearance_mm) const;

  [[nodiscard]] double cell_mm() const { return cell_mm_; }
  [[nodiscard]] const Eigen::Vector3i& dims() const { return dims_; }

 private:
  [[nodiscard]] bool cell_blocks(size_t cell, const Eigen::Vector3d& origin,
                                 const Eigen::Vector3d& direction, double t_max) const;
  std::vector<Eigen::Vector3f> positions_;
  std::vector<std::array<int32_t, 3>> triangles_;
  Eigen::Vector3d origin_;
  Eigen::Vector3i dims_;
  double cell_mm_ = 1;
  std::vector<uint32_t> cell_start_, cell_faces_;  // CSR: cell k's faces are [start[k], start[k+1])
};

}  // namespace colonflat::coverage
