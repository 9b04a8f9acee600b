#pragma once
// Private to core/centerline: one lumen segment cut out of the label volume, with the distance
// of each of its voxels from the lumen boundary (DFB) and the 26-neighbourhood graph over them.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/centerline/big_buffer.hpp"
#include "core/io/label_volume.hpp"

namespace colonflat::centerline_detail {

/// A neighbour step in the 26-neighbourhood: offset in the box's linear index and its length.
struct Step {
  int64_t offset;
  double length_mm;
};

/// The voxels of one segment (label == id) and its closing: the lumen with every structure
/// thinner than 2 · kClosingRadiusMm filled in (strands, haustral folds, small polyps), which
/// is the tube whose axis the centerline follows. Nodes (numbered 0..size()-1) are the voxels
/// of the closed lumen; lumen() tells the segment's own voxels, the only ones a path may visit.
/// Works on the segment's bounding box plus a margin of background wide enough for the
/// closing, so every lumen node's 26 neighbours lie inside the box and need no bounds check.
class SegmentField {
 public:
  static constexpr double kClosingRadiusMm = 5.0;

  /// Throws InvalidInputError if the segment has no voxel.
  SegmentField(const LabelVolume& labels, int id);

  [[nodiscard]] int32_t size() const { return static_cast<int32_t>(box_of_node_.size()); }
  /// Nodes that are voxels of the segment itself.
  [[nodiscard]] int64_t lumen_size() const { return lumen_size_; }
  /// Node at box index `b`, or -1 where the box holds no voxel of the closed lumen.
  [[nodiscard]] int32_t node_at_box(int64_t b) const {
    const int32_t code = code_of_box_[size_t(b)];
    return code >= -1 ? code : -2 - code;
  }
  /// Lumen node at box index `b` (a voxel of the segment itself), or -1. The graph searches'
  /// inner loop: one look-up, no bounds check.
  [[nodiscard]] int32_t lumen_node_at_box(int64_t b) const {
    return std::max(code_of_box_[size_t(b)], -1);
  }
  [[nodiscard]] bool lumen(int32_t node) const { return open_[size_t(node)] > 0; }
  [[nodiscard]] int64_t box_index(int32_t node) const { return box_of_node_[size_t(node)]; }
  [[nodiscard]] const std::array<Step, 26>& steps() const { return steps_; }

  /// Distance (mm) from the voxel centre to the nearest voxel centre outside the segment; 0 at
  /// any voxel outside it.
  [[nodiscard]] float open_dfb(int32_t node) const { return open_[size_t(node)]; }
  /// The same for the closed lumen: what the lumen's radius would be without folds and strands.
  [[nodiscard]] float closed_dfb(int32_t node) const { return closed_[size_t(node)]; }
  /// How far inside the segment itself an LPS point lies: the trilinear open DFB, or 0 where the
  /// nearest voxel is not the segment's (trilinear values stay positive half a voxel beyond it).
  [[nodiscard]] double clearance(const Eigen::Vector3d& lps) const;
  /// Trilinear closed DFB at an LPS point; 0 outside the box.
  [[nodiscard]] double sample_closed_dfb(const Eigen::Vector3d& lps) const;
  /// LPS position of a node's voxel centre.
  [[nodiscard]] Eigen::Vector3d lps(int32_t node) const;

 private:
  void find_box(const LabelVolume& labels, uint8_t id);
  [[nodiscard]] BigVector<uint8_t> segment_mask(const LabelVolume& labels, uint8_t id) const;
  void compute_fields(const LabelVolume& labels, uint8_t id);
  /// Numbers the nodes (the closed segment's voxels) and sets their closed DFB; `d2` is scratch.
  void close_segment(const BigVector<uint8_t>& in_segment, BigVector<float>& d2);
  void add_node(size_t box_index, float closed_dfb, bool lumen);
  void init_steps();
  [[nodiscard]] Eigen::Vector3d box_coordinates(const Eigen::Vector3d& lps) const;
  [[nodiscard]] double sample(const std::vector<float>& field, const Eigen::Vector3d& lps) const;

  VolumeGeometry geometry_;
  std::array<int64_t, 3> lo_{}, dims_{};  // box corner (volume index) and size
  // Per box voxel: n for lumen node n, -2 - n for a node of the closing only, -1 for none.
  BigVector<int32_t> code_of_box_;
  std::vector<int64_t> box_of_node_;
  std::vector<float> open_, closed_;
  int64_t lumen_size_ = 0;
  std::array<Step, 26> steps_{};
};

/// Exact squared Euclidean distance transform (Felzenszwalb & Huttenlocher 2012), in place:
/// `d2` holds 0 at background and +inf at foreground on a grid of `dims` voxels, i fastest;
/// on return every value is the squared distance (mm²) to the nearest background voxel centre,
/// or +inf where that exceeds `max_d2` (a bound lets the passes skip lines out of reach).
void squared_distance_transform(BigVector<float>& d2, const std::array<int64_t, 3>& dims,
                                const Eigen::Vector3d& spacing,
                                float max_d2 = std::numeric_limits<float>::infinity());

}  // namespace colonflat::centerline_detail
