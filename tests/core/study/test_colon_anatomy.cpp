// The colon's anatomical regions from its centerline: on a colon-shaped polyline (and the same
// with a collapsed gap), refused in frames that are not LPS and on partial colons, against the
// phantom's truth (whole and collapsed), and on the real whole-colon midline path of GCA 00020.
//
// Overlap of a labelled interval A with its true interval T: |A ∩ T| / |T| (how much of the true
// region carries its label) and |A ∩ T| / |A| (how much of the label is right); both ≥ 0.8.
#include "core/study/colon_anatomy.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "core/phantom/phantom_truth.hpp"
#include "core/study/flatten_mesh.hpp"
#include "core/study/study_document.hpp"
#include "core/study/study_scene.hpp"
#include "tests/support/gca_data.hpp"
#include "tests/support/json_file.hpp"
#include "tests/support/study_cache.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
using Eigen::Vector3d;

struct Path {
  std::vector<Vector3d> points;
  std::vector<double> s;
};

// A polyline through `corners`, sampled every ~1 mm along each straight leg.
Path polyline(const std::vector<Vector3d>& corners) {
  Path p{{corners.front()}, {0.0}};
  for (size_t k = 1; k < corners.size(); ++k) {
    const Vector3d a = corners[k - 1], b = corners[k];
    const int steps = std::max(1, int(std::lround((b - a).norm())));
    for (int i = 1; i <= steps; ++i) {
      p.points.push_back(a + (b - a) * (double(i) / steps));
      p.s.push_back(p.s.back() + (b - a).norm() / steps);
    }
  }
  return p;
}

// A colon in LPS mm, drawn from the anatomy: the rectum up the midline at the back, a sigmoid
// loop forward, the descending up the left wall, the splenic flexure high on the left, the
// transverse sagging in front, the hepatic flexure on the right, the ascending down the right
// wall to the cecum.
const std::vector<Vector3d> kColonCorners = {
    {0, 40, 0},      {0, 40, 120},    {-40, -10, 160}, {0, -50, 190},
    {40, -20, 150},  {50, 20, 110},   {90, 30, 100},   {100, 30, 300},
    {80, 0, 335},    {60, -30, 310},  {0, -50, 250},   {-60, -30, 300},
    {-80, -10, 325}, {-100, 10, 300}, {-100, 20, 120}, {-95, 10, 80}};

// The arclength of the sample nearest to `p`.
double arclength_nearest(const Path& path, const Vector3d& p) {
  size_t best = 0;
  for (size_t i = 0; i < path.points.size(); ++i)
    if ((path.points[i] - p).squaredNorm() < (path.points[best] - p).squaredNorm()) best = i;
  return path.s[best];
}

Path transformed(Path path, const Eigen::Matrix3d& m) {
  for (Vector3d& p : path.points) p = m * p;
  return path;
}

TEST(ColonAnatomy, RegionNamesReadBack) {
  for (const char* name : {"rectum", "sigmoid", "descending", "splenic_flexure", "transverse",
                           "hepatic_flexure", "ascending", "cecum"})
    EXPECT_EQ(to_string(parse_colon_region(name)), name);
  EXPECT_THROW(parse_colon_region("duodenum"), InvalidInputError);
}

