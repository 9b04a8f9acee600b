#pragma once
// Reading and writing surface meshes (LPS mm).
#include <filesystem>

#include "core/surface/surface_mesh.hpp"

namespace colonflat {

/// Reads a triangle mesh: VTK legacy POLYDATA (.vtk, ASCII or binary, POLYGONS or
/// TRIANGLE_STRIPS), .ply, .obj, .stl, .off. Polygons are triangulated. Duplicate vertices of
/// STL are merged. Throws InvalidInputError (malformed, non-manifold input that cannot be
/// built, no faces) or IoError.
SurfaceMesh read_mesh(const std::filesystem::path& path);

/// Writes binary little-endian PLY with double vertex coordinates, atomically. Throws IoError.
void write_ply(const SurfaceMesh& mesh, const std::filesystem::path& path);

}  // namespace colonflat
