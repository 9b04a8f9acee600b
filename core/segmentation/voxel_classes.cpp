#include "core/segmentation/voxel_classes.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

namespace colonflat::segmentation {
namespace {

// The blurred air–fluid level is about two point-spread widths thick; 3 mm covers CT
// reconstructions from sharp to smooth kernels without reaching across a colon wall (≥ 3 mm
// of wall plus fat separate the lumen from bone and other dense tissue).
constexpr double kMaxInterfaceMm = 3.0;
// Fewer fluid voxels under air than this tell nothing about gravity (noise, a few drops).
constexpr size_t kMinLevelVoxels = 10;

// Walks run in parallel and may meet on one line, where one marks what another reads: every
// class access during a walk is atomic (relaxed: the walks only need each byte whole).
uint8_t load(const uint8_t* classes, int64_t m) {
  return std::atomic_ref<uint8_t>(const_cast<uint8_t&>(classes[m])).load(std::memory_order_relaxed);
}

// How many tissue-class voxels separate fluid voxel n from air along d, if at most `gap`; -1
// if fluid, the grid's edge or more tissue comes first.
int gap_to_air(const uint8_t* classes, const Grid& g, size_t n, GridDirection d, int gap) {
  int64_t coord = g.coords(n)[d.axis];
  const int64_t step = d.sign * g.stride[d.axis];
  auto m = int64_t(n);
  for (int t = 0; t <= gap; ++t) {
    coord += d.sign;
    if (coord < 0 || coord >= g.dims[d.axis]) return -1;
    m += step;
    const VoxelClass c = voxel_class(load(classes, m));
    if (c == kAir) return t;
    if (c == kFluid) return -1;
  }
  return -1;
}

// The fluid voxels of a volume, slice by slice in parallel, in ascending order.
std::vector<uint32_t> fluid_voxels(const Grid& g, const std::vector<uint8_t>& classes) {
  std::vector<std::vector<uint32_t>> slices(size_t(g.dims[2]));
  const size_t slice = size_t(g.stride[2]);
#pragma omp parallel for schedule(static)
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (size_t n = size_t(k) * slice; n < size_t(k + 1) * slice; ++n)
      if (voxel_class(classes[n]) == kFluid) slices[size_t(k)].push_back(uint32_t(n));
  std::vector<uint32_t> out;
  for (const auto& s : slices) out.insert(out.end(), s.begin(), s.end());
  return out;
}

}  // namespace

ClassifiedVolume classify_voxels(const Volume& ct, double air_hu, double fluid_hu) {
  ClassifiedVolume out;
  const auto hu = ct.voxels();
  out.classes.resize(hu.size());
  size_t air = 0;
  int lo = std::numeric_limits<int16_t>::max(), hi = std::numeric_limits<int16_t>::min();
  const auto n = int64_t(hu.size());
#pragma omp parallel for schedule(static) reduction(+ : air) reduction(min : lo) reduction(max : hi)
  for (int64_t v = 0; v < n; ++v) {
    const int16_t h = hu[v];
    const bool is_air = h < air_hu;
    out.classes[v] = is_air ? kAir : h > fluid_hu ? kFluid : kTissue;
    air += is_air;
    lo = std::min<int>(lo, h);
    hi = std::max<int>(hi, h);
  }
  out.air_voxels = air;
  out.min_hu = int16_t(lo);
  out.max_hu = int16_t(hi);
  if (n > 0) out.fluid = fluid_voxels(Grid(ct.dims()), out.classes);
  return out;
}

int max_interface_gap(const VolumeGeometry& geometry, int axis) {
  return std::max(1, int(std::floor(kMaxInterfaceMm / geometry.spacing[axis])));
}

void mark_gaps(const VolumeGeometry& geometry, const std::vector<GridDirection>& towards_air,
               const std::vector<uint32_t>& fluid, std::vector<uint8_t>& classes) {
  const Grid g(geometry.dims);
  uint8_t* c = classes.data();
  const auto count = int64_t(fluid.size());
#pragma omp parallel for schedule(dynamic, 4096)
  for (int64_t f = 0; f < count; ++f) {
    const size_t n = fluid[size_t(f)];
    for (const GridDirection d : towards_air) {
      const int t = gap_to_air(c, g, n, d, max_interface_gap(geometry, d.axis));
      for (int s = 1; s <= t; ++s)
        std::atomic_ref<uint8_t>(c[int64_t(n) + s * d.sign * g.stride[d.axis]])
            .fetch_or(kInterface, std::memory_order_relaxed);  // tissue (0) → interface (3)
    }
  }
}

std::optional<GridDirection> find_up_direction(const VolumeGeometry& geometry,
                                               const std::vector<uint32_t>& fluid,
                                               const std::vector<uint8_t>& classes) {
  const Grid g(geometry.dims);
  std::array<size_t, 6> count{};
  for (uint32_t n : fluid)
    for (int d = 0; d < 6; ++d) {
      const GridDirection dir{d / 2, d % 2 ? 1 : -1};
      count[size_t(d)] +=
          gap_to_air(classes.data(), g, n, dir, max_interface_gap(geometry, dir.axis)) >= 0;
    }
  const auto best = std::max_element(count.begin(), count.end());
  if (*best < kMinLevelVoxels) return std::nullopt;
  const int d = int(best - count.begin());
  return GridDirection{d / 2, d % 2 ? 1 : -1};
}

void clear_interface(std::vector<uint8_t>& classes) {
  const auto n = int64_t(classes.size());
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < n; ++v)
    if (voxel_class(classes[v]) == kInterface) classes[v] &= uint8_t(~kClassBits);
}

}  // namespace colonflat::segmentation
