#include "core/topology/mesh_graph.hpp"

namespace colonflat::topology {

// Index loops rather than OpenMesh's skipping iterators: the mesh is garbage-collected, and this
// runs once per pass over a million faces.
MeshGraph build_mesh_graph(const SurfaceMesh& mesh) {
  using HalfedgeHandle = SurfaceMesh::HalfedgeHandle;
  MeshGraph g;
  g.vertices = static_cast<int>(mesh.n_vertices());
  g.edges = static_cast<int>(mesh.n_edges());
  g.faces = static_cast<int>(mesh.n_faces());
  const auto edges = static_cast<size_t>(g.edges);
  g.length.resize(edges);
  g.edge_vertices.resize(edges);
  g.edge_faces.resize(edges);
  g.first.assign(static_cast<size_t>(g.vertices) + 1, 0);
  for (size_t e = 0; e < edges; ++e) {
    const HalfedgeHandle h(static_cast<int>(2 * e)), o(static_cast<int>(2 * e + 1));
    const auto a = mesh.to_vertex_handle(o), b = mesh.to_vertex_handle(h);
    g.edge_vertices[e] = {a.idx(), b.idx()};
    g.edge_faces[e] = {mesh.face_handle(h).idx(), mesh.face_handle(o).idx()};
    g.length[e] = (mesh.point(b) - mesh.point(a)).norm();
    ++g.first[static_cast<size_t>(a.idx()) + 1];
    ++g.first[static_cast<size_t>(b.idx()) + 1];
  }
  for (size_t v = 0; v < static_cast<size_t>(g.vertices); ++v) g.first[v + 1] += g.first[v];
  g.slot_vertex.resize(2 * edges);
  g.slot_edge.resize(2 * edges);
  std::vector<int> fill(g.first.begin(), g.first.end() - 1);
  for (int e = 0; e < g.edges; ++e) {
    const auto [a, b] = g.edge_vertices[static_cast<size_t>(e)];
    const auto sa = static_cast<size_t>(fill[static_cast<size_t>(a)]++);
    const auto sb = static_cast<size_t>(fill[static_cast<size_t>(b)]++);
    g.slot_vertex[sa] = b;
    g.slot_edge[sa] = e;
    g.slot_vertex[sb] = a;
    g.slot_edge[sb] = e;
  }
  g.face_edges.resize(static_cast<size_t>(g.faces));
  for (size_t f = 0; f < static_cast<size_t>(g.faces); ++f) {
    HalfedgeHandle h = mesh.halfedge_handle(SurfaceMesh::FaceHandle(static_cast<int>(f)));
    for (int c = 0; c < 3; ++c, h = mesh.next_halfedge_handle(h))
      g.face_edges[f][static_cast<size_t>(c)] = h.idx() / 2;
  }
  return g;
}

}  // namespace colonflat::topology
