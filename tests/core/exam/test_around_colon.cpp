// The rotation around the colon: a different cut and a roll that varies along the colon,
// recovered from the folds' sectors.
#include "core/exam/around_colon.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "core/common/errors.hpp"
#include "tests/core/exam/synthetic_wall.hpp"

namespace colonflat::exam {
namespace {
using testing::chart_through;
using testing::identity_map;
using testing::moved_map;
using testing::random_folds;
constexpr double kDeg = std::numbers::pi / 180;

TEST(RotationProfile, InterpolatesAndHoldsItsEnds) {
  const RotationProfile p({100, 200}, {0.0, 1.0});
  EXPECT_DOUBLE_EQ(p(150), 0.5);
  EXPECT_DOUBLE_EQ(p(0), 0.0);
  EXPECT_DOUBLE_EQ(p(300), 1.0);
  EXPECT_DOUBLE_EQ(RotationProfile::from_json(p.to_json())(175), 0.75);
  EXPECT_THROW(RotationProfile({1, 1}, {0, 0}), InvalidInputError);
  EXPECT_THROW(RotationProfile({}, {}), InvalidInputError);
}

TEST(AroundColon, RecoversTheCutOffsetAndTheRollOfAMobilePart) {
  const double length = 800;
  const auto folds = random_folds(length, 11);
  // no stretch: this step alone, the along map exact
  const auto truth = moved_map(250, 550, 1.0, 100 * kDeg, 35 * kDeg);
  const WallChart a = chart_through(folds, length, 128, identity_map());
  const WallChart b = chart_through(folds, length, 128, truth);
  const AroundResult r = align_around_colon(a, b, ArcMap({0, length}, {0, length}), 25);
  double worst = 0;
  for (double s = 60; s < length - 60; s += 10)
    worst = std::max(
        worst, std::abs(std::remainder(r.profile(s) - truth.around(s), 2 * std::numbers::pi)));
  std::cout << "around: worst " << worst / kDeg << "°, residual " << r.residual_mm << " mm, "
            << r.accepted << "/" << r.windows << " windows\n";
  EXPECT_LT(worst, 6 * kDeg);
  EXPECT_GT(r.accepted, r.windows * 3 / 4);
}

TEST(AroundColon, RefusesChartsOfDifferentColumns) {
  const WallChart a = chart_through(random_folds(100, 1), 100, 16, identity_map());
  const WallChart b = chart_through(random_folds(100, 1), 100, 32, identity_map());
  EXPECT_THROW((void)align_around_colon(a, b, ArcMap({0, 100}, {0, 100}), 20), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::exam
