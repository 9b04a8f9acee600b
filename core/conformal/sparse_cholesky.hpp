#pragma once
// A sparse Cholesky factorization kept for repeated solves (CHOLMOD supernodal).
// CHOLMOD's headers stay out of this header: they are the stage's private dependency.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>

namespace colonflat::conformal {

class SparseCholesky {
 public:
  SparseCholesky();
  ~SparseCholesky();
  SparseCholesky(SparseCholesky&&) noexcept;
  SparseCholesky& operator=(SparseCholesky&&) noexcept;

  /// Orders, analyses and factorizes the symmetric positive definite matrix whose lower triangle
  /// is `lower`. Throws SolverError (naming `what`) if it is not positive definite.
  void factorize(const Eigen::SparseMatrix<double>& lower, const char* what);
  [[nodiscard]] Eigen::VectorXd solve(const Eigen::VectorXd& rhs) const;
  [[nodiscard]] Eigen::Index rows() const;

  double analyse_s = 0, factor_s = 0;     ///< seconds spent in ordering + symbolic, and numeric
  double factor_nonzeros = 0;             ///< nonzeros of the factor L
  double factor_flops = 0;                ///< floating-point operations of the factorization
  bool nested_dissection_chosen = false;  ///< which ordering CHOLMOD kept (else AMD)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace colonflat::conformal
