// Topology checks of the conformal stage's input. The solvers rely on every one of them: a
// second component or a handle makes the Laplace problems singular or the cut ill-defined.
#include "core/conformal/annulus.hpp"

#include <Eigen/Geometry>
#include <string>

#include "core/common/errors.hpp"

namespace colonflat::conformal {

namespace {

[[noreturn]] void fail(const std::string& why) { throw TopologyError("conformal: " + why); }

// Walks the fan of faces around the tail of outgoing halfedge `start` in both directions and
// returns how many outgoing halfedges it met; a manifold vertex's fan meets all of them.
int fan_size(const Halfedges& he, int start) {
  int count = 0;
  int g = start;
  do {
    ++count;
    const int t = he.twin[size_t(Halfedges::prev(g))];
    if (t < 0) break;
    g = t;
  } while (g != start);
  if (g == start && count > 1) return count;  // closed fan
  for (int t = he.twin[size_t(start)]; t >= 0; t = he.twin[size_t(g)]) {
    g = Halfedges::next(t);
    if (g == start) break;
    ++count;
  }
  return count;
}

void check_vertices(const Halfedges& he) {
  std::vector<int> outgoing(size_t(he.num_vertices), 0), first(size_t(he.num_vertices), -1);
  std::vector<int> boundary_out(size_t(he.num_vertices), 0);
  for (int h = 0; h < he.num_halfedges(); ++h) {
    const auto v = size_t(he.tail[size_t(h)]);
    ++outgoing[v];
    if (he.is_boundary(h)) {
      ++boundary_out[v];
      first[v] = h;  // a boundary fan must be walked from its boundary halfedge
    } else if (first[v] < 0) {
      first[v] = h;
    }
  }
  for (size_t v = 0; v < outgoing.size(); ++v) {
    if (boundary_out[v] > 1 || fan_size(he, first[v]) != outgoing[v])
      fail("vertex " + std::to_string(v) + " is not manifold (its faces form several fans)");
  }
}

int count_components(const Halfedges& he) {
  std::vector<char> seen(size_t(he.num_faces()), 0);
  std::vector<int> stack;
  int components = 0;
  for (int f0 = 0; f0 < he.num_faces(); ++f0) {
    if (seen[size_t(f0)]) continue;
    ++components;
    seen[size_t(f0)] = 1;
    stack.push_back(f0);
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const int t = he.twin[size_t(3 * f + k)];
        if (t >= 0 && !seen[size_t(Halfedges::face(t))]) {
          seen[size_t(Halfedges::face(t))] = 1;
          stack.push_back(Halfedges::face(t));
        }
      }
    }
  }
  return components;
}

// Zero-area faces have no cotangents; needles are fine (intrinsic flips deal with them).
void check_areas(const TriMesh& mesh) {
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    const Eigen::Vector3d a = mesh.points[size_t(t[1])] - mesh.points[size_t(t[0])];
    const Eigen::Vector3d b = mesh.points[size_t(t[2])] - mesh.points[size_t(t[0])];
    const double longest = std::max({a.squaredNorm(), b.squaredNorm(), (b - a).squaredNorm()});
    if (!(a.cross(b).norm() > 1e-12 * longest))
      fail("face " + std::to_string(f) + " has zero area");
  }
}

// The compact vertex at the tail of OpenMesh halfedge `h`, which must lie on a boundary.
int boundary_vertex_of(const SurfaceMesh& surface, SurfaceMesh::HalfedgeHandle h,
                       const std::vector<int>& compact_of, const char* name) {
  if (!h.is_valid() || size_t(h.idx()) >= surface.n_halfedges())
    fail(std::string(name) + " is not a halfedge of the mesh");
  if (!surface.is_boundary(h) && !surface.is_boundary(surface.opposite_halfedge_handle(h)))
    fail(std::string(name) + " is not a boundary halfedge");
  const int v = compact_of[size_t(surface.from_vertex_handle(h).idx())];
  if (v < 0) fail(std::string(name) + " starts at a vertex without faces");
  return v;
}

}  // namespace

void Annulus::rebuild() {
  he = build_halfedges(mesh.triangles, int(mesh.points.size()), "conformal");
  loops = boundary_loops(he);
  if (loops.size() != 2) fail("the mesh has " + std::to_string(loops.size()) + " boundary loops");
  loop_of = loop_of_vertex(he, loops);
  if (loop_of[size_t(b0_vertex)] != 0) std::swap(loops[0], loops[1]);
  loop_of = loop_of_vertex(he, loops);
}

Annulus annulus_from(const SurfaceMesh& surface, SurfaceMesh::HalfedgeHandle b0,
                     SurfaceMesh::HalfedgeHandle b1) {
  Annulus a;
  std::vector<int> compact_of;
  a.mesh = tri_mesh_from(surface, &compact_of);
  if (a.mesh.triangles.empty()) fail("the mesh has no faces");
  a.he = build_halfedges(a.mesh.triangles, int(a.mesh.points.size()), "conformal");
  check_vertices(a.he);
  if (const int c = count_components(a.he); c != 1)
    fail("the mesh has " + std::to_string(c) + " connected components (expected one tube)");
  a.loops = boundary_loops(a.he);
  if (a.loops.empty()) fail("the mesh is closed (expected an annulus with two boundary loops)");
  if (a.loops.size() != 2)
    fail("the mesh has " + std::to_string(a.loops.size()) +
         " boundary loops (expected two: rectum and cecum)");
  size_t boundary = a.loops[0].size() + a.loops[1].size();
  const long edges = long(a.he.tail.size() + boundary) / 2;
  const long chi = long(a.mesh.points.size()) - edges + long(a.mesh.triangles.size());
  if (chi != 0)
    fail("Euler characteristic " + std::to_string(chi) +
         " (an annulus has 0; the tube has handles)");
  check_areas(a.mesh);
  a.b0_vertex = boundary_vertex_of(surface, b0, compact_of, "b0");
  a.b1_vertex = boundary_vertex_of(surface, b1, compact_of, "b1");
  a.loop_of = loop_of_vertex(a.he, a.loops);
  if (a.loop_of[size_t(a.b0_vertex)] == a.loop_of[size_t(a.b1_vertex)])
    fail("b0 and b1 lie on the same boundary loop");
  a.rebuild();
  return a;
}

}  // namespace colonflat::conformal
