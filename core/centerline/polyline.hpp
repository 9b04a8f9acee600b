#pragma once
// Private to core/centerline: arc length along a polyline.
#include <Eigen/Core>
#include <vector>

namespace colonflat::centerline_detail {

/// Cumulative distance between consecutive points, starting at 0.
inline std::vector<double> chord_lengths(const std::vector<Eigen::Vector3d>& points) {
  std::vector<double> s(points.size(), 0.0);
  for (size_t i = 1; i < points.size(); ++i) s[i] = s[i - 1] + (points[i] - points[i - 1]).norm();
  return s;
}

}  // namespace colonflat::centerline_detail
