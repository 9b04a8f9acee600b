// The stage's pipeline: check → repair + intrinsic Delaunay → (φ, ψ) by either formulation →
// cut along a trajectory → metrics.
#include "core/conformal/conformal_map.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/errors.hpp"
#include "core/conformal/annulus.hpp"
#include "core/conformal/annulus_fields.hpp"
#include "core/conformal/boundary_repair.hpp"
#include "core/conformal/distortion.hpp"
#include "core/conformal/double_covering.hpp"
#include "core/conformal/trajectory_cut.hpp"

namespace colonflat {

using namespace conformal;

namespace {
// Folds left after this many refinements are reported (flipped_faces), not hidden.
constexpr int kMaxRefinements = 4;
}  // namespace

struct ConformalSolver::Impl {
  ConformalOptions options;
  Annulus annulus;
  std::shared_ptr<const IntrinsicTriangulation> tri;
  std::unique_ptr<AnnulusFields> fields;  ///< only for the annulus formulation
  HarmonicPair pair;
  ConformalStats stats;
  Timings timings;
};

ConformalSolver::ConformalSolver(const SurfaceMesh& annulus, SurfaceMesh::HalfedgeHandle b0,
                                 SurfaceMesh::HalfedgeHandle b1, const ConformalOptions& options,
                                 const ProgressFn& progress)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = options;
  if (!(options.height_mm > 0) || !std::isfinite(options.height_mm))
    throw InvalidInputError("conformal: height_mm must be positive");
  Stopwatch watch;
  report_progress(progress, "conformal: checking the mesh", 0.0);
  s.annulus = annulus_from(annulus, b0, b1);
  watch.record(s.timings, "check");
  // Repair, triangulate and solve; where the map still folds a face (near sharp boundary
  // corners of coarse real meshes), split it and solve again: the new vertices get their own
  // harmonic values, and the finer map converges to the smooth one, which folds nothing.
  RepairStats repair;
  for (int pass = 0;; ++pass) {
    report_progress(progress, "conformal: intrinsic Delaunay triangulation", 0.1);
    s.tri =
        std::make_shared<const IntrinsicTriangulation>(repair_and_triangulate(s.annulus, repair));
    watch.record(s.timings, "delaunay");
    report_progress(progress, "conformal: factorizing", 0.2);
    if (options.formulation == ConformalFormulation::kAnnulus) {
      s.fields = std::make_unique<AnnulusFields>(s.tri, s.annulus.loop_of, s.timings);
      report_progress(progress, "conformal: solving", 0.7);
      s.pair = s.fields->solve(s.timings);
    } else {
      s.pair = double_covering_pair(*s.tri, s.annulus.loop_of, s.timings);
    }
    watch.lap();
    const std::vector<char> folded = folded_faces(s.annulus.mesh, s.pair);
    const auto count = std::count(folded.begin(), folded.end(), char(1));
    watch.record(s.timings, "fold_check");
    if (count == 0 || pass == kMaxRefinements) break;
    s.stats.refined_faces += int(count);
    split_longest_edges(s.annulus, folded);
    watch.record(s.timings, "refine");
  }
  s.stats.negative_weights = repair.negative_weights_before;
  s.stats.chords_split = repair.chords_split;
  s.stats.chords_flipped = repair.chords_flipped;
  s.stats.caps_flipped = repair.caps_flipped;
  s.stats.sliver_faces_trimmed = repair.sliver_faces_trimmed;
  s.stats.boundary_edges_split = repair.boundary_edges_split;
  s.stats.intrinsic_flips = repair.flips;
  s.stats.conformal_energy = s.pair.conformal_energy;
  s.stats.factor_nonzeros = s.pair.factor_nonzeros;
  s.stats.factor_flops = s.pair.factor_flops;
  s.stats.ordering = s.pair.nested_dissection ? "nested dissection" : "AMD";
  if (!(s.pair.period > 0) || !std::isfinite(s.pair.period))
    throw SolverError("conformal: the conformal modulus is not a positive number");
  report_progress(progress, "conformal: fields solved", 0.9);
}

ConformalSolver::~ConformalSolver() = default;
ConformalSolver::ConformalSolver(ConformalSolver&&) noexcept = default;
ConformalSolver& ConformalSolver::operator=(ConformalSolver&&) noexcept = default;

FlatMap ConformalSolver::flatten() const {
  return flatten(impl_->options.height_mm, impl_->options.cut_direction_lps);
}

FlatMap ConformalSolver::flatten(double height_mm, const Eigen::Vector3d& cut_direction_lps) const {
  const Impl& s = *impl_;
  if (!(height_mm > 0) || !std::isfinite(height_mm))
    throw InvalidInputError("conformal: height_mm must be positive");
  FlatMap map;
  map.timings_s = s.timings;
  Stopwatch watch;
  CutMesh cut = cut_along_trajectory(s.annulus, s.pair, cut_direction_lps, height_mm);
  watch.record(map.timings_s, "cut");
  map.height = height_mm;
  map.width = s.pair.period * height_mm;
  map.distortion =
      measure_distortion(cut.points, cut.triangles, cut.uv, map.width, map.height, &map.local);
  watch.record(map.timings_s, "metrics");
  map.mesh = surface_mesh_from(cut.points, cut.triangles);
  map.uv = std::move(cut.uv);
  map.input_vertex = std::move(cut.source_vertex);
  map.seam_twin = std::move(cut.seam_twin);
  map.stats = s.stats;
  watch.record(map.timings_s, "output_mesh");
  return map;
}

double ConformalSolver::modulus() const { return impl_->pair.period; }

Eigen::VectorXd ConformalSolver::harmonic_extension(const Eigen::VectorXd& values) const {
  if (!impl_->fields)
    throw InvalidInputError("conformal: harmonic_extension needs the annulus formulation");
  if (values.size() != Eigen::Index(impl_->annulus.mesh.points.size()))
    throw InvalidInputError("conformal: harmonic_extension needs one value per repaired vertex");
  return impl_->fields->harmonic_extension(values);
}

const std::vector<int>& ConformalSolver::repaired_input_vertex() const {
  return impl_->annulus.mesh.source_vertex;
}

FlatMap conformal_flatten(const SurfaceMesh& annulus, SurfaceMesh::HalfedgeHandle b0,
                          SurfaceMesh::HalfedgeHandle b1, const ConformalOptions& options,
                          const ProgressFn& progress) {
  const ConformalSolver solver(annulus, b0, b1, options, progress);
  report_progress(progress, "conformal: cutting", 0.95);
  FlatMap map = solver.flatten();
  report_progress(progress, "conformal: done", 1.0);
  return map;
}

}  // namespace colonflat
