// Genus and handle removal: find the shortest non-separating loop, cut along it, fill both
// holes, repeat until the surface is a sphere.
#include "core/topology/handles.hpp"

#include <cstdio>
#include <string>

#include "core/common/errors.hpp"
#include "core/topology/homology.hpp"
#include "core/topology/mesh_checks.hpp"
#include "core/topology/mesh_graph.hpp"
#include "core/topology/nonseparating_loop.hpp"
#include "core/topology/surgery.hpp"

namespace colonflat {
namespace {
using topology::Loop;

Eigen::Vector3d loop_centroid(const SurfaceMesh& mesh,
                              const std::vector<SurfaceMesh::VertexHandle>& loop) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double total = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const auto& a = mesh.point(loop[i]);
    const auto& b = mesh.point(loop[(i + 1) % loop.size()]);
    const double w = (b - a).norm();
    const auto mid = (a + b) * 0.5;
    sum += w * Eigen::Vector3d(mid[0], mid[1], mid[2]);
    total += w;
  }
  return total > 0 ? Eigen::Vector3d(sum / total) : sum;
}

std::string mm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

RemovedHandle cut_and_fill(SurfaceMesh& mesh, const std::vector<SurfaceMesh::VertexHandle>& loop,
                           double length) {
  RemovedHandle removed;
  removed.loop_length_mm = length;
  removed.center_lps = loop_centroid(mesh, loop);
  const auto holes = topology::cut_along_loop(mesh, loop);
  removed.fill_area_mm2 = fill_hole(mesh, holes[0]) + fill_hole(mesh, holes[1]);
  return removed;
}

// One pass: a fresh homology basis, then every loop it can certify (see loops_to_cut), cut in
// order. Vertex handles stay valid until the garbage collection at the end.
std::vector<RemovedHandle> remove_some_handles(SurfaceMesh& mesh,
                                               const HandleRemovalOptions& options) {
  const topology::MeshGraph graph = topology::build_mesh_graph(mesh);
  const topology::HomologyBasis basis = topology::compute_homology(graph);
  const std::vector<Loop> loops =
      topology::loops_to_cut(graph, basis, {options.max_loop_length_mm, options.base_spacing_mm});
  if (loops.empty())
    throw TopologyError(
        "remove_handles: a handle remains whose shortest non-separating loop is "
        "longer than " +
        mm(options.max_loop_length_mm) + " mm; cutting it would seal the lumen");
  std::vector<RemovedHandle> removed;
  for (const Loop& loop : loops) {
    std::vector<SurfaceMesh::VertexHandle> vertices;
    for (int v : loop.vertices) vertices.emplace_back(v);
    removed.push_back(cut_and_fill(mesh, vertices, loop.length));
  }
  mesh.garbage_collection();
  return removed;
}

}  // namespace

int genus(const SurfaceMesh& mesh) { return topology::genus_of(topology::census(mesh)); }

std::vector<RemovedHandle> remove_handles(SurfaceMesh& mesh, const HandleRemovalOptions& options,
                                          const ProgressFn& progress) {
  topology::compact(mesh);
  const int initial =
      topology::genus_of({topology::require_closed_connected(mesh, "remove_handles")});
  if (initial > options.max_handles)
    throw TopologyError("remove_handles: the surface has genus " + std::to_string(initial) +
                        ", more than the " + std::to_string(options.max_handles) +
                        " handles allowed");
  std::vector<RemovedHandle> removed;
  report_progress(progress, "remove handles", 0.0);
  for (int g = initial; g > 0;) {
    for (RemovedHandle& h : remove_some_handles(mesh, options)) removed.push_back(h);
    const int left = genus(mesh);
    if (left != initial - static_cast<int>(removed.size()))
      throw TopologyError("remove_handles: internal error, genus " + std::to_string(left) +
                          " after cutting " + std::to_string(removed.size()) + " of " +
                          std::to_string(initial) + " handles");
    g = left;
    report_progress(progress, "remove handles", static_cast<double>(removed.size()) / initial);
  }
  mesh.update_normals();
  return removed;
}

}  // namespace colonflat
