// The flattened phantom colon (flat-<id>.ply and study.json's map record) against truth.json:
// the rectangle's size, the distortion targets, and every polyp once, with its shape kept.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <fstream>
#include <numeric>

#include "core/phantom/phantom_truth.hpp"
#include "core/study/flat_mesh_file.hpp"
#include "tests/support/json_file.hpp"
#include "tests/support/study_cache.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

using testing::read_json;

class FlatPhantom : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path dir = testing::small_study_dir();
    study_ = new json(read_json(dir / "study.json"));
    flat_ = new FlatMeshFile(read_flat_mesh(dir / "flat-1.ply"));
    truth_ =
        new phantom::PhantomTruth(phantom::read_truth(testing::small_phantom_dir() / "truth.json"));
  }
  static void TearDownTestSuite() {
    delete study_;
    delete flat_;
    delete truth_;
  }
  static const json& segment() { return (*study_)["segments"][0]; }
  static json* study_;
  static FlatMeshFile* flat_;
  static phantom::PhantomTruth* truth_;
};
json* FlatPhantom::study_ = nullptr;
FlatMeshFile* FlatPhantom::flat_ = nullptr;
phantom::PhantomTruth* FlatPhantom::truth_ = nullptr;

TEST_F(FlatPhantom, RectangleIsTheCenterlineLengthByItsConformalWidth) {
  const json& s = segment();
  const double width = s["rectangle"]["width"], height = s["rectangle"]["height"];
  EXPECT_NEAR(height, s["length_mm"].get<double>(), 1e-6);
  EXPECT_NEAR(height, truth_->colon_length_mm, 0.02 * truth_->colon_length_mm);
  EXPECT_NEAR(width / height, s["distortion"]["modulus"].get<double>(), 1e-9);
  // A tube's conformal width is 2π·(harmonic mean of its radius, roughly): 15–30 mm here.
  EXPECT_GT(width, 2 * M_PI * 15);
  EXPECT_LT(width, 2 * M_PI * 30);
  EXPECT_FLOAT_EQ(float(flat_->width_mm), float(width));
  EXPECT_FLOAT_EQ(float(flat_->height_mm), float(height));
  EXPECT_EQ((*study_)["rectangle"], s["rectangle"]);
}

TEST_F(FlatPhantom, MeetsTheDistortionTargets) {
  const json& d = segment()["distortion"];
  EXPECT_LE(d["qc_mean"].get<double>(), 1.05);
  EXPECT_LE(d["qc_p95"].get<double>(), 1.25);
  EXPECT_EQ(d["flipped_faces"].get<int>(), 0);
  EXPECT_NEAR(d["coverage"].get<double>(), 1.0, 1e-3);
  // Collapsed only at finger tips (cut strands' stubs): a small share of the wall.
  EXPECT_LT(d["degenerate_faces"].get<double>(), 0.02 * double(flat_->triangles.size()));
}

TEST_F(FlatPhantom, EveryVertexLiesInTheRectangleWithACameraOnTheCenterline) {
  const double w = flat_->width_mm, h = flat_->height_mm;
  for (size_t v = 0; v < flat_->uv.size(); ++v) {
    ASSERT_GE(flat_->uv[v].x(), -1e-3 * w);
    ASSERT_LE(flat_->uv[v].x(), w * (1 + 1e-6));
    ASSERT_GE(flat_->uv[v].y(), -1e-3);
    ASSERT_LE(flat_->uv[v].y(), h * (1 + 1e-6));
    ASSERT_GE(flat_->arclength_mm[v], 0);
    ASSERT_LE(flat_->arclength_mm[v], h + 1e-3);
  }
}

// The faces of a polyp's footprint — all corners within the head's radius (+1 mm of meshing
// tolerance) of its centre — and their vertices.
struct Footprint {
  std::vector<size_t> faces;
  std::vector<int32_t> vertices;
};

