// The phantom's truth must match its voxels: every later stage is tested against this truth.
#include "core/phantom/phantom.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <queue>
#include <set>

#include <dcmtk/dcmdata/dctk.h>

#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"
#include "core/io/nifti.hpp"
#include "core/phantom/anatomy.hpp"
#include "core/phantom/colon_path.hpp"
#include "tests/support/phantom_cache.hpp"

namespace colonflat::phantom {
namespace {
namespace fs = std::filesystem;
using Eigen::Vector3d;

struct LoadedPhantom {
  Volume ct, labels;
  PhantomTruth truth;
};

const LoadedPhantom& loaded(uint32_t seed = 1, int strands = 4, bool collapsed = false) {
  static std::map<std::tuple<uint32_t, int, bool>, LoadedPhantom> cache;
  auto key = std::make_tuple(seed, strands, collapsed);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const fs::path dir = testing::small_phantom_dir(seed, strands, collapsed);
  return cache[key] = {read_nifti(dir / "ct.nii.gz"), read_nifti(dir / "labels.nii.gz"),
                       read_truth(dir / "truth.json")};
}

Label label_at(const Volume& labels, const Vector3d& lps) {
  const Vector3d ijk = labels.geometry().lps_to_index(lps);
  const int64_t i = std::lround(ijk.x()), j = std::lround(ijk.y()), k = std::lround(ijk.z());
  return labels.contains(i, j, k) ? Label(labels.at(i, j, k)) : kOutsideAir;
}

std::array<int64_t, 3> nearest_voxel(const Volume& v, const Vector3d& lps) {
  const Vector3d ijk = v.geometry().lps_to_index(lps);
  return {std::lround(ijk.x()), std::lround(ijk.y()), std::lround(ijk.z())};
}

struct Flood {
  std::set<Label> labels;
  std::vector<uint8_t> seen;
};

// 6-connected flood fill over voxels below `threshold` HU from `seed`.
Flood flood_through_air(const LoadedPhantom& p, const Vector3d& seed, int threshold = -800) {
  const auto& d = p.ct.dims();
  std::vector<uint8_t> seen(p.ct.voxels().size(), 0);
  std::queue<std::array<int64_t, 3>> queue;
  const auto s = nearest_voxel(p.ct, seed);
  queue.push(s);
  seen[p.ct.linear_index(s[0], s[1], s[2])] = 1;
  std::set<Label> reached;
  const int64_t steps[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  while (!queue.empty()) {
    const auto [i, j, k] = queue.front();
    queue.pop();
    reached.insert(Label(p.labels.at(i, j, k)));
    for (const auto& st : steps) {
      const int64_t a = i + st[0], b = j + st[1], c = k + st[2];
      if (a < 0 || b < 0 || c < 0 || a >= d[0] || b >= d[1] || c >= d[2]) continue;
      const size_t n = p.ct.linear_index(a, b, c);
      if (seen[n] || p.ct.voxels()[n] >= threshold) continue;
      seen[n] = 1;
      queue.push({a, b, c});
    }
  }
  return {reached, std::move(seen)};
}

TEST(Phantom, TruthDescribesTheVolume) {
  const auto& p = loaded();
  EXPECT_TRUE(p.truth.geometry.approx_equal(p.ct.geometry(), 1e-4));
  EXPECT_EQ(p.ct.dims(), (std::array<int64_t, 3>{256, 256, 230}));
  EXPECT_GE(p.truth.colon_length_mm, 1200.0);
  EXPECT_LE(p.truth.colon_length_mm, 1500.0);
  ASSERT_EQ(p.truth.centerline.size(), size_t(std::floor(p.truth.colon_length_mm)) + 1);
  for (const auto& c : p.truth.centerline) {
    EXPECT_GE(c.radius_mm, 10.0);
    EXPECT_LE(c.radius_mm, 30.0 + 1e-9);
  }
  // The rectum end is inferior and near the midline; the cecum is on the patient's right (-x).
  const Vector3d rectum = p.truth.centerline.front().point_lps,
                 cecum = p.truth.centerline.back().point_lps;
  EXPECT_LT(std::abs(rectum.x()), 15.0);
  EXPECT_LT(rectum.z(), cecum.z());
  EXPECT_LT(cecum.x(), -50.0);
}

// The true regions run end to end from the anal end, bounded by their landmarks, and each
// flexure (bounded by the bend rule, not by a landmark) holds the control point named for it.
TEST(Phantom, AnatomyRunsFromTheAnalEndWithEachFlexureAroundItsLandmark) {
  const ColonPath path(anatomical_colon_controls(), 1.0);
  const std::vector<PathRegion> regions = anatomical_regions(path);
  const std::vector<std::string> names = {"rectum",          "sigmoid",    "descending",
                                          "splenic_flexure", "transverse", "hepatic_flexure",
                                          "ascending",       "cecum"};
  ASSERT_EQ(regions.size(), names.size());
  EXPECT_EQ(regions.front().start_mm, 0.0);
  EXPECT_EQ(regions.back().end_mm, path.length());
  for (size_t k = 0; k < regions.size(); ++k) {
    EXPECT_EQ(regions[k].name, names[k]);
    EXPECT_GT(regions[k].end_mm, regions[k].start_mm) << names[k];
    if (k > 0) {
      EXPECT_EQ(regions[k].start_mm, regions[k - 1].end_mm);
    }
  }
  EXPECT_EQ(regions[0].end_mm, path.landmark("rectosigmoid"));
  EXPECT_EQ(regions[1].end_mm, path.landmark("sigmoid_descending"));
  for (const auto& [k, landmark] : {std::pair{3, "splenic_flexure"}, {5, "hepatic_flexure"}}) {
    EXPECT_LT(regions[k].start_mm, path.landmark(landmark)) << landmark;
    EXPECT_GT(regions[k].end_mm, path.landmark(landmark)) << landmark;
  }
  EXPECT_EQ(loaded().truth.anatomy.size(), regions.size()) << "written into truth.json";
}

TEST(Phantom, CenterlineRunsThroughAirOrFluid) {
  const auto& p = loaded();
  int lumen = 0, total = 0;
  for (const auto& c : p.truth.centerline) {
    const Label l = label_at(p.labels, c.point_lps);
    ++total;
    lumen += (l == kColonAir || l == kTaggedFluid);
    bool near_strand = false;  // partial volume of a strand reaches a few mm
    for (const auto& st : p.truth.strands) {
      const Vector3d q = c.point_lps - st.center_lps;
      near_strand = near_strand ||
                    (q - q.dot(st.direction_lps) * st.direction_lps).norm() < st.radius_mm + 4.0;
    }
    if (l == kColonAir && !near_strand)
      EXPECT_LT(p.ct.sample_lps(c.point_lps), -800.0) << "s=" << c.arclength_mm;
  }
  EXPECT_GT(double(lumen) / total, 0.98);  // only strands may cross the centerline
}

TEST(Phantom, LumenVolumeMatchesTheTubeIntegral) {
  // An independent estimate: the integral of pi r^2 along the path, less the folds' intrusion.
  const auto& p = loaded();
  double tube = 0;
  for (const auto& c : p.truth.centerline) tube += std::numbers::pi * c.radius_mm * c.radius_mm;
  EXPECT_GT(p.truth.lumen_volume_mm3, 0.75 * tube);
  EXPECT_LT(p.truth.lumen_volume_mm3, 1.05 * tube);
}

TEST(Phantom, PolypsAreTissueOfKnownSizeAndKinds) {
  const auto& p = loaded();
  ASSERT_GE(p.truth.polyps.size(), 8u);
  std::set<PolypKind> kinds;
  int behind = 0, submerged = 0;
  for (const auto& pl : p.truth.polyps) {
    SCOPED_TRACE("polyp " + std::to_string(pl.id));
    kinds.insert(pl.kind);
    EXPECT_GE(2 * pl.radius_mm, 4.0);
    EXPECT_LE(2 * pl.radius_mm, 12.0);
    EXPECT_EQ(label_at(p.labels, pl.center_lps), kPolyp);
    EXPECT_GT(p.ct.sample_lps(pl.center_lps), -500.0);  // tissue, even through partial volume
    EXPECT_NEAR(pl.normal_lps.norm(), 1.0, 1e-9);
    // Just beyond the polyp's top, along the wall normal, is lumen (air or fluid).
    const Vector3d above = pl.center_lps + pl.normal_lps * (pl.radius_mm + 2.5);
    const Label l = label_at(p.labels, above);
    EXPECT_TRUE(l == kColonAir || l == kTaggedFluid) << label_name(l);
    if (pl.submerged) {
      ++submerged;
      EXPECT_EQ(l, kTaggedFluid);
    }
    behind += pl.behind_fold;
  }
  EXPECT_EQ(kinds.size(), 3u);
  EXPECT_GE(behind, 2);
  EXPECT_GE(submerged, 2);
}

TEST(Phantom, BehindFoldPolypsSitJustProximalToADeepFold) {
  const auto& p = loaded();
  for (const auto& pl : p.truth.polyps) {
    if (!pl.behind_fold) continue;
    bool found = false;
    for (const auto& f : p.truth.folds) {
      const double ds = pl.arclength_mm - f.arclength_mm;
      const double dth = std::abs(std::remainder(pl.angle_deg - f.angle_deg, 360.0));
      // The fold is on the rectum side of the polyp and at least as tall as the polyp.
      if (ds > 0 && ds < pl.radius_mm + 8 && dth < 20 &&
          f.depth_fraction * 13.0 >= 1.35 * pl.radius_mm)
        found = true;
    }
    EXPECT_TRUE(found) << "polyp " << pl.id;
  }
}

TEST(Phantom, FoldsProtrudeTwentyToThirtyFivePercent) {
  const auto& p = loaded();
  ASSERT_GT(p.truth.folds.size(), 60u);
  for (const auto& f : p.truth.folds) {
    EXPECT_GE(f.depth_fraction, 0.2);
    EXPECT_LE(f.depth_fraction, 0.35);
  }
}

TEST(Phantom, StrandsCrossTheLumen) {
  const auto& p = loaded();
  ASSERT_EQ(p.truth.strands.size(), 4u);
  for (const auto& st : p.truth.strands) {
    SCOPED_TRACE("strand " + std::to_string(st.id));
    EXPECT_GE(st.radius_mm, 1.5);
    EXPECT_LE(st.radius_mm, 2.5);
    EXPECT_NEAR(st.circumference_mm, 2 * std::numbers::pi * st.radius_mm, 1e-9);
    EXPECT_EQ(label_at(p.labels, st.center_lps), kStrand);
    EXPECT_GT(p.ct.sample_lps(st.center_lps), -600.0);
    // Beside the strand, the lumen is air on both sides: the strand is a bridge, not a wall.
    const Vector3d side = st.direction_lps.unitOrthogonal();
    for (double sign : {-1.0, 1.0}) {
      const Vector3d q = st.center_lps + sign * (st.radius_mm + 3.0) * side;
      EXPECT_EQ(label_at(p.labels, q), kColonAir);
    }
    // Both ends are anchored in the wall.
    for (double sign : {-1.0, 1.0}) {
      const Label end =
          label_at(p.labels, st.center_lps + sign * (0.5 * st.length_mm + 1.0) * st.direction_lps);
      EXPECT_TRUE(end == kColonWall || end == kStrand || end == kPolyp) << label_name(end);
    }
  }
}

TEST(Phantom, StrandCountFollowsTheOption) {
  EXPECT_EQ(loaded(1, 0).truth.strands.size(), 0u);
  EXPECT_EQ(loaded(1, 10).truth.strands.size(), 10u);
}

TEST(Phantom, TaggedFluidLiesBelowAHorizontalLevel) {
  const auto& p = loaded();
  ASSERT_GE(p.truth.fluid_pools.size(), 2u);
  EXPECT_GT(p.truth.fluid_volume_mm3, 1000.0);
  const auto& g = p.ct.geometry();
  size_t fluid = 0;
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i) {
        if (p.labels.at(i, j, k) != kTaggedFluid) continue;
        ++fluid;
        const double y = g.index_to_lps(Vector3d(double(i), double(j), double(k))).y();
        double best = 1e9;  // the lowest level of any pool: fluid is posterior to (below) it
        for (const auto& pool : p.truth.fluid_pools) best = std::min(best, pool.level_y_lps);
        EXPECT_GT(y, best);
      }
  EXPECT_NEAR(double(fluid) * g.spacing.prod(), p.truth.fluid_volume_mm3,
              1e-6 * p.truth.fluid_volume_mm3);
  for (const auto& pool : p.truth.fluid_pools) {
    EXPECT_GE(pool.hu, 500.0);
    EXPECT_LE(pool.hu, 900.0);
  }
}

TEST(Phantom, FluidIsBrightInTheCt) {
  const auto& p = loaded();
  const auto& pl = *std::find_if(p.truth.polyps.begin(), p.truth.polyps.end(),
                                 [](auto& x) { return x.submerged; });
  const Vector3d in_fluid = pl.center_lps + pl.normal_lps * (pl.radius_mm + 2.5);
  EXPECT_GT(p.ct.sample_lps(in_fluid), 300.0);
}

TEST(Phantom, ColonAirIsSeparateFromOtherGas) {
  const auto& p = loaded();
  const std::set<Label> reached = flood_through_air(p, p.truth.centerline[300].point_lps).labels;
  EXPECT_TRUE(reached.count(kColonAir));
  for (Label other : {kOutsideAir, kLung, kStomachGas, kSmallBowelGas})
    EXPECT_FALSE(reached.count(other)) << "colon air leaks into " << label_name(other);
  // The distractors exist and are gas.
  ASSERT_GE(p.truth.gas_pockets.size(), 4u);
  for (const auto& g : p.truth.gas_pockets) {
    EXPECT_LT(p.ct.sample_lps(g.center_lps), -800.0) << g.organ;
    EXPECT_TRUE(label_at(p.labels, g.center_lps) == kStomachGas ||
                label_at(p.labels, g.center_lps) == kSmallBowelGas);
  }
  std::set<int16_t> present(p.labels.voxels().begin(), p.labels.voxels().end());
  for (Label l : {kLung, kCorticalBone, kSubcutaneousFat, kMuscle, kLiver, kKidney})
    EXPECT_TRUE(present.count(l)) << label_name(l);
}

TEST(Phantom, ColonIsOneAirSegmentFromRectumToCecum) {
  const auto& p = loaded();
  ASSERT_EQ(p.truth.segments.size(), 1u);
  // Fluid is part of the lumen, so walk through anything below +1000 HU except tissue... use
  // labels: the lumen (air + fluid) must connect rectum to cecum.
  const auto& d = p.labels.dims();
  std::vector<uint8_t> seen(p.labels.voxels().size(), 0);
  std::queue<std::array<int64_t, 3>> queue;
  const auto start = nearest_voxel(p.labels, p.truth.centerline[5].point_lps);
  const auto goal =
      nearest_voxel(p.labels, p.truth.centerline[p.truth.centerline.size() - 6].point_lps);
  queue.push(start);
  bool reached = false;
  while (!queue.empty() && !reached) {
    const auto [i, j, k] = queue.front();
    queue.pop();
    reached = std::array<int64_t, 3>{i, j, k} == goal;
    const int64_t steps[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                 {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
    for (const auto& st : steps) {
      const int64_t a = i + st[0], b = j + st[1], c = k + st[2];
      if (a < 0 || b < 0 || c < 0 || a >= d[0] || b >= d[1] || c >= d[2]) continue;
      const size_t n = p.labels.linear_index(a, b, c);
      const auto l = p.labels.voxels()[n];
      if (seen[n] || (l != kColonAir && l != kTaggedFluid)) continue;
      seen[n] = 1;
      queue.push({a, b, c});
    }
  }
  EXPECT_TRUE(reached);
}

TEST(Phantom, CollapsedSigmoidSplitsTheAirColumn) {
  const auto& p = loaded(1, 4, true);
  ASSERT_EQ(p.truth.segments.size(), 2u);
  EXPECT_GT(p.truth.segments[0].length_mm(), 100.0);
  EXPECT_GT(p.truth.segments[1].length_mm(), 100.0);
  const double gap = 0.5 * (p.truth.segments[0].end_mm + p.truth.segments[1].start_mm);
  const auto& at_gap = p.truth.centerline[size_t(gap)];
  EXPECT_EQ(label_at(p.labels, at_gap.point_lps), kColonWall);
  // Air from the rectum fills its own segment but never reaches the far one.
  const Flood from_rectum = flood_through_air(p, p.truth.centerline[60].point_lps);
  const Vector3d near_point = p.truth.centerline[size_t(p.truth.segments[0].end_mm - 40)].point_lps;
  const Vector3d far_point =
      p.truth.centerline[size_t(p.truth.segments[1].start_mm + 200)].point_lps;
  ASSERT_EQ(label_at(p.labels, far_point), kColonAir);
  auto reached = [&](const Vector3d& q) {
    const auto v = nearest_voxel(p.ct, q);
    return from_rectum.seen[p.ct.linear_index(v[0], v[1], v[2])] != 0;
  };
  EXPECT_TRUE(reached(near_point));
  EXPECT_FALSE(reached(far_point));
  EXPECT_FALSE(from_rectum.labels.count(kOutsideAir));
}

TEST(Phantom, NoiseHasTheRequestedStandardDeviation) {
  const auto& p = loaded();
  // A homogeneous patch of liver far from any boundary.
  std::vector<double> values;
  for (int64_t k = 0; k < p.ct.dims()[2]; ++k)
    for (int64_t j = 0; j < p.ct.dims()[1]; ++j)
      for (int64_t i = 0; i < p.ct.dims()[0]; ++i) {
        bool interior = true;
        for (int64_t dk = -2; dk <= 2 && interior; ++dk)
          for (int64_t dj = -2; dj <= 2 && interior; dj += 2)
            for (int64_t di = -2; di <= 2 && interior; di += 2)
              interior = p.labels.contains(i + di, j + dj, k + dk) &&
                         p.labels.at(i + di, j + dj, k + dk) == kLiver;
        if (interior) values.push_back(p.ct.at(i, j, k));
      }
  ASSERT_GT(values.size(), 1000u);
  double mean = 0, var = 0;
  for (double v : values) mean += v;
  mean /= double(values.size());
  for (double v : values) var += (v - mean) * (v - mean);
  EXPECT_NEAR(mean, tissue_hu(kLiver), 3.0);
  EXPECT_NEAR(std::sqrt(var / double(values.size())), 20.0, 2.0);
}

TEST(Phantom, CtIsClippedToTheCtRange) {
  const auto& p = loaded();
  const auto [lo, hi] = std::minmax_element(p.ct.voxels().begin(), p.ct.voxels().end());
  EXPECT_GE(*lo, -1024);
  EXPECT_LE(*hi, 3071);
}

TEST(Phantom, GenerationIsDeterministicPerSeed) {
  PhantomOptions options;
  options.seed = 1;
  const PhantomTruth again = generate_phantom(options).truth;
  EXPECT_EQ(to_json(again), to_json(loaded(1).truth));
  EXPECT_NE(loaded(2).truth.polyps[0].arclength_mm, loaded(1).truth.polyps[0].arclength_mm);
}

TEST(Phantom, DicomSeriesMatchesTheNifti) {
  const auto& p = loaded();
  const Volume d = read_dicom_series(testing::small_phantom_dir() / "dicom");
  EXPECT_TRUE(d.geometry().approx_equal(p.ct.geometry(), 1e-3));
  EXPECT_TRUE(std::equal(d.voxels().begin(), d.voxels().end(), p.ct.voxels().begin()));
  EXPECT_EQ(d.metadata().modality, "CT");
}

TEST(Phantom, DicomIsUnsignedWithInterceptAndNamesAreNotInSliceOrder) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(testing::small_phantom_dir() / "dicom"))
    files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 230u);
  std::vector<double> z;
  for (const auto& f : files) {
    DcmFileFormat file;
    ASSERT_TRUE(file.loadFile(f.c_str()).good());
    DcmDataset* ds = file.getDataset();
    Float64 position = 0, intercept = 0;
    Uint16 representation = 9;
    ASSERT_TRUE(ds->findAndGetFloat64(DCM_ImagePositionPatient, position, 2).good());
    ASSERT_TRUE(ds->findAndGetFloat64(DCM_RescaleIntercept, intercept).good());
    ASSERT_TRUE(ds->findAndGetUint16(DCM_PixelRepresentation, representation).good());
    EXPECT_EQ(intercept, -1024.0);
    EXPECT_EQ(representation, 0);
    z.push_back(position);
  }
  EXPECT_FALSE(std::is_sorted(z.begin(), z.end()));
  EXPECT_FALSE(std::is_sorted(z.rbegin(), z.rend()));
}

TEST(PhantomOptions, OutOfRangeOptionsAreRejected) {
  PhantomOptions o;
  o.strands = 40;
  EXPECT_THROW((void)generate_phantom(o), InvalidInputError);
  EXPECT_THROW((void)parse_phantom_size("huge"), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::phantom
