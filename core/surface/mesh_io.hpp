#pragma once
// Reading and writing surface meshes (LPS mm).
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "core/surface/surface_mesh.hpp"

namespace colonflat {

/// Reads a triangle mesh: VTK legacy POLYDATA (.vtk, ASCII or binary, POLYGONS or
/// TRIANGLE_STRIPS), .ply, .obj, .stl, .off. Polygons are triangulated. Duplicate vertices of
/// STL are merged. Throws InvalidInputError (malformed, non-manifold input that cannot be
/// built, no faces) or IoError.
SurfaceMesh read_mesh(const std::filesystem::path& path);

/// Writes binary little-endian PLY with double vertex coordinates, atomically. Throws IoError.
void write_ply(const SurfaceMesh& mesh, const std::filesystem::path& path);

/// Builds a mesh from a triangle soup, as every reader does: triangles with a repeated index
/// are dropped (triangle strips use them as stitches), unreferenced points are dropped, and
/// faces are re-oriented consistently per connected component (the first face of each keeps
/// its orientation). Throws InvalidInputError, naming `source`, for indices out of range, an
/// edge shared by more than two triangles, a non-orientable component, a non-manifold vertex or
/// no triangles at all.
SurfaceMesh mesh_from_triangles(const std::vector<OpenMesh::Vec3d>& points,
                                const std::vector<std::array<int, 3>>& triangles,
                                const std::string& source);

}  // namespace colonflat
