// The prone scan of the phantom's patient (core/phantom/position_change.hpp): the same wall with
// the same polyps and folds, moved as a colon moves between supine and prone — the mobile parts
// shifted by centimetres, stretched or shortened by 10–20 % and rolled, the fixed parts still,
// the fluid on the new dependent side. Checked against the voxels and against a naive
// correspondence that a registration must beat.
#include "core/phantom/position_change.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>

#include "core/common/errors.hpp"
#include "core/io/nifti.hpp"
#include "core/phantom/anatomy.hpp"
#include "core/phantom/phantom.hpp"
#include "tests/support/naive_correspondence.hpp"
#include "tests/support/phantom_cache.hpp"

namespace colonflat::phantom {
namespace {
using Eigen::Vector3d;
using testing::centerline_at;
using testing::naive_errors;

// A scan as the build tree's phantom cache holds it: generated once for all test processes
// (ctest runs each test in a process of its own), read back here.
struct Scan {
  Volume labels;
  PhantomTruth truth;
};

const Scan& scan(uint32_t seed, PatientPosition position) {
  static std::map<std::pair<uint32_t, PatientPosition>, Scan> cache;
  const auto key = std::make_pair(seed, position);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const std::filesystem::path dir = testing::small_phantom_dir(seed, 4, false, position);
  return cache[key] = {read_nifti(dir / "labels.nii.gz"), read_truth(dir / "truth.json")};
}

const Scan& supine(uint32_t seed = 1) { return scan(seed, PatientPosition::kSupine); }
const Scan& prone(uint32_t seed = 1) { return scan(seed, PatientPosition::kProne); }

double landmark(const PhantomTruth& t, const std::string& name) {
  for (const auto& [n, s] : t.landmarks_mm)
    if (n == name) return s;
  throw InvalidInputError("no landmark " + name);
}

double part_length(const PhantomTruth& t, const char* from, const char* to) {
  return landmark(t, to) - landmark(t, from);
}

Label label_at(const Scan& p, const Vector3d& lps) {
  const Vector3d ijk = p.labels.geometry().lps_to_index(lps);
  const int64_t i = std::lround(ijk.x()), j = std::lround(ijk.y()), k = std::lround(ijk.z());
  return p.labels.contains(i, j, k) ? Label(p.labels.at(i, j, k)) : kOutsideAir;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

TEST(PatientPosition, ParsesTheTwoPositionsAndNamesTheDicomCodes) {
  EXPECT_EQ(parse_patient_position("prone"), PatientPosition::kProne);
  EXPECT_EQ(to_string(PatientPosition::kSupine), "supine");
  EXPECT_EQ(dicom_patient_position(PatientPosition::kProne), "HFP");
  EXPECT_EQ(dicom_patient_position(PatientPosition::kSupine), "HFS");
  EXPECT_THROW(parse_patient_position("decubitus"), InvalidInputError);
}

TEST(PositionChange, MovesOnlyTheMobilePartsBetweenTheirLandmarks) {
  const auto controls = anatomical_colon_controls();
  const auto moved = moved_controls(controls, prone_position_change(1));
  ASSERT_EQ(moved.size(), controls.size());
  const auto index = [&](const char* name) {
    return size_t(std::find_if(controls.begin(), controls.end(),
                               [&](const PathControlPoint& c) { return c.landmark == name; }) -
                  controls.begin());
  };
  const size_t sigmoid[2] = {index("rectosigmoid"), index("sigmoid_descending")},
               transverse[2] = {index("splenic_flexure"), index("hepatic_flexure")};
  for (size_t i = 0; i < controls.size(); ++i) {
    const bool mobile =
        (i > sigmoid[0] && i < sigmoid[1]) || (i > transverse[0] && i < transverse[1]);
    const double shift = (moved[i].position - controls[i].position).norm();
    if (mobile)
      EXPECT_GT(shift, 0.5) << "control " << i << " lies on a mobile part";
    else
      EXPECT_EQ(shift, 0.0) << "control " << i << " (" << controls[i].landmark << ") is fixed";
    EXPECT_EQ(moved[i].radius_mm, controls[i].radius_mm);
    EXPECT_EQ(moved[i].landmark, controls[i].landmark);
  }
}

TEST(PositionChange, NoChangeIsTheIdentityAlongAndAroundTheColon) {
  const ColonPath path(anatomical_colon_controls(), 1.0);
  ColonPath same(anatomical_colon_controls(), 1.0);
  const WallCorrespondence wall(path, same, PositionChange{});
  for (double s = 0; s <= path.length(); s += 37.5) {
    EXPECT_NEAR(wall.moved_arclength(s), s, 1e-9);
    EXPECT_EQ(wall.roll_rad(s), 0.0);
  }
  wall.reframe(same);
  for (size_t i = 0; i < path.samples().size(); i += 50)
    EXPECT_GT(same.samples()[i].normal.dot(path.samples()[i].normal), 1 - 1e-9) << i;
}

TEST(PositionChange, TheWallCorrespondenceIsMonotoneAndInvertible) {
  const PositionChange change = prone_position_change(2);
  const ColonPath path(anatomical_colon_controls(), 1.0);
  const ColonPath moved(moved_controls(anatomical_colon_controls(), change), 1.0);
  const WallCorrespondence wall(path, moved, change);
  EXPECT_NEAR(wall.moved_arclength(0), 0, 1e-9);
  EXPECT_NEAR(wall.moved_arclength(path.length()), moved.length(), 1e-9);
  double last = -1;
  for (double s = 0; s <= path.length(); s += 2.0) {
    const double m = wall.moved_arclength(s);
    EXPECT_GT(m, last);
    EXPECT_NEAR(wall.supine_arclength(m), s, 1e-9);
    last = m;
  }
  // The roll is a bump over each mobile part: none at the fixed rectum and ascending colon.
  EXPECT_EQ(wall.roll_rad(20), 0.0);
  EXPECT_EQ(wall.roll_rad(path.length() - 20), 0.0);
  const double middle = 0.5 * (path.landmark("splenic_flexure") + path.landmark("hepatic_flexure"));
  EXPECT_NEAR(std::abs(wall.roll_rad(middle)), std::abs(change.transverse_roll_rad), 0.02);
}

// The two scans as series of one study (PatientPosition HFS and HFP) are checked on the written
// DICOM by Cli.PhantomWritesTheProneScanOfTheSamePatient.
TEST(PronePhantom, SaysWhichScanItIs) {
  EXPECT_EQ(prone().truth.position, "prone");
  EXPECT_EQ(supine().truth.position, "supine");
  for (const auto& c : supine().truth.centerline) ASSERT_EQ(c.supine_arclength_mm, c.arclength_mm);
}

TEST(PronePhantom, KeepsEveryPolypOnTheWallAndInTheVoxels) {
  for (uint32_t seed : {1u, 2u}) {
    const PhantomTruth &s = supine(seed).truth, &p = prone(seed).truth;
    ASSERT_EQ(s.polyps.size(), p.polyps.size());
    for (size_t k = 0; k < s.polyps.size(); ++k) {
      const PolypTruth &a = s.polyps[k], &b = p.polyps[k];
      EXPECT_EQ(a.id, b.id);
      EXPECT_EQ(a.kind, b.kind);
      EXPECT_EQ(a.radius_mm, b.radius_mm);
      EXPECT_EQ(a.behind_fold, b.behind_fold);
      EXPECT_EQ(label_at(prone(seed), b.center_lps), kPolyp)
          << "seed " << seed << " polyp " << b.id;
    }
  }
}

TEST(PronePhantom, MovesTheMobilePartsByCentimetresAndLeavesTheFixedOnes) {
  const PhantomTruth &s = supine().truth, &p = prone().truth;
  const double transverse[2] = {landmark(s, "splenic_flexure"), landmark(s, "hepatic_flexure")};
  double largest = 0;
  for (size_t k = 0; k < s.polyps.size(); ++k) {
    const double moved = (s.polyps[k].center_lps - p.polyps[k].center_lps).norm();
    const double at = s.polyps[k].arclength_mm;
    if (at < landmark(s, "rectosigmoid") - 10 || at > landmark(s, "hepatic_flexure") + 60)
      EXPECT_LT(moved, 1.0) << "polyp " << s.polyps[k].id << " on a fixed part";
    if (at > transverse[0] && at < transverse[1]) largest = std::max(largest, moved);
  }
  EXPECT_GT(largest, 25.0) << "a transverse polyp moves by centimetres";
  // The middle of the transverse colon sags: the same wall's centerline point, 3–6 cm away.
  const double middle = 0.5 * (transverse[0] + transverse[1]);
  for (const auto& c : p.centerline)
    if (std::abs(c.supine_arclength_mm - middle) < 0.5) {
      const double sag = (c.point_lps - centerline_at(s, c.supine_arclength_mm)).norm();
      EXPECT_GT(sag, 30.0);
      EXPECT_LT(sag, 60.0);
    }
}

TEST(PronePhantom, StretchesTheTransverseAndShortensTheSigmoidByTenToTwentyPercent) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    const PhantomTruth &s = supine(seed).truth, &p = prone(seed).truth;
    const double transverse = part_length(p, "splenic_flexure", "hepatic_flexure") /
                              part_length(s, "splenic_flexure", "hepatic_flexure");
    const double sigmoid = part_length(p, "rectosigmoid", "sigmoid_descending") /
                           part_length(s, "rectosigmoid", "sigmoid_descending");
    std::cout << "seed " << seed << ": transverse ×" << transverse << ", sigmoid ×" << sigmoid
              << "\n";
    EXPECT_GT(transverse, 1.10);
    EXPECT_LT(transverse, 1.20);
    EXPECT_GT(sigmoid, 0.80);
    EXPECT_LT(sigmoid, 0.90);
  }
}

// The moved colon does not run into itself: parts far apart along it stay apart by more than
// their two walls.
TEST(PronePhantom, TheMovedColonDoesNotTouchItself) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    const auto& c = prone(seed).truth.centerline;
    const double wall = prone(seed).truth.wall_thickness_mm;
    double closest = 1e9;
    for (size_t i = 0; i < c.size(); i += 2)
      for (size_t j = i + 80; j < c.size(); j += 2)
        closest = std::min(closest, (c[i].point_lps - c[j].point_lps).norm() - c[i].radius_mm -
                                        c[j].radius_mm - 2 * wall);
    EXPECT_GT(closest, 2.0) << "seed " << seed;
  }
}

