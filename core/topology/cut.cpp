#include <string>
#include <unordered_map>

#include "core/common/errors.hpp"
#include "core/topology/surgery.hpp"  // the declaration of cut_along_loop

namespace colonflat::topology {
namespace {
using VertexHandle = SurfaceMesh::VertexHandle;
using HalfedgeHandle = SurfaceMesh::HalfedgeHandle;
using FaceHandle = SurfaceMesh::FaceHandle;
using Corners = std::array<VertexHandle, 3>;

Corners corners(const SurfaceMesh& mesh, FaceHandle f) {
  const HalfedgeHandle h = mesh.halfedge_handle(f);
  const HalfedgeHandle n = mesh.next_halfedge_handle(h);
  return {mesh.from_vertex_handle(h), mesh.to_vertex_handle(h), mesh.to_vertex_handle(n)};
}

std::vector<HalfedgeHandle> loop_halfedges(const SurfaceMesh& mesh,
                                           const std::vector<VertexHandle>& loop) {
  std::vector<HalfedgeHandle> forward(loop.size());
  for (size_t i = 0; i < loop.size(); ++i) {
    forward[i] = mesh.find_halfedge(loop[i], loop[(i + 1) % loop.size()]);
    if (!forward[i].is_valid() || mesh.is_boundary(mesh.edge_handle(forward[i])))
      throw TopologyError("cut: loop vertices " + std::to_string(i) + " and " +
                          std::to_string((i + 1) % loop.size()) + " share no interior edge");
  }
  return forward;
}

}  // namespace

std::array<HalfedgeHandle, 2> cut_along_loop(SurfaceMesh& mesh,
                                             const std::vector<VertexHandle>& loop) {
  const size_t k = loop.size();
  if (k < 3) throw TopologyError("cut: a loop needs at least 3 vertices");
  const std::vector<HalfedgeHandle> forward = loop_halfedges(mesh, loop);
  std::vector<VertexHandle> copy(k);
  for (size_t i = 0; i < k; ++i) {
    const SurfaceMesh::Point p = mesh.point(loop[i]);  // a copy: add_vertex may move the points
    copy[i] = mesh.add_vertex(p);
  }

  // At loop vertex i the faces from the incoming edge (reversed) turning counter-clockwise to
  // the outgoing edge lie on the loop's right: they are rebuilt on the copy. Consecutive fans
  // share the face right of their common edge, so `order` is one strip of adjacent faces,
  // which is also an order in which OpenMesh can link them back without trouble.
  std::vector<FaceHandle> order;
  std::unordered_map<int, Corners> rebuilt;
  for (size_t i = 0; i < k; ++i) {
    HalfedgeHandle h = mesh.opposite_halfedge_handle(forward[(i + k - 1) % k]);
    for (size_t turns = 0; h != forward[i]; h = mesh.ccw_rotated_halfedge_handle(h)) {
      if (++turns > mesh.valence(loop[i]))
        throw TopologyError("cut: the loop is not simple at vertex " + std::to_string(i));
      const FaceHandle f = mesh.face_handle(h);
      const auto [it, added] = rebuilt.try_emplace(f.idx(), corners(mesh, f));
      if (added) order.push_back(f);
      for (VertexHandle& v : it->second)
        if (v == loop[i]) v = copy[i];
    }
  }
  for (FaceHandle f : order) mesh.delete_face(f, false);
  for (FaceHandle f : order) {
    const Corners& c = rebuilt.at(f.idx());
    if (!mesh.add_face(c[0], c[1], c[2]).is_valid())
      throw TopologyError("cut: a face right of the loop could not be re-linked");
  }
  const HalfedgeHandle left = mesh.opposite_halfedge_handle(forward[0]);
  const HalfedgeHandle right = mesh.find_halfedge(copy[0], copy[1]);
  if (!mesh.is_boundary(left) || !right.is_valid() || !mesh.is_boundary(right))
    throw TopologyError("cut: the loop did not split into two boundaries");
  return {left, right};
}

}  // namespace colonflat::topology
