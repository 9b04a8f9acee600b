#include "core/render/scene_index.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/errors.hpp"

namespace colonflat::render::detail {

VolumeFrame make_volume_frame(const VolumeGeometry& geometry) {
  VolumeFrame frame;
  const Eigen::Matrix4d lps_to_index = geometry.index_to_lps_matrix().inverse();
  Eigen::Matrix4d index_to_tex = Eigen::Matrix4d::Identity();
  for (int a = 0; a < 3; ++a) {
    const double d = double(geometry.dims[a]);
    index_to_tex(a, a) = 1.0 / d;
    index_to_tex(a, 3) = 0.5 / d;
  }
  frame.lps_to_index = lps_to_index.cast<float>();
  frame.lps_to_tex = (index_to_tex * lps_to_index).cast<float>();
  frame.dims =
      Eigen::Vector3f(float(geometry.dims[0]), float(geometry.dims[1]), float(geometry.dims[2]));
  frame.min_spacing_mm = float(geometry.spacing.minCoeff());
  return frame;
}

// ---------------------------------------------------------------------------------------------
// UvGrid

UvGrid::UvGrid(const FlatMesh& mesh) {
  const Eigen::Index nf = mesh.faces.rows();
  bounds_.resize(size_t(nf));
  for (Eigen::Index f = 0; f < nf; ++f) {
    std::array<float, 4> b{INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (int c = 0; c < 3; ++c) {
      const auto uv = mesh.uv.row(mesh.faces(f, c));
      b = {std::min(b[0], uv[0]), std::min(b[1], uv[1]), std::max(b[2], uv[0]),
           std::max(b[3], uv[1])};
    }
    bounds_[size_t(f)] = b;
  }
  // About two faces per square cell, within bounds that keep the offsets table small.
  const double side =
      std::sqrt(mesh.width_mm * mesh.height_mm / std::max<double>(1.0, double(nf) / 2.0));
  nu_ = std::clamp(int(std::ceil(mesh.width_mm / side)), 1, 4096);
  nv_ = std::clamp(int(std::ceil(mesh.height_mm / side)), 1, (1 << 24) / nu_);
  cell_w_ = mesh.width_mm / nu_;
  cell_h_ = mesh.height_mm / nv_;

  start_.assign(size_t(nu_) * nv_ + 1, 0);
  auto for_each_cell = [&](const std::array<float, 4>& b, auto&& fn) {
    for (int cv = cell_v(b[1]); cv <= cell_v(b[3]); ++cv)
      for (int cu = cell_u(b[0]); cu <= cell_u(b[2]); ++cu) fn(size_t(cv) * nu_ + cu);
  };
  for (const auto& b : bounds_) for_each_cell(b, [&](size_t cell) { ++start_[cell + 1]; });
  for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
  faces_.resize(start_.back());
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  for (size_t f = 0; f < bounds_.size(); ++f)
    for_each_cell(bounds_[f], [&](size_t cell) { faces_[fill[cell]++] = uint32_t(f); });
}

int UvGrid::cell_u(double u) const { return std::clamp(int(std::floor(u / cell_w_)), 0, nu_ - 1); }

int UvGrid::cell_v(double v) const { return std::clamp(int(std::floor(v / cell_h_)), 0, nv_ - 1); }

void UvGrid::faces_in_region(double u0, double u1, double v0, double v1,
                             std::vector<uint32_t>& out) const {
  out.clear();
  if (nu_ == 0) return;
  for (int cv = cell_v(v0); cv <= cell_v(v1); ++cv) {
    for (int cu = cell_u(u0); cu <= cell_u(u1); ++cu) {
      const size_t cell = size_t(cv) * nu_ + cu;
      for (uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) {
        const uint32_t f = faces_[k];
        const auto& b = bounds_[f];
        if (b[2] < u0 || b[0] > u1 || b[3] < v0 || b[1] > v1) continue;
        // A face spans several cells: emit it only from the cell holding the lowest corner of
        // its overlap with the region, so that it is listed once without a visited set.
        if (cell_u(std::max<double>(b[0], u0)) == cu && cell_v(std::max<double>(b[1], v0)) == cv)
          out.push_back(f);
      }
    }
  }
}

std::span<const uint32_t> UvGrid::faces_near(double u, double v) const {
  if (nu_ == 0) return {};
  const size_t cell = size_t(cell_v(v)) * nu_ + cell_u(u);
  return {faces_.data() + start_[cell], faces_.data() + start_[cell + 1]};
}

// ---------------------------------------------------------------------------------------------
// Empty-space skipping

namespace {

// The voxels whose maximum block b holds along an axis of n voxels: a trilinear sample at a
// continuous index in [bB, (b+1)B] reads voxels bB .. (b+1)B + 1 (the last at the upper face,
// where a skip ends); one more below absorbs rounding at the lower face.
std::pair<int64_t, int64_t> apron_range(int b, int block, int64_t n) {
  return {std::max<int64_t>(int64_t(b) * block - 1, 0),
          std::min<int64_t>(int64_t(b + 1) * block + 1, n - 1)};
}

// Per block column (bi, bj) of one slice: the maximum over its apron ranges along i and j.
// Separable: first each row's ranges along i, then the rows' results along j.
void slice_block_max(const Volume& ct, int64_t k, int block, const Eigen::Vector3i& nb,
                     std::vector<int16_t>& rows, int16_t* plane) {
  const auto& d = ct.dims();
  for (int64_t j = 0; j < d[1]; ++j) {
    const int16_t* row = ct.voxels().data() + ct.linear_index(0, j, k);
    for (int bi = 0; bi < nb[0]; ++bi) {
      const auto [i0, i1] = apron_range(bi, block, d[0]);
      rows[size_t(j) * nb[0] + bi] = *std::max_element(row + i0, row + i1 + 1);
    }
  }
  for (int bj = 0; bj < nb[1]; ++bj) {
    int16_t* out = plane + size_t(bj) * nb[0];
    std::fill(out, out + nb[0], std::numeric_limits<int16_t>::min());
    const auto [j0, j1] = apron_range(bj, block, d[1]);
    for (int64_t j = j0; j <= j1; ++j)
      for (int bi = 0; bi < nb[0]; ++bi) out[bi] = std::max(out[bi], rows[size_t(j) * nb[0] + bi]);
  }
}

}  // namespace

BlockMax compute_block_max(const Volume& ct, int block) {
  const auto& d = ct.dims();
  BlockMax blocks;
  blocks.block = block;
  for (int a = 0; a < 3; ++a) blocks.dims[a] = int((d[a] + block - 1) / block);
  const Eigen::Vector3i nb = blocks.dims;
  const size_t plane = size_t(nb[0]) * nb[1];
  // Per slice first (every slice once), then each block slab over its apron range of slices.
  std::vector<int16_t> slices(size_t(d[2]) * plane);
#pragma omp parallel
  {
    std::vector<int16_t> rows(size_t(d[1]) * nb[0]);
#pragma omp for schedule(dynamic, 4)
    for (int64_t k = 0; k < d[2]; ++k)
      slice_block_max(ct, k, block, nb, rows, slices.data() + size_t(k) * plane);
  }
  blocks.max.assign(size_t(nb[2]) * plane, std::numeric_limits<int16_t>::min());
#pragma omp parallel for schedule(static)
  for (int bk = 0; bk < nb[2]; ++bk) {
    const auto [k0, k1] = apron_range(bk, block, d[2]);
    int16_t* out = blocks.max.data() + size_t(bk) * plane;
    for (int64_t k = k0; k <= k1; ++k) {
      const int16_t* in = slices.data() + size_t(k) * plane;
      for (size_t b = 0; b < plane; ++b) out[b] = std::max(out[b], in[b]);
    }
  }
  return blocks;
}

std::vector<uint8_t> skip_distances(const BlockMax& blocks, float threshold_hu) {
  const Eigen::Vector3i n = blocks.dims;
  std::vector<uint8_t> dist(blocks.max.size());
  for (size_t b = 0; b < dist.size(); ++b) dist[b] = float(blocks.max[b]) >= threshold_hu ? 0 : 255;
  auto index = [&](int i, int j, int k) { return (size_t(k) * n[1] + j) * n[0] + i; };
  // Two raster passes with unit weights over the 26-neighbourhood give the exact chessboard
  // distance: forward over the neighbours already visited, then backward over the others.
  auto pass = [&](int sign) {
    const int kb = sign > 0 ? 0 : n[2] - 1, jb = sign > 0 ? 0 : n[1] - 1,
              ib = sign > 0 ? 0 : n[0] - 1;
    for (int k = kb; k >= 0 && k < n[2]; k += sign)
      for (int j = jb; j >= 0 && j < n[1]; j += sign)
        for (int i = ib; i >= 0 && i < n[0]; i += sign) {
          uint8_t& here = dist[index(i, j, k)];
          if (here == 0) continue;
          int best = here;
          for (int dk = -1; dk <= 0; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
              for (int di = -1; di <= 1; ++di) {
                // Visited neighbours: the previous slice, the previous row, the previous voxel.
                if (dk == 0 && (dj > 0 || (dj == 0 && di >= 0))) continue;
                const int ni = i + sign * di, nj = j + sign * dj, nk = k + sign * dk;
                if (ni < 0 || nj < 0 || nk < 0 || ni >= n[0] || nj >= n[1] || nk >= n[2]) continue;
                best = std::min(best, dist[index(ni, nj, nk)] + 1);
              }
          here = uint8_t(std::min(best, 255));
        }
  };
  pass(+1);
  pass(-1);
  return dist;
}

// ---------------------------------------------------------------------------------------------
// PreparedScene

PreparedScene::PreparedScene(std::shared_ptr<const RenderScene> s, bool with_surface_image)
    : scene(std::move(s)) {
  if (!scene) throw InvalidInputError("render: no scene given");
  validate_scene(*scene);
  frame = make_volume_frame(scene->ct->geometry());
  grid = UvGrid(scene->mesh);
  if (with_surface_image) surface_image = make_flat_surface_image(scene->mesh, grid);
  for (const auto& [name, values] : scene->mesh.scalars)
    scalar_ranges[name] = {values.minCoeff(), values.maxCoeff()};
}

bool UvGrid::locate(const FlatMesh& m, double u, double v, uint32_t& face,
                    Eigen::Vector3d& weights) const {
  for (const uint32_t f : faces_near(u, v)) {
    const int ia = m.faces(f, 0), ib = m.faces(f, 1), ic = m.faces(f, 2);
    const Eigen::Vector2d a = m.uv.row(ia).cast<double>(), b = m.uv.row(ib).cast<double>(),
                          c = m.uv.row(ic).cast<double>();
    const Eigen::Vector2d e1 = b - a, e2 = c - a, q = Eigen::Vector2d(u, v) - a;
    const double det = e1.x() * e2.y() - e1.y() * e2.x();
    if (std::abs(det) < 1e-20) continue;  // zero area in uv: the GPU draws nothing either
    const double l1 = (q.x() * e2.y() - q.y() * e2.x()) / det;
    const double l2 = (e1.x() * q.y() - e1.y() * q.x()) / det;
    const double l0 = 1.0 - l1 - l2;
    constexpr double kEdge = -1e-9;  // pixel centres on a shared edge: either face will do
    if (l0 < kEdge || l1 < kEdge || l2 < kEdge) continue;
    face = f;
    weights = {l0, l1, l2};
    return true;
  }
  return false;
}

const GradientVolume& PreparedScene::gradient() {
  if (!gradient_volume)
    gradient_volume = std::make_unique<GradientVolume>(make_gradient_volume(*scene->ct));
  return *gradient_volume;
}

void PreparedScene::release_gradient() { gradient_volume.reset(); }

const std::vector<uint8_t>& PreparedScene::skip_for(float threshold_hu) {
  if (blocks.max.empty()) blocks = compute_block_max(*scene->ct);
  if (skip.empty() || skip_threshold != threshold_hu) {
    skip = skip_distances(blocks, threshold_hu);
    skip_threshold = threshold_hu;
  }
  return skip;
}

std::pair<float, float> PreparedScene::scalar_range(const std::string& name) const {
  const auto it = scalar_ranges.find(name);
  if (it == scalar_ranges.end()) {
    std::string known;
    for (const auto& [n, r] : scalar_ranges) known += (known.empty() ? "" : ", ") + n;
    throw InvalidInputError("render: no per-vertex scalar \"" + name +
                            "\" in the scene (has: " + (known.empty() ? "none" : known) + ")");
  }
  return it->second;
}

}  // namespace colonflat::render::detail
