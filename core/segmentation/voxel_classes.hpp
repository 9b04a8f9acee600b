#pragma once
// Per-voxel classes of the segmentation (air, tagged fluid, air–fluid interface) and the
// direction of gravity read from the air–fluid levels. Private to core/segmentation.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/io/volume.hpp"

namespace colonflat::segmentation {

/// One byte per voxel. The low two bits hold the class; the stages that follow use the high
/// bits as scratch marks (see kMarkBits), so compare classes through voxel_class().
enum VoxelClass : uint8_t {
  kTissue = 0,     ///< neither air nor tagged fluid
  kAir = 1,        ///< below the air threshold
  kFluid = 2,      ///< above the tagging threshold
  kInterface = 3,  ///< partial volume between an air voxel above and a fluid voxel below
};
constexpr uint8_t kClassBits = 0x03;
constexpr uint8_t kMarkBits = 0xC0;
inline VoxelClass voxel_class(uint8_t c) { return VoxelClass(c & kClassBits); }

struct ClassifiedVolume {
  std::vector<uint8_t> classes;  ///< VoxelClass per voxel, i fastest
  std::vector<uint32_t> fluid;   ///< the kFluid voxels' indices, ascending (few: fluid and bone)
  size_t air_voxels = 0;
  int16_t min_hu = 0, max_hu = 0;
};

/// A grid axis (0 = i, 1 = j, 2 = k) and a sign along it.
struct GridDirection {
  int axis = 1;
  int sign = 1;
};

/// Index arithmetic of one grid: strides and steps along an axis with bounds checks.
struct Grid {
  std::array<int64_t, 3> dims;
  std::array<int64_t, 3> stride;
  explicit Grid(const std::array<int64_t, 3>& d) : dims(d), stride{1, d[0], d[0] * d[1]} {}
  [[nodiscard]] size_t index(int64_t i, int64_t j, int64_t k) const {
    return size_t(i + j * stride[1] + k * stride[2]);
  }
  [[nodiscard]] std::array<int64_t, 3> coords(size_t n) const {
    const auto v = int64_t(n);
    return {v % dims[0], (v / dims[0]) % dims[1], v / stride[2]};
  }
  [[nodiscard]] size_t size() const { return size_t(dims[0] * dims[1] * dims[2]); }
  /// Calls fn(m) for each of the (up to six) face neighbours m of voxel n inside the grid.
  template <class Fn>
  void for_each_face_neighbour(size_t n, Fn&& fn) const {
    const auto c = coords(n);
    for (int a = 0; a < 3; ++a) {
      if (c[a] > 0) fn(n - size_t(stride[a]));
      if (c[a] + 1 < dims[a]) fn(n + size_t(stride[a]));
    }
  }
};

/// Classifies every voxel against the two thresholds and gathers the HU range.
ClassifiedVolume classify_voxels(const Volume& ct, double air_hu, double fluid_hu);

/// The widest air–fluid partial-volume layer, in voxels along `axis` (≥ 1).
int max_interface_gap(const VolumeGeometry& geometry, int axis);

/// Marks as kInterface the tissue-class voxels between a fluid voxel of `fluid` and an air
/// voxel reached from it along one of `towards_air` across at most max_interface_gap of them.
void mark_gaps(const VolumeGeometry& geometry, const std::vector<GridDirection>& towards_air,
               const std::vector<uint32_t>& fluid, std::vector<uint8_t>& classes);

/// The grid direction pointing up (against gravity) for the voxels of `fluid`: the one along
/// which they most often reach air (an air–fluid level). nullopt when too few voxels show a
/// level to tell (no tagged fluid under air).
std::optional<GridDirection> find_up_direction(const VolumeGeometry& geometry,
                                               const std::vector<uint32_t>& fluid,
                                               const std::vector<uint8_t>& classes);

/// Turns every kInterface voxel back into kTissue.
void clear_interface(std::vector<uint8_t>& classes);

}  // namespace colonflat::segmentation
