#include "core/segmentation/cleansing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <span>

namespace colonflat::segmentation {
namespace {

constexpr double kAirHu = -1000.0;
// The wall's soft tissue: the tissue end of the fluid–tissue mixture (colon wall ≈ 40 HU).
constexpr double kTissueHu = 40.0;
// A pool this small gives a noisy median; it takes the median of all the colon's fluid.
constexpr size_t kMinPoolVoxels = 50;
// Where the blurred level reads within this of tissue, a voxel's HU cannot tell tissue from
// lumen; its neighbours above and below decide.
constexpr double kAmbiguousHu = 200.0;
// Fewer open voxels than this at one height give no reliable level profile there.
constexpr size_t kMinOpenVoxels = 8;
// Open lumen has no tissue this many voxels across gravity (the point-spread reach).
constexpr int kOpenReach = 2;
// The fluid–wall partial volume reaches about one voxel out of the fluid; two are safe.
constexpr int kRimSteps = 2;
// The air–wall partial-volume voxels darker than the lumen edge lie within two voxels.
constexpr int kGrowSteps = 2;
constexpr uint8_t kInPool = 0x40;    // voxel belongs to a flooded pool
constexpr uint8_t kRemapped = 0x80;  // voxel's cleansed HU is written

struct Pool {
  size_t begin = 0, end = 0;  // its voxels in the flood's voxel list
  bool touches_air = false;
  double hu = 0;
};

template <class T>
T median(std::vector<T>& values) {
  auto mid = values.begin() + ptrdiff_t(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// The HU of the open lumen, without tissue, at each height under one air–fluid level: the
// fluid below, air above, and the blurred level between them as this grid samples it
// (measured in the level's rows: the median per height of the pool voxels with no tissue
// near; all pools under the same level share it, so a thin film of fluid along the wall,
// which has no open voxels of its own, is read against the level of the pool beside it).
// Unmixing a voxel against it finds the tissue fraction of the wall next to fluid, air and the
// level alike, and gives that wall the air → tissue profile it has everywhere else.
class LevelProfile {
 public:
  // `level`: the height of the level's row (see level_height).
  LevelProfile(const Grid& g, const Volume& ct, const std::vector<uint8_t>& classes,
               std::optional<GridDirection> up, const std::vector<size_t>& voxels, int64_t level)
      : g_(g), hu_(ct.voxels()), up_(up) {
    if (!up || voxels.empty()) return;
    // Only the level's rows are measured (and one above it, which the blur may reach):
    // deeper, the open lumen is the pool's fluid.
    const int64_t rows = max_interface_gap(ct.geometry(), up->axis) + 3;
    lowest_ = level + 2 - rows;
    std::vector<std::vector<int16_t>> open_hu(static_cast<size_t>(rows));
    // A pool may reach above its level's row (a pocket of fluid held higher up): those
    // voxels are no sample of the level's blend.
    for (const size_t v : voxels)
      if (height(v) >= lowest_ && height(v) < lowest_ + rows && open(classes, v))
        open_hu[size_t(height(v) - lowest_)].push_back(hu_[v]);
    for (auto& row : open_hu)
      row_hu_.push_back(row.size() >= kMinOpenVoxels ? double(median(row))
                                                     : std::numeric_limits<double>::quiet_NaN());
  }

  [[nodiscard]] int64_t height(size_t n) const { return up_->sign * g_.coords(n)[up_->axis]; }

  // The cleansed HU of voxel n of a pool of `fluid_hu` or of its rim.
  [[nodiscard]] int16_t cleanse(size_t n, double fluid_hu) const {
    if (const auto v = unmix(n, fluid_hu)) return *v;
    double sum = 0;  // the level's blend reads like tissue here: ask the voxels above and below
    int count = 0;
    for (const int64_t side : {-1, 1}) {
      const int64_t c = g_.coords(n)[up_->axis] + side;
      if (c < 0 || c >= g_.dims[up_->axis]) continue;
      if (const auto v = unmix(size_t(int64_t(n) + side * g_.stride[up_->axis]), fluid_hu))
        sum += *v, ++count;
    }
    return count ? clamp_to_int16(sum / count) : hu_[n];
  }

 private:
  [[nodiscard]] double lumen_hu(size_t n, double fluid_hu) const {
    if (!up_ || row_hu_.empty()) return fluid_hu;
    const int64_t r = height(n) - lowest_;
    if (r >= int64_t(row_hu_.size())) return kAirHu;  // above the level: the gas over it
    return r < 0 || std::isnan(row_hu_[size_t(r)]) ? fluid_hu : row_hu_[size_t(r)];
  }
  // A voxel is open lumen if the voxels around it, up to kOpenReach across gravity and one
  // along it, are all pool or air: no tissue blurs into it.
  [[nodiscard]] bool open(const std::vector<uint8_t>& classes, size_t n) const {
    const auto c = g_.coords(n);
    for (int a = 0; a < 3; ++a) {
      const int reach = a == up_->axis ? 1 : kOpenReach;
      if (c[a] < reach || c[a] + reach >= g_.dims[a]) return false;
      for (int s = -reach; s <= reach; ++s) {
        const uint8_t m = classes[size_t(int64_t(n) + s * g_.stride[a])];
        if (!(m & kInPool) && voxel_class(m) != kAir) return false;
      }
    }
    return true;
  }
  // Voxel n as tissue blended with the lumen at its height, the lumen replaced by air; nullopt
  // where that lumen reads like tissue.
  [[nodiscard]] std::optional<int16_t> unmix(size_t n, double fluid_hu) const {
    const double lumen = lumen_hu(n, fluid_hu);
    if (std::abs(kTissueHu - lumen) < kAmbiguousHu) return std::nullopt;
    const double tissue = (hu_[n] - lumen) / (kTissueHu - lumen);
    if (tissue >= 1) return hu_[n];  // beyond tissue from this lumen (fat, bone): no blend
    return clamp_to_int16(kAirHu + std::max(tissue, 0.0) * (kTissueHu - kAirHu));
  }

  const Grid& g_;
  std::span<const int16_t> hu_;
  std::optional<GridDirection> up_;
  int64_t lowest_ = 0;
  std::vector<double> row_hu_;  // lumen HU per height from lowest_ up; NaN: not measured
};

// Floods the 6-connected bodies of fluid and interface voxels from the colon's fluid voxels.
// Every voxel reached lies in the colon's components: those are 6-connected through fluid,
// interface and air alike.
std::vector<Pool> flood_pools(const Grid& g, const std::vector<uint32_t>& colon_fluid,
                              std::vector<uint8_t>& classes, std::vector<size_t>& voxels) {
  std::vector<Pool> pools;
  auto is_wet = [&](size_t m) {
    const VoxelClass c = voxel_class(classes[m]);
    return (c == kFluid || c == kInterface) && !(classes[m] & kInPool);
  };
  for (const size_t n : colon_fluid) {
    if (!is_wet(n)) continue;
    Pool pool{voxels.size(), 0, false, 0};
    classes[n] |= kInPool;
    voxels.push_back(n);
    for (size_t q = pool.begin; q < voxels.size(); ++q)
      g.for_each_face_neighbour(voxels[q], [&](size_t m) {
        if (voxel_class(classes[m]) == kAir) pool.touches_air = true;
        if (!is_wet(m)) return;
        classes[m] |= kInPool;
        voxels.push_back(m);
      });
    pool.end = voxels.size();
    pools.push_back(pool);
  }
  return pools;
}

double median_fluid_hu(const Volume& ct, const std::vector<uint8_t>& classes, const size_t* begin,
                       const size_t* end, std::vector<int16_t>& scratch) {
  scratch.clear();
  for (const size_t* v = begin; v != end; ++v)
    if (voxel_class(classes[*v]) == kFluid) scratch.push_back(ct.voxels()[*v]);
  return scratch.empty() ? 0.0 : double(median(scratch));
}

// Gives each pool the median HU of its fluid, or of all the colon's fluid if it is small.
void estimate_pool_hu(const Volume& ct, const std::vector<uint8_t>& classes,
                      const std::vector<size_t>& voxels, std::vector<Pool>& pools) {
  std::vector<size_t> wet;
  for (const Pool& p : pools)
    if (p.touches_air)
      wet.insert(wet.end(), voxels.begin() + ptrdiff_t(p.begin), voxels.begin() + ptrdiff_t(p.end));
  std::vector<int16_t> scratch;
  const double overall = median_fluid_hu(ct, classes, wet.data(), wet.data() + wet.size(), scratch);
  for (Pool& p : pools) {
    const double own =
        median_fluid_hu(ct, classes, voxels.data() + p.begin, voxels.data() + p.end, scratch);
    p.hu = scratch.size() >= kMinPoolVoxels ? own : overall;
  }
}

// Cleanses one pool: its interface becomes air; its fluid and the partial volume around it are
// unmixed against the profile of its level.
size_t cleanse_pool(const Grid& g, const LevelProfile& profile, const std::vector<size_t>& voxels,
                    const Pool& pool, std::vector<uint8_t>& classes, Volume& cleansed) {
  auto out = cleansed.voxels();
  std::vector<size_t> frontier(voxels.begin() + ptrdiff_t(pool.begin),
                               voxels.begin() + ptrdiff_t(pool.end));
  for (size_t n : frontier) {
    out[n] = voxel_class(classes[n]) == kInterface ? int16_t(kAirHu) : profile.cleanse(n, pool.hu);
    classes[n] |= kRemapped;
  }
  for (int step = 0; step < kRimSteps; ++step) {
    std::vector<size_t> next;
    for (size_t n : frontier)
      g.for_each_face_neighbour(n, [&](size_t m) {
        const VoxelClass c = voxel_class(classes[m]);
        // Air stays; fluid outside the pools is dense tissue (bone), not this pool's rim.
        if ((classes[m] & kMarkBits) || c == kAir || c == kFluid) return;
        classes[m] |= kRemapped;
        out[m] = profile.cleanse(m, pool.hu);
        next.push_back(m);
      });
    frontier = std::move(next);
  }
  return pool.end - pool.begin;
}

// The height of a pool's level: the commonest height among its voxels with air right above
// them (robust to a stray voxel above or below the level); its top height if none has.
int64_t level_height(const Grid& g, GridDirection up, const std::vector<size_t>& voxels,
                     const Pool& p, const std::vector<uint8_t>& classes) {
  std::map<int64_t, size_t> count;
  int64_t top = std::numeric_limits<int64_t>::min();
  for (size_t v = p.begin; v < p.end; ++v) {
    const size_t n = voxels[v];
    const auto c = g.coords(n);
    const int64_t h = up.sign * c[up.axis];
    top = std::max(top, h);
    const int64_t above = c[up.axis] + up.sign;
    if (above >= 0 && above < g.dims[up.axis] &&
        voxel_class(classes[size_t(int64_t(n) + up.sign * g.stride[up.axis])]) == kAir)
      ++count[h];
  }
  if (count.empty()) return top;
  return std::max_element(count.begin(), count.end(),
                          [](const auto& a, const auto& b) { return a.second < b.second; })
      ->first;
}

// The pools that touch air, grouped by the height of their level: pools under one level.
std::map<int64_t, std::vector<const Pool*>> pools_by_level(const Grid& g,
                                                           std::optional<GridDirection> up,
                                                           const std::vector<size_t>& voxels,
                                                           const std::vector<Pool>& pools,
                                                           const std::vector<uint8_t>& classes) {
  std::map<int64_t, std::vector<const Pool*>> levels;
  for (const Pool& p : pools)
    if (p.touches_air) levels[up ? level_height(g, *up, voxels, p, classes) : 0].push_back(&p);
  return levels;
}

}  // namespace

CleansingReport cleanse_fluid(const Volume& ct, std::optional<GridDirection> up,
                              const std::vector<uint32_t>& colon_fluid,
                              std::vector<uint8_t>& classes, Volume& cleansed) {
  const Grid g(ct.dims());
  std::vector<size_t> voxels;
  std::vector<Pool> pools = flood_pools(g, colon_fluid, classes, voxels);
  estimate_pool_hu(ct, classes, voxels, pools);
  CleansingReport report;
  for (const Pool& p : pools)
    if (!p.touches_air)
      report.dense_voxels.insert(report.dense_voxels.end(), voxels.begin() + ptrdiff_t(p.begin),
                                 voxels.begin() + ptrdiff_t(p.end));
  for (const auto& [height, level] : pools_by_level(g, up, voxels, pools, classes)) {
    std::vector<size_t> wet;
    for (const Pool* p : level)
      wet.insert(wet.end(), voxels.begin() + ptrdiff_t(p->begin),
                 voxels.begin() + ptrdiff_t(p->end));
    const LevelProfile profile(g, ct, classes, up, wet, height);
    for (const Pool* p : level) {
      report.fluid_voxels += cleanse_pool(g, profile, voxels, *p, classes, cleansed);
      ++report.pools;
      if (p->end - p->begin >= kMinPoolVoxels) report.pool_hu.push_back(p->hu);
    }
  }
  return report;
}

VoxelBox finish_lumen(const Volume& cleansed, const VoxelBox& box, std::vector<uint8_t>& lumen) {
  const Grid g(cleansed.dims());
  const auto hu = cleansed.voxels();
  // Per slice, so that the frontier comes out in the same order on any number of threads.
  std::vector<std::vector<size_t>> slices(size_t(box.hi[2] - box.lo[2] + 1));
#pragma omp parallel for schedule(dynamic, 2)
  for (int64_t k = box.lo[2]; k <= box.hi[2]; ++k)
    for (int64_t j = box.lo[1]; j <= box.hi[1]; ++j)
      for (int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
        const size_t n = g.index(i, j, k);
        if (lumen[n] && hu[n] >= kLumenEdgeHu) lumen[n] = 0;
      }
#pragma omp parallel for schedule(dynamic, 2)
  for (int64_t k = box.lo[2]; k <= box.hi[2]; ++k)
    for (int64_t j = box.lo[1]; j <= box.hi[1]; ++j)
      for (int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
        const size_t n = g.index(i, j, k);
        if (!lumen[n]) continue;
        bool edge = false;
        g.for_each_face_neighbour(
            n, [&](size_t m) { edge = edge || (!lumen[m] && hu[m] < kLumenEdgeHu); });
        if (edge) slices[size_t(k - box.lo[2])].push_back(n);
      }
  std::vector<size_t> frontier;
  for (const auto& s : slices) frontier.insert(frontier.end(), s.begin(), s.end());
  for (int step = 0; step < kGrowSteps; ++step) {
    std::vector<size_t> next;
    for (size_t n : frontier)
      g.for_each_face_neighbour(n, [&](size_t m) {
        if (lumen[m] || hu[m] >= kLumenEdgeHu) return;
        lumen[m] = lumen[n];
        next.push_back(m);
      });
    frontier = std::move(next);
  }
  VoxelBox grown = box;
  for (int a = 0; a < 3; ++a) {
    grown.lo[a] = std::max<int64_t>(0, box.lo[a] - kGrowSteps);
    grown.hi[a] = std::min<int64_t>(g.dims[a] - 1, box.hi[a] + kGrowSteps);
  }
  return grown;
}

}  // namespace colonflat::segmentation
