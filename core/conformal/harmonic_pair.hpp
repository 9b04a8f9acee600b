#pragma once
// What both formulations produce: the harmonic pair (φ, ψ) per vertex of the intrinsic (= input)
// vertices. φ runs along the colon (0 on B0, 1 on B1), ψ around it and is circle-valued (defined
// modulo its period P = W / H). (u, v) = H (ψ, φ) preserves the input's orientation.
#include <Eigen/Core>

namespace colonflat::conformal {

struct HarmonicPair {
  Eigen::VectorXd phi;
  Eigen::VectorXd psi;  ///< representatives of ψ mod period
  double period = 0;    ///< P: the flux of ∇φ through B0 (the conformal modulus W / H)
  /// The discrete conformal energy ½ ∫|∇ψ − J∇φ|², relative to the image area ∫ dψ ∧ dφ: 0 for
  /// an exactly conformal pair, O(h²) for a good discretisation.
  double conformal_energy = 0;
  double factor_nonzeros = 0, factor_flops = 0;  ///< of the factorization used
  bool nested_dissection = false;                ///< its ordering (else AMD)
};

}  // namespace colonflat::conformal
