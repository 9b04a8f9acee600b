// The conformal stage against analytic truth: cylinders (exactly 2πR × L), surfaces of
// revolution (modulus 2π / ∫√(1+r′²)/r dz), the two formulations against each other, bad
// triangulations, real colon tubes, the cut's topology and bad input.
#include "core/conformal/conformal_map.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <tuple>

#include "core/common/errors.hpp"
#include "core/conformal/halfedge_mesh.hpp"
#include "core/conformal/intrinsic_delaunay.hpp"
#include "core/surface/mesh_io.hpp"
#include "tests/core/conformal/tube_meshes.hpp"

namespace colonflat {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using testing::Tube;
constexpr double kPi = std::numbers::pi;

void print_report(const char* name, const FlatMap& map) {
  const DistortionReport& d = map.distortion;
  std::printf(
      "  %-44s V=%zu F=%zu  W/H=%.6f  K mean %.5f p95 %.5f max %.4f  flips %zu degen %zu  "
      "log-area p5 %.3f p95 %.3f  coverage %.9f  Ec %.2e  (neg.w %d, chords split %d flipped %d, "
      "slivers %d, caps %d, bsplit %d, refined %d, flips %ld)\n",
      name, map.mesh.n_vertices(), map.mesh.n_faces(), d.modulus, d.qc_mean, d.qc_p95, d.qc_max,
      d.flipped_faces, d.degenerate_faces, d.area_log_p5, d.area_log_p95, d.coverage,
      map.stats.conformal_energy, map.stats.negative_weights, map.stats.chords_split,
      map.stats.chords_flipped, map.stats.sliver_faces_trimmed, map.stats.caps_flipped,
      map.stats.boundary_edges_split, map.stats.refined_faces, map.stats.intrinsic_flips);
}

Vector3d point(const SurfaceMesh& mesh, SurfaceMesh::VertexHandle v) {
  const auto& p = mesh.point(v);
  return {p[0], p[1], p[2]};
}

int boundary_loop_count(const SurfaceMesh& mesh) {
  return int(testing::boundary_loops(mesh).size());
}

// Every face keeps its orientation and area, the image fills the rectangle exactly once, and
// the cut mesh is a disk.
void expect_valid_map(const FlatMap& map) {
  const SurfaceMesh& m = map.mesh;
  EXPECT_EQ(long(m.n_vertices()) - long(m.n_edges()) + long(m.n_faces()), 1) << "χ of a disk";
  EXPECT_EQ(boundary_loop_count(m), 1);
  EXPECT_EQ(map.distortion.flipped_faces, 0u);
  EXPECT_EQ(map.distortion.degenerate_faces, 0u);
  EXPECT_NEAR(map.distortion.coverage, 1.0, 1e-9);
  ASSERT_EQ(map.uv.size(), map.mesh.n_vertices());
  for (const Vector2d& uv : map.uv) {
    EXPECT_GE(uv.x(), -1e-9 * map.width);
    EXPECT_LE(uv.x(), map.width * (1 + 1e-9));
    EXPECT_GE(uv.y(), 0.0);
    EXPECT_LE(uv.y(), map.height);
  }
}

FlatMap flatten(const Tube& t, double height, ConformalFormulation formulation) {
  ConformalOptions options;
  options.height_mm = height;
  options.formulation = formulation;
  return conformal_flatten(t.mesh, t.b0, t.b1, options);
}

// ---- analytic surfaces ---------------------------------------------------------------------

TEST(ConformalFlatten, CylinderMapsToExactly2PiRByL) {
  const double radius = 10, length = 40;
  const Tube t = testing::cylinder(radius, length, 128);
  for (auto formulation : {ConformalFormulation::kAnnulus, ConformalFormulation::kDoubleCovering}) {
    const FlatMap map = flatten(t, length, formulation);
    print_report(formulation == ConformalFormulation::kAnnulus ? "cylinder (annulus)"
                                                               : "cylinder (double covering)",
                 map);
    EXPECT_NEAR(map.width / (2 * kPi * radius), 1.0, 1e-3);
    EXPECT_DOUBLE_EQ(map.height, length);
    EXPECT_NEAR(map.distortion.qc_mean, 1.0, 2e-3);
    EXPECT_LT(map.distortion.qc_max, 1.01);
    EXPECT_NEAR(map.distortion.area_log_mean, 0.0, 1e-3);
    expect_valid_map(map);
    for (const auto v : map.mesh.vertices())  // v is the height along the axis
      ASSERT_NEAR(map.uv[size_t(v.idx())].y(), point(map.mesh, v).z(), 1e-6 * length);
  }
}

struct Revolution {
  double radius = 10, length = 60;
  [[nodiscard]] double r(double z) const {
    return radius * (1 + 0.3 * std::sin(2 * kPi * z / length));
  }
  [[nodiscard]] double dr(double z) const {
    return radius * 0.3 * 2 * kPi / length * std::cos(2 * kPi * z / length);
  }
  [[nodiscard]] Tube tube(int around) const {
    return testing::tube_of(
        testing::revolution_grid([this](double z) { return r(z); }, length, radius, around));
  }
  /// W / H of the exact surface: it is conformally [0, 2π] × [0, T], T = ∫ √(1 + r′²) / r dz.
  [[nodiscard]] double modulus() const {
    return 2 * kPi /
           testing::revolution_conformal_height([this](double z) { return r(z); },
                                                [this](double z) { return dr(z); }, length);
  }
};

// We compare W / H = P (the flux of ∇φ, φ = 0 → 1 from end to end) with 2π / T: the height
// parameter is H = options.height_mm, so W = P · H; the exact annulus is [0, 2π] × [0, T].
TEST(ConformalFlatten, SurfaceOfRevolutionModulusConvergesUnderRefinement) {
  const Revolution rev;
  const double exact = rev.modulus();
  double previous = 1e9;
  for (int around : {56, 112, 224}) {
    const Tube t = rev.tube(around);
    const FlatMap map = flatten(t, rev.length, ConformalFormulation::kAnnulus);
    const double error = std::abs(map.distortion.modulus / exact - 1);
    char name[64];
    std::snprintf(name, sizeof name, "revolution %d around (rel. error %.2e)", around, error);
    print_report(name, map);
    expect_valid_map(map);
    EXPECT_LT(error, previous * 0.5) << "the modulus error must drop under refinement";
    if (map.mesh.n_faces() > 90000) {
      EXPECT_LT(error, 5e-3);
    }
    previous = error;
  }
}

// Both formulations on the same repaired mesh: the modulus agrees to rounding (both are E(φ)),
// the coordinates to the discretisation error of ψ's boundary treatment (Dirichlet data from the
// flux vs. the double covering's natural Neumann condition).
void expect_formulations_agree(const Tube& t, double height, double uv_tolerance) {
  const FlatMap a = flatten(t, height, ConformalFormulation::kAnnulus);
  const FlatMap d = flatten(t, height, ConformalFormulation::kDoubleCovering);
  EXPECT_NEAR(a.distortion.modulus / d.distortion.modulus, 1.0, 1e-3);
  EXPECT_NEAR(a.distortion.modulus / d.distortion.modulus, 1.0, 1e-9) << "both are E(φ)";
  std::map<int, Vector2d> by_input;
  for (size_t v = 0; v < d.uv.size(); ++v)
    if (d.input_vertex[v] >= 0 && d.seam_twin[v] < 0) by_input[d.input_vertex[v]] = d.uv[v];
  double du = 0, dv = 0;
  size_t compared = 0;
  for (size_t v = 0; v < a.uv.size(); ++v) {
    const auto it = by_input.find(a.input_vertex[v]);
    if (a.input_vertex[v] < 0 || a.seam_twin[v] >= 0 || it == by_input.end()) continue;
    // Both cuts start at the same B0 vertex; away from the seam u cannot wrap.
    double diff = a.uv[v].x() - it->second.x();
    diff -= a.width * std::round(diff / a.width);
    du = std::max(du, std::abs(diff));
    dv = std::max(dv, std::abs(a.uv[v].y() - it->second.y()));
    ++compared;
  }
  std::printf("  formulations: modulus %.12f vs %.12f, max |du|/W %.2e, max |dv|/H %.2e (%zu)\n",
              a.distortion.modulus, d.distortion.modulus, du / a.width, dv / height, compared);
  EXPECT_GT(compared, a.uv.size() / 2);
  EXPECT_LT(du / a.width, uv_tolerance);
  EXPECT_LT(dv / height, 1e-8);
  expect_valid_map(a);
  expect_valid_map(d);
}

TEST(ConformalFlatten, FormulationsAgreeOnASurfaceOfRevolution) {
  const Revolution rev;
  expect_formulations_agree(rev.tube(80), rev.length, 2e-3);
}

TEST(ConformalFlatten, FormulationsAgreeOnABumpyCurvedTube) {
  const testing::GridTube g = testing::bumpy_grid(64, 200, 12, 150);
  expect_formulations_agree(testing::tube_of(g), 150, 2e-3);
}

// ---- bad triangulations --------------------------------------------------------------------

TEST(ConformalFlatten, BadTriangulationFlattensWithoutFlipsOrCollapsedFaces) {
  const double radius = 10, length = 20;
  const Tube t = testing::bad_cylinder(radius, length, 48, 60, 6);
  for (auto formulation : {ConformalFormulation::kAnnulus, ConformalFormulation::kDoubleCovering}) {
    const FlatMap map = flatten(t, length, formulation);
    print_report("bad cylinder", map);
    EXPECT_GT(map.stats.negative_weights, 0);
    EXPECT_GT(map.stats.chords_flipped, 0) << "the tall ears";
    EXPECT_GT(map.stats.sliver_faces_trimmed, 0) << "the flat ears";
    EXPECT_EQ(map.stats.chords_split + map.stats.chords_flipped + map.stats.sliver_faces_trimmed,
              12);
    EXPECT_GT(map.stats.intrinsic_flips, 0);
    expect_valid_map(map);
    // The ears stick out of the cylinder, so the modulus is a little less than 2πR / L.
    EXPECT_NEAR(map.distortion.modulus / (2 * kPi * radius / length), 1.0, 0.05);
  }
}

// Flips change edge lengths only: the surface's area and each vertex's angle sum stay, and every
// interior edge ends with a non-negative cotan weight.
TEST(IntrinsicDelaunay, FlipsAwayNegativeWeightsAndKeepTheMetric) {
  const Tube t = testing::bad_cylinder(10, 20, 48, 60, 0);
  const conformal::TriMesh arrays = conformal::tri_mesh_from(t.mesh);
  const conformal::Halfedges he =
      conformal::build_halfedges(arrays.triangles, int(arrays.points.size()));
  conformal::IntrinsicTriangulation tri = conformal::intrinsic_from(arrays.points, he);
  auto measure = [](const conformal::IntrinsicTriangulation& x) {
    double area = 0;
    std::vector<double> angle(size_t(x.he.num_vertices), 0.0);
    int negative = 0;
    for (int f = 0; f < x.he.num_faces(); ++f) area += x.face_area(f);
    for (int h = 0; h < x.he.num_halfedges(); ++h) {
      // The angle at the tail of prev(h), opposite h.
      angle[size_t(x.he.tail[size_t(conformal::Halfedges::prev(h))])] +=
          std::atan2(1.0, x.cot_opposite(h));
      if (!x.he.is_boundary(h) && x.he.is_canonical(h) && x.weight(h) < -1e-10) ++negative;
    }
    return std::make_tuple(area, angle, negative);
  };
  const auto [area0, angle0, negative0] = measure(tri);
  const long flips = conformal::flip_to_delaunay(tri);
  const auto [area1, angle1, negative1] = measure(tri);
  EXPECT_GT(negative0, 1000);
  EXPECT_GT(flips, 0);
  EXPECT_EQ(negative1, 0);
  EXPECT_NEAR(area1 / area0, 1.0, 1e-12);
  for (size_t v = 0; v < angle0.size(); ++v) ASSERT_NEAR(angle1[v], angle0[v], 1e-9);
}

// ---- real colon tubes ----------------------------------------------------------------------

class RealTube : public ::testing::TestWithParam<const char*> {};

TEST_P(RealTube, FlattensWithoutFlips) {
  const std::filesystem::path path =
      std::filesystem::path(COLONFLAT_GCA_DATA) / GetParam();
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing (tests/data/gca)";
  const SurfaceMesh mesh = read_mesh(path);
  const auto loops = testing::boundary_loops(mesh);
  ASSERT_EQ(loops.size(), 2u);
  ConformalOptions options;
  options.height_mm = 100;
  const FlatMap map = conformal_flatten(mesh, loops[0], loops[1], options);
  print_report(GetParam(), map);
  expect_valid_map(map);
  EXPECT_LT(map.distortion.qc_mean, 1.2);
  options.formulation = ConformalFormulation::kDoubleCovering;
  const FlatMap d = conformal_flatten(mesh, loops[0], loops[1], options);
  EXPECT_NEAR(d.distortion.modulus / map.distortion.modulus, 1.0, 1e-9);
  expect_valid_map(d);
}

INSTANTIATE_TEST_SUITE_P(Gca, RealTube,
                         ::testing::Values("edin00020-descending-tube.vtk",
                                           "edin00060-descending-sigmoid-tube.vtk",
                                           "edin00060-ascending-tube.vtk",
                                           "edin00060-transverse-tube.vtk",
                                           "edin00020-hepatic-flexure-small-tube.vtk"),
                         [](const auto& info) {
                           std::string name = info.param;
                           name = name.substr(0, name.find('.'));
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

// ---- the cut -------------------------------------------------------------------------------

TEST(ConformalFlatten, CutMakesADiskWithEverySeamVertexTwiceAtUZeroAndW) {
  const testing::GridTube g = testing::bumpy_grid(48, 120, 12, 100);
  const Tube t = testing::tube_of(g);
  const FlatMap map = flatten(t, 100, ConformalFormulation::kAnnulus);
  const SurfaceMesh& m = map.mesh;
  EXPECT_EQ(long(m.n_vertices()) - long(m.n_edges()) + long(m.n_faces()), 1) << "χ of a disk";
  EXPECT_EQ(boundary_loop_count(m), 1);
  size_t seam = 0;
  for (size_t v = 0; v < map.uv.size(); ++v) {
    const int w = map.seam_twin[v];
    if (w < 0) continue;
    ++seam;
    ASSERT_EQ(map.seam_twin[size_t(w)], int(v));
    const Vector2d a = map.uv[v], b = map.uv[size_t(w)];
    EXPECT_EQ(std::min(a.x(), b.x()), 0.0);
    EXPECT_EQ(std::max(a.x(), b.x()), map.width);
    EXPECT_EQ(a.y(), b.y());
    EXPECT_EQ(point(m, m.vertex_handle(unsigned(v))), point(m, m.vertex_handle(unsigned(w))));
  }
  EXPECT_GE(seam, 2 * 120u) << "the seam crosses every ring";
  // The rectangle's edges: the boundary of the disk runs along u ∈ {0, W} or v ∈ {0, H}.
  for (const auto v : m.vertices()) {
    if (!m.is_boundary(v)) continue;
    const Vector2d uv = map.uv[size_t(v.idx())];
    const bool on_edge = uv.x() == 0 || uv.x() == map.width || uv.y() == 0 || uv.y() == map.height;
    EXPECT_TRUE(on_edge) << uv.transpose();
  }
  expect_valid_map(map);
}

TEST(ConformalFlatten, CutStartsAtTheRectumPointFurthestAlongTheCutDirection) {
  const Tube t = testing::cylinder(10, 30, 64);
  for (const Vector3d& dir : {Vector3d(0, -1, 0), Vector3d(1, 0, 0), Vector3d(-0.6, 0.8, 0)}) {
    ConformalOptions options;
    options.height_mm = 30;
    options.cut_direction_lps = dir;
    const FlatMap map = conformal_flatten(t.mesh, t.b0, t.b1, options);
    double best = -1e9, start = -1e9;
    for (const auto v : map.mesh.vertices()) {
      const Vector2d uv = map.uv[size_t(v.idx())];
      if (uv.y() != 0) continue;
      best = std::max(best, point(map.mesh, v).dot(dir));
      if (uv.x() == 0) start = point(map.mesh, v).dot(dir);
    }
    EXPECT_DOUBLE_EQ(start, best);
  }
}

// ---- the solver class ----------------------------------------------------------------------

TEST(ConformalSolver, ReusesItsFieldsAndFactorization) {
  const Revolution rev;
  const Tube t = rev.tube(60);
  ConformalOptions options;
  options.height_mm = 60;
  const ConformalSolver solver(t.mesh, t.b0, t.b1, options);
  const FlatMap a = solver.flatten();
  const FlatMap b = solver.flatten(120, Vector3d(1, 0, 0));
  EXPECT_DOUBLE_EQ(b.width / b.height, a.width / a.height);
  EXPECT_DOUBLE_EQ(b.height, 120);
  EXPECT_NEAR(a.distortion.qc_mean, b.distortion.qc_mean, 1e-3);
  // The kept factorization interpolates harmonically: boundary values 0 / 1 give φ = v / H.
  const std::vector<int>& input = solver.repaired_input_vertex();
  Eigen::VectorXd values = Eigen::VectorXd::Zero(Eigen::Index(input.size()));
  for (size_t v = 0; v < input.size(); ++v) {
    if (input[v] < 0) continue;  // an inserted midpoint: interior
    const auto& p = t.mesh.point(t.mesh.vertex_handle(unsigned(input[v])));
    values[Eigen::Index(v)] = p[2] > 0.5 * rev.length ? 1.0 : 0.0;
  }
  const Eigen::VectorXd phi = solver.harmonic_extension(values);
  for (size_t v = 0; v < a.uv.size(); ++v)
    if (a.input_vertex[v] >= 0) {
      size_t k = 0;
      while (input[k] != a.input_vertex[v]) ++k;
      ASSERT_NEAR(phi[Eigen::Index(k)] * a.height, a.uv[v].y(), 1e-9 * a.height);
    }
}

// ---- bad input -----------------------------------------------------------------------------

TEST(ConformalFlatten, RejectsMeshesThatAreNotAnnuli) {
  const SurfaceMesh closed = testing::capped_cylinder(2, 0);
  const SurfaceMesh one_loop = testing::capped_cylinder(1, 0);
  const SurfaceMesh three_loops = testing::capped_cylinder(0, 1);
  EXPECT_EQ(boundary_loop_count(one_loop), 1);
  EXPECT_EQ(boundary_loop_count(three_loops), 3);
  const SurfaceMesh::HalfedgeHandle none;
  EXPECT_THROW(conformal_flatten(closed, none, none), TopologyError);
  const auto one = testing::boundary_loops(one_loop);
  EXPECT_THROW(conformal_flatten(one_loop, one[0], one[0]), TopologyError);
  const auto three = testing::boundary_loops(three_loops);
  EXPECT_THROW(conformal_flatten(three_loops, three[0], three[1]), TopologyError);
  const SurfaceMesh open = testing::capped_cylinder(0, 0);
  const auto two = testing::boundary_loops(open);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_THROW(conformal_flatten(open, two[0], two[0]), TopologyError) << "b0, b1 on one loop";
  EXPECT_THROW(conformal_flatten(open, two[0], none), TopologyError);
  EXPECT_NO_THROW(conformal_flatten(open, two[0], two[1]));
}

}  // namespace
}  // namespace colonflat
