// The smooth tube of the render fidelity yardstick: its geometry against the formulas it
// promises, and its CT against the analytic profile.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"
#include "core/phantom/smooth_tube.hpp"

namespace colonflat::phantom {
namespace {

TEST(SmoothTube, FrameIsOrthonormalAndTheCenterlineOblique) {
  const SmoothTubeSpec spec;
  for (double s = 0; s <= spec.length_mm; s += 10) {
    const Eigen::Matrix3d f = smooth_tube_frame(spec, s);
    EXPECT_LT((f.transpose() * f - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(f.determinant(), 1.0, 1e-12);
    // The tangent is the centerline's derivative, oblique to every grid axis.
    const Eigen::Vector3d d =
        (smooth_tube_centerline(spec, s + 1e-4) - smooth_tube_centerline(spec, s - 1e-4)) / 2e-4;
    if (s > 0 && s < spec.length_mm) EXPECT_LT((d - f.col(0)).norm(), 1e-6);
    EXPECT_GT(f.col(0).cwiseAbs().minCoeff(), 0.25) << "at s = " << s;
    // Arc length: the centerline's speed is one.
    if (s > 0 && s < spec.length_mm) EXPECT_NEAR(d.norm(), 1.0, 1e-6);
  }
}

TEST(SmoothTube, WallPointsLieAtTheRadius) {
  const SmoothTubeSpec spec;
  for (double s : {10.0, 70.0, 130.0})
    for (double theta = 0; theta < 2 * std::numbers::pi; theta += 0.5)
      EXPECT_NEAR(smooth_tube_axis_distance(spec, smooth_tube_wall_point(spec, s, theta)),
                  spec.radius_mm, 1e-9);
}

TEST(SmoothTube, VolumeFollowsThePartialVolumeProfile) {
  SmoothTubeSpec spec;
  spec.length_mm = 60;
  const Volume ct = make_smooth_tube_volume(spec);
  EXPECT_EQ(ct.geometry().spacing, spec.spacing);
  int air = 0, wall = 0, fat = 0;
  for (int64_t k = 0; k < ct.geometry().dims[2]; k += 3)
    for (int64_t j = 0; j < ct.geometry().dims[1]; j += 3)
      for (int64_t i = 0; i < ct.geometry().dims[0]; i += 3) {
        const double d = smooth_tube_axis_distance(
            spec, ct.geometry().index_to_lps(Eigen::Vector3d(double(i), double(j), double(k))));
        const int hu = ct.at(i, j, k);
        if (d < spec.radius_mm - 3) {
          EXPECT_EQ(hu, -1000);
          ++air;
        }
        // Mid-wall: soft tissue, less the blurred air and fat 1.2–1.8 mm away (σ ≈ 0.8 mm).
        if (d > spec.radius_mm + 1.2 && d < spec.radius_mm + spec.wall_mm - 1.2) {
          EXPECT_GT(hu, -70);
          EXPECT_LE(hu, 40);
          ++wall;
        }
        if (d > spec.radius_mm + spec.wall_mm + 3) {
          EXPECT_EQ(hu, -100);
          ++fat;
        }
        // The −500 HU crossing lies at the radius (the profile is centred there).
        if (std::abs(d - spec.radius_mm) < 0.05) EXPECT_NEAR(hu, -480, 30);
      }
  EXPECT_GT(air, 100);
  EXPECT_GT(wall, 20);  // a 0.6 mm shell, sampled every third voxel
  EXPECT_GT(fat, 100);
}

TEST(SmoothTube, NoiseHasTheRequestedSpread) {
  SmoothTubeSpec spec;
  spec.length_mm = 40;
  const Volume clean = make_smooth_tube_volume(spec);
  spec.noise_hu = 20;
  const Volume noisy = make_smooth_tube_volume(spec);
  double sq = 0;
  size_t n = 0;
  for (size_t i = 0; i < clean.voxels().size(); ++i) {
    if (clean.voxels()[i] != -100) continue;  // the fat: no clamping near it
    const double d = double(noisy.voxels()[i]) - clean.voxels()[i];
    sq += d * d;
    ++n;
  }
  ASSERT_GT(n, 1000u);
  EXPECT_NEAR(std::sqrt(sq / double(n)), 20.0, 1.0);
}

TEST(SmoothTube, RejectsImpossibleSpecs) {
  SmoothTubeSpec spec;
  spec.bend_radius_mm = 10;
  EXPECT_THROW((void)make_smooth_tube_volume(spec), InvalidInputError);
  spec = {};
  spec.spacing.z() = 0;
  EXPECT_THROW((void)make_smooth_tube_volume(spec), InvalidInputError);
  spec = {};
  spec.spacing = {0.1, 0.1, 0.1};
  EXPECT_THROW((void)make_smooth_tube_volume(spec), InvalidInputError);
  spec = {};
  spec.noise_hu = -1;
  EXPECT_THROW((void)make_smooth_tube_volume(spec), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::phantom
