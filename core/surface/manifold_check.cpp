// Manifold verification. Everything is recomputed from the triangles' vertex lists, which
// OpenMesh's halfedges cannot contradict; for a SurfaceMesh the halfedge structure is checked
// as well (closed face loops, fans that cover every incident face).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <span>
#include <sstream>

#include "core/surface/lumen_surface.hpp"
#include "core/surface/manifold_check.hpp"
#include "core/surface/soup_index.hpp"

namespace colonflat {
namespace {

using Eigen::Vector3d;
using Triangle = std::array<uint32_t, 3>;
using surface_detail::build_lists;
using surface_detail::Lists;
using surface_detail::UnionFind;

constexpr double kNeedleRad = 1e-3;

bool is_degenerate(const TriangleSoup& soup, const Triangle& t) {
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return true;
  for (int c = 0; c < 3; ++c) {
    const Vector3d a = soup.points[t[(c + 1) % 3]] - soup.points[t[c]];
    const Vector3d b = soup.points[t[(c + 2) % 3]] - soup.points[t[c]];
    const double angle = std::atan2(a.cross(b).norm(), a.dot(b));
    if (!(angle >= kNeedleRad)) return true;  // also catches zero-length sides (NaN-free: 0)
  }
  return false;
}

// One use of an undirected edge by a face, filed under the edge's lower vertex.
struct EdgeUse {
  uint32_t upper;
  uint32_t face;
  bool forward;  ///< the face runs lower → upper
};

// Whether the faces around `v` form one fan: their link edges (the side opposite v) must make a
// single cycle, or a single path at a boundary.
bool link_is_disk(const TriangleSoup& soup, uint32_t v, std::span<const uint32_t> faces) {
  if (faces.empty()) return false;
  std::vector<std::pair<uint32_t, uint32_t>> link;
  for (uint32_t f : faces) {
    const Triangle& t = soup.triangles[f];
    const int c = t[0] == v ? 0 : t[1] == v ? 1 : 2;
    link.emplace_back(t[(c + 1) % 3], t[(c + 2) % 3]);
  }
  std::vector<uint32_t> nodes;
  for (const auto& [a, b] : link) nodes.insert(nodes.end(), {a, b});
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  auto slot = [&](uint32_t x) {
    return uint32_t(std::lower_bound(nodes.begin(), nodes.end(), x) - nodes.begin());
  };
  std::vector<int> degree(nodes.size(), 0);
  UnionFind uf(nodes.size());
  for (const auto& [a, b] : link) {
    if (a == b) return false;
    ++degree[slot(a)];
    ++degree[slot(b)];
    uf.unite(slot(a), slot(b));
  }
  int ends = 0;
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (degree[i] > 2 || uf.find(uint32_t(i)) != 0) return false;
    ends += degree[i] == 1;
  }
  const bool cycle = ends == 0 && nodes.size() >= 3;
  return cycle || ends == 2;
}

// Closed walks over the directed boundary halfedges (the reverse of each single-face edge).
size_t count_boundary_loops(size_t n, const std::vector<std::pair<uint32_t, uint32_t>>& boundary,
                            UnionFind& components, std::vector<size_t>& loops_per_root) {
  auto lists = build_lists<uint32_t>(
      n, boundary.size(), [&](size_t i) { return boundary[i].first; },
      [](size_t i) { return uint32_t(i); });
  std::vector<uint8_t> used(boundary.size(), 0);
  std::vector<uint32_t> cursor(lists.start.begin(), lists.start.end() - 1);
  size_t loops = 0;
  for (size_t h0 = 0; h0 < boundary.size(); ++h0) {
    if (used[h0]) continue;
    ++loops;
    ++loops_per_root[components.find(boundary[h0].first)];
    for (size_t h = h0; !used[h];) {
      used[h] = 1;
      const uint32_t v = boundary[h].second;
      while (cursor[v] < lists.start[v + 1] && used[lists.items[cursor[v]]]) ++cursor[v];
      if (cursor[v] == lists.start[v + 1]) break;
      h = lists.items[cursor[v]];
    }
  }
  return loops;
}

// The checks, with per-vertex flags of non-manifold vertices so callers can add their own.
ManifoldReport analyse(const TriangleSoup& soup, std::vector<uint8_t>& bad_vertex) {
  ManifoldReport r;
  const size_t n = soup.points.size(), nf = soup.triangles.size();
  r.vertices = n;
  r.faces = nf;
  bad_vertex.assign(n, 0);
  for (const Triangle& t : soup.triangles) r.degenerate_faces += is_degenerate(soup, t);

  // Edges, filed under their lower vertex and grouped by the upper one.
  auto uses = build_lists<EdgeUse>(
      n, 3 * nf,
      [&](size_t i) {
        const Triangle& t = soup.triangles[i / 3];
        return std::min(t[i % 3], t[(i + 1) % 3]);
      },
      [&](size_t i) {
        const Triangle& t = soup.triangles[i / 3];
        const uint32_t a = t[i % 3], b = t[(i + 1) % 3];
        return EdgeUse{std::max(a, b), uint32_t(i / 3), a < b};
      });
  UnionFind components(n);
  for (const Triangle& t : soup.triangles) {
    components.unite(t[0], t[1]);
    components.unite(t[0], t[2]);
  }
  std::vector<std::pair<uint32_t, uint32_t>> boundary;
  std::vector<size_t> edges_per_root(n, 0);
  double length_sum = 0;
  r.min_edge_mm = std::numeric_limits<double>::infinity();
  for (uint32_t v = 0; v < n; ++v) {
    auto list = std::span<EdgeUse>(uses.items.data() + uses.start[v],
                                   uses.items.data() + uses.start[v + 1]);
    std::sort(list.begin(), list.end(),
              [](const EdgeUse& a, const EdgeUse& b) { return a.upper < b.upper; });
    for (size_t i = 0; i < list.size();) {
      size_t j = i;
      int forward = 0;
      while (j < list.size() && list[j].upper == list[i].upper) forward += list[j++].forward;
      const size_t count = j - i;
      const uint32_t w = list[i].upper;
      ++r.edges;
      ++edges_per_root[components.find(v)];
      const double length = (soup.points[w] - soup.points[v]).norm();
      length_sum += length;
      r.min_edge_mm = std::min(r.min_edge_mm, length);
      r.max_edge_mm = std::max(r.max_edge_mm, length);
      if (count == 1) {  // the boundary runs against the face
        boundary.push_back(list[i].forward ? std::pair{w, v} : std::pair{v, w});
      } else if (count == 2) {
        if (forward != 1) r.consistently_oriented = false;
      } else {
        ++r.non_manifold_edges;
        bad_vertex[v] = bad_vertex[w] = 1;
      }
      i = j;
    }
  }
  if (r.edges == 0) r.min_edge_mm = 0;
  r.mean_edge_mm = r.edges ? length_sum / double(r.edges) : 0;

  auto faces = build_lists<uint32_t>(
      n, 3 * nf, [&](size_t i) { return soup.triangles[i / 3][i % 3]; },
      [](size_t i) { return uint32_t(i / 3); });
  for (uint32_t v = 0; v < n; ++v)
    if (!link_is_disk(soup, v, faces.of(v))) bad_vertex[v] = 1;

  std::vector<size_t> loops_per_root(n, 0);
  r.boundary_loops = count_boundary_loops(n, boundary, components, loops_per_root);

  // Components and genus, each from its own Euler characteristic.
  std::vector<size_t> vertices_per_root(n, 0), faces_per_root(n, 0);
  for (uint32_t v = 0; v < n; ++v)
    if (faces.start[v + 1] > faces.start[v]) ++vertices_per_root[components.find(v)];
  for (const Triangle& t : soup.triangles) ++faces_per_root[components.find(t[0])];
  for (uint32_t v = 0; v < n; ++v) {
    if (!faces_per_root[v]) continue;
    ++r.components;
    const auto chi =
        int64_t(vertices_per_root[v]) - int64_t(edges_per_root[v]) + int64_t(faces_per_root[v]);
    r.genus += int((2 - chi - int64_t(loops_per_root[v])) / 2);
  }
  r.euler_characteristic = int(int64_t(n) - int64_t(r.edges) + int64_t(nf));
  r.non_manifold_vertices = size_t(std::count(bad_vertex.begin(), bad_vertex.end(), 1));
  return r;
}

// Halfedge invariants of one face and fan coverage of every vertex; flags what fails.
void check_halfedges(const SurfaceMesh& mesh, const std::vector<int>& compact,
                     const Lists<uint32_t>& faces_of, std::vector<uint8_t>& bad_vertex,
                     ManifoldReport& r) {
  for (auto f : mesh.faces()) {
    auto h = mesh.halfedge_handle(f);
    bool ok = true;
    for (int s = 0; s < 3; ++s, h = mesh.next_halfedge_handle(h))
      ok = ok && mesh.face_handle(h) == f &&
           mesh.opposite_halfedge_handle(mesh.opposite_halfedge_handle(h)) == h &&
           mesh.from_vertex_handle(mesh.next_halfedge_handle(h)) == mesh.to_vertex_handle(h);
    if (!ok || h != mesh.halfedge_handle(f)) ++r.non_manifold_edges;
  }
  for (auto v : mesh.vertices()) {
    size_t fan = 0, steps = 0;
    const auto h0 = mesh.halfedge_handle(v);
    if (h0.is_valid())
      for (auto h = h0; steps < 100000; ++steps) {
        if (!mesh.is_boundary(h)) ++fan;
        h = mesh.next_halfedge_handle(mesh.opposite_halfedge_handle(h));
        if (h == h0) break;
      }
    if (fan != faces_of.of(size_t(compact[size_t(v.idx())])).size())
      bad_vertex[size_t(compact[size_t(v.idx())])] = 1;
  }
}

}  // namespace

