// The lumen wall against analytic truth (spheres, a torus) and against the phantom's labels.
#include "core/surface/lumen_surface.hpp"

#include <gtest/gtest.h>

#include <map>
#include <numbers>

#include "core/common/errors.hpp"
#include "core/io/nifti.hpp"
#include "core/phantom/phantom_truth.hpp"
#include "core/surface/isosurface.hpp"
#include "core/surface/manifold_check.hpp"
#include "core/surface/remesh.hpp"
#include "tests/core/surface/analytic_volumes.hpp"
#include "tests/core/surface/phantom_lumen.hpp"
#include "tests/support/phantom_cache.hpp"

namespace colonflat {
namespace {
using Eigen::Vector3d;
using testing::kSphereCenter;
using testing::kSphereRadius;
using testing::position;

double worst_radial_error(const std::vector<Vector3d>& points, const Vector3d& c, double r) {
  double worst = 0;
  for (const Vector3d& p : points) worst = std::max(worst, std::abs((p - c).norm() - r));
  return worst;
}

std::vector<Vector3d> vertices_of(const SurfaceMesh& mesh) {
  std::vector<Vector3d> out;
  for (auto v : mesh.vertices()) out.push_back(position(mesh, v));
  return out;
}

TEST(LumenSurface, RawIsoSurfaceOfASphereIsAtTheIsoLevel) {
  const auto s = testing::sphere_case();
  const SegmentField field(s.ct, s.lumen, 1);
  const TriangleSoup soup = extract_isosurface(field, -500);
  const ManifoldReport r = check_manifold(soup);
  EXPECT_TRUE(r.closed_manifold()) << r.summary();
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(r.non_manifold_vertices, 0u);
  // The level sits iso_offset from the profile's mid-height; both are within 0.1 mm.
  const double r_iso = kSphereRadius + testing::iso_offset(-500);
  EXPECT_LT(worst_radial_error(soup.points, kSphereCenter, kSphereRadius), 0.1);
  EXPECT_LT(worst_radial_error(soup.points, kSphereCenter, r_iso), 0.05);
}

TEST(LumenSurface, SphereWallIsClosedAccurateAndFacesTheAir) {
  const auto s = testing::sphere_case();
  const SurfaceMesh mesh = extract_lumen_surface(s.ct, s.lumen, 1);
  const ManifoldReport r = check_manifold(mesh);
  ASSERT_TRUE(r.closed_manifold()) << r.summary();
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(r.degenerate_faces, 0u);
  const double r_iso = kSphereRadius + testing::iso_offset(-500);
  EXPECT_LT(worst_radial_error(vertices_of(mesh), kSphereCenter, kSphereRadius), 0.2);
  EXPECT_LT(worst_radial_error(vertices_of(mesh), kSphereCenter, r_iso), 0.1);
  EXPECT_NEAR(r.mean_edge_mm, SurfaceOptions{}.target_edge_mm,
              0.15 * SurfaceOptions{}.target_edge_mm);
  for (auto f : mesh.faces()) {  // into the lumen: towards the centre, where the air is
    const Vector3d n = testing::face_normal(mesh, f);
    ASSERT_GT(n.dot(kSphereCenter - testing::centroid(mesh, f)), 0.0) << "face " << f.idx();
    ASSERT_GT(0.5 * n.norm(), 1e-6);
  }
  const double volume = 4.0 / 3.0 * std::numbers::pi * std::pow(kSphereRadius, 3);
  EXPECT_LT(testing::signed_volume(mesh), 0.0);  // inward normals
  EXPECT_NEAR(-testing::signed_volume(mesh), volume, 0.01 * volume);
}

TEST(LumenSurface, MirroredGridKeepsTheNormalsIntoTheLumen) {
  const auto s = testing::sphere_case(/*mirror=*/true);
  ASSERT_LT(s.ct.geometry().direction.determinant(), 0);
  const SurfaceMesh mesh = extract_lumen_surface(s.ct, s.lumen, 1);
  EXPECT_TRUE(check_manifold(mesh).closed_manifold());
  for (auto f : mesh.faces())
    ASSERT_GT(testing::face_normal(mesh, f).dot(kSphereCenter - testing::centroid(mesh, f)), 0.0);
}

TEST(LumenSurface, TorusHasGenusOne) {
  const Vector3d c(-5, 8, 60), axis = Vector3d(1, 1, 2).normalized();
  const auto t = testing::make_case(
      testing::oblique_grid(c, Vector3d(60, 60, 60), testing::kCtSpacing),
      [&](const Vector3d& p) { return testing::torus_distance(p, c, axis, 18, 6); },
      [](const Vector3d&) { return uint8_t{1}; });
  const SurfaceMesh mesh = extract_lumen_surface(t.ct, t.lumen, 1);
  const ManifoldReport r = check_manifold(mesh);
  EXPECT_TRUE(r.closed_manifold()) << r.summary();
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.genus, 1);
  EXPECT_EQ(r.euler_characteristic, 0);
  const double offset = testing::iso_offset(-500);
  for (auto v : mesh.vertices())
    ASSERT_NEAR(testing::torus_distance(position(mesh, v), c, axis, 18, 6), offset, 0.1);
}

TEST(LumenSurface, OnlyTheRequestedSegmentIsExtracted) {
  // Segment 1 and 2 are 3 mm apart, and unlabelled gas lies 2 mm beside segment 2: both are
  // within the field's margin of segment 2 and must still be ignored.
  const Vector3d c1(0, 0, 0), c2(27, 0, 0), gas(27, 16, 0);
  auto distance = [&](const Vector3d& p) {
    return std::min({(p - c1).norm() - 12, (p - c2).norm() - 12, (p - gas).norm() - 2});
  };
  auto label = [&](const Vector3d& p) {
    return uint8_t((p - c1).norm() < 13 ? 1 : (p - c2).norm() < 13 ? 2 : 0);
  };
  const auto s = testing::make_case(
      testing::oblique_grid(Vector3d(14, 4, 0), Vector3d(60, 44, 32), testing::kCtSpacing),
      distance, label);
  const SurfaceMesh mesh = extract_lumen_surface(s.ct, s.lumen, 2);
  const ManifoldReport r = check_manifold(mesh);
  EXPECT_TRUE(r.closed_manifold()) << r.summary();
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.genus, 0);
  EXPECT_LT(worst_radial_error(vertices_of(mesh), c2, 12.0), 0.2);
  const double volume = 4.0 / 3.0 * std::numbers::pi * 12 * 12 * 12;
  EXPECT_NEAR(-testing::signed_volume(mesh), volume, 0.02 * volume);
}

