#include "core/coverage/flythrough_visibility.hpp"

#include <omp.h>

#include <atomic>
#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"

namespace colonflat::coverage {
using Eigen::Vector3d;

namespace {

struct Camera {
  Vector3d position, ahead;  // ahead: the antegrade direction (unit)
};

void check(const std::vector<Eigen::Vector3f>& points, const std::vector<float>& arclength_mm,
           const Centerline& path, const FlythroughOptions& o) {
  if (points.size() != arclength_mm.size())
    throw InvalidInputError("fly-through visibility: " + std::to_string(points.size()) +
                            " points but " + std::to_string(arclength_mm.size()) + " arclengths");
  if (path.size() < 2) throw InvalidInputError("fly-through visibility: the path needs 2 samples");
  if (!(o.field_of_view_deg > 0 && o.field_of_view_deg < 180) || !(o.camera_step_mm > 0) ||
      !(o.max_distance_mm > 0) || !(o.clearance_mm >= 0))
    throw InvalidInputError(
        "fly-through visibility: the field of view must lie in (0°, 180°), the camera step and "
        "reading distance be positive and the clearance not negative");
}

}  // namespace

std::vector<uint8_t> flythrough_visibility(const std::vector<Eigen::Vector3f>& points,
                                           const std::vector<float>& arclength_mm,
                                           const TriangleGrid& wall, const Centerline& path,
                                           const FlythroughOptions& options,
                                           const ProgressFn& progress) {
  check(points, arclength_mm, path, options);
  const double step = options.camera_step_mm;
  const int count = int(std::floor(path.length_mm() / step)) + 1;
  std::vector<Camera> cameras;
  cameras.resize(size_t(count));
  for (int k = 0; k < count; ++k)
    cameras[size_t(k)] = {path.point_at(k * step), path.tangent_at(k * step).normalized()};
  const double cos_half = std::cos(0.5 * options.field_of_view_deg * std::numbers::pi / 180);
  const int reach = int(std::ceil(options.max_distance_mm / step));

  // Camera k of the flight looking `sign` · ahead sees p.
  auto sees = [&](const Vector3d& p, int k, double sign) {
    const Camera& c = cameras[size_t(k)];
    const Vector3d to_point = p - c.position;
    const double distance = to_point.norm();
    if (distance > options.max_distance_mm || distance < 1e-9) return false;
    if (sign * to_point.dot(c.ahead) < cos_half * distance) return false;  // outside the cone
    return !wall.blocked(c.position, p, options.clearance_mm);
  };
  // The nearest cameras along the path first: most points are seen by one of the first few.
  auto flight_sees = [&](const Vector3d& p, int nearest, double sign) {
    for (int offset = 0; offset <= reach; ++offset) {
      if (nearest - offset >= 0 && sees(p, nearest - offset, sign)) return true;
      if (offset > 0 && nearest + offset < count && sees(p, nearest + offset, sign)) return true;
    }
    return false;
  };

  std::vector<uint8_t> seen(points.size(), 0);
  std::atomic<size_t> done{0};
  const long n = long(points.size());
#pragma omp parallel for schedule(dynamic, 512)
  for (long i = 0; i < n; ++i) {
    const Vector3d p = points[size_t(i)].cast<double>();
    const int nearest = std::clamp(int(std::lround(arclength_mm[size_t(i)] / step)), 0, count - 1);
    seen[size_t(i)] = uint8_t((flight_sees(p, nearest, +1) ? kSeenAntegrade : 0) |
                              (flight_sees(p, nearest, -1) ? kSeenRetrograde : 0));
    const size_t finished = ++done;
    if (omp_get_thread_num() == 0 && finished % 4096 == 0)
      report_progress(progress, "flythrough", double(finished) / double(n));
  }
  report_progress(progress, "flythrough", 1.0);
  return seen;
}

std::vector<double> vertex_areas(const std::vector<Eigen::Vector3f>& positions,
                                 const std::vector<std::array<int32_t, 3>>& triangles) {
  std::vector<double> area(positions.size(), 0.0);
  for (const auto& t : triangles) {
    for (int32_t i : t)
      if (i < 0 || size_t(i) >= positions.size())
        throw InvalidInputError("face index " + std::to_string(i) + " is not one of the " +
                                std::to_string(positions.size()) + " positions");
    const Vector3d a = positions[size_t(t[0])].cast<double>(),
                   b = positions[size_t(t[1])].cast<double>(),
                   c = positions[size_t(t[2])].cast<double>();
    const double third = (b - a).cross(c - a).norm() / 6.0;
    for (int32_t i : t) area[size_t(i)] += third;
  }
  return area;
}

FlythroughCoverage flythrough_coverage(const std::vector<Eigen::Vector3f>& positions,
                                       const std::vector<std::array<int32_t, 3>>& triangles,
                                       const std::vector<float>& arclength_mm,
                                       const Centerline& path, const FlythroughOptions& options,
                                       const ProgressFn& progress) {
  const TriangleGrid wall(positions, triangles, 3.0);
  const std::vector<uint8_t> seen =
      flythrough_visibility(positions, arclength_mm, wall, path, options, progress);
  const std::vector<double> area = vertex_areas(positions, triangles);
  FlythroughCoverage c;
  c.field_of_view_deg = options.field_of_view_deg;
  double antegrade = 0, two_way = 0;
  for (size_t i = 0; i < seen.size(); ++i) {
    c.wall_area_mm2 += area[i];
    antegrade += (seen[i] & kSeenAntegrade) ? area[i] : 0;
    two_way += seen[i] ? area[i] : 0;
  }
  if (c.wall_area_mm2 > 0)
    c.antegrade = antegrade / c.wall_area_mm2, c.two_way = two_way / c.wall_area_mm2;
  return c;
}

}  // namespace colonflat::coverage
