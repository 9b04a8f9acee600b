// Registration of the phantom patient's supine and prone scans, each flattened as the service
// does (the build tree's study cache): every polyp of the supine scan found in the prone one,
// against the truth of both scans and against the naive baseline of issue 16. The benchmark
// (bench/bench_registration) runs more seeds; this test holds one pair to a looser bound.
#include <gtest/gtest.h>

#include <iostream>

#include "core/phantom/phantom_truth.hpp"
#include "tests/support/pair_accuracy.hpp"
#include "tests/support/study_cache.hpp"

namespace colonflat::exam {
namespace {
using phantom::PatientPosition;

struct ScanPair {
  StudyWall supine, prone;
  WallChart supine_chart, prone_chart;
  phantom::PhantomTruth supine_truth, prone_truth;
};

const ScanPair& scan_pair(uint32_t seed) {
  static std::map<uint32_t, ScanPair> cache;
  if (auto it = cache.find(seed); it != cache.end()) return it->second;
  ScanPair p;
  for (auto position : {PatientPosition::kSupine, PatientPosition::kProne}) {
    const bool supine = position == PatientPosition::kSupine;
    StudyWall wall = read_study_wall(colonflat::testing::small_study_dir(seed, 4, false, position));
    (supine ? p.supine_chart : p.prone_chart) = wall_chart(wall);
    (supine ? p.supine : p.prone) = std::move(wall);
    (supine ? p.supine_truth : p.prone_truth) = phantom::read_truth(
        colonflat::testing::small_phantom_dir(seed, 4, false, position) / "truth.json");
  }
  return cache[seed] = std::move(p);
}

TEST(PhantomPair, FindsEverySupinePolypInTheProneScan) {
  const ScanPair& p = scan_pair(1);
  const SeriesRegistration r =
      register_series(p.supine_chart, p.supine.colon.anatomy, p.prone_chart, p.prone.colon.anatomy);
  for (const auto& s : r.steps())
    std::cout << "step " << s.name << ": residual " << s.residual_mm << " mm, " << s.seconds
              << " s\n";
  const auto matches = colonflat::testing::polyp_matches(r, p.supine, p.supine_chart, p.prone_chart,
                                                         p.supine_truth, p.prone_truth);
  std::vector<double> errors, naive;
  int within = 0;
  for (const auto& m : matches) {
    std::cout << "polyp " << m.id << ": " << m.error_mm << " mm (naive " << m.naive_mm
              << ", radius " << m.uncertainty_mm << ")"
              << (m.submerged_supine ? " submerged supine" : "")
              << (m.submerged_prone ? " submerged prone" : "") << "\n";
    errors.push_back(m.error_mm), naive.push_back(m.naive_mm);
    within += m.error_mm <= m.uncertainty_mm;
  }
  const double median = colonflat::testing::quantile(errors, 0.5);
  const double p90 = colonflat::testing::quantile(errors, 0.9);
  const double naive_median = colonflat::testing::quantile(naive, 0.5);
  std::cout << "registered: median " << median << " mm, p90 " << p90 << " mm; naive median "
            << naive_median << " mm; within the radius " << within << "/" << matches.size() << "\n";
  ASSERT_GE(matches.size(), 8u);
  // issue 16's targets are a median ≤ 5 mm and a p90 ≤ 10 mm over several pairs (the
  // benchmark); one pair here, looser (measured: 1.4 and 7.6 mm, naive 17.7 mm)
  EXPECT_LT(median, 4.0);
  EXPECT_LT(p90, 12.0);
  EXPECT_LT(median, 0.5 * naive_median);
  EXPECT_GE(within, int(matches.size()) * 7 / 10);
}

}  // namespace
}  // namespace colonflat::exam
