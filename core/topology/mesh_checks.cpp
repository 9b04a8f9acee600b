#include "core/topology/mesh_checks.hpp"

#include <string>

#include "core/common/errors.hpp"

namespace colonflat::topology {
namespace {

std::vector<int> face_components(const SurfaceMesh& mesh, int& count) {
  std::vector<int> component(mesh.n_faces(), -1);
  std::vector<SurfaceMesh::FaceHandle> queue;
  count = 0;
  for (auto seed : mesh.faces()) {
    if (component[static_cast<size_t>(seed.idx())] >= 0) continue;
    component[static_cast<size_t>(seed.idx())] = count;
    queue.assign(1, seed);
    while (!queue.empty()) {
      const auto f = queue.back();
      queue.pop_back();
      for (auto g : mesh.ff_range(f))
        if (component[static_cast<size_t>(g.idx())] < 0) {
          component[static_cast<size_t>(g.idx())] = count;
          queue.push_back(g);
        }
    }
    ++count;
  }
  return component;
}

int component_of_vertex(const SurfaceMesh& mesh, SurfaceMesh::VertexHandle v,
                        const std::vector<int>& face_component) {
  for (auto f : mesh.vf_range(v)) return face_component[static_cast<size_t>(f.idx())];
  return -1;
}

}  // namespace

std::vector<ComponentCensus> census(const SurfaceMesh& mesh) {
  int count = 0;
  const std::vector<int> fc = face_components(mesh, count);
  std::vector<ComponentCensus> out(static_cast<size_t>(count));
  for (auto f : mesh.faces()) ++out[static_cast<size_t>(fc[static_cast<size_t>(f.idx())])].faces;
  for (auto e : mesh.edges()) {
    auto h = mesh.halfedge_handle(e, 0);
    if (mesh.is_boundary(h)) h = mesh.opposite_halfedge_handle(h);
    if (!mesh.is_boundary(h))
      ++out[static_cast<size_t>(fc[static_cast<size_t>(mesh.face_handle(h).idx())])].edges;
  }
  for (auto v : mesh.vertices())
    if (const int c = component_of_vertex(mesh, v, fc); c >= 0)
      ++out[static_cast<size_t>(c)].vertices;
  std::vector<char> seen(mesh.n_halfedges(), 0);
  for (auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h) || seen[static_cast<size_t>(h.idx())]) continue;
    const auto opposite_face = mesh.opposite_face_handle(h);
    if (!opposite_face.is_valid()) continue;  // a dangling edge: not part of any face
    ++out[static_cast<size_t>(fc[static_cast<size_t>(opposite_face.idx())])].boundary_loops;
    auto g = h;
    for (size_t guard = 0; !seen[static_cast<size_t>(g.idx())] && guard < mesh.n_halfedges();
         ++guard) {
      seen[static_cast<size_t>(g.idx())] = 1;
      g = mesh.next_halfedge_handle(g);
    }
  }
  return out;
}

int genus_of(const std::vector<ComponentCensus>& components) {
  long twice = 0;
  for (const auto& c : components) twice += 2 - c.euler() - c.boundary_loops;
  return static_cast<int>(twice / 2);
}

size_t pinched_vertices(const SurfaceMesh& mesh) {
  std::vector<int> gaps(mesh.n_vertices(), 0);
  size_t pinched = 0;
  for (auto h : mesh.halfedges())
    if (mesh.is_boundary(h) && ++gaps[static_cast<size_t>(mesh.from_vertex_handle(h).idx())] == 2)
      ++pinched;
  return pinched;
}

ComponentCensus require_closed_connected(const SurfaceMesh& mesh, std::string_view operation) {
  const std::string what(operation);
  const auto components = census(mesh);
  if (components.empty()) throw TopologyError(what + ": the mesh has no faces");
  long loops = 0;
  for (const auto& c : components) loops += c.boundary_loops;
  if (const size_t p = pinched_vertices(mesh); p > 0)
    throw TopologyError(what + ": the mesh is not manifold (" + std::to_string(p) +
                        " vertices where sheets touch in a point)");
  if (loops > 0)
    throw TopologyError(what + ": the mesh has " + std::to_string(loops) +
                        " boundary loop(s); a closed surface is required");
  if (components.size() > 1)
    throw TopologyError(what + ": the mesh has " + std::to_string(components.size()) +
                        " connected components; exactly one is required");
  return components.front();
}

void compact(SurfaceMesh& mesh) {
  for (auto v : mesh.vertices())
    if (mesh.is_isolated(v)) mesh.delete_vertex(v, false);
  mesh.garbage_collection();
}

}  // namespace colonflat::topology
