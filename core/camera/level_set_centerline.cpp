// Level sets of v swept face by face: a face meets only the levels between its lowest and its
// highest vertex, so a sweep costs O(faces + crossings) whatever the number of levels.
#include "core/camera/level_set_centerline.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/camera/flat_map_checks.hpp"
#include "core/common/errors.hpp"

namespace colonflat {
namespace {
using Eigen::Vector3d;

// Enough to measure the path's length to a few per cent before choosing the final levels.
constexpr int kEstimateLevels = 256;
// dv ∝ ds / r: where the colon is wide, consecutive levels lie further apart in 3D than on
// average, so the final levels oversample the requested spacing.
constexpr double kLevelsPerSample = 2.0;
constexpr int kMaxLevels = 1 << 20;
constexpr double kMaxSamples = 1e7;
// σ of the smoothing as a fraction of the median loop radius.
constexpr double kSmoothingRadii = 0.25;

// The map as flat arrays: each sweep visits every face.
struct LevelMesh {
  std::vector<Vector3d> points;
  std::vector<std::array<int, 3>> faces;
  std::vector<double> v;
  double v_min = 0, v_max = 0;
};

// `count` values evenly spread over the map's v range, the end ones a hair inside it so that
// the boundary loops themselves are crossed.
struct Levels {
  double first = 0, step = 0;
  int count = 0;
  [[nodiscard]] double at(int k) const { return first + step * k; }
};

struct LevelLoop {
  Vector3d centroid = Vector3d::Zero();
  double length = 0, radius = 0;
};

// Over the faces' corners: an isolated vertex would put a level where no face is.
void find_v_range(LevelMesh& m) {
  m.v_min = m.v_max = m.v[size_t(m.faces.front()[0])];
  for (const auto& face : m.faces)
    for (const int corner : face) {
      m.v_min = std::min(m.v_min, m.v[size_t(corner)]);
      m.v_max = std::max(m.v_max, m.v[size_t(corner)]);
    }
  if (!(m.v_max > m.v_min)) throw InvalidInputError("level-set centerline: v is constant");
}

LevelMesh level_mesh(const FlatMap& map) {
  camera_detail::validate_flat_map(map, "level-set centerline");
  const SurfaceMesh& mesh = map.mesh;
  LevelMesh m;
  m.points.reserve(mesh.n_vertices());
  m.v.reserve(mesh.n_vertices());
  for (int v = 0; v < int(mesh.n_vertices()); ++v) {  // by index, as uv is
    const auto& p = mesh.point(SurfaceMesh::VertexHandle(v));
    m.points.emplace_back(p[0], p[1], p[2]);
    m.v.push_back(map.uv[size_t(v)].y() / map.height);
  }
  m.faces.reserve(mesh.n_faces());
  for (const auto f : mesh.faces()) {
    auto h = mesh.halfedge_handle(f);
    std::array<int, 3>& face = m.faces.emplace_back();
    for (int& corner : face) {
      corner = mesh.to_vertex_handle(h).idx();
      h = mesh.next_halfedge_handle(h);
    }
  }
  find_v_range(m);
  return m;
}

Levels spread_levels(const LevelMesh& m, int count) {
  const double inset = 1e-9 * (m.v_max - m.v_min);
  const double first = m.v_min + inset, last = m.v_max - inset;
  return {first, (last - first) / (count - 1), count};
}

// Calls fn(k, a, b) for every segment a–b in which level k crosses a face. A vertex counts as
// above a level when v ≥ level, so a crossed face has exactly two crossed edges and a vertex
// lying on a level is not counted twice.
template <typename Fn>
void for_each_crossing(const LevelMesh& m, const Levels& levels, Fn&& fn) {
  for (const auto& f : m.faces) {
    const double v0 = m.v[size_t(f[0])], v1 = m.v[size_t(f[1])], v2 = m.v[size_t(f[2])];
    const double lo = std::min({v0, v1, v2}), hi = std::max({v0, v1, v2});
    const int k_lo = std::max(0, int(std::floor((lo - levels.first) / levels.step)));
    const int k_hi = std::min(levels.count - 1, int(std::ceil((hi - levels.first) / levels.step)));
    for (int k = k_lo; k <= k_hi; ++k) {
      const double level = levels.at(k);
      if (!(lo < level && level <= hi)) continue;
      Vector3d ends[2];
      int n = 0;
      for (int e = 0; e < 3; ++e) {
        const int p = f[size_t(e)], q = f[size_t((e + 1) % 3)];
        const double vp = m.v[size_t(p)], vq = m.v[size_t(q)];
        if ((vp < level) == (vq < level)) continue;
        const double t = (level - vp) / (vq - vp);
        ends[n++] = m.points[size_t(p)] + t * (m.points[size_t(q)] - m.points[size_t(p)]);
      }
      fn(k, ends[0], ends[1]);
    }
  }
}

// Two sweeps: the length-weighted centroid of each loop, then its mean distance from the loop
// (Simpson's rule on each segment: the distance is not linear along it).
std::vector<LevelLoop> level_loops(const LevelMesh& m, const Levels& levels) {
  std::vector<LevelLoop> loops(size_t(levels.count));
  for_each_crossing(m, levels, [&](int k, const Vector3d& a, const Vector3d& b) {
    const double length = (b - a).norm();
    loops[size_t(k)].length += length;
    loops[size_t(k)].centroid += 0.5 * length * (a + b);
  });
  for (LevelLoop& loop : loops)
    if (loop.length > 0) loop.centroid /= loop.length;
  for_each_crossing(m, levels, [&](int k, const Vector3d& a, const Vector3d& b) {
    const Vector3d& c = loops[size_t(k)].centroid;
    const double mean = ((a - c).norm() + 4 * (0.5 * (a + b) - c).norm() + (b - c).norm()) / 6;
    loops[size_t(k)].radius += (b - a).norm() * mean;
  });
  std::vector<LevelLoop> crossed;
  for (LevelLoop& loop : loops)
    if (loop.length > 0) crossed.push_back({loop.centroid, loop.length, loop.radius / loop.length});
  if (crossed.empty()) throw InvalidInputError("level-set centerline: no level crosses the map");
  return crossed;
}

std::vector<double> cumulative_length(const std::vector<LevelLoop>& loops) {
  std::vector<double> s(loops.size(), 0.0);
  for (size_t i = 1; i < loops.size(); ++i)
    s[i] = s[i - 1] + (loops[i].centroid - loops[i - 1].centroid).norm();
  return s;
}

double median_radius(const std::vector<LevelLoop>& loops) {
  std::vector<double> r;
  for (const LevelLoop& loop : loops) r.push_back(loop.radius);
  std::nth_element(r.begin(), r.begin() + long(r.size() / 2), r.end());
  return r[r.size() / 2];
}

// Gaussian smoothing over the loop index (levels are near-uniform in arc length), the window
// shrunk symmetrically at the ends so that the end loops stay put and straight runs stay
// straight.
std::vector<LevelLoop> smoothed(const std::vector<LevelLoop>& loops, double sigma_samples) {
  if (!(sigma_samples > 0.5)) return loops;
  const int n = int(loops.size()), reach = int(std::ceil(3 * sigma_samples));
  std::vector<LevelLoop> out(loops.size());
  for (int i = 0; i < n; ++i) {
    const int h = std::min({reach, i, n - 1 - i});
    double total = 0;
    for (int d = -h; d <= h; ++d) {
      const double w = std::exp(-0.5 * d * d / (sigma_samples * sigma_samples));
      out[size_t(i)].centroid += w * loops[size_t(i + d)].centroid;
      out[size_t(i)].radius += w * loops[size_t(i + d)].radius;
      total += w;
    }
    out[size_t(i)].centroid /= total;
    out[size_t(i)].radius /= total;
  }
  return out;
}

Centerline resampled(const std::vector<LevelLoop>& loops, double spacing) {
  const std::vector<double> s = cumulative_length(loops);
  const double length = s.back();
  const int segments = std::max(0, int(std::lround(length / spacing)));
  std::vector<Vector3d> points;
  std::vector<double> radii;
  size_t i = 0;
  for (int k = 0; k <= segments; ++k) {
    const double target = segments > 0 ? length * k / segments : 0.0;
    while (i + 2 < s.size() && s[i + 1] < target) ++i;
    const double span = i + 1 < s.size() ? s[i + 1] - s[i] : 0.0;
    const double t = span > 0 ? std::clamp((target - s[i]) / span, 0.0, 1.0) : 0.0;
    const LevelLoop& a = loops[i];
    const LevelLoop& b = loops[std::min(i + 1, loops.size() - 1)];
    points.push_back((1 - t) * a.centroid + t * b.centroid);
    radii.push_back((1 - t) * a.radius + t * b.radius);
  }
  return {std::move(points), std::move(radii)};
}

}  // namespace

Centerline centerline_from_flat_map(const FlatMap& map, double sample_spacing_mm) {
  if (!(std::isfinite(sample_spacing_mm) && sample_spacing_mm > 0))
    throw InvalidInputError("level-set centerline: sample spacing must be a positive number of mm");
  const LevelMesh mesh = level_mesh(map);
  const std::vector<LevelLoop> coarse = level_loops(mesh, spread_levels(mesh, kEstimateLevels));
  const double estimate = cumulative_length(coarse).back();
  if (estimate / sample_spacing_mm > kMaxSamples)
    throw InvalidInputError("level-set centerline: a spacing of " +
                            std::to_string(sample_spacing_mm) + " mm would need more than 1e7 " +
                            "samples along " + std::to_string(estimate) + " mm");
  const int count = int(std::clamp(std::ceil(kLevelsPerSample * estimate / sample_spacing_mm) + 1,
                                   2.0, double(kMaxLevels)));
  const std::vector<LevelLoop> loops = level_loops(mesh, spread_levels(mesh, count));
  const double step_mm =
      cumulative_length(loops).back() / double(std::max<size_t>(1, loops.size() - 1));
  const double sigma_mm = kSmoothingRadii * median_radius(loops);
  return resampled(smoothed(loops, step_mm > 0 ? sigma_mm / step_mm : 0.0), sample_spacing_mm);
}

}  // namespace colonflat
