#pragma once
// Cutting a closed surface along a loop (the inverse of gluing): the loop's vertices are
// duplicated so that the faces on its right side use the copies.
#include <array>
#include <vector>

#include "core/surface/surface_mesh.hpp"

namespace colonflat::topology {

/// Splits the mesh along the simple closed edge loop `loop` (consecutive vertices share an edge,
/// and so do the last and the first). Faces on the left of the loop keep the original vertices,
/// those on the right get copies. Returns a boundary halfedge on each of the two new holes: [0]
/// on the original vertices, [1] on the copies. Leaves deleted faces: collect garbage later.
/// Throws TopologyError if `loop` is not a simple edge cycle of a closed manifold region.
std::array<SurfaceMesh::HalfedgeHandle, 2> cut_along_loop(
    SurfaceMesh& mesh, const std::vector<SurfaceMesh::VertexHandle>& loop);

}  // namespace colonflat::topology
