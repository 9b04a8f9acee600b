#pragma once
// A cut of the annulus into a disk along a path of faces from B0 to B1, as a cochain: the
// integer 1-form κ that makes multi-valued functions single-valued (ψ jumps by its period where
// the path crosses an edge). κ is closed on every face, and its period is +1 around the tube in
// the direction of B0's halfedges, 0 along it.
#include <vector>

#include "core/conformal/halfedge_mesh.hpp"

namespace colonflat::conformal {

struct DualCut {
  std::vector<double> kappa;  ///< per halfedge: +1 where the path enters a face, −1 where it leaves
  int e0 = -1, e1 = -1;       ///< the boundary halfedges on B0 (entry) and B1 (exit)
};

/// The shortest such path (in faces); `loop_of` per vertex as in Annulus. Throws TopologyError if
/// B1 cannot be reached.
DualCut dual_cut(const Halfedges& he, const std::vector<int>& loop_of);

}  // namespace colonflat::conformal
