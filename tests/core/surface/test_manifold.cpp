// The manifold checker on hand-built meshes, one defect each, and on the extraction's own
// tables: every marching-cubes case, and the connectivity the lumen has.
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "core/surface/isosurface.hpp"
#include "core/surface/lumen_surface.hpp"
#include "core/surface/manifold_check.hpp"
#include "tests/core/surface/analytic_volumes.hpp"

namespace colonflat {
namespace {
using Eigen::Vector3d;
using VH = SurfaceMesh::VertexHandle;

// A regular tetrahedron, outward-oriented.
TriangleSoup tetrahedron(const Vector3d& shift = Vector3d::Zero()) {
  return {{Vector3d(1, 1, 1) + shift, Vector3d(1, -1, -1) + shift, Vector3d(-1, 1, -1) + shift,
           Vector3d(-1, -1, 1) + shift},
          {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}}};
}

// A torus of n × m quads, each split in two.
TriangleSoup grid_torus(int n, int m) {
  TriangleSoup t;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * std::numbers::pi * i / n, v = 2 * std::numbers::pi * j / m;
      t.points.emplace_back((3 + std::cos(v)) * std::cos(u), (3 + std::cos(v)) * std::sin(u),
                            std::sin(v));
    }
  auto id = [&](int i, int j) { return uint32_t(((i + n) % n) * m + (j + m) % m); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      t.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return t;
}

SurfaceMesh to_mesh(const TriangleSoup& soup) {
  SurfaceMesh mesh;
  for (const Vector3d& p : soup.points) mesh.add_vertex(SurfaceMesh::Point(p.x(), p.y(), p.z()));
  for (const auto& t : soup.triangles)
    EXPECT_TRUE(mesh.add_face(VH(int(t[0])), VH(int(t[1])), VH(int(t[2]))).is_valid());
  return mesh;
}

TriangleSoup merged(const TriangleSoup& a, const TriangleSoup& b) {
  TriangleSoup out = a;
  const auto n = uint32_t(a.points.size());
  out.points.insert(out.points.end(), b.points.begin(), b.points.end());
  for (auto t : b.triangles) out.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});
  return out;
}

TEST(ManifoldCheck, ClosedTetrahedron) {
  for (const ManifoldReport& r :
       {check_manifold(tetrahedron()), check_manifold(to_mesh(tetrahedron()))}) {
    EXPECT_TRUE(r.closed_manifold()) << r.summary();
    EXPECT_EQ(r.vertices, 4u);
    EXPECT_EQ(r.edges, 6u);
    EXPECT_EQ(r.faces, 4u);
    EXPECT_EQ(r.components, 1u);
    EXPECT_EQ(r.euler_characteristic, 2);
    EXPECT_EQ(r.genus, 0);
    EXPECT_EQ(r.boundary_loops, 0u);
    EXPECT_EQ(r.degenerate_faces, 0u);
    EXPECT_NEAR(r.mean_edge_mm, std::sqrt(8.0), 1e-12);
    EXPECT_NEAR(r.min_edge_mm, std::sqrt(8.0), 1e-12);
  }
}

TEST(ManifoldCheck, TorusHasGenusOneAndTwoShapesTwoComponents) {
  const ManifoldReport torus = check_manifold(to_mesh(grid_torus(12, 8)));
  EXPECT_TRUE(torus.closed_manifold()) << torus.summary();
  EXPECT_EQ(torus.genus, 1);
  EXPECT_EQ(torus.euler_characteristic, 0);
  const ManifoldReport both =
      check_manifold(to_mesh(merged(grid_torus(12, 8), tetrahedron(Vector3d(9, 0, 0)))));
  EXPECT_TRUE(both.closed_manifold());
  EXPECT_EQ(both.components, 2u);
  EXPECT_EQ(both.genus, 1);  // summed over the components
}

TEST(ManifoldCheck, ThreeFacesOnOneEdgeAreNonManifold) {
  // OpenMesh refuses such a mesh, so the triangle list is checked as it is.
  TriangleSoup t = tetrahedron();
  t.points.emplace_back(0, 0, 3);
  t.triangles.push_back({0, 1, 4});  // a fin on edge 0–1
  const ManifoldReport r = check_manifold(t);
  EXPECT_EQ(r.non_manifold_edges, 1u);
  EXPECT_FALSE(r.closed_manifold());
  EXPECT_EQ(r.boundary_loops, 1u);  // the fin's free edges
}

