#pragma once
// Manifold checks on raw triangle lists, for meshes that OpenMesh cannot even represent
// (three faces on one edge, a face whose orientation disagrees with its neighbours).
#include "core/surface/isosurface.hpp"
#include "core/surface/lumen_surface.hpp"

namespace colonflat {

/// The same checks as check_manifold(const SurfaceMesh&), on an indexed triangle list. Every
/// point counts as a vertex; one that no triangle uses is a non-manifold vertex (empty link).
ManifoldReport check_manifold(const TriangleSoup& soup);

}  // namespace colonflat
