#pragma once
// Counting what the topology algorithms need to know about a mesh, and refusing the meshes they
// cannot work on with a message that says what is wrong.
#include <string_view>
#include <vector>

#include "core/surface/surface_mesh.hpp"

namespace colonflat::topology {

struct ComponentCensus {
  long vertices = 0, edges = 0, faces = 0, boundary_loops = 0;
  [[nodiscard]] long euler() const { return vertices - edges + faces; }
};

/// Per edge-connected component of faces (isolated vertices belong to none).
std::vector<ComponentCensus> census(const SurfaceMesh& mesh);

/// Sum over components of (2 − χ − boundary loops) / 2.
int genus_of(const std::vector<ComponentCensus>& components);

/// Vertices where two sheets meet in a point (more than one boundary gap).
size_t pinched_vertices(const SurfaceMesh& mesh);

/// Throws TopologyError naming `operation` unless the mesh is one closed, manifold component;
/// returns its census.
ComponentCensus require_closed_connected(const SurfaceMesh& mesh, std::string_view operation);

/// Deletes isolated vertices and collects garbage, so that idx() runs over 0..n-1.
void compact(SurfaceMesh& mesh);

}  // namespace colonflat::topology
