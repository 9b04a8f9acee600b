#pragma once
// One series' colon wall on a regular chart: rows along the whole colon (colon mm, the
// ColonLayout's coordinate: anal end 0, collapsed gaps counted) and columns around it (the angle
// θ = 2π u / W of each segment's flattened rectangle). It is each flattened rectangle resampled,
// its v re-parametrised to colon mm, so that two series of one exam share a coordinate system up
// to a monotone map along the colon, a rotation around it and a small warp — what
// SeriesRegistration estimates. Per cell it holds the wall's point (LPS mm), the rectangle's
// point it came from and the wall's *relief*: its distance from the centerline relative to the
// row's median, negative on folds, the pattern the series are matched by.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "core/study/colon_layout.hpp"
#include "core/study/study_scene.hpp"

namespace colonflat::exam {

/// One flattened segment's place on the chart.
struct ChartSegment {
  int id = 0;
  double width_mm = 0, height_mm = 0;  ///< its rectangle: u ∈ [0, W], v ∈ [0, H]
  double start_mm = 0, end_mm = 0;     ///< colon mm of v = 0 and v = H
  /// v at colon mm start_mm + k · step_mm, k = 0 … (non-decreasing; from the flat mesh's
  /// vertices' camera arclengths, made monotone), step_mm the chart's row spacing.
  std::vector<double> v_at;
  double step_mm = 1;
  /// The v shown at colon mm `colon_mm` (clamped to the segment).
  [[nodiscard]] double v_at_colon(double colon_mm) const;
  /// Its inverse: the colon mm of v (clamped to [0, H]).
  [[nodiscard]] double colon_at_v(double v_mm) const;
};

struct WallChartOptions {
  double row_mm = 1;  ///< row spacing along the colon
  int columns = 128;  ///< around the colon (360°/128 ≈ 2.8°, ≈ 1.2 mm at a 25 mm radius)
};

/// A chart position: θ in radians (any value; 2π-periodic) and colon mm.
struct ChartPoint {
  double theta = 0, colon_mm = 0;
};

class WallChart {
 public:
  WallChart() = default;
  [[nodiscard]] int rows() const { return rows_; }
  [[nodiscard]] int columns() const { return columns_; }
  [[nodiscard]] double row_mm() const { return row_mm_; }
  [[nodiscard]] double length_mm() const { return length_mm_; }
  [[nodiscard]] const std::vector<ChartSegment>& segments() const { return segments_; }
  /// rows × columns, row-major; NaN where no flattened wall lies (collapsed gaps).
  [[nodiscard]] const std::vector<float>& relief() const { return relief_; }
  [[nodiscard]] float relief(int row, int column) const;
  /// The row's median distance of the wall from the centerline (mm): the lumen's radius
  /// there; NaN in gaps.
  [[nodiscard]] const std::vector<float>& radius() const { return radius_; }
  /// True where the cell holds relief to match by: wall, in a row the flattened image covers
  /// (at least ¾ of it). A segment's ragged end rows are not covered but their wall still
  /// answers position_lps, inward_lps and frame_lps.
  [[nodiscard]] bool covered(int row, int column) const;

  /// The segment whose flattened image shows colon mm `colon_mm`; nullptr in a gap.
  [[nodiscard]] const ChartSegment* segment_at(double colon_mm) const;
  /// The chart point of (u, v) on flattened segment `id`. InvalidInputError if the study has
  /// no flattened segment `id` or (u, v) is not finite.
  [[nodiscard]] ChartPoint chart_point(int id, double u_mm, double v_mm) const;
  /// The wall at a chart point (bilinear between the four cells around it, periodic in θ);
  /// nullopt where one of them holds no wall.
  [[nodiscard]] std::optional<Eigen::Vector3d> position_lps(const ChartPoint& p) const;
  /// The unit direction from the wall at p towards the centerline (into the lumen); nullopt as
  /// position_lps.
  [[nodiscard]] std::optional<Eigen::Vector3d> inward_lps(const ChartPoint& p) const;
  /// The tube's frame at p (orthonormal, right-handed columns: along the centerline, around
  /// it, and into the lumen: from the wall towards the centerline, square to it): what carries
  /// an offset from the wall (a polyp's head above its foot) from one series to the other. The
  /// tube's and not the wall surface's own normal: at a polyp's foot or on a fold the surface
  /// turns within a millimetre, the tube does not. nullopt where p holds no wall or the
  /// centerline there has no direction.
  [[nodiscard]] std::optional<Eigen::Matrix3d> frame_lps(const ChartPoint& p) const;

 private:
  friend WallChart wall_chart(const StudyWall&, const WallChartOptions&);
  friend WallChart wall_chart_from_relief(std::vector<float>, int, int, double);
  // The row coordinate (fractional) of colon mm `colon_mm`, held within its segment's rows
  // with wall.
  [[nodiscard]] double row_with_wall(double colon_mm) const;
  [[nodiscard]] std::optional<Eigen::Vector3d> bilinear(const std::vector<Eigen::Vector3f>& field,
                                                        const ChartPoint& p) const;
  int rows_ = 0, columns_ = 0;
  double row_mm_ = 1, length_mm_ = 0;
  std::vector<ChartSegment> segments_;
  std::vector<std::pair<int, int>> wall_rows_;  // each segment's first and last row with wall
  std::vector<float> relief_, radius_;
  std::vector<Eigen::Vector3f> position_, axis_;  // the wall point, its centerline point
};

/// The chart of a study's wall. Each flattened segment's triangles are rasterised in (θ, colon
/// mm); a vertex's colon mm is its segment's start plus the arclength its v has along that
/// segment (the vertices' camera arclengths binned by v, their medians made non-decreasing).
/// Throws InvalidInputError if the options are not positive, a segment's flat mesh is empty or
/// its layout has no span for it.
WallChart wall_chart(const StudyWall& wall, const WallChartOptions& options = {});

/// A chart of relief alone (rows × columns, row-major, NaN for no wall), one segment (id 1)
/// covering it: what the registration's stages are tested on. InvalidInputError if the sizes
/// disagree or are not positive.
WallChart wall_chart_from_relief(std::vector<float> relief, int rows, int columns, double row_mm);

/// The chart point of (u, v) on flattened segment `id` of `segments` (clamped to its
/// rectangle). InvalidInputError if there is no segment `id` or (u, v) is not finite.
ChartPoint chart_point_of(const std::vector<ChartSegment>& segments, int id, double u_mm,
                          double v_mm);

/// {id, width_mm, height_mm, start_mm, end_mm, step_mm, v_at}, and back (InvalidInputError
/// naming what is malformed).
nlohmann::json to_json(const ChartSegment& segment);
ChartSegment chart_segment_from_json(const nlohmann::json& json);

/// θ wrapped into [0, 2π).
double wrap_angle(double theta);

}  // namespace colonflat::exam