TEST(ColonAnatomy, ColonShapedPolylineGetsEachRegionWhereItsShapeSaysSo) {
  const Path colon = polyline(kColonCorners);
  const ColonAnatomy a = colon_path_anatomy(colon.points, colon.s);
  ASSERT_EQ(a.regions.size(), 8u);
  EXPECT_TRUE(a.undecided.empty());
  for (size_t k = 0; k < 8; ++k) {
    EXPECT_EQ(a.regions[k].region, ColonRegion(k));
    EXPECT_GT(a.regions[k].end_mm, a.regions[k].start_mm);
    if (k > 0) {
      EXPECT_EQ(a.regions[k].start_mm, a.regions[k - 1].end_mm);
    }
  }
  EXPECT_EQ(a.regions.front().start_mm, 0.0);
  EXPECT_EQ(a.regions.back().end_mm, colon.s.back());
  const std::vector<std::pair<Vector3d, ColonRegion>> expected = {
      {{0, 40, 60}, ColonRegion::kRectum},
      {{0, -50, 190}, ColonRegion::kSigmoid},
      {{50, 20, 110}, ColonRegion::kSigmoid},
      {{95, 30, 200}, ColonRegion::kDescending},
      {{80, 0, 335}, ColonRegion::kSplenicFlexure},
      {{0, -50, 250}, ColonRegion::kTransverse},
      {{-80, -10, 325}, ColonRegion::kHepaticFlexure},
      {{-100, 15, 210}, ColonRegion::kAscending},
      {{-95, 10, 80}, ColonRegion::kCecum}};
  for (const auto& [point, region] : expected)
    EXPECT_EQ(a.region_at(arclength_nearest(colon, point)), region)
        << "at " << point.transpose() << " (" << arclength_nearest(colon, point) << " mm)";
  EXPECT_FALSE(a.region_at(-1).has_value());
  EXPECT_FALSE(a.region_at(colon.s.back() + 1).has_value());
  EXPECT_EQ(a.region_at(colon.s.back()), ColonRegion::kCecum);
  const auto middle = a.within(a.regions[2].start_mm + 1, a.regions[4].start_mm + 1);
  ASSERT_EQ(middle.size(), 3u);
  EXPECT_EQ(middle[0].region, ColonRegion::kDescending);
  EXPECT_EQ(middle[0].start_mm, a.regions[2].start_mm + 1);
  EXPECT_EQ(middle[2].region, ColonRegion::kTransverse);
  EXPECT_EQ(middle[2].end_mm, a.regions[4].start_mm + 1);
}

// LPS is fixed: a colon mirrored left-right (or in RAS), upside down or turned on its side is
// refused, never labelled with the flexures swapped.
TEST(ColonAnatomy, RefusesAColonThatIsNotInLps) {
  const Path colon = polyline(kColonCorners);
  const Eigen::Matrix3d mirrored = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  const Eigen::Matrix3d ras = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  const Eigen::Matrix3d upside_down = Eigen::Vector3d(1, 1, -1).asDiagonal();
  Eigen::Matrix3d on_its_side;  // 90° about the anteroposterior axis: superior becomes left
  on_its_side << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  for (const Eigen::Matrix3d& m : {mirrored, ras, upside_down, on_its_side}) {
    const Path p = transformed(colon, m);
    EXPECT_THROW(colon_path_anatomy(p.points, p.s), AnatomyUndecidedError) << m;
  }
  try {
    const Path p = transformed(colon, mirrored);
    colon_path_anatomy(p.points, p.s);
  } catch (const AnatomyUndecidedError& e) {
    EXPECT_NE(std::string(e.what()).find("mirrored"), std::string::npos) << e.what();
  }
}

TEST(ColonAnatomy, RefusesAPartialColonAndMalformedPaths) {
  const Path colon = polyline(kColonCorners);
  // From the descending to the ascending: no rectum, the first point high on the left.
  const Path middle =
      polyline(std::vector<Vector3d>(kColonCorners.begin() + 6, kColonCorners.end() - 1));
  EXPECT_THROW(colon_path_anatomy(middle.points, middle.s), AnatomyUndecidedError);
  // From the anus to the transverse: no hepatic flexure, the end on the left.
  const Path left =
      polyline(std::vector<Vector3d>(kColonCorners.begin(), kColonCorners.begin() + 11));
  EXPECT_THROW(colon_path_anatomy(left.points, left.s), AnatomyUndecidedError);
  EXPECT_THROW(colon_path_anatomy(colon.points, {0.0, 1.0}), InvalidInputError);
  std::vector<double> backwards = colon.s;
  std::swap(backwards[5], backwards[6]);
  EXPECT_THROW(colon_path_anatomy(colon.points, backwards), InvalidInputError);
  std::vector<Vector3d> not_finite = colon.points;
  not_finite[3].x() = std::nan("");
  EXPECT_THROW(colon_path_anatomy(not_finite, colon.s), InvalidInputError);
}

