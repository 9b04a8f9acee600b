#pragma once
// Meshes with known topology and geometry for the topology tests and benchmarks: parametric
// spheres and tori, and level sets of implicit solids cut out by marching tetrahedra on the
// Kuhn (Freudenthal) split of a cubic lattice — one consistent tetrahedralisation of space, so
// every level set that misses the lattice points is a closed 2-manifold, with no ambiguous cases.
// Test-only and independent of the surface stage, so that topology tests do not depend on it.
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <unordered_map>
#include <vector>

#include "core/surface/mesh_io.hpp"
#include "core/surface/surface_mesh.hpp"

namespace colonflat::testing {

inline SurfaceMesh::Point to_point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
inline Eigen::Vector3d to_eigen(const SurfaceMesh::Point& p) { return {p[0], p[1], p[2]}; }

/// A (u, v) grid of points closed in both directions (or capped in v) as triangles.
inline SurfaceMesh grid_mesh(const std::vector<OpenMesh::Vec3d>& points, int nu, int nv,
                             bool wrap_v) {
  std::vector<std::array<int, 3>> tris;
  const int rows = wrap_v ? nv : nv - 1;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < rows; ++j) {
      const int a = i * nv + j, b = ((i + 1) % nu) * nv + j;
      const int c = ((i + 1) % nu) * nv + (j + 1) % nv, d = i * nv + (j + 1) % nv;
      tris.push_back({a, b, c});
      tris.push_back({a, c, d});
    }
  return mesh_from_triangles(points, tris, "grid");
}

/// Torus around the z axis: main radius R, tube radius r, nu steps around z, nv around the tube.
inline SurfaceMesh torus(double R, double r, int nu, int nv) {
  std::vector<OpenMesh::Vec3d> points;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * std::numbers::pi * i / nu, v = 2 * std::numbers::pi * j / nv;
      points.emplace_back((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                          r * std::sin(v));
    }
  return grid_mesh(points, nu, nv, true);
}

