#pragma once
// Volumes with a known wall (air below a Gaussian-blurred step to soft tissue, on oblique,
// anisotropic grids, with the lumen labels of each gas region) and helpers to measure meshes.
#include <Eigen/Geometry>
#include <cmath>
#include <functional>

#include "core/io/label_volume.hpp"
#include "core/io/volume.hpp"
#include "core/surface/surface_mesh.hpp"

namespace colonflat::testing {

constexpr double kAirHu = -1000.0, kTissueHu = 40.0, kBlurMm = 0.8;

/// HU at signed distance `d` (mm, negative inside the gas) from a wall blurred by kBlurMm.
inline double wall_profile(double d) {
  return kAirHu + (kTissueHu - kAirHu) * 0.5 * std::erfc(-d / (std::sqrt(2.0) * kBlurMm));
}

/// The signed distance from the wall at which wall_profile crosses `iso` (bisection).
inline double iso_offset(double iso) {
  double lo = -5, hi = 5;
  for (int i = 0; i < 100; ++i) (wall_profile(0.5 * (lo + hi)) < iso ? lo : hi) = 0.5 * (lo + hi);
  return 0.5 * (lo + hi);
}

/// A grid covering `extent_mm` around `center`, rotated obliquely, mirrored (a left-handed
/// index frame) if asked.
inline VolumeGeometry oblique_grid(const Eigen::Vector3d& center, const Eigen::Vector3d& extent_mm,
                                   const Eigen::Vector3d& spacing, bool mirror = false) {
  VolumeGeometry g;
  g.spacing = spacing;
  g.direction = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, -2, 3).normalized()).toRotationMatrix();
  if (mirror) g.direction.col(1) *= -1.0;
  for (int a = 0; a < 3; ++a) g.dims[a] = int64_t(std::ceil(extent_mm[a] / spacing[a])) + 1;
  const Eigen::Vector3d half =
      0.5 * Eigen::Vector3d(double(g.dims[0] - 1), double(g.dims[1] - 1), double(g.dims[2] - 1));
  g.origin = center - g.direction * spacing.cwiseProduct(half);
  return g;
}

struct AnalyticCase {
  Volume ct;
  LabelVolume lumen;
};

/// `distance(lps)`: signed distance to the wall (negative in gas); `label(lps)`: the lumen
/// segment a gas point belongs to (0: none). Voxels below −800 HU get their label.
inline AnalyticCase make_case(const VolumeGeometry& g,
                              const std::function<double(const Eigen::Vector3d&)>& distance,
                              const std::function<uint8_t(const Eigen::Vector3d&)>& label) {
  AnalyticCase c{Volume(g, int16_t{0}), LabelVolume(g)};
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i) {
        const Eigen::Vector3d p = g.index_to_lps(Eigen::Vector3d(double(i), double(j), double(k)));
        const double hu = wall_profile(distance(p));
        c.ct.at(i, j, k) = clamp_to_int16(hu);
        c.lumen.at(i, j, k) = hu < -800 ? label(p) : 0;
      }
  return c;
}

constexpr double kSphereRadius = 20.0;
inline const Eigen::Vector3d kSphereCenter(12.0, -30.0, 140.0);
inline const Eigen::Vector3d kCtSpacing(0.9, 0.8, 1.1);

inline AnalyticCase sphere_case(bool mirror = false) {
  const Eigen::Vector3d c = kSphereCenter;
  return make_case(
      oblique_grid(c, Eigen::Vector3d::Constant(2 * kSphereRadius + 12), kCtSpacing, mirror),
      [c](const Eigen::Vector3d& p) { return (p - c).norm() - kSphereRadius; },
      [](const Eigen::Vector3d&) { return uint8_t{1}; });
}

/// Signed distance to a torus about `axis` through `center`: ring radius R, tube radius r.
inline double torus_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& center,
                             const Eigen::Vector3d& axis, double R, double r) {
  const Eigen::Vector3d q = p - center;
  const double h = q.dot(axis);
  return std::hypot((q - h * axis).norm() - R, h) - r;
}

inline Eigen::Vector3d position(const SurfaceMesh& mesh, SurfaceMesh::VertexHandle v) {
  const auto& p = mesh.point(v);
  return {p[0], p[1], p[2]};
}

inline Eigen::Vector3d centroid(const SurfaceMesh& mesh, SurfaceMesh::FaceHandle f) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (auto v : mesh.fv_range(f)) c += position(mesh, v) / 3.0;
  return c;
}

/// (p1 − p0) × (p2 − p0) of a face.
inline Eigen::Vector3d face_normal(const SurfaceMesh& mesh, SurfaceMesh::FaceHandle f) {
  Eigen::Vector3d p[3];
  int i = 0;
  for (auto v : mesh.fv_range(f)) p[i++] = position(mesh, v);
  return (p[1] - p[0]).cross(p[2] - p[0]);
}

/// Enclosed volume by the divergence theorem: negative when the normals point inwards.
inline double signed_volume(const SurfaceMesh& mesh) {
  double v = 0;
  for (auto f : mesh.faces()) {
    Eigen::Vector3d p[3];
    int i = 0;
    for (auto h : mesh.fv_range(f)) p[i++] = position(mesh, h);
    v += p[0].dot(p[1].cross(p[2])) / 6.0;
  }
  return v;
}

}  // namespace colonflat::testing
