// Real colon surfaces (Gut Cell Atlas models, voxel units): handle removal on a segmented
// rectum–sigmoid of genus 3.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/surface/mesh_io.hpp"
#include "core/topology/handles.hpp"
#include "tests/core/topology/procedural_meshes.hpp"

namespace colonflat {
namespace {
using namespace colonflat::testing;
namespace fs = std::filesystem;

fs::path gca(const std::string& name) { return fs::path(COLONFLAT_GCA_DATA) / name; }

std::vector<SurfaceMesh::HalfedgeHandle> one_halfedge_per_boundary(const SurfaceMesh& mesh) {
  std::vector<char> seen(mesh.n_halfedges(), 0);
  std::vector<SurfaceMesh::HalfedgeHandle> loops;
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h) || seen[static_cast<size_t>(h.idx())]) continue;
    loops.push_back(h);
    for (auto g = h; !seen[static_cast<size_t>(g.idx())]; g = mesh.next_halfedge_handle(g))
      seen[static_cast<size_t>(g.idx())] = 1;
  }
  return loops;
}

double boundary_length(const SurfaceMesh& mesh, SurfaceMesh::HalfedgeHandle start) {
  double sum = 0;
  auto h = start;
  do {
    sum += mesh.calc_edge_length(h);
    h = mesh.next_halfedge_handle(h);
  } while (h != start);
  return sum;
}

TEST(RealMeshes, Genus3RectumSigmoidLosesItsHandlesTheShortWay) {
  const fs::path path = gca("edin00020-rectum-sigmoid-genus3.vtk");
  ASSERT_TRUE(fs::exists(path)) << path << " is missing (tests/data/gca)";
  SurfaceMesh mesh = read_mesh(path);
  EXPECT_EQ(genus(mesh), 3);
  // The product's meshes are closed (the surface stage closes the lumen), so remove_handles
  // requires a closed surface; this piece was cut out of a colon and has one open end: close it.
  const auto loops = one_halfedge_per_boundary(mesh);
  ASSERT_EQ(loops.size(), 1u);
  const double open_end = boundary_length(mesh, loops[0]);
  const double patch = fill_hole(mesh, loops[0]);
  EXPECT_GT(patch, 0);
  ASSERT_TRUE(topology_of(mesh).closed_manifold());
  ASSERT_EQ(genus(mesh), 3);

  const auto removed = remove_handles(mesh);
  ASSERT_EQ(removed.size(), 3u);
  for (const auto& h : removed) {
    std::cout << "handle loop " << h.loop_length_mm << " voxels (open end circumference "
              << open_end << "), fill " << h.fill_area_mm2 << " at " << h.center_lps.transpose()
              << "\n";
    EXPECT_LT(h.loop_length_mm, 0.5 * open_end);
  }
  const Topology t = topology_of(mesh);
  EXPECT_TRUE(t.closed_manifold());
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(genus(mesh), 0);
}

TEST(RealMeshes, TubesReadWithTheTopologyTheReadmeStates) {
  for (const char* name :
       {"edin00020-descending-tube.vtk", "edin00020-hepatic-flexure-small-tube.vtk",
        "edin00060-transverse-tube.vtk"}) {
    const fs::path path = gca(name);
    ASSERT_TRUE(fs::exists(path)) << path << " is missing (tests/data/gca)";
    const SurfaceMesh mesh = read_mesh(path);
    const Topology t = topology_of(mesh);
    EXPECT_EQ(t.euler, 0) << name;
    EXPECT_EQ(one_halfedge_per_boundary(mesh).size(), 2u) << name;
    EXPECT_EQ(t.bad_fans, 0u) << name;
  }
}

}  // namespace
}  // namespace colonflat
