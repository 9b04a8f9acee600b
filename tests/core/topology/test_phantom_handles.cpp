// The whole topology stage on the product's phantom: the wall extracted by the surface stage
// from a CT with four tissue strands loses exactly those four handles, each cut around its
// strand, and then opens into an annulus at the rectum and cecum ends.
#include <gtest/gtest.h>

#include <map>

#include "core/io/label_volume.hpp"
#include "core/io/nifti.hpp"
#include "core/phantom/anatomy.hpp"
#include "core/phantom/phantom_truth.hpp"
#include "core/surface/lumen_surface.hpp"
#include "core/topology/handles.hpp"
#include "tests/core/topology/procedural_meshes.hpp"
#include "tests/support/phantom_cache.hpp"

namespace colonflat {
namespace {
using namespace colonflat::testing;

// The lumen (air and tagged fluid from the truth labels) and a cleansed CT in which fluid reads
// as air, as the segmentation stage would give them.
struct PhantomWall {
  SurfaceMesh mesh;
  phantom::PhantomTruth truth;
};

const PhantomWall& phantom_wall() {
  static const PhantomWall wall = [] {
    const auto dir = small_phantom_dir(1, 4);
    Volume cleansed = read_nifti(dir / "ct.nii.gz");
    const Volume labels = read_nifti(dir / "labels.nii.gz");
    LabelVolume lumen(cleansed.geometry());
    const auto& d = labels.dims();
    for (int64_t k = 0; k < d[2]; ++k)
      for (int64_t j = 0; j < d[1]; ++j)
        for (int64_t i = 0; i < d[0]; ++i) {
          const auto l = labels.at(i, j, k);
          if (l != phantom::kColonAir && l != phantom::kTaggedFluid) continue;
          lumen.at(i, j, k) = 1;
          if (l == phantom::kTaggedFluid) cleansed.at(i, j, k) = -1000;
        }
    SurfaceOptions coarse;  // a voxel-sized target keeps this quick
    coarse.target_edge_mm = 1.4;
    return PhantomWall{extract_lumen_surface(cleansed, lumen, 1, coarse),
                       phantom::read_truth(dir / "truth.json")};
  }();
  return wall;
}

double distance_to_axis(const Eigen::Vector3d& p, const phantom::StrandTruth& s) {
  const Eigen::Vector3d q = p - s.center_lps;
  return (q - q.dot(s.direction_lps) * s.direction_lps).norm();
}

TEST(PhantomHandles, EachStrandIsCutAroundOnceThenTheEndsOpen) {
  const PhantomWall& wall = phantom_wall();
  SurfaceMesh mesh = wall.mesh;
  ASSERT_EQ(genus(mesh), 4);
  const auto removed = remove_handles(mesh);
  ASSERT_EQ(removed.size(), wall.truth.strands.size());
  std::vector<int> cuts(wall.truth.strands.size(), 0);
  for (const RemovedHandle& h : removed) {
    size_t nearest = 0;
    for (size_t s = 1; s < wall.truth.strands.size(); ++s)
      if (distance_to_axis(h.center_lps, wall.truth.strands[s]) <
          distance_to_axis(h.center_lps, wall.truth.strands[nearest]))
        nearest = s;
    const auto& strand = wall.truth.strands[nearest];
    ++cuts[nearest];
    std::cout << "strand " << strand.id << ": loop " << h.loop_length_mm << " mm (2πr "
              << strand.circumference_mm << "), " << distance_to_axis(h.center_lps, strand)
              << " mm off its axis, fill " << h.fill_area_mm2 << " mm²\n";
    EXPECT_LT(distance_to_axis(h.center_lps, strand), 3.0);
    EXPECT_NEAR(h.loop_length_mm, strand.circumference_mm, 0.2 * strand.circumference_mm);
  }
  for (int n : cuts) EXPECT_EQ(n, 1);
  const Topology sphere = topology_of(mesh);
  EXPECT_TRUE(sphere.closed_manifold());
  EXPECT_EQ(sphere.euler, 2);

  const auto& ends = wall.truth.centerline;
  const auto [rectum, cecum] =
      open_tube_ends(mesh, ends.front().point_lps, ends.back().point_lps, 10.0);
  const Topology annulus = topology_of(mesh);
  EXPECT_EQ(annulus.components, 1u);
  EXPECT_EQ(annulus.euler, 0);
  EXPECT_TRUE(mesh.is_boundary(rectum));
  EXPECT_TRUE(mesh.is_boundary(cecum));
}

}  // namespace
}  // namespace colonflat
