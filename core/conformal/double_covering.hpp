#pragma once
// The paper's formulation (Hong et al. 2006, section 3, after Gu & Yau 2003): the annulus M and
// a copy M' with reversed orientation, glued along B0 and B1, make a closed symmetric torus T.
// On T: a homology basis (γ1 around the tube, B0 itself; γ2 along it, through M and back through
// M'); the harmonic 1-forms ω1, ω2 dual to it, each a closed cochain plus the exact form that
// minimises the cotangent energy (eq. 1–2); the conjugate ω* of ω2, from the per-face rotation
// of ω2 by the normal (eq. 3) made harmonic by matching its wedge products with ω1 and ω2; and
// the holomorphic 1-form ω2 + i ω*, integrated on M (cut along a dual path) into (φ, ψ).
#include <memory>
#include <vector>

#include "core/conformal/harmonic_pair.hpp"
#include "core/conformal/intrinsic_delaunay.hpp"
#include "core/conformal/stopwatch.hpp"

namespace colonflat::conformal {

/// (φ, ψ) on M's vertices through the double covering. `tri` is M's intrinsic Delaunay
/// triangulation with acute boundary corners (so that T is intrinsic Delaunay too), `loop_of`
/// per vertex as in Annulus. Throws SolverError.
HarmonicPair double_covering_pair(const IntrinsicTriangulation& tri,
                                  const std::vector<int>& loop_of, Timings& timings);

}  // namespace colonflat::conformal
