#pragma once
// Conformal flattening of the colon (the paper, section 3): the annulus M with boundary loops
// B0 (rectum) and B1 (cecum) maps angle-preservingly onto the rectangle [0, W] × [0, H],
// cut along a vertical trajectory.
#include <Eigen/Core>
#include <vector>

#include "core/common/progress.hpp"
#include "core/surface/surface_mesh.hpp"

namespace colonflat {

enum class ConformalFormulation {
  kAnnulus,         ///< harmonic φ (0 on B0, 1 on B1) and its conjugate ψ: half the unknowns
  kDoubleCovering,  ///< the paper's: double cover → genus 1, harmonic 1-form ω + i ω*
};

struct ConformalOptions {
  ConformalFormulation formulation = ConformalFormulation::kAnnulus;
  /// H: the rectangle's height (rectum → cecum) in mm, normally the centerline length.
  double height_mm = 1.0;
  /// The cut runs along the side of the colon facing this LPS direction (default anterior, −y),
  /// chosen at the rectum boundary and kept consistent across studies.
  Eigen::Vector3d cut_direction_lps{0.0, -1.0, 0.0};
};

struct DistortionReport {
  double qc_mean = 0;     ///< area-weighted mean of K = σmax/σmin per face
  double qc_p95 = 0, qc_max = 0;
  size_t flipped_faces = 0;
  double area_log_mean = 0, area_log_p5 = 0, area_log_p95 = 0;  ///< log((a2d/A2d)/(a3d/A3d))
  double modulus = 0;     ///< W / H
  double coverage = 0;    ///< 2D area of the mesh / rectangle area (≈ 1)
};

/// The cut mesh with its rectangle coordinates. The mesh has disk topology: vertices on the
/// seam are duplicated (one copy at u = 0, one at u = W).
struct FlatMap {
  SurfaceMesh mesh;                  ///< LPS mm, faces oriented as in the input
  std::vector<Eigen::Vector2d> uv;   ///< per vertex of `mesh`: u ∈ [0, W] around, v ∈ [0, H] along
  double width = 0, height = 0;
  DistortionReport distortion;
  std::vector<std::pair<std::string, double>> timings_s;  ///< per solve / step
};

/// Flattens `annulus` (a connected genus-0 mesh with exactly two boundary loops; `b0` is a
/// halfedge of the rectum loop, `b1` of the cecum loop). Preconditions: manifold, consistently
/// oriented, no degenerate faces. Throws TopologyError if the preconditions fail, SolverError if a
/// factorization fails. Distortion is measured and filled in.
FlatMap conformal_flatten(const SurfaceMesh& annulus, SurfaceMesh::HalfedgeHandle b0,
                          SurfaceMesh::HalfedgeHandle b1, const ConformalOptions& options = {},
                          const ProgressFn& progress = {});

/// Per-face quasi-conformal distortion, flips, area distortion, modulus and coverage of a map.
DistortionReport measure_distortion(const SurfaceMesh& mesh, const std::vector<Eigen::Vector2d>& uv,
                                    double width, double height);

}  // namespace colonflat