ManifoldReport check_manifold(const TriangleSoup& soup) {
  std::vector<uint8_t> bad;
  return analyse(soup, bad);
}

ManifoldReport check_manifold(const SurfaceMesh& mesh) {
  TriangleSoup soup;
  std::vector<int> compact(mesh.n_vertices(), -1);
  for (auto v : mesh.vertices()) {
    compact[size_t(v.idx())] = int(soup.points.size());
    const auto& p = mesh.point(v);
    soup.points.emplace_back(p[0], p[1], p[2]);
  }
  for (auto f : mesh.faces()) {
    Triangle t{};
    int c = 0;
    for (auto v : mesh.fv_range(f)) {
      if (c < 3) t[size_t(c)] = uint32_t(compact[size_t(v.idx())]);
      ++c;
    }
    if (c == 3) soup.triangles.push_back(t);
  }
  std::vector<uint8_t> bad;
  ManifoldReport r = analyse(soup, bad);
  const size_t nf = soup.triangles.size();
  auto faces_of = build_lists<uint32_t>(
      soup.points.size(), 3 * nf, [&](size_t i) { return soup.triangles[i / 3][i % 3]; },
      [](size_t i) { return uint32_t(i / 3); });
  check_halfedges(mesh, compact, faces_of, bad, r);
  r.non_manifold_vertices = size_t(std::count(bad.begin(), bad.end(), 1));
  return r;
}

std::string ManifoldReport::summary() const {
  std::ostringstream s;
  s.precision(3);
  s << vertices << " vertices, " << edges << " edges, " << faces << " faces; " << components
    << (components == 1 ? " component" : " components") << ", genus " << genus << ", Euler "
    << euler_characteristic << ", " << boundary_loops << " boundary loops; " << non_manifold_edges
    << " non-manifold edges, " << non_manifold_vertices << " non-manifold vertices, "
    << degenerate_faces << " degenerate faces, " << (consistently_oriented ? "" : "not ")
    << "consistently oriented; edges " << mean_edge_mm << " mm mean [" << min_edge_mm << ", "
    << max_edge_mm << "]" << (closed_manifold() ? "; closed manifold" : "; NOT a closed manifold");
  return s.str();
}

}  // namespace colonflat
