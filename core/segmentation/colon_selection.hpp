#pragma once
// Which gas components are the colon (the rule documented in segmentation.hpp) and their
// order, rectum first. Private to core/segmentation.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/io/volume.hpp"
#include "core/segmentation/components.hpp"
#include "core/segmentation/shape.hpp"

namespace colonflat::segmentation {

/// What the rule needs to know of one connected component of gas, fluid and interface.
struct ComponentStats {
  size_t voxels = 0, air = 0;
  double air_hu_sum = 0;
  VoxelBox box{{std::numeric_limits<int64_t>::max(), std::numeric_limits<int64_t>::max(),
                std::numeric_limits<int64_t>::max()},
               {-1, -1, -1}};
  size_t side_voxels = 0;  // in blobs of their slice that reach the i or j edges
  bool touches_edge = false;
  std::array<int64_t, 3> edge_voxel{0, 0, 0};
};

/// What the rule makes of a component, in the order it checks.
enum class Verdict { kNoGas, kOutsideBody, kLungLike, kTooShort, kNotTubular, kColonLike };

/// A component as the rule judged it.
struct Candidate {
  uint32_t component = 0;
  Verdict verdict = Verdict::kNoGas;
  ShapeMeasure shape;
  double volume_mm3 = 0;
};

/// The statistics of every component of `rc`; `classes` holds the VoxelClass of each voxel.
std::vector<ComponentStats> component_stats(const Volume& ct, const std::vector<uint8_t>& classes,
                                            const RunComponents& rc);

/// The colon's components, rectum first: the one at `seed` if given, else every colon-like
/// one. Throws InvalidInputError when there is none, one touches the grid's edge, or the seed
/// is not in gas inside the body. Adds to `warnings` what the caller should know.
std::vector<Candidate> select_colon(const Volume& ct, const RunComponents& rc,
                                    const std::vector<ComponentStats>& stats,
                                    const std::optional<Eigen::Vector3d>& seed,
                                    std::vector<std::string>& warnings);

/// The bounding box of the components of `segments`.
VoxelBox segments_box(const std::vector<Candidate>& segments,
                      const std::vector<ComponentStats>& stats);

}  // namespace colonflat::segmentation
