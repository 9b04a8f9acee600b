// Opening a closed genus-0 tube into an annulus: one geodesic disk removed at each end.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/common/errors.hpp"
#include "core/topology/handles.hpp"
#include "core/topology/mesh_checks.hpp"
#include "core/topology/mesh_graph.hpp"
#include "core/topology/shortest_paths.hpp"

namespace colonflat {
namespace {
using FaceHandle = SurfaceMesh::FaceHandle;
using HalfedgeHandle = SurfaceMesh::HalfedgeHandle;
using FaceSet = std::vector<char>;

int nearest_vertex(const SurfaceMesh& mesh, const Eigen::Vector3d& target) {
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    const double d2 = (Eigen::Vector3d(p[0], p[1], p[2]) - target).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = v.idx();
    }
  }
  return best;
}

// Flood over faces across edges, among faces where `allowed` is set, from the seeds.
FaceSet flood(const SurfaceMesh& mesh, const std::vector<FaceHandle>& seeds,
              const FaceSet& allowed) {
  FaceSet reached(mesh.n_faces(), 0);
  std::vector<FaceHandle> stack;
  for (FaceHandle f : seeds)
    if (!reached[static_cast<size_t>(f.idx())]) {
      reached[static_cast<size_t>(f.idx())] = 1;
      stack.push_back(f);
    }
  while (!stack.empty()) {
    const FaceHandle f = stack.back();
    stack.pop_back();
    for (FaceHandle g : mesh.ff_range(f))
      if (allowed[static_cast<size_t>(g.idx())] && !reached[static_cast<size_t>(g.idx())]) {
        reached[static_cast<size_t>(g.idx())] = 1;
        stack.push_back(g);
      }
  }
  return reached;
}

// Holes of the region: the components of the rest next to it with at most `cap` faces (the rest
// of the surface is far bigger). Flooding stops as soon as it meets the big component.
bool fill_enclosed(const SurfaceMesh& mesh, FaceSet& region, size_t cap) {
  enum : char { kUnseen, kSeen, kBig };
  std::vector<char> state(region.size(), kUnseen);
  std::vector<FaceHandle> part, stack;
  bool changed = false;
  for (auto f : mesh.faces()) {
    if (!region[static_cast<size_t>(f.idx())]) continue;
    for (FaceHandle seed : mesh.ff_range(f)) {
      if (region[static_cast<size_t>(seed.idx())] ||
          state[static_cast<size_t>(seed.idx())] != kUnseen)
        continue;
      part.assign(1, seed);
      stack.assign(1, seed);
      state[static_cast<size_t>(seed.idx())] = kSeen;
      bool big = false;
      while (!stack.empty() && !big) {
        const FaceHandle g = stack.back();
        stack.pop_back();
        for (FaceHandle n : mesh.ff_range(g)) {
          char& st = state[static_cast<size_t>(n.idx())];
          if (region[static_cast<size_t>(n.idx())] || st == kSeen) continue;
          if (st == kBig || part.size() >= cap) {
            big = true;
            break;
          }
          st = kSeen;
          part.push_back(n);
          stack.push_back(n);
        }
      }
      for (FaceHandle g : part) {
        if (big)
          state[static_cast<size_t>(g.idx())] = kBig;
        else
          region[static_cast<size_t>(g.idx())] = 1;
      }
      changed = changed || !big;
    }
  }
  return changed;
}

// A vertex around which region and rest alternate more than once pinches the boundary: the
// region swallows its whole fan.
bool unpinch(const SurfaceMesh& mesh, FaceSet& region) {
  std::vector<SurfaceMesh::VertexHandle> pinched;
  for (auto f : mesh.faces()) {
    if (!region[static_cast<size_t>(f.idx())]) continue;
    for (auto v : mesh.fv_range(f)) {
      int switches = 0;
      for (auto h : mesh.voh_range(v))
        switches += region[static_cast<size_t>(mesh.face_handle(h).idx())] !=
                    region[static_cast<size_t>(mesh.opposite_face_handle(h).idx())];
      if (switches > 2) pinched.push_back(v);
    }
  }
  for (auto v : pinched)
    for (FaceHandle f : mesh.vf_range(v)) region[static_cast<size_t>(f.idx())] = 1;
  return !pinched.empty();
}

