#pragma once
// Procedural tubes with known conformal structure, for the conformal stage's tests and bench:
// cylinders and surfaces of revolution r(z) on a staggered (near-equilateral) grid, bumpy curved
// tubes, deliberately bad triangulations, and meshes of the wrong topology. Faces are oriented
// with normals into the lumen, as the surface stage delivers them.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "core/surface/surface_mesh.hpp"

namespace colonflat::testing {

struct Tube {
  SurfaceMesh mesh;
  SurfaceMesh::HalfedgeHandle b0, b1;  ///< boundary halfedges of the first and the last ring
};

inline SurfaceMesh mesh_of(const std::vector<Eigen::Vector3d>& points,
                           const std::vector<std::array<int, 3>>& triangles) {
  SurfaceMesh mesh;
  std::vector<SurfaceMesh::VertexHandle> v;
  for (const auto& p : points) v.push_back(mesh.add_vertex({p.x(), p.y(), p.z()}));
  for (const auto& t : triangles)
    if (!mesh.add_face(v[size_t(t[0])], v[size_t(t[1])], v[size_t(t[2])]).is_valid())
      throw std::runtime_error("tube_meshes: non-manifold face");
  return mesh;
}

/// A boundary halfedge (the one with no face) whose start vertex satisfies `where`.
inline SurfaceMesh::HalfedgeHandle boundary_halfedge(
    const SurfaceMesh& mesh, const std::function<bool(const Eigen::Vector3d&)>& where) {
  for (const auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h)) continue;
    const auto& p = mesh.point(mesh.from_vertex_handle(h));
    if (where({p[0], p[1], p[2]})) return h;
  }
  return SurfaceMesh::HalfedgeHandle();
}

/// The boundary halfedges, one per boundary loop.
inline std::vector<SurfaceMesh::HalfedgeHandle> boundary_loops(const SurfaceMesh& mesh) {
  std::vector<SurfaceMesh::HalfedgeHandle> loops;
  std::vector<char> seen(mesh.n_halfedges(), 0);
  for (const auto h : mesh.halfedges()) {
    if (!mesh.is_boundary(h) || seen[size_t(h.idx())]) continue;
    loops.push_back(h);
    for (auto g = h; !seen[size_t(g.idx())]; g = mesh.next_halfedge_handle(g))
      seen[size_t(g.idx())] = 1;
  }
  return loops;
}

/// Ring j of `rings`, vertex i of `around`: index j * around + i. Alternate rings are rotated by
/// half a step, so that each quad's diagonal makes near-equilateral triangles.
struct GridTube {
  int around = 0, rings = 0;
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<int, 3>> triangles;

  [[nodiscard]] int index(int i, int j) const {
    return j * around + ((i % around) + around) % around;
  }
};

/// A grid tube with points place(θ, j) (θ the ring angle of vertex i) and inward normals.
inline GridTube grid_tube(int around, int rings,
                          const std::function<Eigen::Vector3d(double theta, int ring)>& place) {
  GridTube g{around, rings, {}, {}};
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < around; ++i)
      g.points.push_back(place(2 * std::numbers::pi * (i + 0.5 * (j % 2)) / around, j));
  for (int j = 0; j + 1 < rings; ++j)
    for (int i = 0; i < around; ++i) {
      // Odd rings sit half a step ahead: the quad (i, j), (i+1, j), (i+1, j+1), (i, j+1) is
      // split along (i+1, j)–(i, j+1) on even rings and (i, j)–(i+1, j+1) on odd ones.
      const int a = g.index(i, j), b = g.index(i + 1, j), c = g.index(i + 1, j + 1),
                d = g.index(i, j + 1);
      if (j % 2 == 0) {
        g.triangles.push_back({a, d, b});
        g.triangles.push_back({b, d, c});
      } else {
        g.triangles.push_back({a, c, b});
        g.triangles.push_back({a, d, c});
      }
    }
  return g;
}

inline Tube tube_of(const GridTube& g) {
  Tube t{mesh_of(g.points, g.triangles), SurfaceMesh::HalfedgeHandle(),
         SurfaceMesh::HalfedgeHandle()};
  const Eigen::Vector3d first = g.points.front(), last = g.points.back();
  const double tol = 1e-9 * (1 + last.norm());
  t.b0 = boundary_halfedge(t.mesh, [&](const Eigen::Vector3d& p) {
    for (int i = 0; i < g.around; ++i)
      if ((p - g.points[size_t(i)]).norm() < tol) return true;
    return false;
  });
  t.b1 = boundary_halfedge(t.mesh, [&](const Eigen::Vector3d& p) {
    for (int i = 0; i < g.around; ++i)
      if ((p - g.points[size_t(g.index(i, g.rings - 1))]).norm() < tol) return true;
    return false;
  });
  (void)first;
  return t;
}

/// The surface of revolution of radius r(z), z ∈ [0, length] along the z axis; rings spaced so
/// that triangles are near-equilateral at radius `mean_radius`.
inline GridTube revolution_grid(const std::function<double(double)>& r, double length,
                                double mean_radius, int around) {
  const double step = 2 * std::numbers::pi * mean_radius / around * std::sqrt(3.0) / 2;
  const int rings = int(std::lround(length / step)) + 1;
  return grid_tube(around, rings, [&](double theta, int j) {
    const double z = length * j / (rings - 1);
    return Eigen::Vector3d(r(z) * std::cos(theta), r(z) * std::sin(theta), z);
  });
}

