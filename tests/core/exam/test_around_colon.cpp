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

TEST(AroundColon, HoldsTheRotationWhereAStrongPeakJumpsAtTheEnd) {
  // B's last 60 mm show A's wall turned 90° further than the cut offset (as an end cap can,
  // where the relief is the centerline's offset from the lumen's centre): the wall's roll does
  // not jump 90° within 60 mm, so the profile must hold the offset there.
  const double length = 600, offset = 40 * kDeg;
  const int columns = 128, rows = int(length) + 1, turned = columns / 4;
  const auto folds = random_folds(length, 5);
  const WallChart a = chart_through(folds, length, columns, identity_map());
  const WallChart moved = chart_through(folds, length, columns, moved_map(0, 1, 1, offset, 0));
  std::vector<float> relief = moved.relief();
  for (int r = rows - 60; r < rows; ++r)
    for (int c = 0; c < columns; ++c)
      relief[size_t(r) * columns + (c + turned) % columns] = moved.relief(r, c);
  const WallChart b = wall_chart_from_relief(relief, rows, columns, 1.0);
  const AroundResult r = align_around_colon(a, b, ArcMap({0, length}, {0, length}), 25);
  double worst = 0;
  for (double s = 40; s <= length; s += 10)
    worst = std::max(worst, std::abs(std::remainder(r.profile(s) - offset, 2 * std::numbers::pi)));
  EXPECT_LT(worst, 8 * kDeg);
}

TEST(AroundColon, RefusesChartsOfDifferentColumns) {
  const WallChart a = chart_through(random_folds(100, 1), 100, 16, identity_map());
  const WallChart b = chart_through(random_folds(100, 1), 100, 32, identity_map());
  EXPECT_THROW((void)align_around_colon(a, b, ArcMap({0, 100}, {0, 100}), 20), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::exam