// Two centerlines with a collapsed stretch of the sigmoid between them: the gap is bridged
// straight, and every boundary after it moves by exactly what the straight gap shortens.
TEST(ColonAnatomy, AGapIsBridgedOnTheLayoutsCoordinate) {
  const Path colon = polyline(kColonCorners);
  const double cut_from = 250, cut_to = 290;  // in the sigmoid, on the leg (0,-50,190)→(40,-20,150)
  std::vector<Vector3d> before, after;
  for (size_t i = 0; i < colon.points.size(); ++i) {
    if (colon.s[i] <= cut_from) before.push_back(colon.points[i]);
    if (colon.s[i] >= cut_to) after.push_back(colon.points[i]);
  }
  const std::vector<Centerline> centerlines = {
      Centerline(before, std::vector<double>(before.size(), 10)),
      Centerline(after, std::vector<double>(after.size(), 10))};
  const ColonLayout layout = colon_layout(centerlines, {1, 2}, {true, true});
  const double shortening = (cut_to - cut_from) - layout.gaps[0].length_mm();
  const ColonAnatomy whole = colon_path_anatomy(colon.points, colon.s);
  const ColonAnatomy gapped = colon_anatomy(centerlines, layout);
  ASSERT_EQ(gapped.regions.size(), 8u);
  EXPECT_NEAR(gapped.regions[0].end_mm, whole.regions[0].end_mm, 1.0) << "before the gap";
  for (size_t k = 1; k < 8; ++k)
    EXPECT_NEAR(gapped.regions[k].end_mm, whole.regions[k].end_mm - shortening, 1.5)
        << to_string(ColonRegion(k));
  EXPECT_EQ(gapped.regions.back().end_mm, layout.length_mm);
  EXPECT_THROW(colon_anatomy({centerlines[0]}, layout), InvalidInputError);
}

// --- the phantom ----------------------------------------------------------------------------

// Where a point lies along the study's whole colon: its nearest place on a segment's centerline
// or on a gap's straight bridge.
double colon_mm_nearest(const StudyView& view, const Vector3d& p) {
  const std::vector<Centerline> centerlines = [&] {
    std::vector<Centerline> all;
    for (const StudySegmentView& s : view.segments) all.push_back(s.centerline);
    return all;
  }();
  double best_distance = INFINITY, best_mm = 0;
  for (const StudySegmentView& s : view.segments) {
    const auto [arclength, distance] = s.centerline.nearest(p);
    if (distance < best_distance)
      best_distance = distance, best_mm = view.layout.span(s.id).start_mm + arclength;
  }
  for (const ColonGap& g : view.layout.gaps) {
    const Vector3d d = g.to_lps - g.from_lps;
    const double t = std::clamp((p - g.from_lps).dot(d) / d.squaredNorm(), 0.0, 1.0);
    if (const double distance = (g.from_lps + t * d - p).norm(); distance < best_distance)
      best_distance = distance, best_mm = g.start_mm + t * g.length_mm();
  }
  return best_mm;
}

// The truth's path point at arc length s (samples every 1 mm).
Vector3d truth_point(const phantom::PhantomTruth& truth, double s) {
  const size_t i = std::min(truth.centerline.size() - 1, size_t(std::lround(std::max(0.0, s))));
  return truth.centerline[i].point_lps;
}

struct Overlap {
  double of_true = 0, of_labelled = 0;
};

Overlap overlap(const AnatomicalInterval& labelled, double true_start, double true_end) {
  const double common =
      std::max(0.0, std::min(labelled.end_mm, true_end) - std::max(labelled.start_mm, true_start));
  return {common / (true_end - true_start), common / (labelled.end_mm - labelled.start_mm)};
}