TEST(LumenSurface, SegmentCutByTheVolumeEdgeIsClosedThere) {
  const auto s = testing::make_case(
      testing::oblique_grid(kSphereCenter, Vector3d(40, 40, 30), testing::kCtSpacing),
      [](const Vector3d& p) { return (p - kSphereCenter).norm() - kSphereRadius; },
      [](const Vector3d&) { return uint8_t{1}; });
  const ManifoldReport r = check_manifold(extract_lumen_surface(s.ct, s.lumen, 1));
  EXPECT_TRUE(r.closed_manifold()) << r.summary();
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.genus, 0);
}

TEST(LumenSurface, BadInputIsRejected) {
  const auto s = testing::sphere_case();
  EXPECT_THROW((void)extract_lumen_surface(s.ct, s.lumen, 3), InvalidInputError);  // empty
  EXPECT_THROW((void)extract_lumen_surface(s.ct, s.lumen, 0), InvalidInputError);
  EXPECT_THROW((void)extract_lumen_surface(s.ct, s.lumen, 300), InvalidInputError);
  SurfaceOptions o;
  o.target_edge_mm = 0;
  EXPECT_THROW((void)extract_lumen_surface(s.ct, s.lumen, 1, o), InvalidInputError);
  LabelVolume other = s.lumen;
  other.geometry.origin.x() += 5;
  EXPECT_THROW((void)extract_lumen_surface(s.ct, other, 1), InvalidInputError);
}

