#pragma once
// Step 3 of registering two series: a smooth 2D warp on top of the along map and the rotation.
// On a grid of nodes over A's chart, a patch of A's relief is matched (normalised
// cross-correlation) against B's around where steps 1 and 2 put it; the best offset, parabolic
// between cells, is the node's correction. Nodes whose patch is flat or whose peak is weak, and
// nodes that disagree with their neighbours' median (a fold matched to the next fold), take the
// median of their neighbours; the field is then averaged over each node's 3 × 3 neighbourhood
// and interpolated bilinearly (periodic around the colon). A node's uncertainty is how far its
// own match lies from the field (a filled node: its neighbours' uncertainty, doubled); the
// "warp" residual is the RMS of that over the matched nodes, mm on the wall.
#include <nlohmann/json.hpp>
#include <vector>

#include "core/exam/along_colon.hpp"
#include "core/exam/around_colon.hpp"
#include "core/exam/wall_chart.hpp"

namespace colonflat::exam {

/// The correction field on a node grid: rows at colon mm k · row_step_mm of A, columns at
/// θ = 2π (j + 0.5) / columns.
class WallWarp {
 public:
  WallWarp() = default;
  /// rows × columns nodes of each field (row-major), finite; InvalidInputError otherwise.
  WallWarp(int rows, int columns, double row_step_mm, std::vector<double> d_theta,
           std::vector<double> d_colon_mm, std::vector<double> sigma_mm);
  /// The correction at A's chart point: (Δθ radians, Δ colon mm), bilinear; zero if empty.
  [[nodiscard]] ChartPoint correction(const ChartPoint& a) const;
  /// The node uncertainty there (mm on the wall), bilinear.
  [[nodiscard]] double sigma_mm(const ChartPoint& a) const;
  [[nodiscard]] int rows() const { return rows_; }
  [[nodiscard]] int columns() const { return columns_; }
  [[nodiscard]] nlohmann::json to_json() const;
  static WallWarp from_json(const nlohmann::json& json);

 private:
  [[nodiscard]] double bilinear(const std::vector<double>& field, const ChartPoint& a) const;
  int rows_ = 0, columns_ = 0;
  double row_step_mm_ = 1;
  std::vector<double> d_theta_, d_colon_, sigma_;
};

struct WarpOptions {
  double node_mm = 15;     ///< node spacing along the colon
  int node_columns = 8;    ///< nodes around the colon
  double patch_mm = 12;    ///< the patch's half height along the colon
  double patch_deg = 35;   ///< its half width around
  double search_mm = 8;    ///< the offsets tried, along
  double search_deg = 20;  ///< and around
  double min_ncc = 0.35;   ///< a weaker peak is no match
  double outlier_mm = 5;   ///< farther than this from the neighbours' median: an outlier
};

struct WarpResult {
  WallWarp warp;
  double residual_mm = 0;
  int nodes = 0, matched = 0;
};

/// The step. `radius_mm` turns angles into mm on the wall. Throws InvalidInputError if the
/// charts' columns differ.
WarpResult refine_warp(const WallChart& a, const WallChart& b, const ArcMap& along,
                       const RotationProfile& around, double radius_mm,
                       const WarpOptions& options = {});

}  // namespace colonflat::exam