TEST(ManifoldCheck, BowTieVertexIsNonManifold) {
  // Two triangles sharing one vertex only (OpenMesh can hold this one)...
  const TriangleSoup open{{Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(0, 1, 0),
                           Vector3d(-1, 0, 0), Vector3d(0, -1, 0)},
                          {{0, 1, 2}, {0, 3, 4}}};
  for (const ManifoldReport& r : {check_manifold(open), check_manifold(to_mesh(open))}) {
    EXPECT_EQ(r.non_manifold_vertices, 1u) << r.summary();
    EXPECT_EQ(r.non_manifold_edges, 0u);
    EXPECT_EQ(r.components, 1u);
  }
  // ... and two closed tetrahedra pinched at a vertex (it cannot): the second one's vertex 3
  // (at (1, 1, 1)) is welded onto the first one's vertex 0.
  TriangleSoup pinched = merged(tetrahedron(), tetrahedron(Vector3d(2, 2, 0)));
  for (auto& t : pinched.triangles)
    for (auto& v : t)
      if (v == 7) v = 0;
  pinched.points.pop_back();
  const ManifoldReport r = check_manifold(pinched);
  EXPECT_EQ(r.non_manifold_vertices, 1u) << r.summary();
  EXPECT_EQ(r.boundary_loops, 0u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_TRUE(r.consistently_oriented);
  EXPECT_FALSE(r.closed_manifold());
}

TEST(ManifoldCheck, UnusedVertexIsNonManifold) {
  TriangleSoup t = tetrahedron();
  t.points.emplace_back(5, 5, 5);
  EXPECT_EQ(check_manifold(t).non_manifold_vertices, 1u);
}

TEST(ManifoldCheck, FlippedFaceBreaksTheOrientation) {
  TriangleSoup t = tetrahedron();
  std::swap(t.triangles[2][1], t.triangles[2][2]);
  const ManifoldReport r = check_manifold(t);
  EXPECT_FALSE(r.consistently_oriented);
  EXPECT_FALSE(r.closed_manifold());
  EXPECT_EQ(r.boundary_loops, 0u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
}

TEST(ManifoldCheck, BoundaryLoopsAreCounted) {
  TriangleSoup t = tetrahedron();
  t.triangles.pop_back();
  for (const ManifoldReport& r : {check_manifold(t), check_manifold(to_mesh(t))}) {
    EXPECT_EQ(r.boundary_loops, 1u);
    EXPECT_FALSE(r.closed_manifold());
    EXPECT_EQ(r.non_manifold_vertices, 0u);  // boundary vertices have a path for a link
    EXPECT_EQ(r.genus, 0);                   // a disk
  }
  TriangleSoup annulus = grid_torus(12, 8);
  annulus.triangles.resize(annulus.triangles.size() - 2 * 8);  // drop one ring of quads
  const ManifoldReport r = check_manifold(to_mesh(annulus));
  EXPECT_EQ(r.boundary_loops, 2u);
  EXPECT_EQ(r.genus, 0);
}

TEST(ManifoldCheck, DegenerateFacesAreCounted) {
  // Split edge 1–2 of the tetrahedron at a new vertex 4, in both faces that share it.
  TriangleSoup t = tetrahedron();
  t.points.emplace_back(0.5 * (t.points[1] + t.points[2]));
  t.triangles[0] = {0, 1, 4};
  t.triangles.push_back({0, 4, 2});
  t.triangles[3] = {1, 3, 4};
  t.triangles.push_back({4, 3, 2});
  ASSERT_TRUE(check_manifold(t).closed_manifold());
  EXPECT_EQ(check_manifold(t).degenerate_faces, 0u);
  // Vertex 4 next to vertex 1: two needles. On edge 1–2 itself, two zero-area faces would
  // remain degenerate too.
  t.points[4] = t.points[1] + 1e-5 * (t.points[2] - t.points[1]);
  const ManifoldReport r = check_manifold(to_mesh(t));
  EXPECT_TRUE(r.closed_manifold());
  EXPECT_EQ(r.degenerate_faces, 2u);
  const TriangleSoup flat{{Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(2, 0, 0)}, {{0, 1, 2}}};
  EXPECT_EQ(check_manifold(flat).degenerate_faces, 1u);
  TriangleSoup repeated = tetrahedron();
  repeated.triangles.push_back({0, 0, 1});
  EXPECT_EQ(check_manifold(repeated).degenerate_faces, 1u);
}

TEST(ManifoldCheck, SummaryNamesTheNumbers) {
  const std::string s = check_manifold(tetrahedron()).summary();
  for (const char* part : {"4 vertices", "6 edges", "4 faces", "genus 0", "closed manifold"})
    EXPECT_NE(s.find(part), std::string::npos) << s;
}

// ---------------------------------------------------------------------------------------------
// The extraction's table, case by case.

// A lattice of given values around the iso level, every voxel in segment 1.
testing::AnalyticCase lattice(int n, const std::function<int16_t(int, int, int)>& hu) {
  VolumeGeometry g;
  g.dims = {n, n, n};
  g.spacing = Vector3d(0.7, 0.8, 1.0);
  testing::AnalyticCase c{Volume(g, int16_t{0}), LabelVolume(g, 1)};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) c.ct.at(i, j, k) = hu(i, j, k);
  return c;
}

TEST(MarchingCubes, RandomFieldsGiveClosedOrientedManifolds) {
  // Random signs hit all 256 cube cases many times over.
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    std::uniform_int_distribution<int> value(trial % 2 ? -1000 : -700, trial % 2 ? 0 : -300);
    const auto c = lattice(14, [&](int, int, int) { return int16_t(value(rng)); });
    const TriangleSoup soup = extract_isosurface(SegmentField(c.ct, c.lumen, 1), -500);
    const ManifoldReport r = check_manifold(soup);
    ASSERT_TRUE(r.closed_manifold()) << "trial " << trial << ": " << r.summary();
    ASSERT_EQ(r.non_manifold_vertices, 0u);
    // Normals towards the low side: the air's enclosed volume is negative overall.
    const SurfaceMesh mesh = to_surface_mesh(soup);
    EXPECT_LT(testing::signed_volume(mesh), 0.0) << "trial " << trial;
  }
}

