#pragma once
// Private to core/centerline: turns the staircase voxel path into a smooth curve sampled
// uniformly by arc length, kept inside the lumen.
#include <Eigen/Core>
#include <functional>
#include <vector>

namespace colonflat::centerline_detail {

/// A clamped cubic B-spline in LPS mm on an arbitrary knot vector (end knots repeated 4 times).
class CubicBSpline {
 public:
  CubicBSpline(std::vector<double> knots, std::vector<Eigen::Vector3d> control);
  [[nodiscard]] Eigen::Vector3d operator()(double u) const;
  [[nodiscard]] const std::vector<double>& knots() const { return knots_; }

  /// Index s of the knot span [knots[s], knots[s+1]) holding u (the last span holds the end).
  [[nodiscard]] static size_t span(const std::vector<double>& knots, double u);
  /// The four non-zero basis functions on span s at u (The NURBS Book, A2.2).
  static void basis(const std::vector<double>& knots, size_t s, double u, double n[4]);

 private:
  std::vector<double> knots_;
  std::vector<Eigen::Vector3d> control_;
};

/// Least-squares cubic B-spline fit of `points` at parameters `u` (increasing) on `knots`, with a
/// faint second-difference penalty on the control points so that spans without data stay tame.
CubicBSpline fit_bspline(const std::vector<double>& knots, const std::vector<double>& u,
                         const std::vector<Eigen::Vector3d>& points);

struct SmoothingOptions {
  double knot_spacing_mm = 12.0;  ///< between interior knots before any local refinement
  double sample_spacing_mm = 1.0;
  /// A sample is "leaving the lumen" where its DFB falls below this fraction of the voxel path's
  /// DFB at the same parameter; the knots there are then refined.
  double min_clearance_fraction = 0.25;
  int max_refinements = 8;
};

/// Samples of the smoothed path, uniformly spaced by arc length (spacing length / round(length /
/// sample_spacing), the first and last on the path's ends).
/// `points` is the voxel path (LPS mm), `point_dfb` the DFB at each of its points and `dfb`
/// samples the DFB anywhere.
std::vector<Eigen::Vector3d> smooth_path(const std::vector<Eigen::Vector3d>& points,
                                         const std::vector<double>& point_dfb,
                                         const std::function<double(const Eigen::Vector3d&)>& dfb,
                                         const SmoothingOptions& options);

}  // namespace colonflat::centerline_detail
