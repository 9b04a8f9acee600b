#pragma once
// The mesh as a weighted graph, for the topology algorithms: compressed vertex adjacency with
// edge ids and lengths, plus the face–edge incidences that the dual graph needs. Indices are
// OpenMesh's idx(), so the mesh must be garbage-collected (no deleted elements) when it is built.
#include <array>
#include <span>
#include <vector>

#include "core/surface/surface_mesh.hpp"

namespace colonflat::topology {

struct MeshGraph {
  int vertices = 0, edges = 0, faces = 0;
  std::vector<int> first;        ///< vertex v's slots are first[v] .. first[v + 1)
  std::vector<int> slot_vertex;  ///< the neighbour in each slot
  std::vector<int> slot_edge;    ///< the edge to it
  std::vector<double> length;    ///< per edge
  std::vector<std::array<int, 2>> edge_vertices;
  std::vector<std::array<int, 2>> edge_faces;  ///< -1 where the edge has no face on that side
  std::vector<std::array<int, 3>> face_edges;

  [[nodiscard]] int slot_begin(int v) const { return first[static_cast<size_t>(v)]; }
  [[nodiscard]] int slot_end(int v) const { return first[static_cast<size_t>(v) + 1]; }
};

MeshGraph build_mesh_graph(const SurfaceMesh& mesh);

}  // namespace colonflat::topology
