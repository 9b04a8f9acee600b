#pragma once
// Numbers and points as the segmentation's messages print them. Private to core/segmentation.
#include <Eigen/Core>
#include <cstdio>
#include <string>

namespace colonflat::segmentation {

inline std::string format_mm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

inline std::string format_lps(const Eigen::Vector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f, %.1f)", p.x(), p.y(), p.z());
  return buf;
}

}  // namespace colonflat::segmentation
