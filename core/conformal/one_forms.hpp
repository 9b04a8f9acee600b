#pragma once
// Discrete 1-forms on halfedges (a value per halfedge, a_twin = −a), given as callables
// h ↦ a(h) so that forms like dψ + P κ need no arrays of their own.
#include "core/conformal/halfedge_mesh.hpp"

namespace colonflat::conformal {

/// The cotangent (L²) inner product Σ_e k_e a_e b_e over undirected edges.
template <class A, class B>
double cotan_inner(const Halfedges& he, const std::vector<double>& weight, A&& a, B&& b) {
  double sum = 0;
  for (int h = 0; h < he.num_halfedges(); ++h)
    if (he.is_canonical(h)) sum += weight[size_t(h)] * a(h) * b(h);
  return sum;
}

/// ∫ a ∧ b of the piecewise-linear forms: per face (i, j, k), ½ (a_ij b_ik − a_ik b_ij), which
/// needs no geometry (it is the face's area times the cross product of the two gradients).
template <class A, class B>
double wedge(const Halfedges& he, A&& a, B&& b) {
  double sum = 0;
  for (int f = 0; f < he.num_faces(); ++f) {
    const int ij = 3 * f, ki = 3 * f + 2;
    sum += 0.5 * (-a(ij) * b(ki) + a(ki) * b(ij));
  }
  return sum;
}

/// d of a vertex function: (df)(h) = f(head) − f(tail).
template <class F>
auto exterior_derivative(const Halfedges& he, const F& f) {
  return [&he, &f](int h) { return f[he.head(h)] - f[he.tail[size_t(h)]]; };
}

/// The conformal energy ½ ∫|∇ψ − R∇φ|² of a pair, relative to the image area ∫ dψ ∧ dφ (R the
/// rotation that makes (ψ, φ) orientation-preserving): ½ (E(ψ) + E(φ)) / area − 1 ≥ 0, zero
/// exactly for a conformal pair.
template <class A, class B>
double conformal_energy(const Halfedges& he, const std::vector<double>& weight, A&& dpsi,
                        B&& dphi) {
  const double area = wedge(he, dpsi, dphi);
  return 0.5 * (cotan_inner(he, weight, dpsi, dpsi) + cotan_inner(he, weight, dphi, dphi)) / area -
         1.0;
}

}  // namespace colonflat::conformal
