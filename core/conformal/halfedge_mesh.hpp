#pragma once
// A compact array-based triangle mesh with implicit halfedges, shared by every algorithm of the
// conformal stage. OpenMesh is only the stage's exchange format: the solvers touch millions of
// halfedges, and flat arrays keep them cache-friendly and easy to flip, split and double.
//
// Halfedge h = 3 f + k belongs to face f and runs from corner k to corner k + 1 of that face, so
// next / prev / face are arithmetic; only `tail` and `twin` are stored (twin = -1 on the
// boundary, where the halfedge's face lies on its left).
#include <Eigen/Core>
#include <array>
#include <vector>

#include "core/surface/surface_mesh.hpp"

namespace colonflat::conformal {

using Triangle = std::array<int, 3>;

struct Halfedges {
  std::vector<int> tail;  ///< per halfedge: its origin vertex
  std::vector<int> twin;  ///< per halfedge: the opposite halfedge, or -1 on the boundary
  int num_vertices = 0;

  static int next(int h) { return h % 3 == 2 ? h - 2 : h + 1; }
  static int prev(int h) { return h % 3 == 0 ? h + 2 : h - 1; }
  static int face(int h) { return h / 3; }
  [[nodiscard]] int head(int h) const { return tail[size_t(next(h))]; }
  [[nodiscard]] int num_halfedges() const { return int(tail.size()); }
  [[nodiscard]] int num_faces() const { return int(tail.size() / 3); }
  [[nodiscard]] bool is_boundary(int h) const { return twin[size_t(h)] < 0; }
  /// One representative per undirected edge: the boundary halfedge or the lower of the pair.
  [[nodiscard]] bool is_canonical(int h) const {
    const int t = twin[size_t(h)];
    return t < 0 || h < t;
  }
  /// The canonical halfedge of h's edge.
  [[nodiscard]] int canonical(int h) const {
    const int t = twin[size_t(h)];
    return t >= 0 && t < h ? t : h;
  }
  /// The next boundary halfedge along the loop, for a boundary halfedge h (manifold vertices).
  [[nodiscard]] int next_on_boundary(int h) const {
    int g = next(h);
    while (twin[size_t(g)] >= 0) g = next(twin[size_t(g)]);
    return g;
  }
};

/// Connects triangles into halfedges. Throws TopologyError (naming `what`) for an edge used
/// twice in the same direction: more than two faces on one edge, or inconsistent orientation.
Halfedges build_halfedges(const std::vector<Triangle>& triangles, int num_vertices,
                          const char* what = "mesh");

/// The boundary loops, each as its halfedges in order (face on the left).
std::vector<std::vector<int>> boundary_loops(const Halfedges& he);

/// Per vertex: the index of the boundary loop it lies on, or -1 for interior vertices.
std::vector<int> loop_of_vertex(const Halfedges& he, const std::vector<std::vector<int>>& loops);

/// A triangle mesh as arrays, with the OpenMesh vertex it came from (-1: created here).
struct TriMesh {
  std::vector<Eigen::Vector3d> points;
  std::vector<Triangle> triangles;
  std::vector<int> source_vertex;
};

/// The live vertices and faces of `mesh` (deleted and isolated vertices are dropped);
/// `compact_of` receives, per OpenMesh vertex index, the compact index or -1.
TriMesh tri_mesh_from(const SurfaceMesh& mesh, std::vector<int>* compact_of = nullptr);

/// Builds an OpenMesh mesh with these points and triangles (orientation kept).
SurfaceMesh surface_mesh_from(const std::vector<Eigen::Vector3d>& points,
                              const std::vector<Triangle>& triangles);

}  // namespace colonflat::conformal
