// The fly-through's visibility on a straight tube, where it is analytic: a camera on the axis
// with a cone of half-angle α sees the wall from R / tan α ahead of it, so a flight starting at
// the tube's end misses its first R / tan α; a ring fold of height h throws a shadow of h / tan α
// behind it (on the side the flight looks away from), which the other flight sees.
#include "core/coverage/flythrough_visibility.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"
#include "tests/core/coverage/procedural_tube.hpp"

namespace colonflat::coverage {
namespace {
using Eigen::Vector3d;
using Eigen::Vector3f;
using testing::axis;
using testing::kAround;
using testing::kFold;
using testing::kFoldHeight;
using testing::kLength;
using testing::kPi;
using testing::kRadius;
using testing::tube;
using testing::tube_mesh;
using testing::TubeMesh;

// The flights' verdicts on wall points at heights `z` (each at a few angles: all agree).
std::vector<uint8_t> seen_at(const TriangleGrid& wall, const std::vector<double>& z) {
  std::vector<Vector3f> points;
  std::vector<float> s;
  for (double h : z)
    for (int j = 0; j < kAround; j += 17) {
      const double theta = 2 * kPi * j / kAround;
      points.emplace_back(float(kRadius * std::cos(theta)), float(kRadius * std::sin(theta)),
                          float(h));
      s.push_back(float(h));
    }
  const std::vector<uint8_t> all = flythrough_visibility(points, s, wall, axis());
  std::vector<uint8_t> out;
  const size_t per = all.size() / z.size();
  for (size_t k = 0; k < z.size(); ++k) {
    for (size_t j = 1; j < per; ++j) EXPECT_EQ(all[k * per + j], all[k * per]) << "z " << z[k];
    out.push_back(all[k * per]);
  }
  return out;
}

const double kReach = kRadius / std::tan(kPi / 3);       // 11.5 mm: the 120° cone's blind start
const double kShadow = kFoldHeight / std::tan(kPi / 3);  // 4.6 mm behind the fold

TEST(FlythroughVisibility, EachFlightMissesTheWallBesideItsStart) {
  const TriangleGrid wall = tube(false);
  const std::vector<double> z = {
      2, kReach - 2, kReach + 2.5, 100, kLength - kReach - 2.5, kLength - kReach + 2, kLength - 2};
  const std::vector<uint8_t> seen = seen_at(wall, z);
  const std::vector<uint8_t> expected = {kSeenRetrograde,
                                         kSeenRetrograde,
                                         kSeenAntegrade | kSeenRetrograde,
                                         kSeenAntegrade | kSeenRetrograde,
                                         kSeenAntegrade | kSeenRetrograde,
                                         kSeenAntegrade,
                                         kSeenAntegrade};
  for (size_t k = 0; k < z.size(); ++k) EXPECT_EQ(int(seen[k]), int(expected[k])) << "z " << z[k];
}

TEST(FlythroughVisibility, AFoldHidesItsFarSideFromOneFlightOnly) {
  const TriangleGrid wall = tube(true);
  const std::vector<double> behind = {0.5, 2, kShadow - 0.6}, clear = {kShadow + 2.4, 9, 15};
  for (double d : behind) {
    // the proximal side (z > fold): the antegrade flight looks at the fold's near face
    EXPECT_EQ(int(seen_at(wall, {kFold + d})[0]), int(kSeenRetrograde)) << "behind by " << d;
    EXPECT_EQ(int(seen_at(wall, {kFold - d})[0]), int(kSeenAntegrade)) << "before by " << d;
  }
  for (double d : clear) {
    EXPECT_EQ(int(seen_at(wall, {kFold + d})[0]), int(kSeenAntegrade | kSeenRetrograde)) << d;
    EXPECT_EQ(int(seen_at(wall, {kFold - d})[0]), int(kSeenAntegrade | kSeenRetrograde)) << d;
  }
}

TEST(FlythroughVisibility, WallBeyondTheReadingDistanceIsNotSeen) {
  // One camera, at the start: the wall 100 mm ahead is in its cone but too far to read.
  std::vector<Vector3d> points = {{0, 0, 0}, {0, 0, 1}};
  const Centerline stub(points, {kRadius, kRadius});
  const std::vector<uint8_t> seen =
      flythrough_visibility({{float(kRadius), 0, 100}, {float(kRadius), 0, 30}}, {1, 1},
                            tube(false), stub, {.camera_step_mm = 2});
  EXPECT_EQ(int(seen[0]), 0);
  EXPECT_EQ(int(seen[1]), int(kSeenAntegrade));
}

TEST(FlythroughVisibility, RefusesMismatchedInputAndOptions) {
  const TriangleGrid wall = tube(false);
  EXPECT_THROW((void)flythrough_visibility({{0, 0, 0}}, {}, wall, axis()), InvalidInputError);
  EXPECT_THROW(
      (void)flythrough_visibility({{0, 0, 0}}, {0}, wall, axis(), {.field_of_view_deg = 180}),
      InvalidInputError);
  EXPECT_THROW((void)flythrough_visibility({{0, 0, 0}}, {0}, wall, axis(), {.camera_step_mm = 0}),
               InvalidInputError);
}

TEST(FlythroughCoverage, ATubeIsSeenWholeBothWaysAndAllButItsStartOneWay) {
  const TubeMesh mesh = tube_mesh(false);
  std::vector<float> s;
  for (const Vector3f& p : mesh.p) s.push_back(p.z());
  const FlythroughCoverage c = flythrough_coverage(mesh.p, mesh.t, s, axis());
  // the 96-gon's area, and the antegrade flight's blind first R / tan 60° (± a camera step)
  EXPECT_NEAR(c.wall_area_mm2, kAround * kRadius * std::sin(kPi / kAround) * 2 * kLength,
              1e-3 * c.wall_area_mm2);
  EXPECT_NEAR(c.antegrade, 1 - kReach / kLength, 2.0 / kLength);
  EXPECT_DOUBLE_EQ(c.two_way, 1.0);
  EXPECT_EQ(c.field_of_view_deg, 120);
}

TEST(FlythroughVisibility, ReportsItsProgress) {
  double last = 0;
  (void)flythrough_visibility({{float(kRadius), 0, 50}}, {50}, tube(false), axis(), {},
                              [&](std::string_view stage, double f) {
                                EXPECT_EQ(stage, "flythrough");
                                last = f;
                              });
  EXPECT_EQ(last, 1.0);
}

}  // namespace
}  // namespace colonflat::coverage
