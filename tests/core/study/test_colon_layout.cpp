// The colon layout: segments placed along the colon with the gaps between them, on straight
// centerlines with known gaps and on the collapsed phantom against its truth.
#include "core/study/colon_layout.hpp"

#include <gtest/gtest.h>

#include "core/common/errors.hpp"
#include "core/phantom/phantom_truth.hpp"
#include "core/study/study_scene.hpp"
#include "tests/support/study_cache.hpp"

namespace colonflat {
namespace {
using Eigen::Vector3d;

// A straight centerline from `a` to `b`, sampled every 1 mm.
Centerline line(const Vector3d& a, const Vector3d& b) {
  const int n = int(std::lround((b - a).norm())) + 1;
  std::vector<Vector3d> points;
  for (int k = 0; k < n; ++k) points.push_back(a + (b - a) * (double(k) / (n - 1)));
  return Centerline(points, std::vector<double>(points.size(), 10.0));
}

TEST(ColonLayout, SegmentsFollowEachOtherWithTheirGapsInBetween) {
  // 100 mm, a 30 mm gap (straight), 200 mm not flattened, a 40 mm gap, 50 mm.
  const std::vector<Centerline> c = {line({0, 0, 0}, {0, 0, 100}), line({0, 0, 130}, {0, 0, 330}),
                                     line({0, 40, 330}, {0, 90, 330})};
  const ColonLayout layout = colon_layout(c, {1, 2, 3}, {true, false, true});
  ASSERT_EQ(layout.segments.size(), 3u);
  ASSERT_EQ(layout.gaps.size(), 2u);
  EXPECT_NEAR(layout.segments[1].start_mm, 130, 1e-9);
  EXPECT_NEAR(layout.segments[1].end_mm, 330, 1e-9);
  EXPECT_FALSE(layout.segments[1].flattened);
  EXPECT_EQ(layout.gaps[0].after_id, 1);
  EXPECT_EQ(layout.gaps[0].before_id, 2);
  EXPECT_NEAR(layout.gaps[0].length_mm(), 30, 1e-9);
  EXPECT_NEAR(layout.gaps[1].length_mm(), 40, 1e-9);
  EXPECT_NEAR(layout.length_mm, 420, 1e-9);
  EXPECT_NEAR(layout.flattened_mm, 150, 1e-9);
  EXPECT_NEAR(layout.coverage(), 150.0 / 420.0, 1e-12);
  const ColonLayout one = colon_layout({c[0]}, {1}, {true});
  EXPECT_TRUE(one.gaps.empty());
  EXPECT_NEAR(one.coverage(), 1.0, 1e-12);
  EXPECT_THROW(colon_layout(c, {1, 2}, {true, true}), InvalidInputError);
}

// On the phantom collapsed in the sigmoid: two segments whose intervals overlap their true ones,
// and a gap that covers the true collapse; segments and gaps add up to the true colon.
TEST(ColonLayout, TheCollapsedPhantomsSegmentsAndGapAddUpToItsColon) {
  const auto study = testing::small_study_dir(1, 4, true);
  const phantom::PhantomTruth truth =
      phantom::read_truth(testing::small_phantom_dir(1, 4, true) / "truth.json");
  ASSERT_EQ(truth.segments.size(), 2u);
  const StudyView view = open_study(study);
  const ColonLayout& layout = view.layout;
  ASSERT_EQ(layout.segments.size(), 2u);
  ASSERT_EQ(layout.gaps.size(), 1u);
  EXPECT_NEAR(layout.length_mm, truth.colon_length_mm, 0.05 * truth.colon_length_mm);
  const double true_gap = truth.segments[1].start_mm - truth.segments[0].end_mm;
  EXPECT_GE(layout.gaps[0].length_mm(), true_gap) << "the gap covers the collapse";
  EXPECT_LE(layout.gaps[0].length_mm(), true_gap + 60) << "and little more";
  for (size_t k = 0; k < 2; ++k) {
    const ColonSpan& s = layout.segments[k];
    const double overlap = std::min(s.end_mm, truth.segments[k].end_mm) -
                           std::max(s.start_mm, truth.segments[k].start_mm);
    EXPECT_GE(overlap, 0.8 * truth.segments[k].length_mm()) << "segment " << s.id;
    EXPECT_TRUE(s.flattened);
  }
  EXPECT_GT(layout.coverage(), 0.9);
  EXPECT_LT(layout.coverage(), 1.0) << "the collapse is not shown";
}

}  // namespace
}  // namespace colonflat
