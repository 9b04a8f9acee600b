// The level-set centerline against analytic axes: a straight cylinder (its axis, radius and
// length), a bent tube of constant radius (a piece of a torus: by symmetry the level loops are
// exactly its rings, so the centroids lie on the arc), a bumpy curved tube, and bad input.
#include "core/camera/level_set_centerline.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "core/common/errors.hpp"
#include "tests/core/conformal/tube_meshes.hpp"

namespace colonflat {
namespace {

using Eigen::Vector3d;
using testing::GridTube;

FlatMap flatten(const GridTube& g, double height) {
  const testing::Tube t = testing::tube_of(g);
  ConformalOptions options;
  options.height_mm = height;
  return conformal_flatten(t.mesh, t.b0, t.b1, options);
}

// The axis as bumpy_grid draws it: an arc of radius rho in the xz plane, from the origin along
// +x and bending towards +z, c(φ) = rho (sin φ, 0, 1 − cos φ), φ ∈ [0, angle].
struct Arc {
  double rho = 1, angle = 1;

  [[nodiscard]] Vector3d at(double s) const {
    const double phi = s / rho;
    return rho * Vector3d(std::sin(phi), 0, 1 - std::cos(phi));
  }
  [[nodiscard]] double distance(const Vector3d& p) const {
    const Vector3d centre(0, 0, rho);
    const double phi = std::atan2(p.x(), rho - p.z());
    if (phi < 0 || phi > angle) return std::min((p - at(0)).norm(), (p - at(rho * angle)).norm());
    const double in_plane = std::hypot(p.x(), p.z() - centre.z());
    return std::hypot(in_plane - rho, p.y());
  }
};

// A tube of constant radius around `arc`, rings near-equilateral.
GridTube arc_tube(const Arc& arc, double radius, int around) {
  const double step = 2 * std::numbers::pi * radius / around * std::sqrt(3.0) / 2;
  const int rings = int(std::lround(arc.rho * arc.angle / step)) + 1;
  return testing::grid_tube(around, rings, [&](double theta, int j) {
    const double phi = arc.angle * j / (rings - 1);
    const Vector3d normal(-std::sin(phi), 0, std::cos(phi)), binormal(0, 1, 0);
    return Vector3d(arc.at(arc.rho * phi) +
                    radius * (std::cos(theta) * normal + std::sin(theta) * binormal));
  });
}

double max_distance(const Centerline& line, const Arc& arc) {
  double worst = 0;
  for (const Vector3d& p : line.points()) worst = std::max(worst, arc.distance(p));
  std::printf("  max distance from the axis %.4f mm, length %.3f mm\n", worst, line.length_mm());
  return worst;
}

void expect_uniform_spacing(const Centerline& line, double spacing) {
  ASSERT_GE(line.size(), 2u);
  const double actual = line.length_mm() / double(line.size() - 1);
  EXPECT_NEAR(actual, spacing, 0.5 * spacing / double(line.size() - 1) + 1e-9);
  for (size_t i = 1; i < line.size(); ++i)
    EXPECT_NEAR(line.arclengths()[i] - line.arclengths()[i - 1], actual, 1e-3 * actual) << i;
}

TEST(LevelSetCenterline, StraightCylinderGivesItsAxisRadiusAndLength) {
  const double radius = 10, length = 120;
  const FlatMap map =
      flatten(testing::revolution_grid([=](double) { return radius; }, length, radius, 48), 1.0);
  const Centerline line = centerline_from_flat_map(map);
  for (size_t i = 0; i < line.size(); ++i) {
    const Vector3d& p = line.points()[i];
    EXPECT_LT(std::hypot(p.x(), p.y()), 0.05 * radius) << "sample " << i;
    EXPECT_NEAR(line.radii()[i], radius, 0.02 * radius) << "sample " << i;
  }
  EXPECT_NEAR(line.length_mm(), length, 0.01 * length);
  EXPECT_NEAR(line.points().front().z(), 0, 0.01 * length) << "starts at the rectum (v = 0)";
  EXPECT_NEAR(line.points().back().z(), length, 0.01 * length);
  expect_uniform_spacing(line, 1.0);
}

TEST(LevelSetCenterline, BentTubeFollowsItsArc) {
  const double radius = 8;
  const Arc arc{40, std::numbers::pi};  // a U: the path turns by 180°
  const FlatMap map = flatten(arc_tube(arc, radius, 48), 1.0);
  const Centerline line = centerline_from_flat_map(map, 2.0);
  EXPECT_LT(max_distance(line, arc), 0.05 * radius);
  EXPECT_NEAR(line.length_mm(), arc.rho * arc.angle, 0.01 * arc.rho * arc.angle);
  for (const double r : line.radii()) EXPECT_NEAR(r, radius, 0.02 * radius);
  EXPECT_LT((line.points().front() - arc.at(0)).norm(), 0.05 * radius);
  EXPECT_LT((line.points().back() - arc.at(arc.rho * arc.angle)).norm(), 0.05 * radius);
  expect_uniform_spacing(line, 2.0);
}

TEST(LevelSetCenterline, BumpyCurvedTubeStaysNearItsAxis) {
  const double radius = 12, length = 100;
  const Arc arc{2 * length, 0.5};  // bumpy_grid's axis
  const FlatMap map = flatten(testing::bumpy_grid(48, 120, radius, length), length);
  const Centerline line = centerline_from_flat_map(map);
  EXPECT_LT(max_distance(line, arc), 0.1 * radius);
  EXPECT_NEAR(line.length_mm(), length, 0.02 * length);
}

TEST(LevelSetCenterline, TheMapsHeightUnitDoesNotMatter) {
  const GridTube g = testing::bumpy_grid(32, 60, 10, 60);
  const Centerline a = centerline_from_flat_map(flatten(g, 1.0));
  const Centerline b = centerline_from_flat_map(flatten(g, 60.0));
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_LT((a.points()[i] - b.points()[i]).norm(), 1e-6) << i;
    EXPECT_NEAR(a.radii()[i], b.radii()[i], 1e-6) << i;
  }
}

TEST(LevelSetCenterline, RejectsBadInput) {
  const FlatMap map = flatten(testing::revolution_grid([](double) { return 5.0; }, 20, 5, 16), 20);
  for (const double spacing : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                               std::numeric_limits<double>::infinity(), 1e-9})
    EXPECT_THROW(centerline_from_flat_map(map, spacing), InvalidInputError) << spacing;
  EXPECT_THROW(centerline_from_flat_map(FlatMap{}), InvalidInputError) << "empty";
  FlatMap bad = map;
  bad.uv.pop_back();
  EXPECT_THROW(centerline_from_flat_map(bad), InvalidInputError) << "uv size";
  bad = map;
  bad.uv[3].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(centerline_from_flat_map(bad), InvalidInputError) << "NaN v";
  bad = map;
  bad.height = 0;
  EXPECT_THROW(centerline_from_flat_map(bad), InvalidInputError) << "height";
  bad = map;
  for (Eigen::Vector2d& uv : bad.uv) uv.y() = 3;
  EXPECT_THROW(centerline_from_flat_map(bad), InvalidInputError) << "constant v";
  EXPECT_NO_THROW(centerline_from_flat_map(map));
}

}  // namespace
}  // namespace colonflat
