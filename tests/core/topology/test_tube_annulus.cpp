// Any tube-like surface made the annulus the conformal map needs: closed, open, one end open,
// with handles, with stray pieces and holes; procedural tubes and a real segmented colon.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/common/errors.hpp"
#include "core/surface/mesh_io.hpp"
#include "core/topology/tube_annulus.hpp"
#include "tests/core/topology/procedural_meshes.hpp"

namespace colonflat {
namespace {
using namespace colonflat::testing;

Eigen::Vector3d loop_centroid(const SurfaceMesh& mesh, SurfaceMesh::HalfedgeHandle start) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  auto h = start;
  do {
    sum += to_eigen(mesh.point(mesh.from_vertex_handle(h)));
    ++n;
    h = mesh.next_halfedge_handle(h);
  } while (h != start && n <= int(mesh.n_halfedges()));
  return sum / n;
}

// An annulus: one piece, Euler characteristic 0, manifold, its boundary exactly the two loops.
void expect_annulus(const SurfaceMesh& mesh, const TubeAnnulus& a) {
  const Topology t = topology_of(mesh);
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.euler, 0);
  EXPECT_EQ(t.bad_fans, 0u);
  ASSERT_TRUE(mesh.is_boundary(a.rectum_boundary));
  ASSERT_TRUE(mesh.is_boundary(a.cecum_boundary));
  size_t loop_halfedges = 0;
  for (auto start : {a.rectum_boundary, a.cecum_boundary}) {
    auto h = start;
    do {
      ++loop_halfedges;
      h = mesh.next_halfedge_handle(h);
    } while (h != start);
  }
  EXPECT_EQ(loop_halfedges, t.boundary_halfedges);
}

// The capsule's wall between z0 and z1 (faces with a corner outside go).
SurfaceMesh cut_between(SurfaceMesh mesh, double z0, double z1) {
  for (auto f : mesh.faces())
    for (auto v : mesh.fv_range(f))
      if (mesh.point(v)[2] < z0 || mesh.point(v)[2] > z1) {
        mesh.delete_face(f, true);
        break;
      }
  mesh.garbage_collection();
  return mesh;
}

TEST(TubeAnnulus, ClosedCapsuleOpensAtItsPolesRectumBelow) {
  SurfaceMesh mesh = capsule(10, 80, 1.0);  // poles at z = −10 and z = 90
  const TubeAnnulus a = make_tube_annulus(mesh);
  expect_annulus(mesh, a);
  EXPECT_EQ(a.boundary_loops_before, 0);
  EXPECT_LT(loop_centroid(mesh, a.rectum_boundary).z(), -5);
  EXPECT_GT(loop_centroid(mesh, a.cecum_boundary).z(), 85);
}

TEST(TubeAnnulus, OpenGenusZeroTubeKeepsItsOwnLoops) {
  SurfaceMesh mesh = cut_between(capsule(10, 80, 1.0), 5, 75);
  const size_t faces = mesh.n_faces();
  const TubeAnnulus a = make_tube_annulus(mesh);
  expect_annulus(mesh, a);
  EXPECT_EQ(mesh.n_faces(), faces);
  EXPECT_TRUE(a.handles.empty());
  EXPECT_NEAR(loop_centroid(mesh, a.rectum_boundary).z(), 5, 1.5);
  EXPECT_NEAR(loop_centroid(mesh, a.cecum_boundary).z(), 75, 1.5);
}

TEST(TubeAnnulus, RectumHintOverridesTheScore) {
  SurfaceMesh mesh = cut_between(capsule(10, 80, 1.0), 5, 75);
  TubeAnnulusOptions options;
  options.rectum_hint_lps = Eigen::Vector3d(0, 0, 100);
  const TubeAnnulus a = make_tube_annulus(mesh, options);
  EXPECT_NEAR(loop_centroid(mesh, a.rectum_boundary).z(), 75, 1.5);
}

TEST(TubeAnnulus, ClosedTubeWithStrandsLosesItsHandles) {
  StrandTube tube = tube_with_strands(3, 0.8, 15, 100);
  const TubeAnnulus a = make_tube_annulus(tube.mesh);
  EXPECT_EQ(a.genus_before, 3);
  EXPECT_EQ(a.handles.size(), 3u);
  expect_annulus(tube.mesh, a);
}

TEST(TubeAnnulus, OneOpenEndAndHandlesOpensTheClosedEndFarthestAway) {
  StrandTube tube = tube_with_strands(2, 0.8, 15, 100);
  SurfaceMesh mesh = cut_between(tube.mesh, -100, 90);  // the top cap cut off at z = 90
  const TubeAnnulus a = make_tube_annulus(mesh);
  EXPECT_EQ(a.boundary_loops_before, 1);
  EXPECT_EQ(a.genus_before, 2);
  expect_annulus(mesh, a);
  EXPECT_LT(loop_centroid(mesh, a.rectum_boundary).z(), -5);  // the closed bottom pole
  EXPECT_NEAR(loop_centroid(mesh, a.cecum_boundary).z(), 90, 3);
}

TEST(TubeAnnulus, StrayPiecesAndSmallHolesAreRepairedWithWarnings) {
  SurfaceMesh mesh = cut_between(capsule(10, 80, 1.0), 5, 75);
  // A hole in the wall: the faces around one vertex at mid-height.
  for (auto v : mesh.vertices())
    if (std::abs(mesh.point(v)[2] - 40) < 0.5) {
      std::vector<SurfaceMesh::FaceHandle> fan(mesh.vf_begin(v), mesh.vf_end(v));
      for (auto f : fan) mesh.delete_face(f, false);
      break;
    }
  mesh.garbage_collection();
  const SurfaceMesh stray = uv_sphere(3, 8, 12);
  std::vector<SurfaceMesh::VertexHandle> map;
  for (auto v : stray.vertices())
    map.push_back(mesh.add_vertex(stray.point(v) + SurfaceMesh::Point(50, 0, 0)));
  for (auto f : stray.faces()) {
    std::vector<SurfaceMesh::VertexHandle> corners;
    for (auto v : stray.fv_range(f)) corners.push_back(map[static_cast<size_t>(v.idx())]);
    mesh.add_face(corners);
  }
  const TubeAnnulus a = make_tube_annulus(mesh);
  EXPECT_EQ(a.boundary_loops_before, 3);
  EXPECT_EQ(a.warnings.size(), 2u);
  expect_annulus(mesh, a);
}

TEST(TubeAnnulus, RealRectumSigmoidWithHandlesAndAClosedEnd) {
  SurfaceMesh mesh = read_mesh(std::filesystem::path(COLONFLAT_GCA_DATA) /
                               "edin00020-rectum-sigmoid-genus3.vtk");
  const TubeAnnulus a = make_tube_annulus(mesh);
  EXPECT_EQ(a.genus_before, 3);
  EXPECT_EQ(a.handles.size(), 3u);
  expect_annulus(mesh, a);
}

TEST(TubeAnnulus, RefusesWhatCannotBeATube) {
  SurfaceMesh empty;
  EXPECT_THROW(make_tube_annulus(empty), TopologyError);
  SurfaceMesh mesh = capsule(10, 80, 1.0);
  TubeAnnulusOptions bad;
  bad.end_opening_fraction = 0;
  EXPECT_THROW(make_tube_annulus(mesh, bad), InvalidInputError);
  bad = {};
  bad.rectum_hint_lps = Eigen::Vector3d(0, NAN, 0);
  EXPECT_THROW(make_tube_annulus(mesh, bad), InvalidInputError);
}

}  // namespace
}  // namespace colonflat