TEST(LumenSurface, ReportsProgressOfTheSurfaceStage) {
  const auto s = testing::sphere_case();
  std::vector<double> seen;
  (void)extract_lumen_surface(s.ct, s.lumen, 1, {}, [&](std::string_view stage, double f) {
    EXPECT_EQ(stage, "surface");
    seen.push_back(f);
  });
  ASSERT_GE(seen.size(), 3u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_EQ(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
}

// ---------------------------------------------------------------------------------------------
// The phantom, with the lumen and cleansed CT taken from its truth labels.

struct PhantomCase {
  Volume cleansed;
  LabelVolume lumen;
  phantom::PhantomTruth truth;
};

const PhantomCase& phantom_case(int strands) {
  static std::map<int, PhantomCase> cache;
  if (auto it = cache.find(strands); it != cache.end()) return it->second;
  const auto dir = testing::small_phantom_dir(1, strands);
  auto lumen =
      testing::lumen_from_labels(read_nifti(dir / "ct.nii.gz"), read_nifti(dir / "labels.nii.gz"));
  return cache[strands] = {std::move(lumen.cleansed), std::move(lumen.lumen),
                           phantom::read_truth(dir / "truth.json")};
}

// Distance from `q` to the nearest voxel face between lumen and other labels (the truth wall,
// blocky), searched within one voxel of q's voxel; 2 voxels if none is that close.
double distance_to_label_wall(const PhantomCase& p, const Vector3d& q) {
  const auto& g = p.lumen.geometry;
  const Vector3d x = g.lps_to_index(q);
  const int64_t ci = std::lround(x[0]), cj = std::lround(x[1]), ck = std::lround(x[2]);
  double best = 2 * g.spacing.maxCoeff();
  for (int64_t k = ck - 1; k <= ck + 1; ++k)
    for (int64_t j = cj - 1; j <= cj + 1; ++j)
      for (int64_t i = ci - 1; i <= ci + 1; ++i)
        for (int axis = 0; axis < 3; ++axis) {
          int64_t n[3] = {i, j, k};
          ++n[axis];
          if (!p.lumen.contains(i, j, k) || !p.lumen.contains(n[0], n[1], n[2])) continue;
          if ((p.lumen.at(i, j, k) != 0) == (p.lumen.at(n[0], n[1], n[2]) != 0)) continue;
          // The face: centred half-way, spanning a voxel in the other two axes.
          Vector3d offset = (x - Vector3d(double(i), double(j), double(k))).cwiseProduct(g.spacing);
          offset[axis] -= 0.5 * g.spacing[axis];
          for (int a = 0; a < 3; ++a)
            if (a != axis) offset[a] = std::max(0.0, std::abs(offset[a]) - 0.5 * g.spacing[a]);
          best = std::min(best, offset.norm());
        }
  return best;
}

// |f − level| / |∇f| of the trilinear CT, the gradient by central differences.
double distance_to_level(const Volume& v, const Vector3d& q, double level) {
  const double h = 0.01;
  Vector3d g;
  for (int a = 0; a < 3; ++a) {
    Vector3d e = Vector3d::Zero();
    e[a] = h;
    g[a] = (v.sample_lps(q + e) - v.sample_lps(q - e)) / (2 * h);
  }
  return std::abs(v.sample_lps(q) - level) / g.norm();
}

TEST(LumenSurfacePhantom, StrandFreeWallIsOneGenusZeroSurfaceOnTheTruthWall) {
  const PhantomCase& p = phantom_case(0);
  const SurfaceMesh mesh = extract_lumen_surface(p.cleansed, p.lumen, 1);
  const ManifoldReport r = check_manifold(mesh);
  ASSERT_TRUE(r.closed_manifold()) << r.summary();
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.genus, 0) << r.summary();
  EXPECT_EQ(r.degenerate_faces, 0u);
  double sum = 0, worst_level = 0;
  for (auto v : mesh.vertices()) {
    const Vector3d q = position(mesh, v);
    sum += distance_to_label_wall(p, q);
    worst_level = std::max(worst_level, distance_to_level(p.cleansed, q, -500));
  }
  const double mean = sum / double(mesh.n_vertices());
  const double voxel = std::cbrt(p.lumen.geometry.spacing.prod());
  EXPECT_LT(mean, 0.7 * voxel) << "mean distance to the label wall " << mean << " mm";
  EXPECT_LT(worst_level, 0.1) << "a vertex is off the -500 HU level";
  // Quality for the cotangent weights: no needles, few angles below 15°.
  size_t below15 = 0;
  double smallest = 90;
  for (auto f : mesh.faces()) {
    const double a = min_angle_deg(mesh, f);
    smallest = std::min(smallest, a);
    below15 += a < 15;
  }
  EXPECT_GE(smallest, 5.0);
  EXPECT_LT(double(below15) / double(mesh.n_faces()), 0.01);
  std::printf(
      "[ phantom h0 ] %s; mean distance to labels %.3f mm, worst off-level %.2e mm, "
      "min angle %.1f°, %.3f%% below 15°\n",
      r.summary().c_str(), mean, worst_level, smallest,
      100.0 * double(below15) / double(mesh.n_faces()));
}

TEST(LumenSurfacePhantom, EachStrandAddsOneHandle) {
  const PhantomCase& p = phantom_case(4);
  ASSERT_EQ(p.truth.strands.size(), 4u);
  SurfaceOptions coarse;  // a voxel-sized target keeps this quick; topology does not depend on it
  coarse.target_edge_mm = 1.4;
  const ManifoldReport r = check_manifold(extract_lumen_surface(p.cleansed, p.lumen, 1, coarse));
  EXPECT_TRUE(r.closed_manifold()) << r.summary();
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.genus, int(p.truth.strands.size())) << r.summary();
}

}  // namespace
}  // namespace colonflat
