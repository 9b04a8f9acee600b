#pragma once
// A label image on a Volume's grid (same geometry): 0 is background, other values name regions,
// e.g. the colon segments 1..N of the segmentation, ordered rectum → cecum.
#include <cstdint>
#include <vector>

#include "core/io/volume.hpp"

namespace colonflat {

struct LabelVolume {
  VolumeGeometry geometry;
  std::vector<uint8_t> labels;  ///< i fastest, then j, then k; size == geometry.voxel_count()

  LabelVolume() = default;
  explicit LabelVolume(const VolumeGeometry& g, uint8_t fill = 0) : geometry(g), labels(g.voxel_count(), fill) {}

  [[nodiscard]] size_t linear_index(int64_t i, int64_t j, int64_t k) const {
    return static_cast<size_t>((k * geometry.dims[1] + j) * geometry.dims[0] + i);
  }
  [[nodiscard]] uint8_t at(int64_t i, int64_t j, int64_t k) const { return labels[linear_index(i, j, k)]; }
  uint8_t& at(int64_t i, int64_t j, int64_t k) { return labels[linear_index(i, j, k)]; }
  [[nodiscard]] bool contains(int64_t i, int64_t j, int64_t k) const {
    const auto& d = geometry.dims;
    return i >= 0 && j >= 0 && k >= 0 && i < d[0] && j < d[1] && k < d[2];
  }
};

}  // namespace colonflat
