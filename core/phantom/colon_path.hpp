#pragma once
// The phantom colon's central path: a smooth C2 curve through anatomical control
// points, sampled uniformly in arc length with a rotation-minimising frame.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

namespace colonflat::phantom {

/// A control point of the path in phantom-local mm (x left, y posterior, z superior) with the
/// lumen radius there and, optionally, the name of the landmark it marks.
struct PathControlPoint {
  Eigen::Vector3d position;
  double radius_mm;
  std::string landmark;
};

/// One arc-length sample of the path.
struct PathSample {
  double s;                                           ///< arc length from the rectum end, mm
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    ///< phantom-local mm
  Eigen::Vector3d tangent = Eigen::Vector3d::Zero();  ///< unit, towards the cecum
  Eigen::Vector3d normal =
      Eigen::Vector3d::Zero();  ///< unit, rotation-minimising (parallel transported)
  Eigen::Vector3d binormal = Eigen::Vector3d::Zero();  ///< tangent × normal
  double radius_mm = 0;                                ///< nominal lumen radius (without folds)
};

class ColonPath {
 public:
  /// Builds a clamped uniform cubic B-spline on `controls` (≥ 4) and samples it every
  /// `step_mm` of arc length. Radii follow the same spline.
  ColonPath(const std::vector<PathControlPoint>& controls, double step_mm);

  [[nodiscard]] double length() const { return length_; }
  [[nodiscard]] double step() const { return step_; }
  [[nodiscard]] const std::vector<PathSample>& samples() const { return samples_; }
  /// Sample interpolated at arc length s (clamped to [0, length]); frame re-orthonormalised.
  [[nodiscard]] PathSample at(double s) const;
  /// Arc length of the path point nearest to each named control point.
  [[nodiscard]] double landmark(const std::string& name) const;
  /// Arc length of the path point nearest to every control point, in their order.
  [[nodiscard]] const std::vector<double>& control_arclengths() const { return control_s_; }
  /// Replaces the frame: each sample's normal becomes `normal(sample)` made orthogonal to its
  /// tangent (it must not be parallel to it), the binormal tangent × normal. For a path whose
  /// angle around it must mean the same wall as on another path (the phantom's second scan).
  void reframe(const std::function<Eigen::Vector3d(const PathSample&)>& normal);
  /// Smallest radius of curvature along the path (mm); the tube must stay thinner than it.
  [[nodiscard]] double min_curvature_radius() const;

 private:
  std::vector<PathSample> samples_;
  std::vector<std::pair<std::string, double>> landmarks_;
  std::vector<double> control_s_;
  double length_ = 0.0;
  double step_ = 1.0;
};

/// One anatomical region of the path: its arc-length interval and what bounds it.
struct PathRegion {
  std::string name;  ///< as colon_anatomy names them: rectum, sigmoid, …, cecum
  double start_mm = 0, end_mm = 0;
  std::string from, to;  ///< what bounds it at each end (a landmark or a stated rule)
};

/// The true anatomical regions of `path` (built on anatomical_colon_controls()), anal end first,
/// contiguous over [0, length]:
///   rectum      anal end → landmark rectosigmoid
///   sigmoid     rectosigmoid → sigmoid_descending
///   descending  sigmoid_descending → the splenic flexure's start
///   splenic_flexure, hepatic_flexure: the landmarks name one control point of each bend, not
///               its extent; the flexure is the unbroken stretch around the path's highest point
///               between landmarks descending and transverse (transverse and ascending) that
///               lies within 10 % of the path's height span below that point
///   transverse  between the flexures
///   ascending   the hepatic flexure's end → the cecum
///   cecum       the last 5 % of the length (the phantom has no ileocecal valve to bound it)
/// Throws InvalidInputError if a landmark is missing or the regions do not follow each other.
std::vector<PathRegion> anatomical_regions(const ColonPath& path);

/// The anatomical path of the phantom colon (rectum → sigmoid → descending → splenic flexure →
/// transverse → hepatic flexure → ascending → cecum) in phantom-local mm.
std::vector<PathControlPoint> anatomical_colon_controls();

}  // namespace colonflat::phantom
