// The 2D warp: what the along map and the rotation leave wrong, corrected by block matching.
#include "core/exam/wall_warp.hpp"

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

TEST(WallWarp, InterpolatesItsNodesPeriodicallyAroundTheColon) {
  // 2 rows × 4 columns: the first column's Δθ is 1, the others 0
  const WallWarp w(2, 4, 10, {1, 0, 0, 0, 1, 0, 0, 0}, {0, 0, 0, 0, 2, 2, 2, 2},
                   std::vector<double>(8, 3));
  EXPECT_NEAR(w.correction({2 * std::numbers::pi * 0.125, 5}).theta, 1, 1e-12);  // node 0
  // halfway between the last column (θ = 7/8 turn) and the first across 2π: 0.5
  EXPECT_NEAR(w.correction({0, 0}).theta, 0.5, 1e-12);
  EXPECT_NEAR(w.correction({1, 5}).colon_mm, 1, 1e-12);
  EXPECT_NEAR(w.sigma_mm({1, 3}), 3, 1e-12);
  EXPECT_NEAR(WallWarp::from_json(w.to_json()).correction({0, 0}).theta, 0.5, 1e-12);
  EXPECT_THROW(WallWarp(2, 4, 10, {1}, {1}, {1}), InvalidInputError);
}

TEST(WallWarp, CorrectsWhatTheFirstStepsLeftWrong) {
  const double length = 600;
  const auto folds = random_folds(length, 5);
  const auto truth = moved_map(150, 450, 1.12, 40 * kDeg, 30 * kDeg);
  const WallChart a = chart_through(folds, length, 128, identity_map());
  const WallChart b = chart_through(folds, length, 128, truth);
  // steps 1 and 2 off by 4 mm along and 10° around
  std::vector<double> from, to, knots, phi;
  for (double s = 0; s <= length; s += 5) {
    from.push_back(s), to.push_back(truth.along(s) + 4);
    knots.push_back(s), phi.push_back(truth.around(s) - 10 * kDeg);
  }
  const ArcMap along(from, to);
  const RotationProfile around(knots, phi);
  const WarpResult r = refine_warp(a, b, along, around, 25);
  double before = 0, after = 0;
  int n = 0;
  for (double s = 30; s < length - 30; s += 7)
    for (double t = 0.2; t < 6.2; t += 0.7, ++n) {
      const ChartPoint d = r.warp.correction({t, s});
      const double e_t =
          std::remainder(around(s) + d.theta - truth.around(s), 2 * std::numbers::pi);
      after += std::hypot(25 * e_t, along(s) + d.colon_mm - truth.along(s));
      before += std::hypot(25 * 10 * kDeg, 4.0);
    }
  std::cout << "warp: mean error " << before / n << " → " << after / n << " mm, " << r.matched
            << "/" << r.nodes << " nodes matched, residual " << r.residual_mm << "\n";
  EXPECT_LT(after / n, 1.5);
  EXPECT_GT(r.matched, r.nodes / 3);  // a node between the sparse folds has nothing to match
}

}  // namespace
}  // namespace colonflat::exam
