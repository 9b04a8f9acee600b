// The whole precompute on the phantom, checked against its truth.json.
#include "core/study/precompute.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "core/common/errors.hpp"
#include "core/io/nifti.hpp"
#include "core/phantom/phantom_truth.hpp"
#include "core/surface/mesh_io.hpp"
#include "tests/support/json_file.hpp"
#include "tests/support/study_cache.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using Eigen::Vector3d;
using nlohmann::json;

using testing::read_json;

Vector3d vec(const json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

double distance_to_strand_axis(const phantom::StrandTruth& s, const Vector3d& p) {
  const Vector3d q = p - s.center_lps;
  const double t = std::clamp(q.dot(s.direction_lps), -0.5 * s.length_mm, 0.5 * s.length_mm);
  return (q - t * s.direction_lps).norm();
}

class PrecomputeOnPhantom : public ::testing::TestWithParam<std::tuple<uint32_t, int>> {};

TEST_P(PrecomputeOnPhantom, RemovesEachStrandByAShortLoopAtItsPlace) {
  const auto [seed, strands] = GetParam();
  const fs::path study = testing::small_study_dir(seed, strands);
  const auto truth = phantom::read_truth(testing::small_phantom_dir(seed, strands) / "truth.json");
  const json s = read_json(study / "study.json");
  EXPECT_EQ(s["genus_before"].get<int>(), strands);
  EXPECT_EQ(s["genus_after"].get<int>(), 0);
  ASSERT_EQ(s["handles"].size(), size_t(strands));
  std::vector<bool> matched(truth.strands.size(), false);
  for (const auto& h : s["handles"]) {
    const Vector3d c = vec(h["center_lps"]);
    const double length = h["loop_length_mm"].get<double>();
    size_t best = 0;
    for (size_t n = 1; n < truth.strands.size(); ++n)
      if (distance_to_strand_axis(truth.strands[n], c) <
          distance_to_strand_axis(truth.strands[best], c))
        best = n;
    const auto& strand = truth.strands[best];
    EXPECT_LT(distance_to_strand_axis(strand, c), strand.radius_mm + 2.0) << "loop not at a strand";
    EXPECT_NEAR(length, strand.circumference_mm, 0.25 * strand.circumference_mm)
        << "strand " << strand.id;
    EXPECT_FALSE(matched[best]) << "two loops at one strand";
    matched[best] = true;
    EXPECT_GT(h["fill_area_mm2"].get<double>(), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(StrandCounts, PrecomputeOnPhantom,
                         ::testing::Values(std::make_tuple(1u, 0), std::make_tuple(1u, 4),
                                           std::make_tuple(2u, 4), std::make_tuple(1u, 10)));

TEST(Precompute, CenterlineMatchesTheTruth) {
  const fs::path study = testing::small_study_dir();
  const auto truth = phantom::read_truth(testing::small_phantom_dir() / "truth.json");
  const json c = read_json(study / "centerline.json");
  ASSERT_EQ(c["segments"].size(), 1u);
  const Centerline line = Centerline::from_json(c["segments"][0]);
  EXPECT_NEAR(line.length_mm(), truth.colon_length_mm, 0.03 * truth.colon_length_mm);
  double sum = 0;
  for (const auto& p : line.points()) {
    double best = 1e9;
    for (const auto& t : truth.centerline) best = std::min(best, (t.point_lps - p).norm());
    sum += best;
  }
  EXPECT_LT(sum / double(line.size()), 2.0);
  EXPECT_LT((line.points().front() - truth.centerline.front().point_lps).norm(), 25.0)
      << "starts at the rectum";
}

TEST(Precompute, WritesEveryArtifact) {
  const fs::path study = testing::small_study_dir();
  for (const char* f : {"study.json", "centerline.json", "surface.ply", "annulus-1.ply",
                        "cleansed.nii", "lumen.nii.gz"})
    EXPECT_TRUE(fs::exists(study / f)) << f;
  const json s = read_json(study / "study.json");
  EXPECT_EQ(s["format"], "colonflat-study/1");
  for (const char* stage : {"read", "segmentation", "centerline", "surface", "topology",
                            "open_ends", "flythrough", "write"})
    EXPECT_TRUE(s["timings_s"].contains(stage)) << stage;
  EXPECT_GT(s["faces"].get<size_t>(), 10000u);
  const SurfaceMesh closed = read_mesh(study / "surface.ply");
  const ManifoldReport closed_report = check_manifold(closed);
  EXPECT_TRUE(closed_report.closed_manifold()) << closed_report.summary();
  EXPECT_EQ(closed_report.genus, 0);
  EXPECT_EQ(closed_report.degenerate_faces, 0u);
  const ManifoldReport annulus = check_manifold(read_mesh(study / "annulus-1.ply"));
  EXPECT_EQ(annulus.boundary_loops, 2u) << annulus.summary();
  EXPECT_EQ(annulus.euler_characteristic, 0);
  EXPECT_EQ(annulus.components, 1u);
  const Volume cleansed = read_nifti(study / "cleansed.nii");
  const auto truth = phantom::read_truth(testing::small_phantom_dir() / "truth.json");
  EXPECT_TRUE(cleansed.geometry().approx_equal(truth.geometry, 1e-3));
}

// What a fly-through along the centerline shows of the phantom's wall: most of it one way, nearly
// all two ways (the flights themselves are checked against the analytic tube in
// tests/core/coverage), and the study's figure the segments' by area.
TEST(Precompute, RecordsWhatAFlythroughShowsOfEachSegment) {
  for (const bool collapsed : {false, true}) {
    SCOPED_TRACE(collapsed ? "collapsed" : "distended");
    const json s = read_json(testing::small_study_dir(1, 4, collapsed) / "study.json");
    double lowest = 1, highest = 0;
    for (const json& seg : s["segments"]) {
      if (!seg["flattened"].get<bool>()) continue;
      const json& f = seg["flythrough"];
      ASSERT_TRUE(f.is_object()) << seg.dump();
      EXPECT_EQ(f["field_of_view_deg"], 120);
      EXPECT_GT(f["antegrade"].get<double>(), 0.7);
      EXPECT_GT(f["two_way"].get<double>(), f["antegrade"].get<double>());
      EXPECT_GT(f["two_way"].get<double>(), 0.9);
      EXPECT_LE(f["two_way"].get<double>(), 1.0);
      EXPECT_GT(f["wall_area_mm2"].get<double>(), 1e4);
      lowest = std::min(lowest, f["two_way"].get<double>());
      highest = std::max(highest, f["two_way"].get<double>());
    }
    const double whole = s["flythrough"]["two_way"];
    EXPECT_GE(whole, lowest - 1e-12);
    EXPECT_LE(whole, highest + 1e-12);
  }
}

TEST(Precompute, CollapsedColonGivesTwoFlattenedSegmentsInOrder) {
  const fs::path study = testing::small_study_dir(1, 4, true);
  const auto truth = phantom::read_truth(testing::small_phantom_dir(1, 4, true) / "truth.json");
  const json s = read_json(study / "study.json");
  int flattened = 0;
  for (const auto& seg : s["segments"]) flattened += seg["flattened"].get<bool>();
  EXPECT_EQ(flattened, 2);
  const json c = read_json(study / "centerline.json");
  ASSERT_EQ(c["segments"].size(), 2u);
  const Centerline first = Centerline::from_json(c["segments"][0]);
  const Centerline second = Centerline::from_json(c["segments"][1]);
  EXPECT_NEAR(first.length_mm(), truth.segments[0].length_mm(),
              0.06 * truth.segments[0].length_mm());
  EXPECT_LT((first.points().front() - truth.centerline.front().point_lps).norm(), 25.0);
  EXPECT_LT((second.points().back() - truth.centerline.back().point_lps).norm(), 40.0);
  EXPECT_TRUE(fs::exists(study / "annulus-1.ply") || fs::exists(study / "annulus-2.ply"));
}

TEST(Precompute, NoColonIsAClearErrorAndWritesNothing) {
  testing::TempDir dir;
  VolumeGeometry g;
  g.dims = {64, 64, 64};
  Volume tissue(g, int16_t{40});
  write_nifti(tissue, dir / "tissue.nii");
  EXPECT_THROW((void)run_precompute(dir / "tissue.nii", dir / "study"), InvalidInputError);
  EXPECT_FALSE(fs::exists(dir / "study"));
}

}  // namespace
}  // namespace colonflat
