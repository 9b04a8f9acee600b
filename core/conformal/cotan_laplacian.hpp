#pragma once
// The cotangent Laplacian (Pinkall & Polthier 1993): edge weights k_e = ½ (cot α + cot β) and
// the matrix L = D − W of the Dirichlet energy Σ_e k_e (f_i − f_j)², here of an intrinsic
// triangulation.
#include <Eigen/SparseCore>
#include <vector>

#include "core/conformal/intrinsic_delaunay.hpp"

namespace colonflat::conformal {

/// Per halfedge: the cotangent weight of its edge (twins equal).
std::vector<double> cotan_weights(const IntrinsicTriangulation& tri);

/// L restricted to the vertices with index[v] >= 0 (the unknowns; the others are fixed and go to
/// the right-hand side), as the lower triangle in compressed columns, numbered by `index`. Loop
/// edges add nothing; multi-edges add up.
Eigen::SparseMatrix<double> laplacian_block(const Halfedges& he, const std::vector<double>& weight,
                                            const std::vector<int>& index, int unknowns);

/// The right-hand side of the system for the unknowns, when the other vertices are fixed to
/// `values` and, where `kappa` is given, the function jumps by period · κ_h across each
/// halfedge h: the minimiser of Σ_e k_e (f_head − f_tail + period κ_e)².
Eigen::VectorXd laplacian_rhs(const Halfedges& he, const std::vector<double>& weight,
                              const std::vector<int>& index, int unknowns,
                              const Eigen::VectorXd& values, const std::vector<double>* kappa,
                              double period);

}  // namespace colonflat::conformal