TEST(MarchingCubes, AirIsSixConnectedAndTissueTwentySixConnected) {
  // Two air voxels in tissue: one surface if they share a face, two if they share only an edge
  // or a corner (the lumen is 6-connected).
  auto air_pair = [](int di, int dj, int dk) {
    const auto c = lattice(8, [&](int i, int j, int k) {
      const bool air = (i == 3 && j == 3 && k == 3) || (i == 3 + di && j == 3 + dj && k == 3 + dk);
      return int16_t(air ? -1000 : 40);
    });
    return check_manifold(extract_isosurface(SegmentField(c.ct, c.lumen, 1), -500));
  };
  EXPECT_EQ(air_pair(1, 0, 0).components, 1u);
  EXPECT_EQ(air_pair(1, 1, 0).components, 2u);
  EXPECT_EQ(air_pair(1, 1, 1).components, 2u);
  // Two tissue voxels in air (inside the lattice's tissue border, a component of its own):
  // joined across a corner, apart across a gap.
  auto tissue_pair = [](int di, int dj, int dk) {
    const auto c = lattice(8, [&](int i, int j, int k) {
      const bool tissue =
          (i == 3 && j == 3 && k == 3) || (i == 3 + di && j == 3 + dj && k == 3 + dk);
      return int16_t(tissue ? 40 : -1000);
    });
    return check_manifold(extract_isosurface(SegmentField(c.ct, c.lumen, 1), -500));
  };
  EXPECT_EQ(tissue_pair(1, 1, 1).components, 2u);
  EXPECT_EQ(tissue_pair(1, 1, 0).components, 2u);
  EXPECT_EQ(tissue_pair(2, 0, 0).components, 3u);
  // A tissue sheet one voxel thin that runs diagonally (a staircase, in every orientation) keeps
  // the air on its two sides apart: no holes in a thin fold.
  for (const Vector3d& step : {Vector3d(1, 1, 0), Vector3d(1, -1, 0), Vector3d(1, 0, -1),
                               Vector3d(1, 1, 1), Vector3d(1, -1, 1)}) {
    const auto c = lattice(16, [&](int i, int j, int k) {
      const Vector3d p(i - 8, j - 8, k - 8);
      return int16_t(std::lround(p.dot(step)) == 0 ? 40 : -1000);
    });
    const ManifoldReport r =
        check_manifold(extract_isosurface(SegmentField(c.ct, c.lumen, 1), -500));
    EXPECT_TRUE(r.closed_manifold());
    EXPECT_EQ(r.components, 2u) << "sheet normal " << step.transpose();
    EXPECT_EQ(r.genus, 0) << "sheet normal " << step.transpose();
  }
}

}  // namespace
}  // namespace colonflat
