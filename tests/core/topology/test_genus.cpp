// Genus from the Euler characteristic, and the Z2 homology basis behind the loop search.
#include <gtest/gtest.h>

#include "core/topology/handles.hpp"
#include "core/topology/homology.hpp"
#include "core/topology/mesh_graph.hpp"
#include "tests/core/topology/procedural_meshes.hpp"

namespace colonflat {
namespace {
using namespace colonflat::testing;

TEST(Genus, SphereIsZero) { EXPECT_EQ(genus(uv_sphere(10, 12, 16)), 0); }

TEST(Genus, TorusIsOne) { EXPECT_EQ(genus(torus(40, 3, 64, 12)), 1); }

TEST(Genus, TwoOverlappingToriAreTwo) {
  const SurfaceMesh mesh = double_torus();
  EXPECT_TRUE(topology_of(mesh).closed_manifold());
  EXPECT_EQ(topology_of(mesh).components, 1u);
  EXPECT_EQ(genus(mesh), 2);
}

TEST(Genus, TubeWithStrandsHasOneHandlePerStrand) {
  EXPECT_EQ(genus(tube_with_strands(3, 0.8, 15, 100).mesh), 3);
}

TEST(Genus, SumsOverComponentsAndCountsBoundaries) {
  SurfaceMesh mesh = torus(10, 2, 24, 8);
  // A sphere as a second component: still genus 1 in total.
  const SurfaceMesh sphere = uv_sphere(1, 6, 8);
  std::vector<SurfaceMesh::VertexHandle> map;
  for (auto v : sphere.vertices())
    map.push_back(mesh.add_vertex(sphere.point(v) + SurfaceMesh::Point(50, 0, 0)));
  for (auto f : sphere.faces()) {
    std::vector<SurfaceMesh::VertexHandle> c;
    for (auto v : sphere.fv_range(f)) c.push_back(map[static_cast<size_t>(v.idx())]);
    mesh.add_face(c);
  }
  EXPECT_EQ(genus(mesh), 1);
  // A hole in the torus: a boundary loop does not change the genus.
  mesh.delete_face(*mesh.faces().begin(), false);
  mesh.garbage_collection();
  EXPECT_EQ(genus(mesh), 1);
}

TEST(Homology, RankIsTwiceTheGenusAndFacesSumToZero) {
  for (const SurfaceMesh& mesh : {uv_sphere(5, 8, 10), torus(20, 4, 40, 10), double_torus(0.7)}) {
    const topology::MeshGraph g = topology::build_mesh_graph(mesh);
    const topology::HomologyBasis h = topology::compute_homology(g);
    EXPECT_EQ(h.rank, 2 * genus(mesh));
    // The annotation is a cocycle: the three edges of every face cancel.
    for (int f = 0; f < g.faces; ++f)
      for (int w = 0; w < h.words; ++w) {
        uint64_t sum = 0;
        for (int e : g.face_edges[static_cast<size_t>(f)])
          sum ^= h.edge_class(e)[static_cast<size_t>(w)];
        ASSERT_EQ(sum, 0u) << "face " << f;
      }
  }
}

TEST(Homology, TorusMeridianIsNonSeparatingAndABoundaryIsNot) {
  const SurfaceMesh mesh = torus(20, 4, 40, 10);
  const topology::MeshGraph g = topology::build_mesh_graph(mesh);
  const topology::HomologyBasis h = topology::compute_homology(g);
  auto class_of_cycle = [&](const std::vector<int>& cycle) {
    std::vector<uint64_t> sum(static_cast<size_t>(h.words), 0);
    for (size_t i = 0; i < cycle.size(); ++i) {
      const auto e = mesh.edge_handle(
          mesh.find_halfedge(SurfaceMesh::VertexHandle(cycle[i]),
                             SurfaceMesh::VertexHandle(cycle[(i + 1) % cycle.size()])));
      for (int w = 0; w < h.words; ++w)
        sum[static_cast<size_t>(w)] ^= h.edge_class(e.idx())[static_cast<size_t>(w)];
    }
    return sum != std::vector<uint64_t>(static_cast<size_t>(h.words), 0);
  };
  std::vector<int> meridian, longitude, triangle;
  for (int j = 0; j < 10; ++j) meridian.push_back(5 * 10 + j);  // vertex (i, j) is i * nv + j
  for (int i = 0; i < 40; ++i) longitude.push_back(i * 10 + 3);
  EXPECT_TRUE(class_of_cycle(meridian));
  EXPECT_TRUE(class_of_cycle(longitude));
  // The boundary of two adjacent faces (a quad of the grid) separates.
  EXPECT_FALSE(class_of_cycle({0, 10, 11, 1}));
}

}  // namespace
}  // namespace colonflat
