#pragma once
// Private to core/centerline: the minimum-cost voxel path through a segment, from one end to the
// other, following the ridge of the distance from the boundary (Wan et al. 2002, Bitter 2001).
#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/centerline/segment_field.hpp"

namespace colonflat::centerline_detail {

/// Single-source shortest paths over the segment's 26-neighbourhood graph.
struct ShortestPaths {
  static constexpr uint64_t kUnreached = ~uint64_t{0};
  BigVector<uint64_t> cost;   ///< in units of `unit` (mm × weight); kUnreached where unreached
  BigVector<int32_t> parent;  ///< -1 at the source and where unreached
  double unit = 1;
};

/// Dijkstra from `source` over the lumen nodes. An edge u–v costs step_mm · (weight[u] +
/// weight[v]) / 2, or step_mm with no weights (geodesic distance), rounded to integer units of
/// 1/16 of the shortest step; a node of weight 0 is left out. Stops once `target` (if ≥ 0) is
/// settled.
ShortestPaths shortest_paths(const SegmentField& field, int32_t source,
                             const std::vector<float>& weight = {}, int32_t target = -1);

/// A node of the largest 26-connected piece of the segment (the rest cannot join a path).
int32_t node_in_largest_piece(const SegmentField& field);

struct SegmentEnds {
  int32_t first = -1, second = -1;
  ShortestPaths from_first;  ///< geodesic distances from `first`
};

/// The two ends of the segment's largest 26-connected piece by a double sweep of geodesic
/// distance: the node farthest from an arbitrary one, then the node farthest from that one.
SegmentEnds segment_ends(const SegmentField& field);

/// Per-node step penalty that keeps the path away from the wall: (DFBmax / DFB)² of the closed
/// lumen, so that a step next to the wall costs orders of magnitude more than one on the axis,
/// while folds and strands, filled in by the closing, do not push the path about.
std::vector<float> wall_penalty(const SegmentField& field);

/// Nodes from `ends.first` to `ends.second` along the minimum-cost path; throws
/// InvalidInputError (naming `segment_id`) if the path has fewer than 3 voxels.
/// The search first runs on the lumen's core: the nodes at least half as far from the wall as
/// the deepest node at the same geodesic distance from `ends.first` (a cross-section of the
/// tube), about a quarter of them, where the minimum-cost path lies anyway; only if the core
/// does not connect the ends does it run on every node.
std::vector<int32_t> centered_voxel_path(const SegmentField& field, const SegmentEnds& ends,
                                         int segment_id);

/// The part of a voxel path (LPS points, DFB at each) that lies on the lumen's axis: [first, last].
/// A path found between the two farthest voxels starts and ends on the wall, and its first and
/// last stretch climb the DFB from the wall to the centre of the end's largest inscribed ball
/// (the centre of a closed end cap, or the axis one radius in from a flat end). The climb is cut
/// off: it goes on while the DFB somewhere in the next `window_mm` of path exceeds the current
/// one by more than a quarter of the window plus `tolerance_mm` (voxel noise), and ends at the
/// first point within `tolerance_mm` of that window's top. A path that is all climb (a blob,
/// not a tube) is kept whole.
std::pair<size_t, size_t> trim_end_bulbs(const std::vector<Eigen::Vector3d>& points,
                                         const std::vector<double>& dfb, double window_mm,
                                         double tolerance_mm);

}  // namespace colonflat::centerline_detail
