#pragma once
// Step 2 of registering two series: the rotation of the wall about the centerline. Each
// series' flattened image starts its circumference at its own cut, and the mobile parts roll
// between positions, so B's angle is A's plus an offset φ that varies slowly along the colon.
// In windows along A's colon, the circular cross-correlation of A's relief with B's (B's rows
// taken through the along map) peaks at φ; the path through the windows' correlations that
// gains most with least change (dynamic programming) picks each window's peak, windows whose
// peak is weak give way to their neighbours, and the profile is smoothed. The "around"
// residual is the RMS, in mm on the wall, of the accepted windows' peaks about the profile.
#include <nlohmann/json.hpp>
#include <vector>

#include "core/exam/along_colon.hpp"
#include "core/exam/wall_chart.hpp"

namespace colonflat::exam {

/// φ(c): the angle (radians, unwrapped) to add to A's θ at A's colon mm c to get B's;
/// piecewise linear through its knots, constant beyond them.
class RotationProfile {
 public:
  RotationProfile() = default;
  /// Knots strictly increasing in colon mm, finite, ≥ 1; InvalidInputError otherwise.
  RotationProfile(std::vector<double> colon_mm, std::vector<double> phi);
  [[nodiscard]] double operator()(double colon_mm) const;
  [[nodiscard]] const std::vector<double>& colon_mm() const { return colon_mm_; }
  [[nodiscard]] const std::vector<double>& phi() const { return phi_; }
  [[nodiscard]] nlohmann::json to_json() const;  ///< {colon_mm: [...], phi_rad: [...]}
  static RotationProfile from_json(const nlohmann::json& json);

 private:
  std::vector<double> colon_mm_, phi_;
};

struct AroundOptions {
  double window_mm = 80;  ///< the rows each correlation sums over
  double step_mm = 20;    ///< between window centres
  double min_peak = 0.2;  ///< normalised correlation below this: no estimate there
  double smooth_mm = 60;  ///< the profile's smoothing window
  /// What a change of the rotation between neighbouring windows costs the path through the
  /// windows' correlations, in normalised correlation per radian²: 4 lets the roll of a mobile
  /// part (tens of degrees over 10 cm) through, and holds back a jump of 20° from one window to
  /// the next unless it gains half a perfect correlation.
  double stiffness = 4;
  /// A window counts only where the path's peak is at least this fraction of the window's
  /// best: elsewhere its strongest pattern lies at an angle its neighbours do not support.
  double path_peak_fraction = 0.8;
};

struct AroundResult {
  RotationProfile profile;
  double residual_mm = 0;  ///< RMS of the accepted windows about the profile, mm on the wall
  int windows = 0, accepted = 0;
};

/// The step. `radius_mm` turns angles into mm on the wall for the residual. Throws
/// InvalidInputError if the charts' columns differ.
AroundResult align_around_colon(const WallChart& a, const WallChart& b, const ArcMap& along,
                                double radius_mm, const AroundOptions& options = {});

}  // namespace colonflat::exam
