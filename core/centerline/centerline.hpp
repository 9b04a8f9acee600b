#pragma once
// The colon's central path: per lumen segment, a smooth curve from the rectum end to the cecum
// end following the maximum distance from the wall, sampled uniformly with the local radius.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "core/common/progress.hpp"
#include "core/io/label_volume.hpp"

namespace colonflat {

class Centerline {
 public:
  Centerline() = default;
  /// Takes uniformly spaced samples (LPS mm) with the lumen radius at each; arc length starts at 0.
  Centerline(std::vector<Eigen::Vector3d> points_lps, std::vector<double> radius_mm);

  [[nodiscard]] const std::vector<Eigen::Vector3d>& points() const { return points_; }
  [[nodiscard]] const std::vector<double>& radii() const { return radius_; }
  [[nodiscard]] const std::vector<double>& arclengths() const { return arclength_; }
  [[nodiscard]] double length_mm() const { return arclength_.empty() ? 0.0 : arclength_.back(); }
  [[nodiscard]] size_t size() const { return points_.size(); }
  /// Linear interpolation at arc length s (clamped to [0, length]).
  [[nodiscard]] Eigen::Vector3d point_at(double s) const;
  [[nodiscard]] Eigen::Vector3d tangent_at(double s) const;
  [[nodiscard]] double radius_at(double s) const;
  /// Arc length of the sample nearest to `p` and its distance.
  [[nodiscard]] std::pair<double, double> nearest(const Eigen::Vector3d& p) const;

  [[nodiscard]] nlohmann::json to_json() const;  ///< {points_lps, radius_mm, arclength_mm, length_mm}
  static Centerline from_json(const nlohmann::json& json);

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> radius_;
  std::vector<double> arclength_;
};

struct CenterlineOptions {
  double sample_spacing_mm = 1.0;
  /// Overrides the automatic orientation: the end nearer to this point is the rectum end.
  std::optional<Eigen::Vector3d> rectum_hint_lps;
};

/// One centerline per segment id in `segment_ids`, returned in rectum → cecum order (the first
/// segment holds the rectum; each next one starts nearest to where the previous one ended), each
/// oriented from its rectum-side end to its cecum-side end. The rectum end of the colon is its
/// inferior end near the midline. Throws InvalidInputError if a segment is empty.
std::vector<Centerline> extract_centerlines(const LabelVolume& lumen, const std::vector<int>& segment_ids,
                                            const CenterlineOptions& options = {},
                                            const ProgressFn& progress = {});

}  // namespace colonflat
