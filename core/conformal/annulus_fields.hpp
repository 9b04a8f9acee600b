#pragma once
// The direct annulus formulation. φ: harmonic, 0 on B0, 1 on B1. ψ: its conjugate, found on the
// same interior unknowns so that both share one factorization: its boundary values come from
// integrating the discrete flux of ∇φ along B0 and B1 (the discrete ∂ψ/∂s = ∂φ/∂n), it jumps by
// P = ∮ *dφ across a dual cut, and the one free constant (the twist between the two loops) is the
// one of least Dirichlet energy, i.e. the ψ whose gradient is nearest to the rotated ∇φ.
#include <memory>
#include <vector>

#include "core/conformal/harmonic_pair.hpp"
#include "core/conformal/intrinsic_delaunay.hpp"
#include "core/conformal/sparse_cholesky.hpp"
#include "core/conformal/stopwatch.hpp"

namespace colonflat::conformal {

class AnnulusFields {
 public:
  /// Assembles and factorizes the interior cotangent Laplacian of `tri` (an intrinsic Delaunay
  /// triangulation; `loop_of` per vertex as in Annulus). Throws SolverError.
  AnnulusFields(std::shared_ptr<const IntrinsicTriangulation> tri, std::vector<int> loop_of,
                Timings& timings);

  /// Solves for φ and ψ (two back-substitutions).
  [[nodiscard]] HarmonicPair solve(Timings& timings) const;

  /// The harmonic function with the given values on the boundary vertices (interior entries of
  /// `values` are ignored), with the kept factorization.
  [[nodiscard]] Eigen::VectorXd harmonic_extension(const Eigen::VectorXd& values) const;

 private:
  [[nodiscard]] Eigen::VectorXd extend(const Eigen::VectorXd& values,
                                       const std::vector<double>* kappa, double period) const;
  [[nodiscard]] Eigen::VectorXd boundary_flux(const Eigen::VectorXd& phi) const;
  void integrate_flux(const std::vector<int>& loop, int start, double sign, double total,
                      const Eigen::VectorXd& flux, Eigen::VectorXd& psi) const;

  std::shared_ptr<const IntrinsicTriangulation> tri_;
  std::vector<int> loop_of_;
  std::vector<double> weight_;
  std::vector<int> unknown_;  ///< per vertex: its interior index, or -1 on the boundary
  SparseCholesky cholesky_;
};

}  // namespace colonflat::conformal
