#pragma once
// A fill-reducing ordering for the factorization: George & Liu's automatic nested dissection
// with level-structure separators. On a tube, breadth-first levels are rings, so the top
// separators cut it across; pieces are then split the same way in their own longest direction.
// It is cheap (two or three BFS per level), never erratic on regular grids (where AMD's tie
// breaking can double the flops), and CHOLMOD keeps whichever of it and AMD fills less.
#include <Eigen/SparseCore>
#include <vector>

namespace colonflat::conformal {

/// perm[k] = the matrix row eliminated k-th, for the symmetric matrix with lower triangle `lower`.
std::vector<int> nested_dissection(const Eigen::SparseMatrix<double>& lower);

}  // namespace colonflat::conformal