Footprint footprint_of(const FlatMeshFile& flat, const phantom::PolypTruth& p) {
  const Eigen::Vector3f c = p.center_lps.cast<float>();
  const float r = float(p.radius_mm + 1.0);
  std::vector<char> inside(flat.position_lps.size(), 0);
  Footprint out;
  for (size_t v = 0; v < inside.size(); ++v)
    if ((flat.position_lps[v] - c).norm() <= r) {
      inside[v] = 1;
      out.vertices.push_back(int32_t(v));
    }
  for (size_t f = 0; f < flat.triangles.size(); ++f) {
    const auto& t = flat.triangles[f];
    if (inside[size_t(t[0])] && inside[size_t(t[1])] && inside[size_t(t[2])])
      out.faces.push_back(f);
  }
  return out;
}

// Connected pieces of the footprint in the flat mesh, where the two copies of a seam vertex (same
// 3D point, u = 0 and u = W) join their pieces: the viewer wraps around the cut.
int pieces_joined_across_the_seam(const FlatMeshFile& flat, const Footprint& fp) {
  std::vector<int32_t> parent(flat.position_lps.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int32_t(int32_t)> root = [&](int32_t v) {
    return parent[size_t(v)] == v ? v : parent[size_t(v)] = root(parent[size_t(v)]);
  };
  auto join = [&](int32_t a, int32_t b) { parent[size_t(root(a))] = root(b); };
  for (size_t f : fp.faces) {
    join(flat.triangles[f][0], flat.triangles[f][1]);
    join(flat.triangles[f][1], flat.triangles[f][2]);
  }
  for (size_t i = 0; i < fp.vertices.size(); ++i)
    for (size_t j = i + 1; j < fp.vertices.size(); ++j)
      if ((flat.position_lps[size_t(fp.vertices[i])] - flat.position_lps[size_t(fp.vertices[j])])
              .norm() < 1e-4f)
        join(fp.vertices[i], fp.vertices[j]);
  std::set<int32_t> roots;
  for (size_t f : fp.faces) roots.insert(root(flat.triangles[f][0]));
  return int(roots.size());
}

// √(λmax/λmin) of the covariance of 2D points: the ratio of the principal axes.
double axis_ratio(const std::vector<Eigen::Vector2d>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p / double(points.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  const Eigen::Vector2d l = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues();
  return std::sqrt(l(1) / l(0));
}

TEST_F(FlatPhantom, EveryPolypAppearsOnceAndKeepsItsShape) {
  ASSERT_FALSE(truth_->polyps.empty());
  const double w = flat_->width_mm;
  for (const auto& p : truth_->polyps) {
    SCOPED_TRACE("polyp " + std::to_string(p.id));
    const Footprint fp = footprint_of(*flat_, p);
    ASSERT_GE(fp.faces.size(), 10u);
    EXPECT_EQ(pieces_joined_across_the_seam(*flat_, fp), 1);
    // 3D: the footprint seen along the wall normal (its tangent-plane projection).
    const Eigen::Vector3d n = p.normal_lps.normalized();
    const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
    std::vector<Eigen::Vector2d> in3d, in2d;
    const float u_ref = flat_->uv[size_t(fp.vertices[0])].x();
    for (int32_t v : fp.vertices) {
      const Eigen::Vector3d q = flat_->position_lps[size_t(v)].cast<double>() - p.base_lps;
      in3d.emplace_back(q.dot(e1), q.dot(e2));
      Eigen::Vector2d uv = flat_->uv[size_t(v)].cast<double>();
      uv.x() -= w * std::round((uv.x() - u_ref) / w);  // one side of the seam
      in2d.push_back(uv);
    }
    const double r3 = axis_ratio(in3d), r2 = axis_ratio(in2d);
    EXPECT_NEAR(r2 / r3, 1.0, 0.15) << "3D axis ratio " << r3 << ", 2D " << r2;
  }
}

}  // namespace
}  // namespace colonflat
