// core/render/flat_surface_image: the flat mesh's wall points resampled on a grid, on the
// procedural cylinder (its flat mesh is exact: u = R·θ, v = z) and on a mesh with a hole.
#include "core/render/flat_surface_image.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/render/scene_index.hpp"
#include "tests/core/render/render_test_support.hpp"

namespace colonflat::testing {
namespace {

using render::detail::FlatSurfaceImage;
using render::detail::UvGrid;

// The mesh's own interpolation at (u, v), as the rasteriser would give it.
Eigen::Vector4d mesh_point(const render::FlatMesh& m, const UvGrid& grid, double u, double v) {
  uint32_t f = 0;
  Eigen::Vector3d w;
  EXPECT_TRUE(grid.locate(m, u, v, f, w));
  Eigen::Vector4d out = Eigen::Vector4d::Zero();
  for (int c = 0; c < 3; ++c) {
    const int i = m.faces(f, c);
    out.head<3>() += w[c] * m.positions.row(i).cast<double>().transpose();
    out[3] += w[c] * m.camera_s[i];
  }
  return out;
}

TEST(FlatSurfaceImage, GridIsFinerThanAQuarterMillimetreAndCoversTheCylinder) {
  const render::FlatMesh mesh = make_cylinder_mesh({});
  const UvGrid grid(mesh);
  const FlatSurfaceImage im = render::detail::make_flat_surface_image(mesh, grid);
  EXPECT_LE(im.spacing_mm(), render::detail::kFlatSurfaceSpacingMm + 1e-9);
  EXPECT_EQ(im.p_s.size(), size_t(im.nu) * im.nv);
  for (const float c : im.covered) ASSERT_EQ(c, 1.0f);
}

// Bilinear interpolation between nodes 0.25 mm apart of a mesh whose facets are ~1 mm: the
// sample equals the mesh's own point to within a few micrometres (the kinks between facets), and
// lies on the cylinder of radius R to within the facets' own chord sag.
TEST(FlatSurfaceImage, SamplesAreTheMeshsPointsOnTheCylinder) {
  const CylinderSpec spec;
  const render::FlatMesh mesh = make_cylinder_mesh(spec);
  const UvGrid grid(mesh);
  const FlatSurfaceImage im = render::detail::make_flat_surface_image(mesh, grid);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, mesh.width_mm), v(0.0, mesh.height_mm);
  const double sag = spec.radius_mm * (1 - std::cos(kPi / spec.mesh_columns));
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const double a = u(rng), b = v(rng);
    Eigen::Vector3f p;
    float s = 0;
    ASSERT_TRUE(render::detail::sample_flat_surface(im, a, b, p, s));
    const Eigen::Vector4d exact = mesh_point(mesh, grid, a, b);
    worst = std::max(worst, (p.cast<double>() - exact.head<3>()).norm());
    EXPECT_NEAR(s, exact[3], 1e-3);
    EXPECT_NEAR(std::hypot(p.x(), p.y()), spec.radius_mm, sag + 1e-3);
  }
  EXPECT_LT(worst, 0.01) << "mm between the sample and the mesh's point";
}

// Where no face lies (a hole cut into the mesh) the sample says so; next to the hole the
// uncovered nodes carry their covered neighbours' points, so samples stay on the wall.
TEST(FlatSurfaceImage, AHoleInTheMeshIsNotSampled) {
  render::FlatMesh mesh = make_cylinder_mesh({});
  std::vector<int> kept;
  const Eigen::Vector2d hole(40.0, 60.0);
  for (int f = 0; f < mesh.faces.rows(); ++f) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (int j = 0; j < 3; ++j) c += mesh.uv.row(mesh.faces(f, j)).cast<double>().transpose() / 3;
    if ((c - hole).norm() > 5.0) kept.push_back(f);
  }
  render::Faces faces(Eigen::Index(kept.size()), 3);
  for (size_t k = 0; k < kept.size(); ++k) faces.row(Eigen::Index(k)) = mesh.faces.row(kept[k]);
  mesh.faces = faces;
  const UvGrid grid(mesh);
  const FlatSurfaceImage im = render::detail::make_flat_surface_image(mesh, grid);
  Eigen::Vector3f p;
  float s = 0;
  EXPECT_FALSE(render::detail::sample_flat_surface(im, hole.x(), hole.y(), p, s));
  ASSERT_TRUE(render::detail::sample_flat_surface(im, hole.x() + 6.5, hole.y(), p, s));
  EXPECT_NEAR(std::hypot(p.x(), p.y()), CylinderSpec{}.radius_mm, 0.2);
  EXPECT_NEAR(s, hole.y(), 0.01);
}

TEST(FlatSurfaceImage, OnlyCoarseRequestsWithoutAnOverlayReadIt) {
  const render::FlatMesh mesh = make_cylinder_mesh({});
  const UvGrid grid(mesh);
  const FlatSurfaceImage im = render::detail::make_flat_surface_image(mesh, grid);
  render::FlatRequest r;
  r.u0 = 0, r.u1 = 64, r.v0 = 0, r.v1 = 64, r.width = r.height = 256;  // 0.25 mm a pixel
  EXPECT_TRUE(render::detail::reads_flat_surface_image(im, r));
  r.width = 512;  // finer along u
  EXPECT_FALSE(render::detail::reads_flat_surface_image(im, r));
  r.width = 128;
  r.mode = render::RenderMode::kDistortion;  // a per-vertex overlay: the mesh carries it
  EXPECT_FALSE(render::detail::reads_flat_surface_image(im, r));
  r.mode = render::RenderMode::kEndoluminal;
  EXPECT_FALSE(render::detail::reads_flat_surface_image(FlatSurfaceImage{}, r));  // none built
}

}  // namespace
}  // namespace colonflat::testing
