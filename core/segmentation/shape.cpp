#include "core/segmentation/shape.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <vector>

namespace colonflat::segmentation {
namespace {

// Cells of about 2.5 mm keep the graph small (a colon is ~10^5 cells) while a colon wall
// between two touching loops (≥ 6 mm) still separates them.
constexpr double kCellMm = 2.5;

// The component rasterised onto cells of f[a] voxels along each axis, with one empty cell of
// margin all round so that every occupied cell has all 26 neighbours inside the grid.
class CellGrid {
 public:
  CellGrid(const RunComponents& rc, uint32_t component, const VoxelBox& box,
           const VolumeGeometry& geometry)
      : lo_(box.lo) {
    for (int a = 0; a < 3; ++a) {
      f_[a] = std::max<int64_t>(1, std::lround(kCellMm / geometry.spacing[a]));
      size_mm_[a] = double(f_[a]) * geometry.spacing[a];
      dims_[a] = (box.hi[a] - box.lo[a]) / f_[a] + 3;
    }
    occupied_.assign(size_t(dims_[0] * dims_[1] * dims_[2]), 0);
    rasterise(rc, component, box);
    build_neighbours();
  }

  [[nodiscard]] size_t size() const { return occupied_.size(); }
  [[nodiscard]] bool occupied(size_t c) const { return occupied_[c] != 0; }
  [[nodiscard]] double min_cell_mm() const { return size_mm_.minCoeff(); }

  // Shortest-path distances (mm) from `sources` through occupied cells; +inf elsewhere.
  [[nodiscard]] std::vector<float> distances(const std::vector<uint32_t>& sources) const {
    std::vector<float> dist(size(), std::numeric_limits<float>::infinity());
    using Item = std::pair<float, uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    for (uint32_t s : sources) dist[s] = 0, queue.push({0.0f, s});
    while (!queue.empty()) {
      const auto [d, c] = queue.top();
      queue.pop();
      if (d > dist[c]) continue;
      for (const auto& [offset, weight] : neighbours_) {
        const auto n = uint32_t(int64_t(c) + offset);
        if (!occupied_[n] || d + weight >= dist[n]) continue;
        dist[n] = d + weight;
        queue.push({dist[n], n});
      }
    }
    return dist;
  }

  // Occupied cells with an empty face neighbour: the component's surface.
  [[nodiscard]] std::vector<uint32_t> surface_cells() const {
    std::vector<uint32_t> out;
    const int64_t face[6] = {1, -1, dims_[0], -dims_[0], dims_[0] * dims_[1], -dims_[0] * dims_[1]};
    for (size_t c = 0; c < size(); ++c)
      if (occupied_[c] && std::any_of(std::begin(face), std::end(face), [&](int64_t o) {
            return !occupied_[size_t(int64_t(c) + o)];
          }))
        out.push_back(uint32_t(c));
    return out;
  }

  [[nodiscard]] uint32_t first_occupied() const {
    return uint32_t(std::find(occupied_.begin(), occupied_.end(), 1) - occupied_.begin());
  }

  // Centre of cell c in voxel index space.
  [[nodiscard]] Eigen::Vector3d centre_ijk(uint32_t c) const {
    const int64_t cell[3] = {int64_t(c) % dims_[0], (int64_t(c) / dims_[0]) % dims_[1],
                             int64_t(c) / (dims_[0] * dims_[1])};
    Eigen::Vector3d ijk;
    for (int a = 0; a < 3; ++a)
      ijk[a] = double(lo_[a] + (cell[a] - 1) * f_[a]) + 0.5 * double(f_[a] - 1);
    return ijk;
  }

 private:
  void rasterise(const RunComponents& rc, uint32_t component, const VoxelBox& box) {
    for (int64_t k = box.lo[2]; k <= box.hi[2]; ++k)
      for (int64_t j = box.lo[1]; j <= box.hi[1]; ++j) {
        const size_t r = size_t(j + k * rc.dims[1]);
        const int64_t cj = (j - lo_[1]) / f_[1] + 1, ck = (k - lo_[2]) / f_[2] + 1;
        for (size_t n = rc.row_begin[r]; n < rc.row_begin[r + 1]; ++n) {
          if (rc.component[n] != component) continue;
          const int64_t c0 = (rc.runs[n].i0 - lo_[0]) / f_[0] + 1,
                        c1 = (rc.runs[n].i1 - lo_[0]) / f_[0] + 1;
          for (int64_t ci = c0; ci <= c1; ++ci)
            occupied_[size_t(ci + dims_[0] * (cj + dims_[1] * ck))] = 1;
        }
      }
  }

  void build_neighbours() {
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if (!di && !dj && !dk) continue;
          const Eigen::Vector3d step(di * size_mm_[0], dj * size_mm_[1], dk * size_mm_[2]);
          neighbours_.push_back({di + dims_[0] * (dj + dims_[1] * dk), float(step.norm())});
        }
  }

  std::array<int64_t, 3> lo_, f_{1, 1, 1}, dims_{0, 0, 0};
  Eigen::Vector3d size_mm_;
  std::vector<uint8_t> occupied_;
  std::vector<std::pair<int64_t, float>> neighbours_;
};

// The reachable cell farthest from the sources of `dist`, and its distance.
std::pair<uint32_t, float> farthest(const std::vector<float>& dist) {
  std::pair<uint32_t, float> best{0, 0.0f};
  for (size_t c = 0; c < dist.size(); ++c)
    if (std::isfinite(dist[c]) && dist[c] >= best.second) best = {uint32_t(c), dist[c]};
  return best;
}

}  // namespace

ShapeMeasure measure_shape(const RunComponents& rc, uint32_t component, const VoxelBox& box,
                           const VolumeGeometry& geometry) {
  const CellGrid cells(rc, component, box, geometry);
  ShapeMeasure out;
  // Double sweep: the cell farthest from any cell is one end of the longest geodesic; the cell
  // farthest from that end is the other (exact on trees, close on tubes).
  const uint32_t a = farthest(cells.distances({cells.first_occupied()})).first;
  const auto [b, extent] = farthest(cells.distances({a}));
  out.extent_mm = double(extent) + cells.min_cell_mm();  // from the far side of each end cell
  out.ends_ijk = {cells.centre_ijk(a), cells.centre_ijk(b)};
  // A surface cell's centre lies about half a cell inside the wall.
  out.max_radius_mm =
      double(farthest(cells.distances(cells.surface_cells())).second) + 0.5 * cells.min_cell_mm();
  return out;
}

}  // namespace colonflat::segmentation
