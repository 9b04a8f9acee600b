// The wall a fly-through misses, as patches, on the tube where it is analytic: the antegrade
// flight misses a band of R / tan 60° beside its start and the band of h / tan 60° behind the
// ring fold; the retrograde flight the mirror bands; the two flights together nothing.
#include "core/coverage/unseen_patches.hpp"

#include <gtest/gtest.h>

#include "core/common/errors.hpp"
#include "core/coverage/flythrough_visibility.hpp"
#include "tests/core/coverage/procedural_tube.hpp"

namespace colonflat::coverage {
namespace {
using testing::kAround;
using testing::kFold;
using testing::kFoldHeight;
using testing::kLength;
using testing::kPi;
using testing::kRadius;

struct SeenTube {
  testing::TubeMesh wall;  // the tube alone: the fold hides, its faces are not wall to read
  std::vector<float> s;
  std::vector<uint8_t> seen;
};

const SeenTube& seen_tube() {
  static const SeenTube t = [] {
    SeenTube out{testing::tube_mesh(false), {}, {}};
    for (const auto& p : out.wall.p) out.s.push_back(p.z());
    out.seen = flythrough_visibility(out.wall.p, out.s, testing::tube(true), testing::axis());
    return out;
  }();
  return t;
}

// A band of the tube `length` mm long, as the rings every millimetre sample it: its area.
double band_area(double length) { return kAround * kRadius * std::sin(kPi / kAround) * 2 * length; }

TEST(UnseenPatches, TheAntegradeFlightMissesItsStartAndTheFoldsFarSide) {
  const SeenTube& t = seen_tube();
  const auto patches = unseen_patches(t.wall.p, t.wall.t, t.s, t.seen, kSeenAntegrade);
  ASSERT_EQ(patches.size(), 2u);
  const double reach = kRadius / std::tan(kPi / 3), shadow = kFoldHeight / std::tan(kPi / 3);
  // the start: z ∈ [0, 11.5) → rings 0 … 11, the first holding half a band
  EXPECT_NEAR(patches[0].area_mm2, band_area(reach), band_area(1.0));
  EXPECT_EQ(patches[0].from_mm, 0);
  EXPECT_NEAR(patches[0].to_mm, reach, 1.0);
  // behind the fold: z ∈ (150, 154.6], and up to a camera step (2 mm) more where no camera
  // stands at the one place that sees over the fold → rings 151 … 154 or 155
  EXPECT_NEAR(patches[1].area_mm2, band_area(shadow), band_area(1.0));
  EXPECT_GT(patches[1].from_mm, kFold);
  EXPECT_LE(patches[1].to_mm, kFold + shadow + 2);
  EXPECT_NEAR(patches[1].arclength_mm, kFold + 0.5 * (patches[1].to_mm - kFold), 1.0);
  EXPECT_NEAR(patches[1].center_lps.head<2>().norm(), 0, 1e-3);  // whole rings: centred
  EXPECT_EQ(patches[1].vertices % kAround, 0u);
}

TEST(UnseenPatches, TheRetrogradeFlightMissesTheMirrorBandsAndBothTogetherNothing) {
  const SeenTube& t = seen_tube();
  const auto back = unseen_patches(t.wall.p, t.wall.t, t.s, t.seen, kSeenRetrograde);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].to_mm, kLength);
  EXPECT_LT(back[1].to_mm, kFold);
  EXPECT_TRUE(
      unseen_patches(t.wall.p, t.wall.t, t.s, t.seen, kSeenAntegrade | kSeenRetrograde).empty());
  // the smallest left out
  EXPECT_EQ(unseen_patches(t.wall.p, t.wall.t, t.s, t.seen, kSeenAntegrade, 1000).size(), 1u);
}

TEST(UnseenPatches, RefusesMismatchedInputAndNoFlight) {
  const SeenTube& t = seen_tube();
  EXPECT_THROW((void)unseen_patches(t.wall.p, t.wall.t, t.s, {}, kSeenAntegrade),
               InvalidInputError);
  EXPECT_THROW((void)unseen_patches(t.wall.p, t.wall.t, t.s, t.seen, 0), InvalidInputError);
  EXPECT_THROW((void)unseen_patches(t.wall.p, {{0, 1, int32_t(t.wall.p.size())}}, t.s, t.seen,
                                    kSeenAntegrade),
               InvalidInputError);
}

}  // namespace
}  // namespace colonflat::coverage
