#pragma once
// Angles of 3D triangles, for the mesh repairs' shape tests.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace colonflat::conformal {

/// The angle between two vectors (atan2 of |u × v| and u · v: accurate near 0 and π).
inline double angle_between(const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

/// The smallest angle of triangle (a, b, c).
inline double min_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c) {
  return std::min(
      {angle_between(b - a, c - a), angle_between(c - b, a - b), angle_between(a - c, b - c)});
}

}  // namespace colonflat::conformal
