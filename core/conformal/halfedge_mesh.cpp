// Halfedge connectivity from triangle lists, boundary loops, and the OpenMesh exchange.
#include "core/conformal/halfedge_mesh.hpp"

#include <string>

#include "core/common/errors.hpp"
#include "core/conformal/parallel.hpp"

namespace colonflat::conformal {

namespace {

// Outgoing halfedges grouped by tail vertex (counting sort): the twin of a→b is found among
// b's few outgoing halfedges, which is linear time without hashing.
struct Outgoing {
  std::vector<int> start, halfedges;
};

Outgoing group_by_tail(const std::vector<int>& tail, int num_vertices) {
  Outgoing out;
  out.start.assign(size_t(num_vertices) + 1, 0);
  for (int v : tail) ++out.start[size_t(v) + 1];
  for (size_t v = 0; v < size_t(num_vertices); ++v) out.start[v + 1] += out.start[v];
  out.halfedges.resize(tail.size());
  std::vector<int> fill(out.start.begin(), out.start.end() - 1);
  for (size_t h = 0; h < tail.size(); ++h) out.halfedges[size_t(fill[size_t(tail[h])]++)] = int(h);
  return out;
}

}  // namespace

Halfedges build_halfedges(const std::vector<Triangle>& triangles, int num_vertices,
                          const char* what) {
  Halfedges he;
  he.num_vertices = num_vertices;
  he.tail.resize(triangles.size() * 3);
  for (size_t f = 0; f < triangles.size(); ++f)
    for (size_t k = 0; k < 3; ++k) he.tail[3 * f + k] = triangles[f][k];
  he.twin.assign(he.tail.size(), -1);
  const Outgoing out = group_by_tail(he.tail, num_vertices);
  int duplicate = -1;  // a halfedge whose direction another one repeats (no throw inside OpenMP)
#pragma omp parallel for schedule(static) if (he.num_halfedges() > kParallelItems)
  for (int h = 0; h < he.num_halfedges(); ++h) {
    const int a = he.tail[size_t(h)], b = he.head(h);
    for (int i = out.start[size_t(a)]; i < out.start[size_t(a) + 1]; ++i) {
      const int g = out.halfedges[size_t(i)];
      if (g != h && he.head(g) == b) {
#pragma omp critical(colonflat_duplicate_halfedge)
        duplicate = h;
      }
    }
    for (int i = out.start[size_t(b)]; i < out.start[size_t(b) + 1]; ++i) {
      const int g = out.halfedges[size_t(i)];
      if (he.head(g) == a) he.twin[size_t(h)] = g;
    }
  }
  if (duplicate >= 0) {
    const int a = he.tail[size_t(duplicate)], b = he.head(duplicate);
    throw TopologyError(std::string(what) + ": edge (" + std::to_string(a) + ", " +
                        std::to_string(b) +
                        ") is used twice in the same direction (more than two faces on an edge, "
                        "or inconsistent face orientation)");
  }
  return he;
}

std::vector<std::vector<int>> boundary_loops(const Halfedges& he) {
  std::vector<std::vector<int>> loops;
  std::vector<char> seen(he.tail.size(), 0);
  for (int h = 0; h < he.num_halfedges(); ++h) {
    if (!he.is_boundary(h) || seen[size_t(h)]) continue;
    std::vector<int> loop;
    for (int g = h; !seen[size_t(g)]; g = he.next_on_boundary(g)) {
      seen[size_t(g)] = 1;
      loop.push_back(g);
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

std::vector<int> loop_of_vertex(const Halfedges& he, const std::vector<std::vector<int>>& loops) {
  std::vector<int> loop_of(size_t(he.num_vertices), -1);
  for (size_t l = 0; l < loops.size(); ++l)
    for (int h : loops[l]) loop_of[size_t(he.tail[size_t(h)])] = int(l);
  return loop_of;
}

TriMesh tri_mesh_from(const SurfaceMesh& mesh, std::vector<int>* compact_of) {
  TriMesh out;
  std::vector<int> index(mesh.n_vertices(), -1);
  for (const auto f : mesh.faces()) {
    if (mesh.status(f).deleted()) continue;
    Triangle t{};
    int k = 0;
    for (const auto v : mesh.fv_range(f)) {
      if (k == 3) throw TopologyError("conformal: the mesh has a face with more than 3 corners");
      int& i = index[size_t(v.idx())];
      if (i < 0) {
        i = int(out.points.size());
        const auto& p = mesh.point(v);
        out.points.emplace_back(p[0], p[1], p[2]);
        out.source_vertex.push_back(v.idx());
      }
      t[size_t(k++)] = i;
    }
    if (k != 3) throw TopologyError("conformal: the mesh has a face with fewer than 3 corners");
    out.triangles.push_back(t);
  }
  if (compact_of) *compact_of = std::move(index);
  return out;
}

SurfaceMesh surface_mesh_from(const std::vector<Eigen::Vector3d>& points,
                              const std::vector<Triangle>& triangles) {
  SurfaceMesh mesh;
  mesh.reserve(points.size(), points.size() + triangles.size(), triangles.size());
  std::vector<SurfaceMesh::VertexHandle> handles;
  handles.reserve(points.size());
  for (const auto& p : points) handles.push_back(mesh.add_vertex({p.x(), p.y(), p.z()}));
  for (const auto& t : triangles) {
    const auto f =
        mesh.add_face(handles[size_t(t[0])], handles[size_t(t[1])], handles[size_t(t[2])]);
    if (!f.is_valid()) throw TopologyError("conformal: the cut mesh is not a manifold (internal)");
  }
  return mesh;
}

}  // namespace colonflat::conformal