void expect_regions_match_truth(
    uint32_t seed, bool collapsed,
    phantom::PatientPosition position = phantom::PatientPosition::kSupine) {
  const phantom::PhantomTruth truth =
      phantom::read_truth(testing::small_phantom_dir(seed, 4, collapsed, position) / "truth.json");
  const StudyView view = open_study(testing::small_study_dir(seed, 4, collapsed, position));
  ASSERT_EQ(view.anatomy.regions.size(), 8u) << view.anatomy.undecided;
  ASSERT_EQ(truth.anatomy.size(), 8u);
  for (size_t k = 0; k < 8; ++k) {
    const phantom::PathRegion& t = truth.anatomy[k];
    const AnatomicalInterval& labelled = view.anatomy.regions[k];
    ASSERT_EQ(to_string(labelled.region), t.name);
    // The truth's interval on the study's coordinate (its centerline starts at the lowest air).
    const double start = k == 0 ? 0.0 : colon_mm_nearest(view, truth_point(truth, t.start_mm));
    const double end =
        k == 7 ? view.layout.length_mm : colon_mm_nearest(view, truth_point(truth, t.end_mm));
    const Overlap o = overlap(labelled, start, end);
    std::cout << "seed " << seed << (collapsed ? " collapsed " : " ") << truth.position << " "
              << t.name << ": labelled " << labelled.start_mm << "–" << labelled.end_mm
              << " mm, true " << start << "–" << end << " mm; overlap " << o.of_true
              << " of the true, " << o.of_labelled << " of the labelled\n";
    EXPECT_GE(o.of_true, 0.8) << t.name;
    EXPECT_GE(o.of_labelled, 0.8) << t.name;
  }
  // Each polyp away from a boundary (beyond 15 mm) gets its true region.
  int checked = 0;
  for (const phantom::PolypTruth& p : truth.polyps) {
    const auto region = std::find_if(truth.anatomy.begin(), truth.anatomy.end(), [&](auto& r) {
      return p.arclength_mm >= r.start_mm && p.arclength_mm < r.end_mm;
    });
    ASSERT_NE(region, truth.anatomy.end());
    if (p.arclength_mm - region->start_mm < 15 || region->end_mm - p.arclength_mm < 15) continue;
    const auto labelled = view.anatomy.region_at(colon_mm_nearest(view, p.center_lps));
    ASSERT_TRUE(labelled.has_value());
    EXPECT_EQ(to_string(*labelled), region->name) << "polyp " << p.id;
    ++checked;
  }
  std::cout << "polyps named by their true region: " << checked << " of " << truth.polyps.size()
            << " (the others within 15 mm of a boundary)\n";
  EXPECT_GE(checked, 3);
}

// The generator's path does not vary with the seed (only the folds, polyps, strands and fluid
// do), so one seed per shape covers the anatomy; the prone scan is a second shape (the
// transverse sagging, the sigmoid shortened).
TEST(ColonAnatomy, ThePhantomsRegionsOverlapItsTruth) { expect_regions_match_truth(1, false); }

TEST(ColonAnatomy, TheProneScansRegionsOverlapItsTruth) {
  expect_regions_match_truth(1, false, phantom::PatientPosition::kProne);
}

TEST(ColonAnatomy, TheCollapsedPhantomsRegionsOverlapItsTruthAcrossTheGap) {
  expect_regions_match_truth(1, true);
}

TEST(ColonAnatomy, ThePhantomsTruthIsContiguousFromTheAnalEnd) {
  const phantom::PhantomTruth truth =
      phantom::read_truth(testing::small_phantom_dir() / "truth.json");
  ASSERT_EQ(truth.anatomy.size(), 8u);
  EXPECT_EQ(truth.anatomy.front().start_mm, 0.0);
  EXPECT_NEAR(truth.anatomy.back().end_mm, truth.colon_length_mm, 1e-9);
  for (size_t k = 0; k < 8; ++k) {
    EXPECT_EQ(truth.anatomy[k].name, to_string(ColonRegion(k)));
    if (k > 0) {
      EXPECT_EQ(truth.anatomy[k].start_mm, truth.anatomy[k - 1].end_mm);
    }
  }
}

// --- the real colon -------------------------------------------------------------------------

