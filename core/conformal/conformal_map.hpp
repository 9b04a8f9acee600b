#pragma once
// Conformal flattening of the colon (the paper, section 3): the annulus M with boundary loops
// B0 (rectum) and B1 (cecum) maps angle-preservingly onto the rectangle [0, W] × [0, H],
// cut along a vertical trajectory.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <utility>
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

/// Means and percentiles are weighted by 3D face area (the map's quality per mm² of colon wall,
/// whatever the meshing density).
struct DistortionReport {
  double qc_mean = 0;             ///< area-weighted mean of K = σmax/σmin per face
  double qc_p95 = 0, qc_max = 0;  ///< over the faces whose image is not degenerate
  /// Faces whose image has the opposite orientation (among those not degenerate).
  size_t flipped_faces = 0;
  /// Faces whose image is under 1e-6 of their share of the rectangle, of either sign: finger tips
  /// (stubs of cut strands, deep pockets), where a conformal map shrinks exponentially.
  size_t degenerate_faces = 0;
  /// log((a2d/A2d)/(a3d/A3d)), A the totals: 0 where a face keeps its share of the area.
  double area_log_mean = 0, area_log_p5 = 0, area_log_p95 = 0;
  double modulus = 0;   ///< W / H
  double coverage = 0;  ///< 2D area of the mesh / rectangle area (≈ 1)
};

/// What the stage did to the mesh and how close to conformal the discrete pair (φ, ψ) is.
struct ConformalStats {
  int negative_weights = 0;      ///< interior edges of the input with a negative cotan weight
  int chords_split = 0;          ///< interior edges joining two boundary vertices, split
  int chords_flipped = 0;        ///< … or flipped
  int caps_flipped = 0;          ///< faces with an angle above 160°, flipped away
  int sliver_faces_trimmed = 0;  ///< boundary fins and caps removed (boundary_repair.hpp)
  int boundary_edges_split = 0;  ///< boundary edges with an obtuse opposite corner, split
  long intrinsic_flips = 0;      ///< intrinsic Delaunay edge flips
  int refined_faces = 0;         ///< faces the first solves folded, refined and solved again
  double factor_nonzeros = 0;    ///< of the (last) Cholesky factor
  double factor_flops = 0;       ///< of that factorization
  std::string ordering;          ///< the fill-reducing ordering CHOLMOD kept
  /// ½∫|∇ψ − R∇φ|² / ∫dψ∧dφ: 0 for an exactly conformal pair, O(h²) for a good discretisation.
  double conformal_energy = 0;
};

/// Per vertex of a map: K = σmax/σmin and the log area factor log((a2d/A2d)/(a3d/A3d)) of the
/// faces around it, averaged weighted by 3D face area — what a distortion overlay shows.
/// Collapsed faces count as K = 1e6 and log factor −30.
struct VertexDistortion {
  std::vector<float> qc, log_area;
};

/// The cut mesh with its rectangle coordinates. The mesh has disk topology: vertices on the
/// seam are duplicated (one copy at u = 0, one at u = W). The map preserves the input's
/// orientation (with normals into the lumen, the image is the wall seen from inside).
struct FlatMap {
  SurfaceMesh mesh;                 ///< LPS mm, faces oriented as in the input
  std::vector<Eigen::Vector2d> uv;  ///< per vertex of `mesh`: u ∈ [0, W] around, v ∈ [0, H] along
  double width = 0, height = 0;
  /// Per vertex of `mesh`: the index of the input vertex it copies, or -1 for vertices the stage
  /// inserted (edge midpoints of the boundary repair, seam crossings).
  std::vector<int> input_vertex;
  std::vector<int> seam_twin;  ///< per vertex: its other copy across the seam, or -1
  DistortionReport distortion;
  VertexDistortion local;  ///< per vertex of `mesh`; unchanged when the map is scaled
  ConformalStats stats;
  std::vector<std::pair<std::string, double>> timings_s;  ///< per solve / step
};

/// Flattens `annulus` (a connected genus-0 mesh with exactly two boundary loops; `b0` is a
/// halfedge of the rectum loop, `b1` of the cecum loop). Preconditions: manifold, consistently
/// oriented, no zero-area faces. Throws TopologyError if the preconditions fail, SolverError if
/// a factorization fails. Distortion is measured and filled in.
///
/// The Laplacian is that of the intrinsic Delaunay triangulation (no negative weights, same
/// vertices). The output mesh is the input's, repaired where the map would otherwise collapse or
/// fold faces, then cut: boundary chords flipped or split, caps (> 160°) flipped, boundary
/// slivers (fins, needle or cap ears, caps on the boundary) trimmed, boundary edges with obtuse
/// opposite corners split, faces that still fold split and solved again (FlatMap::stats counts
/// each). Splits are at edge midpoints; flips move the surface by under 5% of an edge.
FlatMap conformal_flatten(const SurfaceMesh& annulus, SurfaceMesh::HalfedgeHandle b0,
                          SurfaceMesh::HalfedgeHandle b1, const ConformalOptions& options = {},
                          const ProgressFn& progress = {});

/// Keeps what repeated flattenings of one mesh share — the repaired mesh, its intrinsic Delaunay
/// triangulation, the factorization and the harmonic fields — so that another height or cut
/// direction costs only the cut and the metrics (the style of geometry-central's solvers).
class ConformalSolver {
 public:
  /// Checks, repairs and triangulates the annulus, factorizes and solves for φ and ψ with
  /// options.formulation. Throws as conformal_flatten.
  ConformalSolver(const SurfaceMesh& annulus, SurfaceMesh::HalfedgeHandle b0,
                  SurfaceMesh::HalfedgeHandle b1, const ConformalOptions& options = {},
                  const ProgressFn& progress = {});
  ~ConformalSolver();
  ConformalSolver(ConformalSolver&&) noexcept;
  ConformalSolver& operator=(ConformalSolver&&) noexcept;

  /// The map with the constructor's height and cut direction.
  [[nodiscard]] FlatMap flatten() const;
  /// The map with another height (mm) and cut direction (LPS); the fields are reused.
  [[nodiscard]] FlatMap flatten(double height_mm, const Eigen::Vector3d& cut_direction_lps) const;

  /// The conformal modulus W / H.
  [[nodiscard]] double modulus() const;
  /// The harmonic function with the given values at the boundary vertices of the repaired mesh
  /// (indexed as `repaired_input_vertex`; interior entries are ignored), solved with the kept
  /// factorization. Annulus formulation only (throws InvalidInputError otherwise).
  [[nodiscard]] Eigen::VectorXd harmonic_extension(const Eigen::VectorXd& values) const;
  /// Per vertex of the repaired mesh: the input vertex it is, or -1 for an inserted midpoint.
  [[nodiscard]] const std::vector<int>& repaired_input_vertex() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Per-face quasi-conformal distortion, flips, area distortion, modulus and coverage of a map.
DistortionReport measure_distortion(const SurfaceMesh& mesh, const std::vector<Eigen::Vector2d>& uv,
                                    double width, double height);

}  // namespace colonflat
