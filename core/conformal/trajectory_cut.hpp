#pragma once
// The cut along a vertical trajectory: a level line of ψ (an integral curve of ∇φ) from B0 to
// B1, traced through the faces of the mesh, with a vertex inserted wherever it crosses an edge;
// the faces it crosses are split and its vertices duplicated, so that the mesh becomes a disk
// whose image is exactly the rectangle [0, W] × [0, H].
#include <Eigen/Core>
#include <vector>

#include "core/conformal/annulus.hpp"
#include "core/conformal/harmonic_pair.hpp"

namespace colonflat::conformal {

struct CutMesh {
  std::vector<Eigen::Vector3d> points;
  std::vector<Triangle> triangles;  ///< orientation as in the input
  std::vector<Eigen::Vector2d> uv;  ///< u = H ψ ∈ [0, W] around, v = H φ ∈ [0, H] along
  std::vector<int> source_vertex;   ///< the input (OpenMesh) vertex each copies, or -1
  std::vector<int> seam_twin;       ///< per vertex: its other copy on the seam, or -1
};

/// Cuts `annulus` (whose vertices carry `pair`) along the ψ-level whose point on B0 lies
/// furthest along `direction`, scaled by `height` (H). Throws SolverError if no level line near
/// that point runs simply from B0 to B1 (ψ would have to be far from harmonic).
CutMesh cut_along_trajectory(const Annulus& annulus, const HarmonicPair& pair,
                             const Eigen::Vector3d& direction, double height);

}  // namespace colonflat::conformal
