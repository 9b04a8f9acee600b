// φ and ψ on the annulus with one factorization of the interior Laplacian.
#include "core/conformal/annulus_fields.hpp"

#include <cmath>

#include "core/common/errors.hpp"
#include "core/conformal/cotan_laplacian.hpp"
#include "core/conformal/dual_cut.hpp"
#include "core/conformal/one_forms.hpp"

namespace colonflat::conformal {

AnnulusFields::AnnulusFields(std::shared_ptr<const IntrinsicTriangulation> tri,
                             std::vector<int> loop_of, Timings& timings)
    : tri_(std::move(tri)), loop_of_(std::move(loop_of)) {
  Stopwatch watch;
  weight_ = cotan_weights(*tri_);
  unknown_.assign(loop_of_.size(), -1);
  int n = 0;
  for (size_t v = 0; v < loop_of_.size(); ++v)
    if (loop_of_[v] < 0) unknown_[v] = n++;
  if (n == 0) throw TopologyError("conformal: the annulus has no interior vertices");
  const Eigen::SparseMatrix<double> lower = laplacian_block(tri_->he, weight_, unknown_, n);
  watch.record(timings, "laplacian");
  cholesky_.factorize(lower, "interior cotangent Laplacian");
  add_timing(timings, "analyse", cholesky_.analyse_s);
  add_timing(timings, "factorize", cholesky_.factor_s);
  watch.lap();
}

Eigen::VectorXd AnnulusFields::extend(const Eigen::VectorXd& values,
                                      const std::vector<double>* kappa, double period) const {
  const Eigen::VectorXd x = cholesky_.solve(
      laplacian_rhs(tri_->he, weight_, unknown_, int(cholesky_.rows()), values, kappa, period));
  Eigen::VectorXd f = values;
  for (size_t v = 0; v < unknown_.size(); ++v)
    if (unknown_[v] >= 0) f[Eigen::Index(v)] = x[unknown_[v]];
  return f;
}

Eigen::VectorXd AnnulusFields::harmonic_extension(const Eigen::VectorXd& values) const {
  return extend(values, nullptr, 0);
}

// Per boundary vertex: the flux of ∇φ through its dual cell (Σ_j k_ij (φ_j − φ_i), outward from
// the colon's side: into the surface at B0, out of it at B1, so both are ≥ 0 when k ≥ 0).
Eigen::VectorXd AnnulusFields::boundary_flux(const Eigen::VectorXd& phi) const {
  const Halfedges& he = tri_->he;
  Eigen::VectorXd flux = Eigen::VectorXd::Zero(phi.size());
  auto add = [&](int v, int other, double w) {
    if (loop_of_[size_t(v)] == 0) flux[v] += w * (phi[other] - phi[v]);
    if (loop_of_[size_t(v)] == 1) flux[v] += w * (phi[v] - phi[other]);
  };
  for (int h = 0; h < he.num_halfedges(); ++h) {
    if (!he.is_canonical(h)) continue;
    const int a = he.tail[size_t(h)], b = he.head(h);
    add(a, b, weight_[size_t(h)]);
    add(b, a, weight_[size_t(h)]);
  }
  return flux;
}

// ψ along one loop, starting with 0 at the head of `start` and walking the loop's direction
// (sign +1: ψ grows that way, as on B0; −1 on B1). Each vertex's flux is shared between its two
// boundary edges in proportion to their lengths: exact for a flux density that is linear along
// the boundary, where splitting it evenly would be wrong to first order on uneven edges.
void AnnulusFields::integrate_flux(const std::vector<int>& loop, int start, double sign,
                                   double total, const Eigen::VectorXd& flux,
                                   Eigen::VectorXd& psi) const {
  const Halfedges& he = tri_->he;
  const auto m = long(loop.size());
  long s = 0;
  while (loop[size_t(s)] != start) ++s;
  auto edge = [&](long k) { return loop[size_t(((s + k) % m + m) % m)]; };
  auto len = [&](long k) { return tri_->length[size_t(edge(k))]; };
  auto increment = [&](long k) {
    const int a = he.tail[size_t(edge(k))], b = he.head(edge(k));
    return flux[a] * len(k) / (len(k - 1) + len(k)) + flux[b] * len(k) / (len(k) + len(k + 1));
  };
  double sum = 0;
  for (long k = 0; k < m; ++k) sum += increment(k);
  const double scale = sum > 0 ? total / sum : 0.0;  // both loops carry exactly the same period
  double value = 0;
  psi[he.head(edge(0))] = 0;
  for (long k = 1; k < m; ++k) {
    value += sign * scale * increment(k);
    psi[he.head(edge(k))] = value;
  }
}

HarmonicPair AnnulusFields::solve(Timings& timings) const {
  Stopwatch watch;
  const Halfedges& he = tri_->he;
  const auto nv = Eigen::Index(loop_of_.size());
  Eigen::VectorXd fixed = Eigen::VectorXd::Zero(nv);
  for (Eigen::Index v = 0; v < nv; ++v) fixed[v] = loop_of_[size_t(v)] == 1 ? 1.0 : 0.0;
  HarmonicPair pair;
  pair.phi = extend(fixed, nullptr, 0);
  watch.record(timings, "solve_phi");

  const Eigen::VectorXd flux = boundary_flux(pair.phi);
  double p0 = 0;
  for (Eigen::Index v = 0; v < nv; ++v)
    if (loop_of_[size_t(v)] == 0) p0 += flux[v];
  if (!(p0 > 0))
    throw SolverError("conformal: the flux of the harmonic field through B0 is not positive");
  const DualCut cut = dual_cut(he, loop_of_);
  std::vector<std::vector<int>> loops(2);
  for (int h = 0; h < he.num_halfedges(); ++h)
    if (he.is_boundary(h)) loops[size_t(loop_of_[size_t(he.tail[size_t(h)])])].push_back(h);
  for (auto& loop : loops) {  // in loop order
    std::vector<int> ordered{loop.front()};
    while (ordered.size() < loop.size()) ordered.push_back(he.next_on_boundary(ordered.back()));
    loop = std::move(ordered);
  }
  Eigen::VectorXd boundary = Eigen::VectorXd::Zero(nv);
  integrate_flux(loops[0], cut.e0, +1, p0, flux, boundary);
  integrate_flux(loops[1], cut.e1, -1, p0, flux, boundary);
  Eigen::VectorXd psi = extend(boundary, &cut.kappa, p0);

  // The twist: ψ + t φ keeps every boundary condition but shifts B1 against B0; the energy is
  // quadratic in t, least where ∇ψ ⊥ ∇φ on average, as for the true conjugate.
  const auto dphi = exterior_derivative(he, pair.phi);
  auto tau = [&](int h) {
    return psi[he.head(h)] - psi[he.tail[size_t(h)]] + p0 * cut.kappa[size_t(h)];
  };
  const double t = -cotan_inner(he, weight_, tau, dphi) / cotan_inner(he, weight_, dphi, dphi);
  psi += t * pair.phi;
  pair.conformal_energy = conformal_energy(he, weight_, tau, dphi);
  pair.psi = std::move(psi);
  pair.period = p0;
  pair.factor_nonzeros = cholesky_.factor_nonzeros;
  pair.factor_flops = cholesky_.factor_flops;
  pair.nested_dissection = cholesky_.nested_dissection_chosen;
  watch.record(timings, "solve_psi");
  return pair;
}

}  // namespace colonflat::conformal
