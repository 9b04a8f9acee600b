// Camera registration against the known arc length of every ring of procedural tubes: a
// straight cylinder (s = z), and a hairpin whose wide leg runs 2 mm from its narrow leg, where
// the wide leg's wall is nearer to the narrow leg's axis than to its own (a naive nearest camera
// snaps across); then the whole CT-less path (level-set centerline, then registration).
#include "core/camera/camera_registration.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>

#include "core/camera/level_set_centerline.hpp"
#include "core/common/errors.hpp"
#include "tests/core/conformal/tube_meshes.hpp"

namespace colonflat {
namespace {

using Eigen::Vector3d;
using testing::GridTube;
constexpr double kPi = std::numbers::pi;

Vector3d point(const SurfaceMesh& mesh, SurfaceMesh::VertexHandle v) {
  const auto& p = mesh.point(v);
  return {p[0], p[1], p[2]};
}

// A planar tube in the xz plane: its axis by arc length, the radius along it, its grid.
struct AxisTube {
  std::function<Vector3d(double)> axis;  ///< by arc length
  std::function<double(double)> radius;
  double length = 0;
  GridTube grid;

  [[nodiscard]] double ring_arclength(int ring) const { return length * ring / (grid.rings - 1); }
  [[nodiscard]] Centerline centerline(double spacing) const {
    const int n = int(std::lround(length / spacing));
    std::vector<Vector3d> points;
    std::vector<double> radii;
    for (int k = 0; k <= n; ++k) {
      points.push_back(axis(length * k / n));
      radii.push_back(radius(length * k / n));
    }
    return {points, radii};
  }
};

// Rings every ~`ring_step` mm; the frame (normal, y, tangent) is right-handed like (x, y, z) for
// the z-axis cylinder, so the faces face the lumen as tube_meshes.hpp's do.
void mesh_tube(AxisTube& t, int around, double ring_step) {
  const int rings = int(std::lround(t.length / ring_step)) + 1;
  t.grid = testing::grid_tube(around, rings, [&](double theta, int j) {
    const double s = t.length * j / (rings - 1), h = 1e-4;
    const Vector3d tangent =
        (t.axis(std::min(s + h, t.length)) - t.axis(std::max(s - h, 0.0))).normalized();
    const Vector3d normal(tangent.z(), 0, -tangent.x()), binormal(0, 1, 0);
    return Vector3d(t.axis(s) +
                    t.radius(s) * (std::cos(theta) * normal + std::sin(theta) * binormal));
  });
}

// Up the wide leg A (radius 12, x = 0, s ∈ [0, 100]), over a half turn of radius 20 tapering
// to radius 4, down the narrow leg B, which closes in to x = 18 below z = 40: a 2 mm gap
// between the walls. Leg B is drawn as a dense polyline and measured, to know its arc length.
AxisTube hairpin() {
  constexpr double kLegA = 100, kBend = 20 * kPi;
  std::vector<Vector3d> leg_b;
  for (double z = 100; z >= 0; z -= 0.01) {
    const double t = std::clamp((z - 40) / 50, 0.0, 1.0);
    leg_b.emplace_back(18 + 22 * t * t * (3 - 2 * t), 0, z);
  }
  std::vector<double> leg_s(leg_b.size(), 0.0);
  for (size_t i = 1; i < leg_b.size(); ++i)
    leg_s[i] = leg_s[i - 1] + (leg_b[i] - leg_b[i - 1]).norm();
  AxisTube t;
  t.length = kLegA + kBend + leg_s.back();
  t.axis = [=](double s) -> Vector3d {
    if (s <= kLegA) return {0, 0, s};
    if (s <= kLegA + kBend) {
      const double a = (s - kLegA) / 20;
      return {20 - 20 * std::cos(a), 0, kLegA + 20 * std::sin(a)};
    }
    const double r = std::min(s - kLegA - kBend, leg_s.back());
    const size_t i = std::min<size_t>(
        size_t(std::upper_bound(leg_s.begin(), leg_s.end(), r) - leg_s.begin()), leg_s.size() - 1);
    const double f = i > 0 ? (r - leg_s[i - 1]) / (leg_s[i] - leg_s[i - 1]) : 0.0;
    return i > 0 ? Vector3d((1 - f) * leg_b[i - 1] + f * leg_b[i]) : leg_b[0];
  };
  t.radius = [=](double s) {
    const double f = std::clamp((s - kLegA) / kBend, 0.0, 1.0);
    return 12 - 8 * 0.5 * (1 - std::cos(kPi * f));
  };
  mesh_tube(t, 64, 1.0);
  return t;
}

AxisTube straight(double radius, double length) {
  AxisTube t;
  t.length = length;
  t.axis = [](double s) { return Vector3d(0, 0, s); };
  t.radius = [=](double) { return radius; };
  mesh_tube(t, 48, 2 * kPi * radius / 48 * std::sqrt(3.0) / 2);
  return t;
}

FlatMap flatten(const AxisTube& t, double height) {
  const testing::Tube tube = testing::tube_of(t.grid);
  ConformalOptions options;
  options.height_mm = height;
  return conformal_flatten(tube.mesh, tube.b0, tube.b1, options);
}

// Per vertex of the map copied from an input vertex: |camera arc length − its ring's|.
std::vector<double> errors(const FlatMap& map, const AxisTube& t,
                           const std::vector<float>& arclength) {
  std::vector<double> out;
  for (size_t v = 0; v < map.uv.size(); ++v) {
    const int input = map.input_vertex[v];
    if (input < 0) continue;
    out.push_back(std::abs(arclength[v] - t.ring_arclength(input / t.grid.around)));
  }
  return out;
}

double max_of(const std::vector<double>& values) {
  const double worst = *std::max_element(values.begin(), values.end());
  std::printf("  largest error of %zu vertices: %.3f mm\n", values.size(), worst);
  return worst;
}

void expect_monotone(const CameraRegistration& r) {
  EXPECT_TRUE(std::is_sorted(r.band_arclength_mm.begin(), r.band_arclength_mm.end()));
}

TEST(CameraRegistration, StraightTubeArclengthIsZ) {
  const AxisTube t = straight(10, 200);
  const FlatMap map = flatten(t, t.length);
  const Centerline line = t.centerline(1.0);
  const CameraRegistration r = register_cameras(map, line);
  ASSERT_EQ(r.arclength_mm.size(), map.mesh.n_vertices());
  for (const auto v : map.mesh.vertices())
    EXPECT_NEAR(r.arclength_mm[size_t(v.idx())], point(map.mesh, v).z(), 0.5 + 1e-4);
  ASSERT_EQ(r.band_arclength_mm.size(), 20u);
  expect_monotone(r);
  for (size_t b = 0; b < r.band_arclength_mm.size(); ++b)
    EXPECT_NEAR(r.band_arclength_mm[b], 10 * (double(b) + 0.5), 1.0) << "band " << b;
}

TEST(CameraRegistration, TheMapsHeightUnitDoesNotMatter) {
  const AxisTube t = straight(8, 80);
  const Centerline line = t.centerline(1.0);
  const CameraRegistration mm = register_cameras(flatten(t, t.length), line);
  const CameraRegistration unit = register_cameras(flatten(t, 1.0), line);
  EXPECT_EQ(mm.arclength_mm, unit.arclength_mm);
  EXPECT_EQ(mm.band_arclength_mm, unit.band_arclength_mm);
}

TEST(CameraRegistration, HairpinNeverSnapsAcrossToTheOtherLeg) {
  const AxisTube t = hairpin();
  const FlatMap map = flatten(t, t.length);
  const Centerline line = t.centerline(1.0);
  const CameraRegistration r = register_cameras(map, line);
  expect_monotone(r);
  EXPECT_LT(max_of(errors(map, t, r.arclength_mm)), 2.0);

  // The test means something: nearest in 3D alone sends the wide leg's inner wall across.
  std::vector<float> naive;
  for (const auto v : map.mesh.vertices())
    naive.push_back(float(line.nearest(point(map.mesh, v)).first));
  const std::vector<double> naive_errors = errors(map, t, naive);
  EXPECT_GT(
      std::count_if(naive_errors.begin(), naive_errors.end(), [](double e) { return e > 50; }),
      100);
}

TEST(CameraRegistration, WithoutACtTheLevelSetCenterlineServesAsWell) {
  const AxisTube t = hairpin();
  const FlatMap map = flatten(t, 1.0);
  const Centerline line = centerline_from_flat_map(map);
  EXPECT_NEAR(line.length_mm(), t.length, 0.02 * t.length);
  const CameraRegistration r = register_cameras(map, line);
  expect_monotone(r);
  EXPECT_LT(max_of(errors(map, t, r.arclength_mm)), 4.0);
}

TEST(CameraRegistration, OneSampleCenterlineTakesEveryVertex) {
  const AxisTube t = straight(5, 20);
  const CameraRegistration r = register_cameras(flatten(t, 20), Centerline({{0, 0, 10}}, {5}));
  EXPECT_EQ(r.band_arclength_mm, std::vector<double>{0.0});
  for (const float s : r.arclength_mm) EXPECT_EQ(s, 0.0f);
}

TEST(CameraRegistration, RejectsBadInput) {
  const AxisTube t = straight(5, 20);
  const FlatMap map = flatten(t, 20);
  const Centerline line = t.centerline(1.0);
  for (const double h : {0.0, -5.0, std::numeric_limits<double>::quiet_NaN(),
                         std::numeric_limits<double>::infinity()})
    EXPECT_THROW(register_cameras(map, line, {h}), InvalidInputError) << h;
  EXPECT_THROW(register_cameras(map, Centerline()), InvalidInputError) << "empty centerline";
  EXPECT_THROW(register_cameras(FlatMap{}, line), InvalidInputError) << "empty map";
  FlatMap bad = map;
  bad.uv.push_back({0, 0});
  EXPECT_THROW(register_cameras(bad, line), InvalidInputError) << "uv size";
  bad = map;
  bad.uv[0].x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(register_cameras(bad, line), InvalidInputError) << "infinite u";
  bad = map;
  bad.height = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(register_cameras(bad, line), InvalidInputError) << "height";
  EXPECT_NO_THROW(register_cameras(map, line));
}

}  // namespace
}  // namespace colonflat
