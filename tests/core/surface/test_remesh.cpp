// Isotropic remeshing: keeps the topology, stays on the surface, reaches the target edge
// length and removes the needles the extraction leaves.
#include "core/surface/remesh.hpp"

#include <gtest/gtest.h>

#include "core/surface/isosurface.hpp"
#include "core/surface/lumen_surface.hpp"
#include "tests/core/surface/analytic_volumes.hpp"

namespace colonflat {
namespace {
using Eigen::Vector3d;
using testing::position;

// The exact sphere, to test the remesher apart from the field.
class SphereOracle final : public SurfaceOracle {
 public:
  SphereOracle(const Vector3d& c, double r) : c_(c), r_(r) {}
  std::optional<Vector3d> project(const Vector3d& p, double max_move) const override {
    const Vector3d q = c_ + r_ * (p - c_).normalized();
    return (q - p).norm() <= max_move ? std::optional<Vector3d>(q) : std::nullopt;
  }
  std::optional<Vector3d> project_along(const Vector3d& p, const Vector3d& /*direction*/,
                                        double max_move) const override {
    return project(p, max_move);
  }
  double distance(const Vector3d& p) const override { return std::abs((p - c_).norm() - r_); }

 private:
  Vector3d c_;
  double r_;
};

struct Quality {
  double min_angle = 90, below15 = 0, min_area = 1e9;
};

Quality quality(const SurfaceMesh& mesh) {
  Quality q;
  size_t below = 0;
  for (auto f : mesh.faces()) {
    const double a = min_angle_deg(mesh, f);
    q.min_angle = std::min(q.min_angle, a);
    below += a < 15;
    q.min_area = std::min(q.min_area, 0.5 * testing::face_normal(mesh, f).norm());
  }
  q.below15 = double(below) / double(mesh.n_faces());
  return q;
}

void expect_good_triangles(const SurfaceMesh& mesh, const RemeshStats& stats) {
  const Quality q = quality(mesh);
  EXPECT_GE(q.min_angle, 5.0);
  EXPECT_LT(q.below15, 0.01);
  EXPECT_GT(q.min_area, 1e-6);
  EXPECT_EQ(stats.needles_left, 0u);
  EXPECT_NEAR(stats.min_angle_deg, q.min_angle, 1e-9);
}

struct Extracted {
  testing::AnalyticCase volume;
  std::unique_ptr<SegmentField> field;
  SurfaceMesh mesh;
};

Extracted extract_raw(testing::AnalyticCase c) {
  Extracted e{std::move(c), nullptr, {}};
  e.field = std::make_unique<SegmentField>(e.volume.ct, e.volume.lumen, 1);
  e.mesh = to_surface_mesh(extract_isosurface(*e.field, -500));
  return e;
}

TEST(Remesh, ExactSphereReachesTheTargetOnTheSurface) {
  Extracted e = extract_raw(testing::sphere_case());
  const double r = testing::kSphereRadius + testing::iso_offset(-500);
  const SphereOracle sphere(testing::kSphereCenter, r);
  for (double target : {0.5, 0.8, 2.0}) {
    SCOPED_TRACE("target " + std::to_string(target));
    SurfaceMesh mesh = e.mesh;
    RemeshOptions o;
    o.target_edge_mm = target;
    const RemeshStats stats = remesh_isotropic(mesh, sphere, o);
    const ManifoldReport m = check_manifold(mesh);
    EXPECT_TRUE(m.closed_manifold()) << m.summary();
    EXPECT_EQ(m.genus, 0);
    EXPECT_EQ(m.components, 1u);
    EXPECT_NEAR(m.mean_edge_mm, target, 0.15 * target);
    for (auto v : mesh.vertices()) ASSERT_LT(sphere.distance(position(mesh, v)), 1e-6);
    for (auto f : mesh.faces())
      ASSERT_LT(sphere.distance(testing::centroid(mesh, f)), o.max_deviation_mm);
    expect_good_triangles(mesh, stats);
  }
}

TEST(Remesh, IsoSurfaceRemeshingKeepsTopologyAndDeviation) {
  Extracted e = extract_raw(testing::sphere_case());
  const ManifoldReport before = check_manifold(e.mesh);
  const RemeshStats stats = remesh_isotropic(e.mesh, IsoProjector(*e.field, -500), {});
  const ManifoldReport after = check_manifold(e.mesh);
  EXPECT_TRUE(after.closed_manifold()) << after.summary();
  EXPECT_EQ(after.genus, before.genus);
  EXPECT_EQ(after.components, before.components);
  EXPECT_LT(stats.max_vertex_deviation_mm, 1e-3);
  // Against the analytic sphere: vertices and face centroids within the allowed deviation.
  const double r = testing::kSphereRadius + testing::iso_offset(-500);
  auto off = [&](const Vector3d& p) { return std::abs((p - testing::kSphereCenter).norm() - r); };
  for (auto v : e.mesh.vertices()) ASSERT_LT(off(position(e.mesh, v)), 0.1);
  for (auto f : e.mesh.faces()) ASSERT_LT(off(testing::centroid(e.mesh, f)), 0.2);
  expect_good_triangles(e.mesh, stats);
}

TEST(Remesh, TorusKeepsItsHandleAtEveryResolution) {
  const Vector3d c(3, -4, 20), axis = Vector3d(2, -1, 1).normalized();
  auto distance = [&](const Vector3d& p) { return testing::torus_distance(p, c, axis, 16, 5); };
  Extracted e = extract_raw(
      testing::make_case(testing::oblique_grid(c, Vector3d(50, 50, 50), testing::kCtSpacing),
                         distance, [](const Vector3d&) { return uint8_t{1}; }));
  ASSERT_EQ(check_manifold(e.mesh).genus, 1);
  const double offset = testing::iso_offset(-500);
  for (double target : {0.4, 1.0, 2.5}) {
    SCOPED_TRACE("target " + std::to_string(target));
    SurfaceMesh mesh = e.mesh;
    RemeshOptions o;
    o.target_edge_mm = target;
    const RemeshStats stats = remesh_isotropic(mesh, IsoProjector(*e.field, -500), o);
    const ManifoldReport m = check_manifold(mesh);
    EXPECT_TRUE(m.closed_manifold()) << m.summary();
    EXPECT_EQ(m.genus, 1);
    EXPECT_EQ(m.components, 1u);
    // The remesher holds faces to the sampled field's iso-surface, which itself lies within
    // 0.05 mm of the analytic one (see the sphere).
    for (auto f : mesh.faces())
      ASSERT_LT(std::abs(distance(testing::centroid(mesh, f)) - offset), o.max_deviation_mm + 0.05);
    expect_good_triangles(mesh, stats);
  }
}

TEST(Remesh, RemovesTheSliversOfSamplesOnTheLevel) {
  // Every voxel of the wall's ramp reads exactly −500 HU: the level (nudged by 1/32 HU) passes
  // a hair from each of them, and the raw surface is full of zero-area and needle triangles.
  const Vector3d c = testing::kSphereCenter;
  testing::AnalyticCase s = testing::make_case(
      testing::oblique_grid(c, Vector3d::Constant(40), testing::kCtSpacing),
      [&](const Vector3d& p) { return (p - c).norm() - 14; },
      [](const Vector3d&) { return uint8_t{1}; });
  for (int16_t& v : s.ct.voxels())
    if (v > -700 && v < -300) v = -500;
  Extracted e = extract_raw(std::move(s));
  const ManifoldReport raw = check_manifold(e.mesh);
  ASSERT_TRUE(raw.closed_manifold());
  ASSERT_GT(raw.degenerate_faces, 100u) << "the test needs slivers to remove";
  const RemeshStats stats = remesh_isotropic(e.mesh, IsoProjector(*e.field, -500), {});
  const ManifoldReport m = check_manifold(e.mesh);
  EXPECT_TRUE(m.closed_manifold()) << m.summary();
  EXPECT_EQ(m.genus, 0);
  EXPECT_EQ(m.degenerate_faces, 0u);
  expect_good_triangles(e.mesh, stats);
}

}  // namespace
}  // namespace colonflat
