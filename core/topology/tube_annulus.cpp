#include "core/topology/tube_annulus.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/common/errors.hpp"
#include "core/topology/mesh_checks.hpp"
#include "core/topology/mesh_graph.hpp"
#include "core/topology/shortest_paths.hpp"

namespace colonflat {
namespace {

using HalfedgeHandle = SurfaceMesh::HalfedgeHandle;

Eigen::Vector3d lps(const SurfaceMesh::Point& p) { return {p[0], p[1], p[2]}; }

struct BoundaryLoop {
  HalfedgeHandle halfedge;
  double length = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< of the loop's edges, length-weighted
  double mean_radius = 0;                              ///< mean distance of its vertices from it
};

std::vector<BoundaryLoop> boundary_loops(const SurfaceMesh& mesh) {
  std::vector<char> seen(mesh.n_halfedges(), 0);
  std::vector<BoundaryLoop> loops;
  for (auto start : mesh.halfedges()) {
    if (!mesh.is_boundary(start) || seen[static_cast<size_t>(start.idx())]) continue;
    BoundaryLoop loop{start};
    std::vector<Eigen::Vector3d> corners;
    for (HalfedgeHandle h = start; !seen[static_cast<size_t>(h.idx())];
         h = mesh.next_halfedge_handle(h)) {
      seen[static_cast<size_t>(h.idx())] = 1;
      const Eigen::Vector3d a = lps(mesh.point(mesh.from_vertex_handle(h)));
      const Eigen::Vector3d b = lps(mesh.point(mesh.to_vertex_handle(h)));
      loop.length += (b - a).norm();
      loop.centroid += 0.5 * (a + b) * (b - a).norm();
      corners.push_back(a);
    }
    if (loop.length > 0) loop.centroid /= loop.length;
    for (const auto& c : corners) loop.mean_radius += (c - loop.centroid).norm();
    loop.mean_radius /= double(corners.size());
    loops.push_back(loop);
  }
  std::sort(loops.begin(), loops.end(),
            [](const BoundaryLoop& a, const BoundaryLoop& b) { return a.length > b.length; });
  return loops;
}

// Deletes every face outside the largest edge-connected piece; returns how many pieces went.
size_t keep_largest_piece(SurfaceMesh& mesh) {
  std::vector<int> piece(mesh.n_faces(), -1);
  std::vector<size_t> sizes;
  for (auto seed : mesh.faces()) {
    if (piece[static_cast<size_t>(seed.idx())] >= 0) continue;
    const int id = int(sizes.size());
    sizes.push_back(0);
    std::vector<SurfaceMesh::FaceHandle> stack{seed};
    piece[static_cast<size_t>(seed.idx())] = id;
    while (!stack.empty()) {
      const auto f = stack.back();
      stack.pop_back();
      ++sizes.back();
      for (auto g : mesh.ff_range(f))
        if (piece[static_cast<size_t>(g.idx())] < 0) {
          piece[static_cast<size_t>(g.idx())] = id;
          stack.push_back(g);
        }
    }
  }
  if (sizes.size() <= 1) return 0;
  const int largest = int(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  for (auto f : mesh.faces())
    if (piece[static_cast<size_t>(f.idx())] != largest) mesh.delete_face(f, true);
  topology::compact(mesh);
  return sizes.size() - 1;
}

double surface_area(const SurfaceMesh& mesh) {
  double area = 0;
  for (auto f : mesh.faces()) area += mesh.calc_face_area(f);
  return area;
}

int nearest_vertex(const SurfaceMesh& mesh, const Eigen::Vector3d& target) {
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (auto v : mesh.vertices())
    if (const double d = (lps(mesh.point(v)) - target).squaredNorm(); d < best_d) {
      best_d = d;
      best = v.idx();
    }
  return best;
}

// The vertex geodesically farthest from `source` and its distance.
std::pair<int, double> farthest_vertex(const topology::MeshGraph& graph, int source) {
  topology::ShortestPaths paths(graph);
  const double unlimited = std::numeric_limits<double>::infinity();
  int far = source;
  paths.run(source, unlimited, [&](int v) { far = v; });
  return {far, paths.distance(far)};
}

double rectum_score(const Eigen::Vector3d& end, double x_mid) {
  return end.z() + 0.5 * std::abs(end.x() - x_mid);
}

// True if `a` is the rectum end of the pair (a, b).
bool is_rectum_end(const SurfaceMesh& mesh, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                   const TubeAnnulusOptions& options) {
  if (options.rectum_hint_lps)
    return (a - *options.rectum_hint_lps).norm() <= (b - *options.rectum_hint_lps).norm();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (auto v : mesh.vertices()) {
    lo = std::min(lo, mesh.point(v)[0]);
    hi = std::max(hi, mesh.point(v)[0]);
  }
  const double x_mid = 0.5 * (lo + hi);
  return rectum_score(a, x_mid) <= rectum_score(b, x_mid);
}

void check_options(const TubeAnnulusOptions& o) {
  if (!(o.end_opening_fraction > 0) || !std::isfinite(o.end_opening_fraction))
    throw InvalidInputError("tube annulus: end_opening_fraction must be positive and finite");
  if (o.rectum_hint_lps && !o.rectum_hint_lps->allFinite())
    throw InvalidInputError("tube annulus: the rectum hint must be a finite LPS point");
}

// Fills the open ends, removes the handles and opens the tube again where its ends are.
void rebuild_ends(SurfaceMesh& mesh, std::vector<BoundaryLoop> ends, const TubeAnnulusOptions& o,
                  TubeAnnulus& out, const ProgressFn& progress) {
  for (const auto& end : ends) fill_hole(mesh, end.halfedge);
  out.handles = remove_handles(mesh, o.handles, progress);
  topology::compact(mesh);
  const topology::MeshGraph graph = topology::build_mesh_graph(mesh);
  double length = 0;
  if (ends.empty()) {  // closed: the double sweep
    const int a = farthest_vertex(graph, 0).first;
    const auto [b, d] = farthest_vertex(graph, a);
    ends.push_back({HalfedgeHandle(), 0, lps(mesh.point(SurfaceMesh::VertexHandle(a))), 0});
    ends.push_back({HalfedgeHandle(), 0, lps(mesh.point(SurfaceMesh::VertexHandle(b))), 0});
    length = d;
  } else if (ends.size() == 1) {
    const auto [b, d] = farthest_vertex(graph, nearest_vertex(mesh, ends[0].centroid));
    ends.push_back({HalfedgeHandle(), 0, lps(mesh.point(SurfaceMesh::VertexHandle(b))), 0});
    length = d;
  } else {
    topology::ShortestPaths paths(graph);
    const int target = nearest_vertex(mesh, ends[1].centroid);
    double radius = std::numeric_limits<double>::infinity();
    paths.run(nearest_vertex(mesh, ends[0].centroid), radius, [&](int v) {
      if (v == target) radius = 0;  // stop: its distance is final
    });
    length = paths.distance(target);
  }
  const double tube_radius = surface_area(mesh) / (2 * std::numbers::pi * std::max(length, 1e-9));
  double disk = o.end_opening_fraction * tube_radius;
  // A filled end opens again almost where it was: most of its patch goes.
  for (const auto& end : ends)
    if (end.mean_radius > 0) disk = std::min(disk, 0.9 * end.mean_radius);
  const bool first_is_rectum = is_rectum_end(mesh, ends[0].centroid, ends[1].centroid, o);
  out.rectum_end_lps = ends[first_is_rectum ? 0 : 1].centroid;
  out.cecum_end_lps = ends[first_is_rectum ? 1 : 0].centroid;
  const auto [b0, b1] = open_tube_ends(mesh, out.rectum_end_lps, out.cecum_end_lps, disk);
  out.rectum_boundary = b0;
  out.cecum_boundary = b1;
}

}  // namespace

TubeAnnulus make_tube_annulus(SurfaceMesh& mesh, const TubeAnnulusOptions& o,
                              const ProgressFn& progress) {
  check_options(o);
  topology::compact(mesh);
  if (mesh.n_faces() == 0) throw TopologyError("tube annulus: the mesh has no faces");
  if (const size_t pinched = topology::pinched_vertices(mesh); pinched > 0)
    throw TopologyError("tube annulus: " + std::to_string(pinched) +
                        " vertices are pinched (two sheets meet in a point); not a manifold");
  TubeAnnulus out;
  if (const size_t dropped = keep_largest_piece(mesh); dropped > 0)
    out.warnings.push_back("dropped " + std::to_string(dropped) +
                           " pieces disconnected from the largest one");
  std::vector<BoundaryLoop> loops = boundary_loops(mesh);
  out.boundary_loops_before = int(loops.size());
  for (size_t i = 2; i < loops.size(); ++i) fill_hole(mesh, loops[i].halfedge);
  if (loops.size() > 2) {
    out.warnings.push_back("filled " + std::to_string(loops.size() - 2) +
                           " holes in the wall (all boundary loops but the two longest)");
    loops.resize(2);
  }
  out.genus_before = genus(mesh);
  if (out.genus_before == 0 && loops.size() == 2) {
    const bool first_is_rectum = is_rectum_end(mesh, loops[0].centroid, loops[1].centroid, o);
    const BoundaryLoop& rectum = loops[first_is_rectum ? 0 : 1];
    const BoundaryLoop& cecum = loops[first_is_rectum ? 1 : 0];
    out.rectum_boundary = rectum.halfedge;
    out.cecum_boundary = cecum.halfedge;
    out.rectum_end_lps = rectum.centroid;
    out.cecum_end_lps = cecum.centroid;
    return out;
  }
  rebuild_ends(mesh, loops, o, out, progress);
  return out;
}

}  // namespace colonflat
