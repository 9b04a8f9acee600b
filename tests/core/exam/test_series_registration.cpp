// The three steps together on a procedural pair: the map both ways, its uncertainty, its file.
#include "core/exam/series_registration.hpp"

#include <gtest/gtest.h>

#include <algorithm>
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

struct Pair {
  WallChart a, b;
  testing::TruthMap truth;
};

const Pair& pair() {
  static const Pair p = [] {
    const double length = 900;
    const auto folds = random_folds(length, 3);
    const auto truth = moved_map(300, 650, 1.16, 130 * kDeg, -30 * kDeg);
    return Pair{chart_through(folds, length, 128, identity_map()),
                chart_through(folds, length, 128, truth), truth};
  }();
  return p;
}

TEST(SeriesRegistration, MapsEveryPointOfAToItsTruthInB) {
  const Pair& p = pair();
  const SeriesRegistration r = register_series(p.a, {}, p.b, {});
  std::vector<double> along, around;
  int covered = 0, n = 0;
  for (double s = 20; s < 880; s += 9)
    for (double t = 0.1; t < 6.2; t += 0.5, ++n) {
      const ChartPoint b = r.map_a_to_b({t, s});
      const double ea = std::abs(b.colon_mm - p.truth.along(s));
      const double et =
          std::abs(std::remainder(b.theta - t - p.truth.around(s), 2 * std::numbers::pi));
      along.push_back(ea), around.push_back(et / kDeg);
      // the uncertainty is in mm on the wall: here on a wall of radius 1, θ counts as mm ×
      // (25 mm / rad) of a real colon — check it against the along error, its own unit
      covered += ea <= r.uncertainty_at_a({t, s});
    }
  std::sort(along.begin(), along.end());
  std::sort(around.begin(), around.end());
  std::cout << "along error median " << along[along.size() / 2] << " mm, p90 "
            << along[along.size() * 9 / 10] << "; around median " << around[around.size() / 2]
            << "°, p90 " << around[around.size() * 9 / 10] << "°; within the radius "
            << 100.0 * covered / n << " %\n";
  EXPECT_LT(along[along.size() / 2], 1.5);
  EXPECT_LT(along[along.size() * 9 / 10], 4.0);
  EXPECT_LT(around[around.size() / 2], 4.0);
  EXPECT_LT(around[around.size() * 9 / 10], 10.0);
  EXPECT_GT(covered, n * 8 / 10);
  ASSERT_EQ(r.steps().size(), 4u);
  EXPECT_EQ(r.steps()[0].name, "landmarks");
  EXPECT_EQ(r.steps()[3].name, "warp");
}

TEST(SeriesRegistration, GoesBackTheWayItCame) {
  const SeriesRegistration r = register_series(pair().a, {}, pair().b, {});
  for (double s : {50.0, 333.0, 700.0})
    for (double t : {0.3, 3.0, 5.9}) {
      const ChartPoint back = r.map_b_to_a(r.map_a_to_b({t, s}));
      EXPECT_NEAR(back.colon_mm, s, 0.2);
      EXPECT_NEAR(std::remainder(back.theta - t, 2 * std::numbers::pi), 0, 0.01);
    }
}

TEST(SeriesRegistration, AnswersInSeriesPointsAndSurvivesItsFile) {
  const SeriesRegistration r = register_series(pair().a, {}, pair().b, {});
  const SeriesRegistration copy = SeriesRegistration::from_json(r.to_json());
  const SeriesPoint p{1, 2.0, 400};  // wall_chart_from_relief: W = 2π, v = colon mm
  const CorrespondingPoint x = r.a_to_b(p), y = copy.a_to_b(p);
  ASSERT_TRUE(x.point && y.point);
  EXPECT_EQ(x.point->segment, 1);
  EXPECT_DOUBLE_EQ(x.point->u_mm, y.point->u_mm);
  EXPECT_DOUBLE_EQ(x.point->v_mm, y.point->v_mm);
  EXPECT_DOUBLE_EQ(x.uncertainty_mm, y.uncertainty_mm);
  EXPECT_NEAR(x.colon_mm, pair().truth.along(400), 3);
  const CorrespondingPoint back = r.b_to_a(*x.point);
  ASSERT_TRUE(back.point);
  EXPECT_NEAR(back.point->v_mm, 400, 0.3);
  EXPECT_THROW((void)r.a_to_b({7, 0, 0}), InvalidInputError);
  EXPECT_THROW((void)r.a_to_b({1, std::nan(""), 0}), InvalidInputError);
  EXPECT_THROW((void)SeriesRegistration::from_json({{"format", "other"}}), InvalidInputError);
  nlohmann::json broken = r.to_json();
  broken["warp"]["d_theta"] = {1, 2};
  EXPECT_THROW((void)SeriesRegistration::from_json(broken), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::exam
