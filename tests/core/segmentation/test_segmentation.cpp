// The segmentation against the phantom's ground truth: the lumen, electronic cleansing at the
// air–fluid levels, the choice of the colon among all gas, and the errors on bad input.
#include "core/segmentation/segmentation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <tuple>

#include "core/common/errors.hpp"
#include "core/io/nifti.hpp"
#include "core/phantom/anatomy.hpp"
#include "tests/support/phantom_cache.hpp"

namespace colonflat {
namespace {
using Eigen::Vector3d;
using phantom::Label;

struct Case {
  Volume ct, labels;
  phantom::PhantomTruth truth;
  ColonSegmentation seg;
};

// Each phantom variant is read and segmented once for the whole test binary.
const Case& phantom_case(uint32_t seed = 1, int strands = 4, bool collapsed = false) {
  static std::map<std::tuple<uint32_t, int, bool>, Case> cache;
  const auto key = std::make_tuple(seed, strands, collapsed);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const auto dir = testing::small_phantom_dir(seed, strands, collapsed);
  Case c{read_nifti(dir / "ct.nii.gz"),
         read_nifti(dir / "labels.nii.gz"),
         phantom::read_truth(dir / "truth.json"),
         {}};
  c.seg = segment_colon(c.ct);
  return cache[key] = std::move(c);
}

std::array<int64_t, 3> nearest_voxel(const VolumeGeometry& g, const Vector3d& lps) {
  const Vector3d ijk = g.lps_to_index(lps);
  return {std::lround(ijk.x()), std::lround(ijk.y()), std::lround(ijk.z())};
}

uint8_t lumen_at(const ColonSegmentation& seg, const Vector3d& lps) {
  const auto v = nearest_voxel(seg.lumen.geometry, lps);
  return seg.lumen.contains(v[0], v[1], v[2]) ? seg.lumen.at(v[0], v[1], v[2]) : 0;
}

bool is_true_lumen(int16_t label) {
  return label == phantom::kColonAir || label == phantom::kTaggedFluid;
}

// True if all eight voxels that trilinear sampling at `lps` reads are true lumen.
bool deep_in_lumen(const Volume& labels, const Vector3d& lps) {
  const Vector3d ijk = labels.geometry().lps_to_index(lps);
  for (int corner = 0; corner < 8; ++corner) {
    std::array<int64_t, 3> v;
    for (int a = 0; a < 3; ++a) v[a] = int64_t(std::floor(ijk[a])) + ((corner >> a) & 1);
    if (!labels.contains(v[0], v[1], v[2]) || !is_true_lumen(labels.at(v[0], v[1], v[2])))
      return false;
  }
  return true;
}

// Runs `fn` and checks that it throws InvalidInputError whose message contains `needle`.
template <class Fn>
void expect_invalid(Fn&& fn, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "no InvalidInputError; expected one mentioning '" << needle << "'";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

// A tissue block (40 HU with noise) with the phantom's small grid, for synthetic bad inputs.
Volume noisy_tissue(int64_t n = 96) {
  VolumeGeometry g;
  g.dims = {n, n, n};
  g.spacing = {1.4, 1.4, 2.0};
  Volume v(g, int16_t{40});
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 20);
  for (int16_t& h : v.voxels()) h = clamp_to_int16(40 + noise(rng));
  return v;
}

// A sub-block of `ct` starting at voxel `lo` with `dims` voxels, placed where it was.
Volume crop(const Volume& ct, const std::array<int64_t, 3>& lo,
            const std::array<int64_t, 3>& dims) {
  VolumeGeometry g = ct.geometry();
  g.origin = g.index_to_lps(Vector3d(double(lo[0]), double(lo[1]), double(lo[2])));
  g.dims = dims;
  Volume out(g);
  for (int64_t k = 0; k < dims[2]; ++k)
    for (int64_t j = 0; j < dims[1]; ++j)
      for (int64_t i = 0; i < dims[0]; ++i)
        out.at(i, j, k) = ct.at(i + lo[0], j + lo[1], k + lo[2]);
  return out;
}

// Separable Gaussian blur of `v` (sigma in voxels, the same along every axis), as a CT's
// point-spread function would blur it.
void blur(Volume& v, double sigma) {
  const int radius = int(std::ceil(3 * sigma));
  std::vector<double> w(size_t(2 * radius + 1));
  double sum = 0;
  for (int t = -radius; t <= radius; ++t)
    sum += w[size_t(t + radius)] = std::exp(-0.5 * t * t / (sigma * sigma));
  for (double& x : w) x /= sum;
  const auto& d = v.dims();
  std::vector<double> f(v.voxels().begin(), v.voxels().end()), g(f.size());
  const int64_t stride[3] = {1, d[0], d[0] * d[1]};
  for (int a = 0; a < 3; ++a) {
    for (int64_t k = 0; k < d[2]; ++k)
      for (int64_t j = 0; j < d[1]; ++j)
        for (int64_t i = 0; i < d[0]; ++i) {
          const int64_t c[3] = {i, j, k}, n = v.linear_index(i, j, k);
          double acc = 0;
          for (int t = -radius; t <= radius; ++t) {
            const int64_t q = std::clamp<int64_t>(c[a] + t, 0, d[a] - 1);
            acc += w[size_t(t + radius)] * f[size_t(n + (q - c[a]) * stride[a])];
          }
          g[size_t(n)] = acc;
        }
    std::swap(f, g);
  }
  for (size_t n = 0; n < f.size(); ++n) v.voxels()[n] = clamp_to_int16(f[n]);
}

// A straight colon along k in soft tissue: radius 12 mm, 1 mm voxels, fluid of 700 HU filling
// it below a level `level` mm under its axis (gravity along +j), blurred wider than a voxel.
struct Tube {
  static constexpr double kRadius = 12, kCentre = 40;
  Volume ct;
  explicit Tube(double level) : ct(geometry(), int16_t{40}) {
    // 8x8 samples per voxel across the tube, so that the level and the wall fall anywhere.
    for (int64_t j = 0; j < 80; ++j)
      for (int64_t i = 0; i < 80; ++i) {
        double hu = 0;
        for (int s = 0; s < 64; ++s) {
          const double x = double(i) + (s % 8 + 0.5) / 8 - 0.5 - kCentre,
                       y = double(j) + (s / 8 + 0.5) / 8 - 0.5 - kCentre;
          hu += std::hypot(x, y) >= kRadius ? 40 : y > level ? 700 : -1000;
        }
        for (int64_t k = 10; k < 150; ++k) ct.at(i, j, k) = clamp_to_int16(hu / 64);
      }
    blur(ct, 1.2);
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0, 15);
    for (int16_t& h : ct.voxels()) h = clamp_to_int16(h + noise(rng));
  }
  static VolumeGeometry geometry() {
    VolumeGeometry g;
    g.dims = {80, 80, 160};
    return g;
  }
};

// Distance from the tube's axis (mm, at slice k) where the HU along `dir` first reaches -500.
double wall_radius(const Volume& v, int64_t k, const Vector3d& dir) {
  for (double r = 0; r < 20; r += 0.05) {
    const Vector3d p = Vector3d(Tube::kCentre, Tube::kCentre, double(k)) + r * dir;
    if (v.sample_index(p) >= -500) return r;
  }
  return 20;
}

class BlurredLevel : public ::testing::TestWithParam<double> {};

TEST_P(BlurredLevel, LeavesNoMembraneAndKeepsTheWall) {
  // Where the level falls between voxel centres decides which voxels blur into tissue-like HU.
  const Tube tube(GetParam());
  const ColonSegmentation seg = segment_colon(tube.ct);
  ASSERT_EQ(seg.segments.size(), 1u);
  // Across the level, a vertical line through the axis stays air in the cleansed volume.
  for (int64_t k = 30; k < 130; k += 10)
    for (double dy = -8; dy <= 9; dy += 0.25) {
      const Vector3d p(Tube::kCentre, Tube::kCentre + dy, double(k));
      ASSERT_LT(seg.cleansed.sample_index(p), -500.0) << "k " << k << " dy " << dy;
      ASSERT_NE(seg.lumen.at(40, std::lround(p.y()), k), 0);
    }
  // The wall sits at its radius above the fluid, under it and sideways through it: the
  // fluid–wall partial volume is unmixed to the air–wall profile, neither eroded nor thickened.
  // Where the level meets the wall (30° below the axis) three materials share the blur and
  // the wall may read up to 0.8 mm thicker; elsewhere it is within 0.6 mm.
  const Vector3d meniscus(1, 0.6, 0), below(1, 1, 0);
  for (int64_t k = 30; k < 130; k += 10) {
    for (const Vector3d& dir :
         {Vector3d(0, -1, 0), Vector3d(0, 1, 0), Vector3d(1, 0, 0), Vector3d(-1, 0, 0),
          below.normalized(), Vector3d(-below.x(), below.y(), 0).normalized()})
      EXPECT_NEAR(wall_radius(seg.cleansed, k, dir), Tube::kRadius, 0.6)
          << "k " << k << " direction " << dir.transpose();
    for (const Vector3d& dir :
         {meniscus.normalized(), Vector3d(-meniscus.x(), meniscus.y(), 0).normalized()})
      EXPECT_NEAR(wall_radius(seg.cleansed, k, dir), Tube::kRadius, 0.8)
          << "k " << k << " direction " << dir.transpose();
  }
  // The lumen is the tube: air and fluid alike.
  const double volume = std::numbers::pi * Tube::kRadius * Tube::kRadius * 140;
  EXPECT_NEAR(seg.segments[0].volume_mm3 / volume, 1.0, 0.04);
}

INSTANTIATE_TEST_SUITE_P(Segmentation, BlurredLevel, ::testing::Values(4.0, 4.25, 4.5, 4.75));

TEST(Segmentation, LumenMatchesTheTruthVolumeAndLabels) {
  const Case& c = phantom_case();
  size_t truth = 0, found = 0, both = 0;
  for (size_t n = 0; n < c.seg.lumen.labels.size(); ++n) {
    const bool t = is_true_lumen(c.labels.voxels()[n]), s = c.seg.lumen.labels[n] != 0;
    truth += t, found += s, both += t && s;
  }
  const double voxel_mm3 = c.ct.geometry().spacing.prod();
  const double volume = double(found) * voxel_mm3;
  EXPECT_NEAR(double(truth) * voxel_mm3, c.truth.lumen_volume_mm3, 1e-3 * c.truth.lumen_volume_mm3);
  EXPECT_NEAR(volume / c.truth.lumen_volume_mm3, 1.0, 0.05) << volume;
  const double dice = 2.0 * double(both) / double(truth + found);
  EXPECT_GE(dice, 0.9);
  RecordProperty("dice", std::to_string(dice));
  std::printf("lumen %.0f mm3 (truth %.0f), Dice %.5f, %zu/%zu/%zu voxels truth/found/both\n",
              volume, c.truth.lumen_volume_mm3, dice, truth, found, both);
}

TEST(Segmentation, OneFlattenedSegmentForTheWholeColon) {
  const Case& c = phantom_case();
  ASSERT_EQ(c.seg.segments.size(), 1u);
  const LumenSegment& s = c.seg.segments[0];
  EXPECT_EQ(s.id, 1);
  EXPECT_TRUE(s.flatten);
  EXPECT_GT(s.length_mm, 0.6 * c.truth.colon_length_mm);
  EXPECT_LT(s.length_mm, 1.1 * c.truth.colon_length_mm);
  EXPECT_NEAR(s.volume_mm3, double(s.voxels) * c.ct.geometry().spacing.prod(), 1e-6);
  EXPECT_TRUE(c.seg.cleansed.geometry().approx_equal(c.ct.geometry()));
  EXPECT_TRUE(c.seg.lumen.geometry.approx_equal(c.ct.geometry()));
  // Along the truth centerline the lumen is segment 1 (strands may cross it here and there).
  size_t inside = 0;
  for (const auto& p : c.truth.centerline) inside += lumen_at(c.seg, p.point_lps) == 1;
  EXPECT_GT(double(inside) / double(c.truth.centerline.size()), 0.97);
}

TEST(Segmentation, EveryTaggedFluidVoxelIsLumenAndCleansedToAir) {
  const Case& c = phantom_case();
  size_t fluid = 0, outside = 0, bright = 0;
  for (size_t n = 0; n < c.seg.lumen.labels.size(); ++n) {
    if (c.labels.voxels()[n] != phantom::kTaggedFluid) continue;
    ++fluid;
    outside += c.seg.lumen.labels[n] == 0;
    bright += c.seg.cleansed.voxels()[n] >= -500;
  }
  ASSERT_GT(fluid, 1000u);
  EXPECT_EQ(outside, 0u) << "of " << fluid;
  EXPECT_EQ(bright, 0u) << "of " << fluid;
}

TEST(Segmentation, NoMembraneAcrossTheFluidLevel) {
  const Case& c = phantom_case();
  ASSERT_EQ(c.truth.fluid_pools.size(), 3u);
  for (const auto& pool : c.truth.fluid_pools) {
    SCOPED_TRACE("pool at " + std::to_string(pool.start_mm) + " mm");
    int lines = 0;
    for (const auto& cp : c.truth.centerline) {
      if (cp.arclength_mm < pool.start_mm + 5 || cp.arclength_mm > pool.end_mm - 5) continue;
      // A vertical line through the level, 4 mm either side, clear of the wall.
      std::vector<Vector3d> line;
      bool clear = true;
      for (double dy = -4.0; dy <= 4.0; dy += 0.25) {
        const Vector3d p(cp.point_lps.x(), pool.level_y_lps + dy, cp.point_lps.z());
        clear = clear && deep_in_lumen(c.labels, p);
        line.push_back(p);
      }
      if (!clear) continue;
      ++lines;
      for (const Vector3d& p : line) {
        ASSERT_LT(c.seg.cleansed.sample_lps(p), -500.0) << "y - level " << p.y() - pool.level_y_lps;
        ASSERT_NE(lumen_at(c.seg, p), 0);
      }
    }
    EXPECT_GE(lines, 10);
  }
}

TEST(Segmentation, SubmergedPolypsStayTissue) {
  const Case& c = phantom_case();
  int submerged = 0;
  for (const auto& p : c.truth.polyps) {
    if (!p.submerged) continue;
    SCOPED_TRACE("polyp " + std::to_string(p.id));
    ++submerged;
    EXPECT_EQ(lumen_at(c.seg, p.center_lps), 0);
    EXPECT_GT(c.seg.cleansed.sample_lps(p.center_lps), -300.0);
    // Above its top, in the fluid, is lumen cleansed to air.
    const Vector3d above = p.center_lps + p.normal_lps * (p.radius_mm + 2.5);
    EXPECT_NE(lumen_at(c.seg, above), 0);
    EXPECT_LT(c.seg.cleansed.sample_lps(above), -500.0);
  }
  EXPECT_EQ(submerged, 2);
}

TEST(Segmentation, OtherGasIsNotLumen) {
  const Case& c = phantom_case();
  std::map<int16_t, size_t> wrong;
  for (size_t n = 0; n < c.seg.lumen.labels.size(); ++n) {
    const int16_t l = c.labels.voxels()[n];
    if (c.seg.lumen.labels[n] && (l == phantom::kLung || l == phantom::kStomachGas ||
                                  l == phantom::kSmallBowelGas || l == phantom::kOutsideAir))
      ++wrong[l];
  }
  for (const auto& [l, n] : wrong) ADD_FAILURE() << n << " voxels of " << label_name(Label(l));
  ASSERT_GE(c.truth.gas_pockets.size(), 5u);
  for (const auto& g : c.truth.gas_pockets) EXPECT_EQ(lumen_at(c.seg, g.center_lps), 0) << g.organ;
  // The cleansed volume differs from the CT only around the colon's fluid.
  size_t changed = 0;
  for (size_t n = 0; n < c.ct.voxels().size(); ++n)
    changed += c.ct.voxels()[n] != c.seg.cleansed.voxels()[n];
  EXPECT_LT(double(changed) * c.ct.geometry().spacing.prod(), 3.0 * c.truth.fluid_volume_mm3);
}

TEST(Segmentation, CollapsedColonGivesTwoSegmentsRectumFirst) {
  const Case& c = phantom_case(1, 4, true);
  ASSERT_EQ(c.seg.segments.size(), 2u);
  ASSERT_EQ(c.truth.segments.size(), 2u);
  for (const LumenSegment& s : c.seg.segments) {
    EXPECT_TRUE(s.flatten) << s.id;
    EXPECT_GT(s.voxels, 1000u);
  }
  // Segment 1 holds the rectum, segment 2 the cecum, each with about its true length.
  auto point_at = [&](double s) { return c.truth.centerline[size_t(std::lround(s))].point_lps; };
  EXPECT_EQ(lumen_at(c.seg, point_at(30)), 1);
  EXPECT_EQ(lumen_at(c.seg, point_at(c.truth.colon_length_mm - 30)), 2);
  for (size_t s = 0; s < 2; ++s)
    EXPECT_NEAR(c.seg.segments[s].length_mm, c.truth.segments[s].length_mm(),
                0.35 * c.truth.segments[s].length_mm())
        << s;
  EXPECT_EQ(phantom_case().seg.segments.size(), 1u);
}

TEST(Segmentation, SeedSelectsTheGasItLiesIn) {
  const Case& c = phantom_case();
  // In the colon: the same colon as without a seed.
  SegmentationOptions in_colon;
  in_colon.seed_lps = c.truth.centerline[c.truth.centerline.size() / 2].point_lps;
  const ColonSegmentation colon = segment_colon(c.ct, in_colon);
  ASSERT_EQ(colon.segments.size(), 1u);
  EXPECT_EQ(colon.segments[0].voxels, c.seg.segments[0].voxels);
  // In a small-bowel gas pocket: that pocket, as asked, with a warning and no flattening.
  const auto pocket = std::find_if(c.truth.gas_pockets.begin(), c.truth.gas_pockets.end(),
                                   [](const auto& g) { return g.organ == "small_bowel"; });
  ASSERT_NE(pocket, c.truth.gas_pockets.end());
  SegmentationOptions in_bowel;
  in_bowel.seed_lps = pocket->center_lps;
  const ColonSegmentation bowel = segment_colon(c.ct, in_bowel);
  ASSERT_EQ(bowel.segments.size(), 1u);
  EXPECT_FALSE(bowel.segments[0].flatten);
  EXPECT_EQ(lumen_at(bowel, pocket->center_lps), 1);
  EXPECT_EQ(lumen_at(bowel, in_colon.seed_lps.value()), 0);
  const double r = pocket->radius_mm;
  EXPECT_NEAR(bowel.segments[0].volume_mm3, 4.0 / 3.0 * std::numbers::pi * r * r * r,
              0.25 * r * r * r * 4);
  ASSERT_FALSE(bowel.warnings.empty());
  EXPECT_NE(bowel.warnings.front().find("not colon-like"), std::string::npos);
}

TEST(Segmentation, SeedOutsideGasIsAnError) {
  const Case& c = phantom_case();
  SegmentationOptions o;
  o.seed_lps = c.truth.polyps.front().center_lps;  // tissue
  expect_invalid([&] { segment_colon(c.ct, o); }, "is not in gas");
  o.seed_lps = Vector3d(0, 99.4, -290);  // a vertebral body: dense, but not fluid under gas
  expect_invalid([&] { segment_colon(c.ct, o); }, "is not in gas");
  o.seed_lps = c.ct.geometry().index_to_lps(Vector3d(2, 2, 100));  // air outside the body
  expect_invalid([&] { segment_colon(c.ct, o); }, "outside the body");
  o.seed_lps = Vector3d(0, 0, 1000);
  expect_invalid([&] { segment_colon(c.ct, o); }, "outside the volume");
}

TEST(Segmentation, PronePatientFluidLevelsFaceTheOtherWay) {
  // Mirror the CT front to back: the fluid now lies at small j, the air above it at large j.
  const Case& c = phantom_case();
  Volume mirrored(c.ct.geometry());
  const auto& d = c.ct.dims();
  for (int64_t k = 0; k < d[2]; ++k)
    for (int64_t j = 0; j < d[1]; ++j)
      for (int64_t i = 0; i < d[0]; ++i) mirrored.at(i, d[1] - 1 - j, k) = c.ct.at(i, j, k);
  const ColonSegmentation seg = segment_colon(mirrored);
  ASSERT_EQ(seg.segments.size(), 1u);
  EXPECT_NEAR(seg.segments[0].volume_mm3 / c.truth.lumen_volume_mm3, 1.0, 0.05);
  size_t fluid = 0, bright = 0;
  for (int64_t k = 0; k < d[2]; ++k)
    for (int64_t j = 0; j < d[1]; ++j)
      for (int64_t i = 0; i < d[0]; ++i) {
        if (c.labels.at(i, j, k) != phantom::kTaggedFluid) continue;
        ++fluid;
        bright += seg.cleansed.at(i, d[1] - 1 - j, k) >= -500;
      }
  EXPECT_EQ(bright, 0u) << "of " << fluid;
}

TEST(Segmentation, SegmentsTheProneScansToTheirTruth) {
  // The prone phantom's pools lie anteriorly, under levels the other way up; seed 3's holds
  // fluid above its level's rows (a pocket in a loop), which once read past the level
  // profile's rows (a heap overflow that ASan catches).
  for (uint32_t seed : {1u, 2u, 3u}) {
    const auto dir = testing::small_phantom_dir(seed, 4, false, phantom::PatientPosition::kProne);
    const phantom::PhantomTruth truth = phantom::read_truth(dir / "truth.json");
    const ColonSegmentation seg = segment_colon(read_nifti(dir / "ct.nii.gz"));
    ASSERT_EQ(seg.segments.size(), 1u) << "seed " << seed;
    EXPECT_NEAR(seg.segments[0].volume_mm3 / truth.lumen_volume_mm3, 1.0, 0.05) << "seed " << seed;
  }
}

TEST(Segmentation, ReportsProgress) {
  const Case& c = phantom_case();
  std::vector<double> seen;
  const ColonSegmentation seg = segment_colon(c.ct, {}, [&](std::string_view stage, double f) {
    EXPECT_EQ(stage, "segmentation");
    seen.push_back(f);
  });
  ASSERT_GE(seen.size(), 3u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_EQ(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
  EXPECT_EQ(seg.lumen.labels, c.seg.lumen.labels);  // deterministic
  EXPECT_EQ(seg.cleansed.voxels().size(), c.seg.cleansed.voxels().size());
}

TEST(Segmentation, RejectsVolumesWithoutAColon) {
  expect_invalid([] { segment_colon(Volume()); }, "empty");
  VolumeGeometry g;
  g.dims = {64, 64, 64};
  expect_invalid([&] { segment_colon(Volume(g, int16_t{40})); }, "constant");
  expect_invalid([] { segment_colon(noisy_tissue()); },
                 "no colon-like gas component found: 0 gas components");
  Volume air = noisy_tissue();
  for (size_t n = 0; n < air.voxels().size() * 97 / 100; ++n) air.voxels()[n] = -1000;
  expect_invalid([&] { segment_colon(air); }, "all air");
  // Small bubbles of gas in tissue: gas, but nothing long enough to be a colon.
  Volume bubbles = noisy_tissue();
  for (const Vector3d& centre : {Vector3d(30, 30, 30), Vector3d(60, 40, 50), Vector3d(40, 70, 70)})
    for (int64_t k = 0; k < 96; ++k)
      for (int64_t j = 0; j < 96; ++j)
        for (int64_t i = 0; i < 96; ++i) {
          const Vector3d mm = Vector3d(double(i - centre.x()) * 1.4, double(j - centre.y()) * 1.4,
                                       double(k - centre.z()) * 2.0);
          if (mm.norm() < 9.0) bubbles.at(i, j, k) = -1000;
        }
  expect_invalid([&] { segment_colon(bubbles); },
                 "no colon-like gas component found: 3 gas components, largest");
  SegmentationOptions swapped;
  swapped.air_threshold_hu = 300;
  expect_invalid([&] { segment_colon(bubbles, swapped); }, "below the tagging threshold");
}

TEST(Segmentation, ColonCutByTheVolumeEdgeIsAnError) {
  const Case& c = phantom_case();
  const auto& d = c.ct.dims();
  // Drop the slices below 40 mm up the rectum: the grid's bottom face cuts the colon.
  const auto cut = nearest_voxel(c.ct.geometry(), c.truth.centerline[40].point_lps);
  const Volume cropped = crop(c.ct, {0, 0, cut[2]}, {d[0], d[1], d[2] - cut[2]});
  expect_invalid([&] { segment_colon(cropped); }, "touches the volume edge at slice 0");
  // A field of view too narrow on the patient's right: its side face cuts the ascending colon.
  const auto side = nearest_voxel(c.ct.geometry(), Vector3d(-115, 0, 0));
  const Volume narrow = crop(c.ct, {side[0], 0, 0}, {d[0] - side[0], d[1], d[2]});
  expect_invalid([&] { segment_colon(narrow); }, "touches the volume edge at slice");
}

}  // namespace
}  // namespace colonflat
