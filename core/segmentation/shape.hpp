#pragma once
// Shape of one connected gas component, measured on a coarse cell grid: how long it is (its
// geodesic extent) and how thick (its largest inscribed radius). Private to core/segmentation.
#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "core/io/volume.hpp"
#include "core/segmentation/components.hpp"

namespace colonflat::segmentation {

struct VoxelBox {
  std::array<int64_t, 3> lo{0, 0, 0}, hi{-1, -1, -1};  ///< inclusive voxel index bounds
};

struct ShapeMeasure {
  /// The longest shortest path inside the component (a double sweep of Dijkstra over 26-connected
  /// cells): about the centerline length for a tube, a little less where it cuts bends.
  double extent_mm = 0;
  double max_radius_mm = 0;  ///< radius of the largest ball inside (distance to the outside)
  std::array<Eigen::Vector3d, 2> ends_ijk{
      Eigen::Vector3d::Zero(),
      Eigen::Vector3d::Zero()};  ///< the two ends of that path, voxel index space
};

/// Measures component `component` of `rc`, whose voxels lie within `box`.
ShapeMeasure measure_shape(const RunComponents& rc, uint32_t component, const VoxelBox& box,
                           const VolumeGeometry& geometry);

}  // namespace colonflat::segmentation
