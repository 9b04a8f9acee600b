// Handle removal cuts the short way: around a strand, never across the lumen.
#include <gtest/gtest.h>

#include <numbers>

#include "core/common/errors.hpp"
#include "core/topology/handles.hpp"
#include "core/topology/homology.hpp"
#include "core/topology/nonseparating_loop.hpp"
#include "tests/core/topology/procedural_meshes.hpp"

namespace colonflat {
namespace {
using namespace colonflat::testing;
using std::numbers::pi;

void expect_closed_sphere(const SurfaceMesh& mesh) {
  const Topology t = topology_of(mesh);
  EXPECT_TRUE(t.closed_manifold())
      << t.boundary_halfedges << " boundary halfedges, " << t.bad_fans << " bad fans";
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.euler, 2);
  EXPECT_EQ(genus(mesh), 0);
}

TEST(RemoveHandles, TorusIsCutAlongItsMeridianNotAroundTheHole) {
  const double R = 40, r = 3;
  SurfaceMesh mesh = torus(R, r, 160, 24);
  const auto removed = remove_handles(mesh);
  ASSERT_EQ(removed.size(), 1u);
  EXPECT_NEAR(removed[0].loop_length_mm, 2 * pi * r, 0.05 * 2 * pi * r);
  EXPECT_NEAR(removed[0].fill_area_mm2, 2 * pi * r * r, 0.15 * 2 * pi * r * r);
  // The meridian's centroid lies on the tube's core circle.
  const Eigen::Vector3d c = removed[0].center_lps;
  EXPECT_NEAR(std::hypot(c.x(), c.y()), R, 0.5);
  EXPECT_NEAR(c.z(), 0, 0.5);
  expect_closed_sphere(mesh);
}

TEST(RemoveHandles, ExactSearchAgreesWithSampledBases) {
  SurfaceMesh sampled = torus(30, 4, 90, 20), exact = sampled;
  HandleRemovalOptions all_bases;
  all_bases.base_spacing_mm = 0;
  const double a = remove_handles(sampled)[0].loop_length_mm;
  const double b = remove_handles(exact, all_bases)[0].loop_length_mm;
  EXPECT_NEAR(a, b, 1e-9);
}

TEST(RemoveHandles, DoubleTorusEndsAsASphere) {
  SurfaceMesh mesh = double_torus();
  const auto removed = remove_handles(mesh);
  ASSERT_EQ(removed.size(), 2u);
  for (const auto& h : removed) EXPECT_NEAR(h.loop_length_mm, 2 * pi * 2.5, 0.25 * 2 * pi * 2.5);
  expect_closed_sphere(mesh);
}

TEST(RemoveHandles, StrandsAreCutAroundAndTheLumenStaysOpen) {
  StrandTube tube = tube_with_strands(3, 0.6);
  const double area_before = surface_area(tube.mesh);
  std::vector<std::string> stages;
  const auto removed =
      remove_handles(tube.mesh, {}, [&](std::string_view s, double) { stages.emplace_back(s); });
  ASSERT_EQ(removed.size(), 3u);
  EXPECT_FALSE(stages.empty());
  std::vector<int> hits(tube.strands.size(), 0);
  double fill = 0;
  for (const auto& h : removed) {
    const double circumference = 2 * pi * 2;
    EXPECT_NEAR(h.loop_length_mm, circumference, 0.25 * circumference);
    for (size_t s = 0; s < tube.strands.size(); ++s) {
      const Strand& strand = tube.strands[s];
      const Eigen::Vector3d q = h.center_lps - strand.center;
      if ((q - q.dot(strand.direction) * strand.direction).norm() < 3) ++hits[s];
    }
    EXPECT_NEAR(h.fill_area_mm2, 2 * pi * 2 * 2, 0.15 * 2 * pi * 2 * 2);  // two disks of r = 2
    fill += h.fill_area_mm2;
    std::cout << "strand loop " << h.loop_length_mm << " mm (2πr = " << circumference << "), fill "
              << h.fill_area_mm2 << " mm², at " << h.center_lps.transpose() << "\n";
  }
  for (int n : hits) EXPECT_EQ(n, 1);  // each strand cut exactly once
  expect_closed_sphere(tube.mesh);
  // Not sealed: the tube's axis still runs through open lumen from end to end, and the patches
  // are strand-sized (a patch across the lumen would be about π·15² ≈ 700 mm²).
  EXPECT_FALSE(segment_hits_mesh(tube.mesh, {0, 0, 1}, {0, 0, tube.length - 1}));
  EXPECT_LT(fill, 3 * 2 * pi * 2 * 2 * 1.5);
  EXPECT_NEAR(surface_area(tube.mesh), area_before + fill, 1e-6 * area_before);
}

TEST(RemoveHandles, SphereIsLeftAlone) {
  SurfaceMesh mesh = uv_sphere(10, 10, 12);
  const size_t faces = mesh.n_faces();
  EXPECT_TRUE(remove_handles(mesh).empty());
  EXPECT_EQ(mesh.n_faces(), faces);
}

TEST(RemoveHandles, RefusesLoopsLongerThanTheLimit) {
  SurfaceMesh mesh = torus(40, 3, 160, 24);
  HandleRemovalOptions options;
  options.max_loop_length_mm = 10;  // the meridian is 18.8 mm
  EXPECT_THROW(remove_handles(mesh, options), TopologyError);
  options.max_loop_length_mm = 200;
  options.max_handles = 1;
  SurfaceMesh two = double_torus(0.7);
  EXPECT_THROW(remove_handles(two, options), TopologyError);
}

TEST(RemoveHandles, RefusesOpenOrDisconnectedMeshes) {
  SurfaceMesh open = torus(20, 3, 40, 10);
  open.delete_face(*open.faces().begin(), false);
  open.garbage_collection();
  try {
    remove_handles(open);
    ADD_FAILURE() << "no error for a mesh with a hole";
  } catch (const TopologyError& e) {
    EXPECT_NE(std::string(e.what()).find("boundary"), std::string::npos) << e.what();
  }
  SurfaceMesh two = torus(20, 3, 40, 10);
  const SurfaceMesh other = torus(20, 3, 40, 10);
  std::vector<SurfaceMesh::VertexHandle> map;
  for (auto v : other.vertices())
    map.push_back(two.add_vertex(other.point(v) + SurfaceMesh::Point(100, 0, 0)));
  for (auto f : other.faces()) {
    std::vector<SurfaceMesh::VertexHandle> c;
    for (auto v : other.fv_range(f)) c.push_back(map[static_cast<size_t>(v.idx())]);
    two.add_face(c);
  }
  EXPECT_THROW(remove_handles(two), TopologyError);
}

TEST(LoopSearch, FindsTheMeridianThroughAnyBase) {
  const SurfaceMesh mesh = torus(25, 3, 80, 16);
  const topology::MeshGraph g = topology::build_mesh_graph(mesh);
  const topology::HomologyBasis h = topology::compute_homology(g);
  topology::LoopSearchStats stats;
  const auto loop = topology::shortest_nonseparating_loop(g, h, {}, &stats);
  ASSERT_TRUE(loop);
  EXPECT_NEAR(loop->length, 16 * 2 * 3 * std::sin(pi / 16), 1e-9);
  // Simple: no vertex twice.
  std::vector<int> sorted = loop->vertices;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
  EXPECT_LT(stats.base_runs, static_cast<size_t>(g.vertices) / 4);
}

TEST(FillHole, ClosesACapWithAFlatFairPatch) {
  SurfaceMesh mesh = uv_sphere(10, 24, 32);
  // Remove the northern cap above latitude 30° from the pole: a hole of radius 5.
  for (auto f : mesh.faces()) {
    bool above = true;
    for (auto v : mesh.fv_range(f))
      above = above && mesh.point(v)[2] > 10 * std::cos(pi / 6) - 1e-9;
    if (above) mesh.delete_face(f, true);
  }
  mesh.garbage_collection();
  SurfaceMesh::HalfedgeHandle boundary;
  for (auto h : mesh.halfedges())
    if (mesh.is_boundary(h)) boundary = h;
  const double area = fill_hole(mesh, boundary);
  EXPECT_NEAR(area, pi * 25, 0.05 * pi * 25);
  EXPECT_TRUE(topology_of(mesh).closed_manifold());
  EXPECT_EQ(genus(mesh), 0);
  // Fair: the patch is the flat disk the boundary circle spans.
  for (auto v : mesh.vertices()) EXPECT_LE(mesh.point(v)[2], 10 * std::cos(pi / 6) + 1e-6);
  EXPECT_THROW(fill_hole(mesh, *mesh.halfedges().begin()), TopologyError);
}

}  // namespace
}  // namespace colonflat