// GCA 00020's midline path, in its image's voxel units. The voxel axes are read as LPS: the
// third axis is the colon's long one and its first point, the lowest, is the anal end (+k
// superior); i and j run as an axial CT's columns and rows (+i left, +j posterior), which the
// data confirm where they can: the rectum and the descending and ascending colon (retroperitoneal)
// lie behind the transverse (on its mesentery). The scale does not matter: the rules are relative.
Path gca_midline() {
  const nlohmann::json j =
      testing::read_json(std::filesystem::path(COLONFLAT_GCA_DATA) / "edin00020-midline-path.json");
  Path p;
  for (const auto& q : j.at("points")) {
    p.points.emplace_back(q[0].get<double>(), q[1].get<double>(), q[2].get<double>());
    p.s.push_back(p.s.empty() ? 0.0
                              : p.s.back() + (p.points.back() - p.points[p.s.size() - 1]).norm());
  }
  return p;
}

double mean_y(const Path& p, const AnatomicalInterval& r) {
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < p.points.size(); ++i)
    if (p.s[i] >= r.start_mm && p.s[i] < r.end_mm) sum += p.points[i].y(), ++n;
  return sum / n;
}

TEST(ColonAnatomy, TheRealWholeColonIsLabelledInAnatomicalOrder) {
  const Path gca = gca_midline();
  ASSERT_EQ(gca.points.size(), 4338u);
  const ColonAnatomy a = colon_path_anatomy(gca.points, gca.s);
  ASSERT_EQ(a.regions.size(), 8u);
  for (const AnatomicalInterval& r : a.regions)
    std::cout << "GCA 00020 " << to_string(r.region) << ": " << r.start_mm << "–" << r.end_mm
              << " voxel units (" << 100 * (r.end_mm - r.start_mm) / gca.s.back() << " %)\n";
  // The flexures: the splenic left of and above the hepatic (it usually is; not a rule input).
  const auto top = [&](const AnatomicalInterval& r) {
    Vector3d best = gca.points.front();
    for (size_t i = 0; i < gca.points.size(); ++i)
      if (gca.s[i] >= r.start_mm && gca.s[i] <= r.end_mm && gca.points[i].z() > best.z())
        best = gca.points[i];
    return best;
  };
  const Vector3d splenic = top(a.regions[3]), hepatic = top(a.regions[5]);
  EXPECT_GT(splenic.x(), hepatic.x());
  EXPECT_GT(splenic.z(), hepatic.z());
  // Posterior (+y): the rectum, the descending and the ascending behind the transverse.
  const double transverse = mean_y(gca, a.regions[4]);
  for (size_t k : {0, 2, 6})
    EXPECT_GT(mean_y(gca, a.regions[k]), transverse) << to_string(ColonRegion(k));
  // A part of it — the anal end to the descending — is not labelled.
  const Path part{{gca.points.begin(), gca.points.begin() + 2300},
                  {gca.s.begin(), gca.s.begin() + 2300}};
  EXPECT_THROW(colon_path_anatomy(part.points, part.s), AnatomyUndecidedError);
}

// Each of the six real tubes is a piece of a colon: its study (flattened from the mesh) names no
// region and says why, rather than guessing from a piece.
class RealColonPiece : public ::testing::TestWithParam<const char*> {};

TEST_P(RealColonPiece, NamesNoRegionAndSaysWhy) {
  const testing::TempDir tmp;
  const std::filesystem::path study = tmp.path() / "study";
  (void)run_flatten_mesh(std::filesystem::path(COLONFLAT_GCA_DATA) / GetParam(), study);
  const StudyColon colon = read_study_colon(study, read_study_document(study / "study.json"));
  EXPECT_TRUE(colon.anatomy.regions.empty());
  EXPECT_NE(colon.anatomy.undecided.find("not a whole colon"), std::string::npos)
      << colon.anatomy.undecided;
  std::cout << GetParam() << ": " << colon.anatomy.undecided << "\n";
}

INSTANTIATE_TEST_SUITE_P(Gca, RealColonPiece, ::testing::ValuesIn(testing::kGcaSurfaces));

}  // namespace
}  // namespace colonflat
