// flat_ruler on procedural tubes whose true scale and arc length are known.
#include "core/study/flat_ruler.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/common/errors.hpp"

namespace colonflat {
namespace {

// A cylinder of radius r and length l (rings along z), flattened isometrically (u along the
// ring's chords, so each 3D face and its image are congruent) and then scaled by `flat_scale`;
// every vertex's camera sits at s = z + s_offset.
render::FlatMesh cylinder(double r, double l, int around, int rings, double flat_scale,
                          double s_offset) {
  render::FlatMesh m;
  const int n = (around + 1) * (rings + 1);
  m.positions.resize(n, 3);
  m.uv.resize(n, 2);
  m.camera_s.resize(n);
  const double chord = 2 * r * std::sin(M_PI / around);
  for (int k = 0; k <= rings; ++k)
    for (int j = 0; j <= around; ++j) {
      const int i = k * (around + 1) + j;
      const double theta = 2 * M_PI * j / around, z = l * k / rings;
      m.positions.row(i) << float(r * std::cos(theta)), float(r * std::sin(theta)), float(z);
      m.uv.row(i) << float(flat_scale * chord * j), float(flat_scale * z);
      m.camera_s[i] = float(z + s_offset);
    }
  m.faces.resize(2 * around * rings, 3);
  int f = 0;
  for (int k = 0; k < rings; ++k)
    for (int j = 0; j < around; ++j) {
      const int a = k * (around + 1) + j, b = a + 1, c = a + around + 1, d = c + 1;
      m.faces.row(f++) << a, b, d;
      m.faces.row(f++) << a, d, c;
    }
  m.width_mm = flat_scale * chord * around;
  m.height_mm = flat_scale * l;
  return m;
}

TEST(FlatRuler, AnIsometricCylinderHasScaleOneAndArcLengthAlongV) {
  const auto bands = flat_ruler(cylinder(10, 100, 32, 50, 1.0, 5.0), 10);
  ASSERT_EQ(bands.size(), 10u);
  for (size_t i = 0; i < bands.size(); ++i) {
    EXPECT_NEAR(bands[i].v0_mm, 10.0 * double(i), 1e-9);
    EXPECT_NEAR(bands[i].v1_mm, 10.0 * double(i + 1), 1e-9);
    EXPECT_NEAR(bands[i].wall_mm_per_flat_mm, 1.0, 1e-5);
    EXPECT_NEAR(bands[i].arclength_mm, 10.0 * double(i) + 5.0 + 5.0, 1e-3);  // band centre + 5
  }
}

TEST(FlatRuler, AShrunkMapReportsItsMagnification) {
  // The rectangle at 0.4 of the wall's size: each flat mm is 2.5 mm of wall.
  for (const auto& b : flat_ruler(cylinder(10, 100, 32, 50, 0.4, 0.0), 7))
    EXPECT_NEAR(b.wall_mm_per_flat_mm, 2.5, 1e-4);
}

TEST(FlatRuler, BandsNoFaceReachesAreInterpolatedAndArcLengthNeverDecreases) {
  const auto bands = flat_ruler(cylinder(10, 100, 16, 5, 1.0, 0.0), 40);  // 8 bands per ring
  for (size_t i = 1; i < bands.size(); ++i) {
    EXPECT_GE(bands[i].arclength_mm, bands[i - 1].arclength_mm);
    EXPECT_NEAR(bands[i].wall_mm_per_flat_mm, 1.0, 1e-4);
  }
  // Rings 20 mm long: their two triangles' centroids lie at 1/3 and 2/3 of the ring, and the
  // bands before the first centroid take its value.
  EXPECT_NEAR(bands.front().arclength_mm, 20.0 / 3, 1e-3);
  EXPECT_NEAR(bands[21].arclength_mm, 60.0 - 20.0 / 3, 1e-3);  // filled: v ∈ [52.5, 55)
  EXPECT_NEAR(bands[20].arclength_mm, 40.0 + 20.0 / 3 + 2 * (20.0 / 9), 1e-3);  // between
  EXPECT_NEAR(bands.back().arclength_mm, 100.0 - 20.0 / 3, 1e-3);
}

TEST(FlatRuler, RefusesBadBandCountsAndMeshes) {
  const auto m = cylinder(10, 100, 8, 4, 1.0, 0.0);
  EXPECT_THROW(flat_ruler(m, 0), InvalidInputError);
  EXPECT_THROW(flat_ruler(m, 100001), InvalidInputError);
  auto bad = m;
  bad.camera_s.resize(3);
  EXPECT_THROW(flat_ruler(bad, 4), InvalidInputError);
  bad = m;
  bad.faces(0, 0) = 10000;
  EXPECT_THROW(flat_ruler(bad, 4), InvalidInputError);
  bad = m;
  bad.faces.resize(0, 3);
  EXPECT_THROW(flat_ruler(bad, 4), InvalidInputError);
}

}  // namespace
}  // namespace colonflat
