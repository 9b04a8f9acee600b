#pragma once
// Electronic cleansing of the selected colon components: tagged fluid and the air–fluid level
// become air, and the fluid–wall partial volume is remapped so the wall under the fluid shows
// the same air → tissue profile as the wall above it. Private to core/segmentation.
#include <cstdint>
#include <optional>
#include <vector>

#include "core/io/volume.hpp"
#include "core/segmentation/shape.hpp"
#include "core/segmentation/voxel_classes.hpp"

namespace colonflat::segmentation {

/// The HU at which the lumen ends: the level the surface stage extracts (midway between air
/// and soft tissue), so that the lumen mask and the wall surface agree.
constexpr double kLumenEdgeHu = -500.0;

struct CleansingReport {
  size_t pools = 0;             ///< connected bodies of tagged fluid under the colon's air
  size_t fluid_voxels = 0;      ///< voxels of those pools (fluid and interface)
  std::vector<double> pool_hu;  ///< the median HU of each pool large enough to have its own
  /// Dense voxels of the colon's components that touch none of its air: bone or other dense
  /// tissue that the partial-volume bridges joined to the gas. Not fluid, not lumen.
  std::vector<size_t> dense_voxels;
};

/// Cleanses, into `cleansed` (a copy of `ct`), the fluid bodies flooded from `colon_fluid` (the
/// colon's fluid voxels) through fluid and interface voxels. `up` is the direction against
/// gravity (nullopt: no air–fluid level seen). Uses the high bits of `classes` as marks.
CleansingReport cleanse_fluid(const Volume& ct, std::optional<GridDirection> up,
                              const std::vector<uint32_t>& colon_fluid,
                              std::vector<uint8_t>& classes, Volume& cleansed);

/// Final lumen: keeps the labelled voxels (all within `box`) darker than kLumenEdgeHu in
/// `cleansed` and grows each label into the adjacent partial-volume voxels that are darker too
/// (two voxels at most). Returns the box that holds the labels now.
VoxelBox finish_lumen(const Volume& cleansed, const VoxelBox& box, std::vector<uint8_t>& lumen);

}  // namespace colonflat::segmentation
