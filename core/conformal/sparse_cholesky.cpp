// CHOLMOD supernodal LLᵀ, called directly (Eigen's wrapper cannot pass an ordering). CHOLMOD
// analyses two orderings — our nested dissection and AMD — and keeps the one with less fill;
// its default (AMD, then METIS when AMD's fill looks high) costs seconds of METIS on long tubes.
#include "core/conformal/sparse_cholesky.hpp"

#include <Eigen/CholmodSupport>
#include <string>

#include "core/common/errors.hpp"
#include "core/conformal/nested_dissection.hpp"
#include "core/conformal/stopwatch.hpp"

namespace colonflat::conformal {

struct SparseCholesky::Impl {
  cholmod_common common{};
  cholmod_factor* factor = nullptr;
  Eigen::Index n = 0;

  Impl() { cholmod_start(&common); }
  ~Impl() {
    if (factor) cholmod_free_factor(&factor, &common);
    cholmod_finish(&common);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
};

SparseCholesky::SparseCholesky() : impl_(std::make_unique<Impl>()) {}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

void SparseCholesky::factorize(const Eigen::SparseMatrix<double>& lower, const char* what) {
  cholmod_common& c = impl_->common;
  if (impl_->factor) cholmod_free_factor(&impl_->factor, &c);
  impl_->n = lower.rows();
  Stopwatch watch;
  std::vector<int> perm = nested_dissection(lower);
  c.nmethods = 2;
  c.method[0].ordering = CHOLMOD_GIVEN;
  c.method[1].ordering = CHOLMOD_AMD;
  c.postorder = 1;
  c.supernodal = CHOLMOD_SUPERNODAL;
  Eigen::SparseMatrix<double>& a = const_cast<Eigen::SparseMatrix<double>&>(lower);
  cholmod_sparse view = Eigen::viewAsCholmod(a);  // CHOLMOD does not write to it
  view.stype = -1;                                // the lower triangle holds the matrix
  impl_->factor = cholmod_analyze_p(&view, perm.data(), nullptr, 0, &c);
  analyse_s = watch.lap();
  if (!impl_->factor || c.status != CHOLMOD_OK)
    throw SolverError(std::string("conformal: analysis of the ") + what + " failed");
  cholmod_factorize(&view, impl_->factor, &c);
  factor_s = watch.lap();
  if (c.status != CHOLMOD_OK || impl_->factor->minor < impl_->factor->n)
    throw SolverError(std::string("conformal: the ") + what +
                      " is not positive definite (Cholesky factorization broke down)");
  factor_nonzeros = c.lnz;
  factor_flops = c.fl;
  nested_dissection_chosen = c.selected == 0;
}

Eigen::VectorXd SparseCholesky::solve(const Eigen::VectorXd& rhs) const {
  cholmod_common& c = impl_->common;
  Eigen::VectorXd b = rhs;
  cholmod_dense view = Eigen::viewAsCholmod(b);
  cholmod_dense* x = cholmod_solve(CHOLMOD_A, impl_->factor, &view, &c);
  if (!x) throw SolverError("conformal: a Laplace solve failed");
  Eigen::VectorXd out = Eigen::Map<Eigen::VectorXd>(static_cast<double*>(x->x), impl_->n);
  cholmod_free_dense(&x, &c);
  if (!out.allFinite()) throw SolverError("conformal: a Laplace solve produced non-finite values");
  return out;
}

Eigen::Index SparseCholesky::rows() const { return impl_->n; }

}  // namespace colonflat::conformal
