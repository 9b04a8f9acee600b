#pragma once
// Sub-voxel iso-surface extraction for one lumen segment.
//
// The field is the cleansed CT restricted to the segment (SegmentField); the surface is cut out
// of it by marching cubes with a topologically consistent table: every face of the lattice is
// decided the same way from both sides (the low side, air, is 6-connected; the high side,
// tissue, 26-connected — the complement of the segmentation's 6-connected lumen), so the
// surface is a closed, consistently oriented 2-manifold whenever no sample equals the level,
// with every vertex on one lattice edge and shared by all its triangles. Plain marching cubes
// would instead open spurious holes in folds thinner than a voxel, and a tetrahedral split of
// the cubes would connect air along one of the two face diagonals (the same holes, in half the
// directions).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/io/label_volume.hpp"
#include "core/io/volume.hpp"
#include "core/surface/remesh.hpp"
#include "core/surface/surface_mesh.hpp"

namespace colonflat {

/// A zero-filled byte array that costs nothing where it is never written: calloc hands out fresh
/// zero pages, where std::vector would clear every byte (most of a bounding box stays empty).
class ZeroedBytes {
 public:
  ZeroedBytes() = default;
  explicit ZeroedBytes(size_t n);
  [[nodiscard]] uint8_t* data() { return data_.get(); }
  [[nodiscard]] const uint8_t* data() const { return data_.get(); }
  uint8_t& operator[](size_t i) { return data_[i]; }
  const uint8_t& operator[](size_t i) const { return data_[i]; }

 private:
  struct Free {
    void operator()(uint8_t* p) const;
  };
  std::unique_ptr<uint8_t[], Free> data_;
};

/// Indexed triangles in LPS mm. Each triangle is counter-clockwise seen from the side its normal
/// points to.
struct TriangleSoup {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<uint32_t, 3>> triangles;
};

/// The scalar field whose iso-surface is the wall of one segment: the cleansed HU on lattice
/// points within `margin_voxels` (Chebyshev) of a segment voxel, `tissue_hu` everywhere else.
/// The margin keeps the partial-volume ramp of the wall; the tissue value outside it hides every
/// other gas (other segments, small bowel, outside air) and closes the surface. The lattice is
/// the segment's bounding box grown by the margin and one more layer, so that layer is all
/// tissue and the surface closes even where the segment touches the edge of the volume.
/// Lattice point (a, b, c) is voxel lo + (a, b, c) of the volume. Keeps a reference to `cleansed`.
class SegmentField {
 public:
  SegmentField(const Volume& cleansed, const LabelVolume& lumen, int segment_id,
               int margin_voxels = 3, float tissue_hu = 100.0f);

  [[nodiscard]] size_t segment_voxels() const { return segment_voxels_; }
  [[nodiscard]] const std::array<int64_t, 3>& dims() const { return dims_; }
  [[nodiscard]] const std::array<int64_t, 3>& lo() const { return lo_; }
  [[nodiscard]] float tissue_hu() const { return tissue_; }

  /// Whether lattice row (·, b, c) has a point where the field is the volume's HU; elsewhere it
  /// is tissue throughout.
  [[nodiscard]] bool row_inside(int64_t b, int64_t c) const {
    return row_inside_[size_t(c * dims_[1] + b)] != 0;
  }

  /// The field at lattice point (a, b, c); all three inside dims().
  [[nodiscard]] float at(int64_t a, int64_t b, int64_t c) const {
    const size_t n = static_cast<size_t>((c * dims_[1] + b) * dims_[0] + a);
    if (!inside_[n]) return tissue_;
    return volume_
        ->voxels()[static_cast<size_t>(n_offset_ + c * vstride_[2] + b * vstride_[1] + a)];
  }

  [[nodiscard]] Eigen::Vector3d lattice_to_lps(const Eigen::Vector3d& abc) const {
    return origin_ + linear_ * abc;
  }
  [[nodiscard]] Eigen::Vector3d lps_to_lattice(const Eigen::Vector3d& lps) const {
    return inverse_ * (lps - origin_);
  }
  /// Lattice-to-LPS linear part (direction · diag(spacing)).
  [[nodiscard]] const Eigen::Matrix3d& linear() const { return linear_; }

  /// Trilinear value at an LPS point (tissue outside the lattice); with its LPS gradient if asked.
  [[nodiscard]] double sample(const Eigen::Vector3d& lps,
                              Eigen::Vector3d* gradient = nullptr) const;

 private:
  void build_mask(const LabelVolume& lumen, int segment_id, int margin);

  const Volume* volume_;
  std::array<int64_t, 3> lo_{0, 0, 0}, dims_{0, 0, 0};
  std::array<int64_t, 3> vstride_{1, 0, 0};
  int64_t n_offset_ = 0;  ///< linear index of lattice point (0,0,0) in the volume (may be < 0)
  ZeroedBytes inside_;    ///< 1 where the field is the volume's HU
  std::vector<uint8_t> row_inside_;  ///< per lattice row: any point inside
  size_t segment_voxels_ = 0;
  float tissue_;
  Eigen::Vector3d origin_;
  Eigen::Matrix3d linear_, inverse_;
};

/// Marching cubes at `iso` (nudged by 1/32 HU when it is an integer, so that no integral
/// sample equals it), which must be below the field's tissue value. Triangles are oriented with
/// normals towards lower values. Parallel over slabs; the output is the same for any thread count.
TriangleSoup extract_isosurface(const SegmentField& field, double iso);

struct ComponentSelection {
  size_t components = 0;       ///< in the input
  double kept_volume_mm3 = 0;  ///< |enclosed volume| of the kept one
  size_t dropped_triangles = 0;
};

/// Keeps the connected component that encloses the largest volume and drops the others:
/// gas clipped by the field's margin and tissue islands floating inside the lumen.
ComponentSelection keep_largest_component(TriangleSoup& soup);

/// Builds the OpenMesh mesh. Throws TopologyError if a triangle cannot be added (non-manifold).
SurfaceMesh to_surface_mesh(const TriangleSoup& soup);

/// The iso-surface of a SegmentField's trilinear interpolant, for the remesher: Newton steps
/// along the gradient. Thread-safe.
class IsoProjector final : public SurfaceOracle {
 public:
  IsoProjector(const SegmentField& field, double iso) : field_(&field), iso_(iso) {}
  /// The nearby point where the field equals the level, or nullopt when the steps do not
  /// converge within `max_move_mm` of `p` (flat field, or another sheet of the surface).
  [[nodiscard]] std::optional<Eigen::Vector3d> project(const Eigen::Vector3d& p,
                                                       double max_move_mm) const override;
  /// Bracketing search along the line, then bisection.
  [[nodiscard]] std::optional<Eigen::Vector3d> project_along(const Eigen::Vector3d& p,
                                                             const Eigen::Vector3d& direction,
                                                             double max_move_mm) const override;
  /// First-order distance estimate |f − iso| / |∇f| (infinite where the gradient vanishes).
  [[nodiscard]] double distance(const Eigen::Vector3d& p) const override;
  [[nodiscard]] double iso() const { return iso_; }

 private:
  const SegmentField* field_;
  double iso_;
};

}  // namespace colonflat
