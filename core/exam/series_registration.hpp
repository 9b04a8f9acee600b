#pragma once
// Registration of two series of one CT colonography exam (supine and prone, or a decubitus
// scan): a dense map from each series' flattened images to the other's, with the radius within
// which the true corresponding wall point lies. Three steps, on each series' WallChart:
//   1. along the colon (along_colon.hpp): anatomical landmarks, then dynamic time warping of the
//      rows' rotation-invariant fold signature, a monotone map of colon mm;
//   2. around the colon (around_colon.hpp): the rotation of the wall about the centerline, from
//      the circular correlation of the relief (the folds' sectors) in windows along the colon;
//   3. a smooth 2D warp (wall_warp.hpp): block matching of the relief on a grid of nodes,
//      outliers replaced by their neighbours, interpolated between nodes.
// Each step reports its residual. Coordinates: a series point is (segment id, u, v) of its
// flattened rectangle (mm), as the viewer and the API give it.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/common/progress.hpp"
#include "core/exam/along_colon.hpp"
#include "core/exam/around_colon.hpp"
#include "core/exam/wall_chart.hpp"
#include "core/exam/wall_warp.hpp"
#include "core/study/study_scene.hpp"

namespace colonflat::exam {

/// A point of a series' flattened images.
struct SeriesPoint {
  int segment = 0;
  double u_mm = 0, v_mm = 0;
};

/// Where a point of one series lies in the other.
struct CorrespondingPoint {
  double colon_mm = 0;  ///< along the other series' colon (anal end 0)
  /// On the other series' flattened images; nullopt where that wall lies in a stretch the other
  /// series did not flatten (a collapsed gap): colon_mm still says where.
  std::optional<SeriesPoint> point;
  /// The radius (mm, on the wall) within which the true point lies: the steps' residuals and
  /// the local disagreement of the warp's nodes; larger where the wall has no folds to match
  /// and within a radius of the colon's ends, where the wall closes into its caps.
  double uncertainty_mm = 0;
};

/// One step's account: its name ("landmarks", "along", "around", "warp"), its residual (mm;
/// what each measures is in the step's header) and its time.
struct RegistrationStep {
  std::string name;
  double residual_mm = 0;
  double seconds = 0;
};

/// The map between series A and B, both ways.
class SeriesRegistration {
 public:
  /// A's point in B. Throws InvalidInputError if A has no flattened segment `p.segment` or (u, v)
  /// is not finite (values outside the rectangle are clamped to it).
  [[nodiscard]] CorrespondingPoint a_to_b(const SeriesPoint& p) const;
  /// B's point in A (the inverse of a_to_b, by fixed-point iteration); throws as a_to_b.
  [[nodiscard]] CorrespondingPoint b_to_a(const SeriesPoint& p) const;
  /// The chart-level map (what a_to_b composes with the charts' segment tables).
  [[nodiscard]] ChartPoint map_a_to_b(const ChartPoint& a) const;
  [[nodiscard]] ChartPoint map_b_to_a(const ChartPoint& b) const;
  /// The uncertainty radius at chart point `a` of A (mm): twice the warp's node σ, the chart's
  /// resolution and, within a colon radius of either end, up to half that radius (the caps).
  [[nodiscard]] double uncertainty_at_a(const ChartPoint& a) const;
  [[nodiscard]] const std::vector<RegistrationStep>& steps() const { return steps_; }

  /// {format: "colonflat-registration/1", steps, segments_a, segments_b, along, around, warp}:
  /// everything a_to_b and b_to_a need, without the charts.
  [[nodiscard]] nlohmann::json to_json() const;
  /// Reads to_json's document; InvalidInputError naming what is malformed.
  static SeriesRegistration from_json(const nlohmann::json& json);

 private:
  friend SeriesRegistration register_series(const WallChart&, const ColonAnatomy&, const WallChart&,
                                            const ColonAnatomy&, const ProgressFn&);
  friend SeriesRegistration register_series(const std::filesystem::path&,
                                            const std::filesystem::path&, const ProgressFn&);
  [[nodiscard]] CorrespondingPoint corresponding(const ChartPoint& to, double uncertainty,
                                                 const std::vector<ChartSegment>& in) const;
  std::vector<ChartSegment> segments_a_, segments_b_;
  ArcMap along_;
  RotationProfile around_;
  WallWarp warp_;
  std::vector<RegistrationStep> steps_;
  double radius_mm_ = 25;  ///< the colon's median radius: turns angles into mm on the wall
};

/// Registers chart B to chart A (each with its series' anatomy; an undecided anatomy gives no
/// landmarks but the ends). Progress: stage "register", fraction over the steps. Throws
/// InvalidInputError if a chart is empty or the two share no wall to match.
SeriesRegistration register_series(const WallChart& a, const ColonAnatomy& anatomy_a,
                                   const WallChart& b, const ColonAnatomy& anatomy_b,
                                   const ProgressFn& progress = {});

/// The one-off call: reads both study directories (read_study_wall), charts them and registers.
/// Throws what read_study_wall and register_series throw.
SeriesRegistration register_series(const std::filesystem::path& study_a,
                                   const std::filesystem::path& study_b,
                                   const ProgressFn& progress = {});

}  // namespace colonflat::exam