inline Tube cylinder(double radius, double length, int around) {
  return tube_of(revolution_grid([=](double) { return radius; }, length, radius, around));
}

/// The conformal height T = ∫ √(1 + r′²) / r dz of a surface of revolution (Simpson's rule):
/// it is conformally the annulus [0, 2π] × [0, T], modulus 2π / T.
inline double revolution_conformal_height(const std::function<double(double)>& r,
                                          const std::function<double(double)>& dr, double length) {
  const int n = 200000;
  const double h = length / n;
  double sum = 0;
  for (int k = 0; k <= n; ++k) {
    const double z = k * h;
    const double f = std::sqrt(1 + dr(z) * dr(z)) / r(z);
    sum += f * (k == 0 || k == n ? 1 : k % 2 ? 4 : 2);
  }
  return sum * h / 3;
}

/// A curved, bumpy tube: along a planar arc, radius modulated around and along (haustra-like).
inline GridTube bumpy_grid(int around, int rings, double radius, double length) {
  const double bend = 1.0 / (2 * length);  // the centerline turns by half a radian
  return grid_tube(around, rings, [=](double theta, int j) {
    const double s = length * j / (rings - 1);
    const double phi = s * bend;
    const Eigen::Vector3d c(std::sin(phi) / bend, 0, (1 - std::cos(phi)) / bend);
    const Eigen::Vector3d normal(-std::sin(phi), 0, std::cos(phi)), binormal(0, 1, 0);
    const double rr = radius * (1 +
                                0.15 * std::sin(2 * std::numbers::pi * s / (0.6 * radius)) *
                                    (0.6 + 0.4 * std::cos(3 * theta)) +
                                0.05 * std::sin(5 * theta + s / radius));
    return Eigen::Vector3d(c + rr * (std::cos(theta) * normal + std::sin(theta) * binormal));
  });
}

/// A cylinder meshed badly: rings much closer than the spacing around (so every ring edge has
/// two obtuse opposite corners and a negative cotan weight), and at both ends "ear" triangles
/// with all three corners on the boundary loop, alternately flat (caps) and tall.
inline Tube bad_cylinder(double radius, double length, int around, int rings, int ears) {
  GridTube g = grid_tube(around, rings, [&](double theta, int j) {
    return Eigen::Vector3d(radius * std::cos(theta), radius * std::sin(theta),
                           length * j / (rings - 1));
  });
  for (int end = 0; end < 2; ++end) {
    const int j = end == 0 ? 0 : rings - 1;
    for (int e = 0; e < ears; ++e) {
      const double out = (e % 2 ? 2.0 : 0.3) * length / rings;
      const double z = end == 0 ? -out : length + out;
      const int i = e * (around / ears);
      const int a = g.index(i, j), b = g.index(i + 1, j);
      const double theta = 2 * std::numbers::pi * (i + 0.5 + 0.5 * (j % 2)) / around;
      g.points.emplace_back(radius * std::cos(theta), radius * std::sin(theta), z);
      const int m = int(g.points.size()) - 1;
      // Orient the ear like its neighbour across a–b: that face runs b → a on that side.
      g.triangles.push_back(end == 0 ? std::array<int, 3>{a, b, m} : std::array<int, 3>{b, a, m});
    }
  }
  Tube t{mesh_of(g.points, g.triangles), SurfaceMesh::HalfedgeHandle(),
         SurfaceMesh::HalfedgeHandle()};
  t.b0 = boundary_halfedge(t.mesh, [&](const Eigen::Vector3d& p) { return p.z() < 0.5 * length; });
  t.b1 = boundary_halfedge(t.mesh, [&](const Eigen::Vector3d& p) { return p.z() > 0.5 * length; });
  return t;
}

/// A cylinder with `caps` ends closed by a fan (0: the open tube, 1: one loop, 2: closed), or
/// with `holes` faces removed from the middle (each adds a loop).
inline SurfaceMesh capped_cylinder(int caps, int holes) {
  GridTube g = grid_tube(24, 12, [](double theta, int j) {
    return Eigen::Vector3d(std::cos(theta), std::sin(theta), 0.3 * j);
  });
  for (int end = 0; end < caps; ++end) {
    const int j = end == 0 ? 0 : g.rings - 1;
    g.points.emplace_back(0, 0, end == 0 ? -0.5 : 0.3 * (g.rings - 1) + 0.5);
    const int c = int(g.points.size()) - 1;
    for (int i = 0; i < g.around; ++i) {
      const int a = g.index(i, j), b = g.index(i + 1, j);
      g.triangles.push_back(end == 0 ? std::array<int, 3>{a, b, c} : std::array<int, 3>{b, a, c});
    }
  }
  for (int h = 0; h < holes; ++h) g.triangles.erase(g.triangles.begin() + 2 * g.around * 5 + 8 * h);
  return mesh_of(g.points, g.triangles);
}

}  // namespace colonflat::testing
