#pragma once
// Step 1 of registering two series: the map along the colon. The colon stretches and shortens
// between positions (the sigmoid and the transverse by 10–20 %), but its order along the path
// never changes, so the map is monotone:
//   - landmarks: where the anatomical regions meet (ColonAnatomy), matched by name, give a
//     piecewise-linear first map; their mismatch after step 1 is the "landmarks" residual;
//   - dynamic time warping of the rows' fold signature (the magnitude of the relief's first
//     circular harmonics: invariant to the wall's rotation) within a band around the landmark
//     map, with local slopes between 1/2 and 2, the path smoothed; the "along" residual is the
//     RMS distance between the warped path and its smoothed map (mm).
#include <nlohmann/json.hpp>
#include <vector>

#include "core/exam/wall_chart.hpp"
#include "core/study/colon_anatomy.hpp"

namespace colonflat::exam {

/// A monotone map between two colon mm coordinates, piecewise linear through (from[k], to[k]).
class ArcMap {
 public:
  ArcMap() = default;
  /// Knots strictly increasing in `from`, non-decreasing in `to`, ≥ 2 of them, finite;
  /// InvalidInputError otherwise.
  ArcMap(std::vector<double> from, std::vector<double> to);
  [[nodiscard]] double operator()(double from_mm) const;  ///< linear beyond the ends
  [[nodiscard]] double inverse(double to_mm) const;
  [[nodiscard]] const std::vector<double>& from() const { return from_; }
  [[nodiscard]] const std::vector<double>& to() const { return to_; }
  [[nodiscard]] nlohmann::json to_json() const;  ///< {from: [...], to: [...]}
  static ArcMap from_json(const nlohmann::json& json);

 private:
  std::vector<double> from_, to_;
};

struct AlongOptions {
  double band_mm = 60;      ///< how far DTW may leave the landmark map
  double smooth_mm = 30;    ///< the window that smooths the warped path
  int harmonics = 6;        ///< circular harmonics of a row's relief in its signature
  double signature_mm = 6;  ///< rows averaged into one signature (folds are a few mm thick)
  /// The cost per row of lying a band's width off the landmark map (an average mismatch costs
  /// 1): keeps DTW from trading the landmarks for a run of look-alike folds (the haustra repeat
  /// every few folds). Measured on the phantom pairs of seeds 1–3 (p90 17.8 mm at 0.25, 7.0 mm
  /// at 6).
  double pull = 6;
  /// The same where the anatomy gave no landmarks: the map between the colon's ends alone is
  /// only a guess to stay near.
  double pull_ends_only = 0.25;
};

struct AlongResult {
  ArcMap map;                       ///< A's colon mm → B's
  double landmark_residual_mm = 0;  ///< RMS of (landmark in B − map(landmark in A))
  double along_residual_mm = 0;     ///< RMS of the raw DTW path about `map`
  int landmarks = 0;                ///< matched, the colon's ends included
};

/// The landmark map alone: the colon's ends and every region boundary and flexure middle found
/// in both anatomies (none when either is undecided), piecewise linear between them.
ArcMap landmark_map(const ColonAnatomy& a, double length_a_mm, const ColonAnatomy& b,
                    double length_b_mm);

/// The full step. Throws InvalidInputError if either chart has no covered row.
AlongResult align_along_colon(const WallChart& a, const ColonAnatomy& anatomy_a, const WallChart& b,
                              const ColonAnatomy& anatomy_b, const AlongOptions& options = {});

}  // namespace colonflat::exam