/// Sphere of radius r: a latitude/longitude grid closed with a fan at each pole.
inline SurfaceMesh uv_sphere(double r, int nlat, int nlon) {
  std::vector<OpenMesh::Vec3d> points;
  std::vector<std::array<int, 3>> tris;
  for (int i = 1; i < nlat; ++i)
    for (int j = 0; j < nlon; ++j) {
      const double t = std::numbers::pi * i / nlat, p = 2 * std::numbers::pi * j / nlon;
      points.emplace_back(r * std::sin(t) * std::cos(p), r * std::sin(t) * std::sin(p),
                          r * std::cos(t));
    }
  const int north = static_cast<int>(points.size()), south = north + 1;
  points.emplace_back(0, 0, r);
  points.emplace_back(0, 0, -r);
  auto at = [&](int i, int j) { return (i - 1) * nlon + (j % nlon); };
  for (int j = 0; j < nlon; ++j) {
    tris.push_back({north, at(1, j), at(1, j + 1)});
    tris.push_back({south, at(nlat - 1, j + 1), at(nlat - 1, j)});
    for (int i = 1; i + 1 < nlat; ++i) {
      tris.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      tris.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return mesh_from_triangles(points, tris, "sphere");
}

/// The boundary of {x : f(x) < 0} inside the box [lo, hi], sampled every h.
template <class Field>
SurfaceMesh mesh_implicit(Field&& f, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                          double h) {
  const Eigen::Vector3i n = ((hi - lo) / h).array().ceil().cast<int>() + 1;
  const auto index = [&](int i, int j, int k) {
    return (static_cast<int64_t>(k) * n.y() + j) * n.x() + i;
  };
  std::vector<float> value(static_cast<size_t>(index(0, 0, n.z())));
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) {
        const bool border =
            i == 0 || j == 0 || k == 0 || i == n.x() - 1 || j == n.y() - 1 || k == n.z() - 1;
        const auto v = static_cast<float>(f(lo + h * Eigen::Vector3d(i, j, k)));
        // Outside at the border closes the surface; never exactly 0 keeps it manifold.
        value[static_cast<size_t>(index(i, j, k))] =
            border ? std::max(v, 1e-3f) : (v == 0 ? 1e-6f : v);
      }
  const auto position = [&](int64_t id) {
    const int64_t i = id % n.x(), j = (id / n.x()) % n.y(),
                  k = id / (static_cast<int64_t>(n.x()) * n.y());
    return Eigen::Vector3d(lo + h * Eigen::Vector3d(double(i), double(j), double(k)));
  };
  std::vector<OpenMesh::Vec3d> points;
  std::vector<std::array<int, 3>> tris;
  std::unordered_map<uint64_t, int> on_edge;
  const auto vertex = [&](int64_t a, int64_t b) {  // where the level set crosses lattice edge ab
    if (a > b) std::swap(a, b);
    const auto [it, added] = on_edge.try_emplace(
        static_cast<uint64_t>(a) << 32 | static_cast<uint64_t>(b), static_cast<int>(points.size()));
    if (added) {
      const double fa = value[static_cast<size_t>(a)], fb = value[static_cast<size_t>(b)];
      points.push_back(to_point(position(a) + fa / (fa - fb) * (position(b) - position(a))));
    }
    return it->second;
  };
  const auto triangle = [&](int64_t inside_corner, int64_t outside_corner, std::array<int, 3> t) {
    const Eigen::Vector3d a = to_eigen(points[static_cast<size_t>(t[0])]);
    const Eigen::Vector3d b = to_eigen(points[static_cast<size_t>(t[1])]);
    const Eigen::Vector3d c = to_eigen(points[static_cast<size_t>(t[2])]);
    if ((b - a).cross(c - a).dot(position(outside_corner) - position(inside_corner)) < 0)
      std::swap(t[1], t[2]);
    tris.push_back(t);
  };
  // The six tetrahedra of a cube along its main diagonal (corner bits: x = 1, y = 2, z = 4).
  static constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                      {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
  for (int k = 0; k + 1 < n.z(); ++k)
    for (int j = 0; j + 1 < n.y(); ++j)
      for (int i = 0; i + 1 < n.x(); ++i) {
        int64_t corner[8];
        int inside = 0;
        for (int c = 0; c < 8; ++c) {
          corner[c] = index(i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1));
          inside += value[static_cast<size_t>(corner[c])] < 0;
        }
        if (inside == 0 || inside == 8) continue;
        for (const auto& tet : kTets) {
          std::vector<int64_t> in, out;
          for (int c : tet)
            (value[static_cast<size_t>(corner[c])] < 0 ? in : out).push_back(corner[c]);
          if (in.size() == 1 || out.size() == 1) {
            const bool lone_in = in.size() == 1;
            const int64_t lone = lone_in ? in[0] : out[0];
            const auto& others = lone_in ? out : in;
            triangle(lone_in ? lone : others[0], lone_in ? others[0] : lone,
                     {vertex(lone, others[0]), vertex(lone, others[1]), vertex(lone, others[2])});
          } else if (in.size() == 2) {
            const int q0 = vertex(in[0], out[0]), q1 = vertex(in[0], out[1]);
            const int q2 = vertex(in[1], out[1]), q3 = vertex(in[1], out[0]);
            triangle(in[0], out[0], {q0, q1, q2});
            triangle(in[0], out[0], {q0, q2, q3});
          }
        }
      }
  return mesh_from_triangles(points, tris, "marching tetrahedra");
}

/// Distance from p to the segment ab.
inline double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                               const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

/// Signed distance to a torus around the z axis through `center`.
inline double torus_field(const Eigen::Vector3d& p, const Eigen::Vector3d& center, double R,
                          double r) {
  const Eigen::Vector3d q = p - center;
  return std::hypot(std::hypot(q.x(), q.y()) - R, q.z()) - r;
}

/// Two overlapping solid tori: a genus-2 surface.
inline SurfaceMesh double_torus(double h = 0.5) {
  const Eigen::Vector3d c0(-7, 0, 0), c1(7, 0, 0);
  return mesh_implicit(
      [&](const Eigen::Vector3d& p) {
        return std::min(torus_field(p, c0, 8, 2.5), torus_field(p, c1, 8, 2.5));
      },
      Eigen::Vector3d(-19, -12, -4), Eigen::Vector3d(19, 12, 4), h);
}

/// A closed capsule around the z axis from z = 0 to z = length (caps beyond), radius r.
inline SurfaceMesh capsule(double r, double length, double h) {
  const Eigen::Vector3d a(0, 0, 0), b(0, 0, length);
  return mesh_implicit([&](const Eigen::Vector3d& p) { return segment_distance(p, a, b) - r; },
                       Eigen::Vector3d(-r - 2 * h, -r - 2 * h, -r - 2 * h),
                       Eigen::Vector3d(r + 2 * h, r + 2 * h, length + r + 2 * h), h);
}

struct Strand {
  Eigen::Vector3d center, direction;  ///< a point on the axis (mid-lumen) and the unit axis
  double radius = 0;
};

struct StrandTube {
  SurfaceMesh mesh;
  std::vector<Strand> strands;
  double radius = 0, length = 0;
};

/// The lumen wall of a closed tube (capsule of `radius` from z = 0 to `length`) crossed by k
/// cylindrical tissue strands of `strand_radius`, each a chord at `offset` from the axis so that
/// the axis itself stays in open lumen: genus k, one component.
inline StrandTube tube_with_strands(int k, double h, double radius = 15, double length = 200,
                                    double strand_radius = 2, double offset = 7) {
  StrandTube tube;
  tube.radius = radius;
  tube.length = length;
  for (int i = 0; i < k; ++i) {
    const double angle = 2.399963 * i;  // golden angle: directions spread evenly
    const Eigen::Vector3d dir(std::cos(angle), std::sin(angle), 0);
    const Eigen::Vector3d side(-dir.y(), dir.x(), 0);
    tube.strands.push_back(
        {offset * side + Eigen::Vector3d(0, 0, length * (i + 1) / (k + 1)), dir, strand_radius});
  }
  const Eigen::Vector3d a(0, 0, 0), b(0, 0, length);
  const auto lumen = [&](const Eigen::Vector3d& p) {
    double f = segment_distance(p, a, b) - radius;
    for (const Strand& s : tube.strands) {
      const Eigen::Vector3d q = p - s.center;
      f = std::max(f, s.radius - (q - q.dot(s.direction) * s.direction).norm());
    }
    return f;
  };
  const double m = radius + 2 * h;
  tube.mesh =
      mesh_implicit(lumen, Eigen::Vector3d(-m, -m, -m), Eigen::Vector3d(m, m, length + m), h);
  return tube;
}

/// Summed triangle area.
inline double surface_area(const SurfaceMesh& mesh) {
  double sum = 0;
  for (auto f : mesh.faces()) {
    std::vector<Eigen::Vector3d> p;
    for (auto v : mesh.fv_range(f)) p.push_back(to_eigen(mesh.point(v)));
    sum += 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
  }
  return sum;
}

/// Facts checked independently of the code under test: boundary halfedges, vertex fans that
/// are single cycles, connected components over edges, Euler characteristic.
struct Topology {
  size_t boundary_halfedges = 0, bad_fans = 0, components = 0;
  long euler = 0;
  [[nodiscard]] bool closed_manifold() const { return boundary_halfedges == 0 && bad_fans == 0; }
};

inline Topology topology_of(const SurfaceMesh& mesh) {
  Topology t;
  std::vector<int> faces_at(mesh.n_vertices(), 0);
  for (auto f : mesh.faces())
    for (auto v : mesh.fv_range(f)) ++faces_at[static_cast<size_t>(v.idx())];
  long used = 0, edges = 0, faces = 0;
  for (auto v : mesh.vertices()) {
    int fan = 0;
    for ([[maybe_unused]] auto f : mesh.vf_range(v)) ++fan;
    t.bad_fans += fan != faces_at[static_cast<size_t>(v.idx())];
    used += faces_at[static_cast<size_t>(v.idx())] > 0;
  }
  for (auto h : mesh.halfedges()) t.boundary_halfedges += mesh.is_boundary(h);
  for ([[maybe_unused]] auto e : mesh.edges()) ++edges;
  for ([[maybe_unused]] auto f : mesh.faces()) ++faces;
  t.euler = used - edges + faces;
  std::vector<char> seen(mesh.n_vertices(), 0);
  for (auto seed : mesh.vertices()) {
    if (seen[static_cast<size_t>(seed.idx())] || faces_at[static_cast<size_t>(seed.idx())] == 0)
      continue;
    ++t.components;
    std::vector<SurfaceMesh::VertexHandle> stack{seed};
    seen[static_cast<size_t>(seed.idx())] = 1;
    while (!stack.empty()) {
      const auto v = stack.back();
      stack.pop_back();
      for (auto w : mesh.vv_range(v))
        if (!seen[static_cast<size_t>(w.idx())]) {
          seen[static_cast<size_t>(w.idx())] = 1;
          stack.push_back(w);
        }
    }
  }
  return t;
}

/// Whether the segment pq crosses any triangle of the mesh (Möller–Trumbore).
inline bool segment_hits_mesh(const SurfaceMesh& mesh, const Eigen::Vector3d& p,
                              const Eigen::Vector3d& q) {
  const Eigen::Vector3d d = q - p;
  for (auto f : mesh.faces()) {
    std::vector<Eigen::Vector3d> v;
    for (auto u : mesh.fv_range(f)) v.push_back(to_eigen(mesh.point(u)));
    const Eigen::Vector3d e1 = v[1] - v[0], e2 = v[2] - v[0], s = d.cross(e2);
    const double det = e1.dot(s);
    if (std::abs(det) < 1e-14) continue;
    const Eigen::Vector3d t0 = p - v[0];
    const double a = t0.dot(s) / det;
    const Eigen::Vector3d qv = t0.cross(e1);
    const double b = d.dot(qv) / det, t = e2.dot(qv) / det;
    if (a >= 0 && b >= 0 && a + b <= 1 && t >= 0 && t <= 1) return true;
  }
  return false;
}

}  // namespace colonflat::testing
