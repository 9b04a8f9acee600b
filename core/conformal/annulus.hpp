#pragma once
// The input of the conformal stage checked and put into arrays: a connected, oriented, genus-0
// triangle mesh with exactly two boundary loops, B0 (rectum) and B1 (cecum).
#include <vector>

#include "core/conformal/halfedge_mesh.hpp"

namespace colonflat::conformal {

struct Annulus {
  TriMesh mesh;
  Halfedges he;
  std::vector<std::vector<int>> loops;  ///< loops[0] = B0, loops[1] = B1 (halfedges in order)
  std::vector<int> loop_of;             ///< per vertex: 0 (B0), 1 (B1) or -1 (interior)
  int b0_vertex = -1, b1_vertex = -1;   ///< a vertex of each loop, to tell them apart after edits

  /// Recomputes he, loops and loop_of after `mesh` changed (vertices are only ever added).
  void rebuild();
};

/// Validates `surface` and the loop handles. Throws TopologyError (closed mesh, not exactly two
/// boundary loops, several components, genus > 0, non-manifold or inconsistently oriented,
/// zero-area faces, b0 / b1 not on two different boundary loops).
Annulus annulus_from(const SurfaceMesh& surface, SurfaceMesh::HalfedgeHandle b0,
                     SurfaceMesh::HalfedgeHandle b1);

}  // namespace colonflat::conformal