TEST(PronePhantom, KeepsTheFoldsOnTheirWall) {
  const PhantomTruth &s = supine().truth, &p = prone().truth;
  ASSERT_EQ(s.folds.size(), p.folds.size());
  for (size_t k = 0; k < s.folds.size(); ++k) {
    EXPECT_EQ(s.folds[k].id, p.folds[k].id);
    EXPECT_EQ(s.folds[k].angle_deg, p.folds[k].angle_deg);
    EXPECT_NEAR(p.folds[k].supine_arclength_mm, s.folds[k].arclength_mm, 1e-6);
  }
}

TEST(PronePhantom, SettlesTheFluidAnteriorlySoOtherPolypsAreSubmerged) {
  const Scan& p = prone();
  for (const auto& pool : p.truth.fluid_pools) EXPECT_EQ(pool.dependent_side, "anterior");
  const auto& g = p.labels.geometry();
  double deepest = -1e9;  // fluid lies anterior to (below, prone) the highest level
  for (const auto& pool : p.truth.fluid_pools) deepest = std::max(deepest, pool.level_y_lps);
  size_t fluid = 0;
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i)
        if (p.labels.at(i, j, k) == kTaggedFluid) {
          ++fluid;
          ASSERT_LT(g.index_to_lps(Vector3d(double(i), double(j), double(k))).y(), deepest);
        }
  EXPECT_GT(double(fluid) * g.spacing.prod(), 1000.0);
  int supine_only = 0, prone_only = 0;
  for (size_t k = 0; k < p.truth.polyps.size(); ++k) {
    const PolypTruth &a = supine().truth.polyps[k], &b = p.truth.polyps[k];
    supine_only += a.submerged && !b.submerged;
    prone_only += b.submerged && !a.submerged;
    if (b.submerged)  // fluid over its top in the prone voxels
      EXPECT_EQ(label_at(p, b.center_lps + (b.radius_mm + 1.5) * b.normal_lps), kTaggedFluid)
          << "polyp " << b.id;
  }
  EXPECT_GE(supine_only, 1);
  EXPECT_GE(prone_only, 1);
}

// Realistic rather than easy: carrying a supine polyp to the same fraction of the prone colon,
// in a frame transported from the rectum, misses by a centimetre or more.
TEST(PronePhantom, DefeatsTheNaiveCorrespondence) {
  std::vector<double> all;
  for (uint32_t seed : {1u, 2u, 3u}) {
    const auto errors = naive_errors(supine(seed).truth, prone(seed).truth);
    all.insert(all.end(), errors.begin(), errors.end());
  }
  const double m = median(all);
  std::cout << "naive correspondence over " << all.size() << " polyps: median " << m << " mm\n";
  EXPECT_GT(m, 10.0);
}

}  // namespace
}  // namespace colonflat::phantom
