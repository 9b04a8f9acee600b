#pragma once
// Distortion of a piecewise-linear map from a 3D triangle mesh to the plane, on arrays.
#include <Eigen/Core>
#include <vector>

#include "core/conformal/conformal_map.hpp"
#include "core/conformal/halfedge_mesh.hpp"
#include "core/conformal/harmonic_pair.hpp"

namespace colonflat::conformal {

/// With `local`, also the per-vertex distortion (FlatMap::local), from the same face measures.
DistortionReport measure_distortion(const std::vector<Eigen::Vector3d>& points,
                                    const std::vector<Triangle>& triangles,
                                    const std::vector<Eigen::Vector2d>& uv, double width,
                                    double height, VertexDistortion* local = nullptr);

/// Per face: whether its image under (ψ, φ) (ψ unwrapped within the face) is turned over or
/// (numerically) collapsed; the cut cannot change this, since it only subdivides faces.
std::vector<char> folded_faces(const TriMesh& mesh, const HarmonicPair& pair);

}  // namespace colonflat::conformal
