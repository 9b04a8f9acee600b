// The map along the colon: the landmark map from the anatomy, the DTW of the fold signature,
// checked against a known stretch of a procedural wall.
#include "core/exam/along_colon.hpp"

#include <gtest/gtest.h>

#include "core/common/errors.hpp"
#include "tests/core/exam/synthetic_wall.hpp"

namespace colonflat::exam {
namespace {
using testing::chart_through;
using testing::identity_map;
using testing::moved_map;
using testing::random_folds;

ColonAnatomy anatomy_with_boundaries(std::vector<double> ends) {
  ColonAnatomy a;
  double start = 0;
  for (size_t k = 0; k < ends.size(); ++k) {
    a.regions.push_back({ColonRegion(k), start, ends[k]});
    start = ends[k];
  }
  return a;
}

TEST(ArcMap, IsMonotoneInvertibleAndRefusesKnotsThatGoBack) {
  const ArcMap m({0, 100, 200}, {0, 150, 230});
  EXPECT_DOUBLE_EQ(m(50), 75);
  EXPECT_DOUBLE_EQ(m(150), 190);
  EXPECT_DOUBLE_EQ(m.inverse(190), 150);
  EXPECT_DOUBLE_EQ(m(250), 270);  // linear beyond the ends
  EXPECT_DOUBLE_EQ(ArcMap::from_json(m.to_json())(120), m(120));
  EXPECT_THROW(ArcMap({0, 0}, {0, 1}), InvalidInputError);
  EXPECT_THROW(ArcMap({0, 1}, {1, 0}), InvalidInputError);
  EXPECT_THROW(ArcMap({0}, {0}), InvalidInputError);
}

TEST(LandmarkMap, PairsTheRegionBoundariesAndFlexureMiddles) {
  const ColonAnatomy a = anatomy_with_boundaries({100, 400, 600, 650, 1000, 1060, 1300, 1400});
  const ColonAnatomy b = anatomy_with_boundaries({100, 350, 550, 600, 1050, 1110, 1350, 1450});
  const ArcMap m = landmark_map(a, 1400, b, 1450);
  EXPECT_NEAR(m(400), 350, 1e-9);                      // sigmoid | descending
  EXPECT_NEAR(m(625), 575, 1e-9);                      // the splenic flexure's middle
  EXPECT_NEAR(m(800), 600 + 150 * 450.0 / 350, 1e-9);  // inside the transverse
  EXPECT_NEAR(m(1400), 1450, 1e-9);
  // an undecided anatomy leaves the ends alone
  const ArcMap ends = landmark_map(ColonAnatomy{}, 1000, b, 1200);
  EXPECT_EQ(ends.from().size(), 2u);
  EXPECT_NEAR(ends(500), 600, 1e-9);
}

TEST(AlongColon, RecoversAStretchOfTheMiddleFromTheFoldsAlone) {
  const double length = 800;
  const auto folds = random_folds(length, 7);
  const auto truth = moved_map(250, 550, 1.17, 0.8, 0.5);  // +51 mm, rolled and cut elsewhere
  const WallChart a = chart_through(folds, length, 128, identity_map());
  const WallChart b = chart_through(folds, length, 128, truth);
  const AlongResult r = align_along_colon(a, ColonAnatomy{}, b, ColonAnatomy{});
  double worst = 0, naive_worst = 0;
  for (double s = 20; s < length - 20; s += 5) {
    worst = std::max(worst, std::abs(r.map(s) - truth.along(s)));
    naive_worst =
        std::max(naive_worst, std::abs(s * b.length_mm() / a.length_mm() - truth.along(s)));
  }
  std::cout << "along: worst " << worst << " mm (proportional: " << naive_worst << " mm), residual "
            << r.along_residual_mm << " mm\n";
  EXPECT_LT(worst, 3.0);
  EXPECT_GT(naive_worst, 10.0);  // the test's stretch is not one a proportional map gets right
}

TEST(AlongColon, RefusesAnEmptyChart) {
  const WallChart empty;
  const WallChart a = chart_through(random_folds(100, 1), 100, 16, identity_map());
  EXPECT_THROW((void)align_along_colon(empty, {}, a, {}), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::exam
