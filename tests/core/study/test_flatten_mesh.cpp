// flatten-mesh on real colon surfaces segmented from human CT (Gut Cell Atlas, CC BY 4.0; voxel
// units): every tube flattens without flips, and the centerline derived from the map follows the
// model's own midline path.
#include "core/study/flatten_mesh.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "core/common/errors.hpp"
#include "core/study/flat_mesh_file.hpp"
#include "tests/support/gca_data.hpp"
#include "tests/support/json_file.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

fs::path gca(const std::string& name) { return fs::path(COLONFLAT_GCA_DATA) / name; }

using testing::read_json;

class RealColon : public ::testing::TestWithParam<const char*> {};

TEST_P(RealColon, FlattensWithoutFlipsIntoACompleteStudy) {
  testing::TempDir tmp;
  const fs::path out = tmp.path() / "study";
  const PrecomputeResult r = run_flatten_mesh(gca(GetParam()), out);
  ASSERT_EQ(r.segments.size(), 1u);
  const DistortionReport& d = r.segments[0].distortion;
  EXPECT_EQ(d.flipped_faces, 0u);
  EXPECT_NEAR(d.coverage, 1.0, 1e-3);
  EXPECT_LT(d.qc_mean, 1.2);
  for (const char* f : {"study.json", "centerline.json", "annulus-1.ply", "flat-1.ply"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const json study = read_json(out / "study.json");
  EXPECT_EQ(study["input"]["format"], "mesh");
  EXPECT_EQ(study["segments"][0]["genus_after"], 0);
  const FlatMeshFile flat = read_flat_mesh(out / "flat-1.ply");
  EXPECT_NEAR(flat.height_mm, r.segments[0].length_mm, 1e-3);
  EXPECT_NEAR(flat.height_mm, study["segments"][0]["rectangle"]["height"].get<double>(), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Gca, RealColon, ::testing::ValuesIn(testing::kGcaSurfaces));

TEST(FlattenMesh, HandlesAndAClosedEndAreRemovedFirst) {
  testing::TempDir tmp;
  const PrecomputeResult r =
      run_flatten_mesh(gca("edin00020-rectum-sigmoid-genus3.vtk"), tmp.path() / "s");
  EXPECT_EQ(r.segments[0].genus_before, 3);
  EXPECT_EQ(r.segments[0].handles.size(), 3u);
}

// Distance from p to the polyline.
double distance_to_path(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector3d a = path[i], ab = path[i + 1] - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

TEST(FlattenMesh, DerivedCenterlineFollowsTheModelsMidlinePath) {
  const json midline = read_json(gca("edin00020-midline-path.json"));
  std::vector<Eigen::Vector3d> path;
  for (const auto& p : midline["points"]) path.emplace_back(p[0], p[1], p[2]);
  testing::TempDir tmp;
  const PrecomputeResult r =
      run_flatten_mesh(gca("edin00020-descending-tube.vtk"), tmp.path() / "s");
  const Centerline& c = r.segments[0].centerline;
  ASSERT_GT(c.size(), 10u);
  double sum = 0, radius = 0;
  // The ends (a radius from each loop) are where the level loops are cut obliquely.
  int counted = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    if (c.arclengths()[i] < c.radii()[i] || c.arclengths()[i] > c.length_mm() - c.radii()[i])
      continue;
    sum += distance_to_path(path, c.points()[i]);
    radius += c.radii()[i];
    ++counted;
  }
  ASSERT_GT(counted, 0);
  EXPECT_LT(sum / counted, 0.25 * radius / counted)
      << "mean distance " << sum / counted << ", mean radius " << radius / counted;
}

TEST(FlattenMesh, RectumHintChoosesTheEnd) {
  testing::TempDir tmp;
  const fs::path mesh = gca("edin00020-hepatic-flexure-small-tube.vtk");
  const PrecomputeResult a = run_flatten_mesh(mesh, tmp.path() / "a");
  FlattenMeshOptions o;
  o.annulus.rectum_hint_lps = a.segments[0].centerline.points().back();
  const PrecomputeResult b = run_flatten_mesh(mesh, tmp.path() / "b", o);
  EXPECT_LT(
      (b.segments[0].centerline.points().front() - a.segments[0].centerline.points().back()).norm(),
      (b.segments[0].centerline.points().front() - a.segments[0].centerline.points().front())
          .norm());
}

TEST(FlattenMesh, BadInputIsAClearErrorAndWritesNothing) {
  testing::TempDir tmp;
  const fs::path bad = tmp.path() / "bad.obj";
  std::ofstream(bad) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n";
  EXPECT_THROW(run_flatten_mesh(bad, tmp.path() / "s"), Error);  // a closed tetrahedron: no tube
  EXPECT_FALSE(fs::exists(tmp.path() / "s"));
  EXPECT_THROW(run_flatten_mesh(tmp.path() / "missing.vtk", tmp.path() / "s"), IoError);
  EXPECT_FALSE(fs::exists(tmp.path() / "s"));
}

}  // namespace
}  // namespace colonflat