// Faces whose corners are all within `radius` of the seed (at least its own fan), connected to
// it, then grown until the region is a topological disk.
FaceSet geodesic_disk(const SurfaceMesh& mesh, const topology::MeshGraph& graph, int seed,
                      double radius) {
  topology::ShortestPaths paths(graph);
  paths.run(seed, radius, [](int) {});
  FaceSet near(mesh.n_faces(), 0);
  for (int v : paths.order())
    for (FaceHandle f : mesh.vf_range(SurfaceMesh::VertexHandle(v))) {
      bool all = true;
      for (auto u : mesh.fv_range(f)) all = all && paths.settled(u.idx());
      near[static_cast<size_t>(f.idx())] = all;
    }
  std::vector<FaceHandle> fan;
  for (FaceHandle f : mesh.vf_range(SurfaceMesh::VertexHandle(seed))) {
    fan.push_back(f);
    near[static_cast<size_t>(f.idx())] = 1;
  }
  FaceSet region = flood(mesh, fan, near);
  const auto size = static_cast<size_t>(std::count(region.begin(), region.end(), 1));
  while (fill_enclosed(mesh, region, 4 * size + 100) | unpinch(mesh, region)) {
  }
  return region;
}

bool share_a_vertex(const SurfaceMesh& mesh, const FaceSet& a, const FaceSet& b) {
  std::vector<char> touched(mesh.n_vertices(), 0);
  for (auto f : mesh.faces())
    if (a[static_cast<size_t>(f.idx())])
      for (auto v : mesh.fv_range(f)) touched[static_cast<size_t>(v.idx())] = 1;
  for (auto f : mesh.faces())
    if (b[static_cast<size_t>(f.idx())])
      for (auto v : mesh.fv_range(f))
        if (touched[static_cast<size_t>(v.idx())]) return true;
  return false;
}

// A halfedge of the region's rim on the region's side: the boundary once the region is gone.
HalfedgeHandle rim(const SurfaceMesh& mesh, const FaceSet& region) {
  for (auto h : mesh.halfedges()) {
    const FaceHandle f = mesh.face_handle(h), g = mesh.opposite_face_handle(h);
    if (region[static_cast<size_t>(f.idx())] && !region[static_cast<size_t>(g.idx())]) return h;
  }
  throw TopologyError("open_tube_ends: the disk covers the whole surface");
}

}  // namespace

std::pair<HalfedgeHandle, HalfedgeHandle> open_tube_ends(SurfaceMesh& mesh,
                                                         const Eigen::Vector3d& rectum_end_lps,
                                                         const Eigen::Vector3d& cecum_end_lps,
                                                         double disk_radius_mm) {
  if (!(disk_radius_mm > 0) || !std::isfinite(disk_radius_mm))
    throw InvalidInputError("open_tube_ends: the disk radius must be positive, not " +
                            std::to_string(disk_radius_mm));
  topology::compact(mesh);
  if (const int g =
          topology::genus_of({topology::require_closed_connected(mesh, "open_tube_ends")});
      g != 0)
    throw TopologyError("open_tube_ends: the surface has genus " + std::to_string(g) +
                        "; remove its handles first");
  const topology::MeshGraph graph = topology::build_mesh_graph(mesh);
  const FaceSet rectum =
      geodesic_disk(mesh, graph, nearest_vertex(mesh, rectum_end_lps), disk_radius_mm);
  const FaceSet cecum =
      geodesic_disk(mesh, graph, nearest_vertex(mesh, cecum_end_lps), disk_radius_mm);
  if (share_a_vertex(mesh, rectum, cecum))
    throw TopologyError("open_tube_ends: the disks of radius " + std::to_string(disk_radius_mm) +
                        " mm around the two ends meet; the ends are too close along the surface");
  HalfedgeHandle ends[2] = {rim(mesh, rectum), rim(mesh, cecum)};
  for (auto f : mesh.faces())
    if (rectum[static_cast<size_t>(f.idx())] || cecum[static_cast<size_t>(f.idx())])
      mesh.delete_face(f, true);
  std::vector<SurfaceMesh::VertexHandle*> no_vertices;
  std::vector<HalfedgeHandle*> keep{&ends[0], &ends[1]};
  std::vector<FaceHandle*> no_faces;
  mesh.garbage_collection(no_vertices, keep, no_faces);
  const auto parts = topology::census(mesh);
  if (parts.size() != 1 || parts[0].boundary_loops != 2 || parts[0].euler() != 0)
    throw TopologyError("open_tube_ends: internal error, the result is not an annulus");
  return {ends[0], ends[1]};
}

}  // namespace colonflat
