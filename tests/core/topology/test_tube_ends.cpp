// Opening the closed tube into an annulus: one small disk off each end.
#include <gtest/gtest.h>

#include "core/common/errors.hpp"
#include "core/topology/handles.hpp"
#include "tests/core/topology/procedural_meshes.hpp"

namespace colonflat {
namespace {
using namespace colonflat::testing;

struct BoundaryLoop {
  size_t edges = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double max_distance_from_centroid = 0;
};

BoundaryLoop walk(const SurfaceMesh& mesh, SurfaceMesh::HalfedgeHandle start) {
  BoundaryLoop loop;
  std::vector<Eigen::Vector3d> points;
  auto h = start;
  do {
    points.push_back(to_eigen(mesh.point(mesh.from_vertex_handle(h))));
    h = mesh.next_halfedge_handle(h);
  } while (h != start && points.size() <= mesh.n_halfedges());
  loop.edges = points.size();
  for (const auto& p : points) loop.centroid += p / static_cast<double>(points.size());
  for (const auto& p : points)
    loop.max_distance_from_centroid =
        std::max(loop.max_distance_from_centroid, (p - loop.centroid).norm());
  return loop;
}

class TubeEnds : public ::testing::Test {
 protected:
  static const SurfaceMesh& closed_capsule() {
    static const SurfaceMesh mesh = capsule(10, 80, 1.0);
    return mesh;
  }
  const Eigen::Vector3d rectum{0, 0, -10}, cecum{0, 0, 90};  // the capsule's two poles
};

TEST_F(TubeEnds, CapsuleBecomesAnAnnulusWithLoopsAtTheEnds) {
  SurfaceMesh mesh = closed_capsule();
  const auto [h0, h1] = open_tube_ends(mesh, rectum, cecum, 5.0);
  const Topology t = topology_of(mesh);
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.euler, 0);
  EXPECT_EQ(t.bad_fans, 0u);
  ASSERT_TRUE(mesh.is_boundary(h0));
  ASSERT_TRUE(mesh.is_boundary(h1));
  const BoundaryLoop l0 = walk(mesh, h0), l1 = walk(mesh, h1);
  EXPECT_EQ(l0.edges + l1.edges, t.boundary_halfedges);  // exactly these two loops
  // Each loop circles its pole: a disk of geodesic radius ≈ 5 mm on the hemisphere.
  EXPECT_LT((l0.centroid - Eigen::Vector3d(0, 0, -10)).norm(), 2.0);
  EXPECT_LT((l1.centroid - Eigen::Vector3d(0, 0, 90)).norm(), 2.0);
  EXPECT_GT(l0.max_distance_from_centroid, 3.0);
  EXPECT_LT(l0.max_distance_from_centroid, 6.0);
}

TEST_F(TubeEnds, BoundaryZeroIsAtTheRectumWhicheverEndThatIs) {
  SurfaceMesh mesh = closed_capsule();
  const auto [h0, h1] = open_tube_ends(mesh, cecum, rectum, 3.0);  // swapped
  EXPECT_GT(walk(mesh, h0).centroid.z(), 80);
  EXPECT_LT(walk(mesh, h1).centroid.z(), 0);
}

TEST_F(TubeEnds, TinyRadiusStillOpensTheSeedsFan) {
  SurfaceMesh mesh = closed_capsule();
  const auto [h0, h1] = open_tube_ends(mesh, rectum, cecum, 1e-3);
  EXPECT_GE(walk(mesh, h0).edges, 3u);
  EXPECT_EQ(topology_of(mesh).euler, 0);
}

TEST_F(TubeEnds, DisksThatMeetAreRefused) {
  SurfaceMesh mesh = closed_capsule();
  EXPECT_THROW(open_tube_ends(mesh, rectum, cecum, 60.0), TopologyError);
  SurfaceMesh again = closed_capsule();
  EXPECT_THROW(open_tube_ends(again, rectum, rectum, 2.0), TopologyError);
}

TEST_F(TubeEnds, RefusesHandlesHolesAndBadRadius) {
  SurfaceMesh ring = torus(20, 3, 40, 10);
  EXPECT_THROW(open_tube_ends(ring, {20, 0, 0}, {-20, 0, 0}, 2.0), TopologyError);
  SurfaceMesh open = closed_capsule();
  open.delete_face(*open.faces().begin(), false);
  EXPECT_THROW(open_tube_ends(open, rectum, cecum, 2.0), TopologyError);
  SurfaceMesh mesh = closed_capsule();
  EXPECT_THROW(open_tube_ends(mesh, rectum, cecum, -1.0), InvalidInputError);
}

}  // namespace
}  // namespace colonflat
