#pragma once
// The colon's central path: per lumen segment, a smooth curve from the rectum end to the cecum
// end following the maximum distance from the wall, sampled uniformly with the local radius.
//
// Per segment (voxels whose label is the segment id, on the segment's bounding box):
//  1. DFB, the distance from the boundary, by exact Euclidean distance transforms
//     (Felzenszwalb–Huttenlocher, anisotropic spacing): to the nearest voxel centre outside the
//     segment ("open"), and the same for the segment closed by a 5 mm ball ("closed"): the tube
//     with everything thinner than 10 mm that juts into it (strands, haustral folds, polyps up
//     to ~1 cm) filled in, whose axis is the centerline.
//  2. Ends: double sweep of geodesic distance over the 26-neighbourhood of the segment's
//     largest connected piece (farthest voxel from an arbitrary one, then farthest from that).
//  3. Voxel path: Dijkstra between the ends over the segment's own voxels, a step costing
//     length · (DFBmax / DFB)² with the closed DFB (searched on the lumen's core first).
//  4. End bulbs: the ends lie on the wall; the stretch of path that climbs the DFB from there is
//     cut, so the curve ends at the centre of the end's largest inscribed ball: the centre of a
//     closed (hemispherical) end cap, as the rectum's and the cecum's, or the axis one radius
//     in from a flat end.
//  5. Least-squares cubic B-spline, knots every ~12 mm, resampled uniformly by arc length.
//     Where a sample falls outside the segment or closer to its wall than a quarter of the
//     voxel path's open DFB there, the knots around it are split and the fit repeated (up to 8
//     times): the curve stays inside the segment, going round a strand or a polyp, not through.
//  6. Radius at each sample: the closed DFB there (trilinear): the local radius of the lumen,
//     not dented by folds, strands and polyps.
// Limitation: the closing also bridges two loops of one segment whose walls are thinner than
// 10 mm together; the path cannot cross there, but its centring and radius suffer locally.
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
  /// Takes uniformly spaced samples (LPS mm) with the lumen radius at each; arc length starts at 0
  /// and is the cumulative distance between samples. Throws InvalidInputError if the sizes differ,
  /// or a point is not finite or a radius negative.
  Centerline(std::vector<Eigen::Vector3d> points_lps, std::vector<double> radius_mm);

  [[nodiscard]] const std::vector<Eigen::Vector3d>& points() const { return points_; }
  [[nodiscard]] const std::vector<double>& radii() const { return radius_; }
  [[nodiscard]] const std::vector<double>& arclengths() const { return arclength_; }
  [[nodiscard]] double length_mm() const { return arclength_.empty() ? 0.0 : arclength_.back(); }
  [[nodiscard]] size_t size() const { return points_.size(); }
  /// Linear interpolation at arc length s (clamped to [0, length]). These four throw
  /// InvalidInputError on an empty centerline.
  [[nodiscard]] Eigen::Vector3d point_at(double s) const;
  /// Unit tangent towards increasing s: a central difference over one sample spacing either side.
  [[nodiscard]] Eigen::Vector3d tangent_at(double s) const;
  [[nodiscard]] double radius_at(double s) const;
  /// Arc length of the sample nearest to `p` and its distance.
  [[nodiscard]] std::pair<double, double> nearest(const Eigen::Vector3d& p) const;

  /// {points_lps: [[x, y, z], ...], radius_mm: [...], arclength_mm: [...], length_mm}
  [[nodiscard]] nlohmann::json to_json() const;
  /// Reads to_json()'s document (arclength_mm and length_mm are optional and derived from the
  /// points). Throws InvalidInputError if it is malformed or its arc lengths disagree.
  static Centerline from_json(const nlohmann::json& json);

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> radius_;
  std::vector<double> arclength_;
};

struct CenterlineOptions {
  /// Target spacing; the actual one is length / round(length / sample_spacing_mm), so that the
  /// samples are exactly uniform and the last one lies on the curve's end.
  double sample_spacing_mm = 1.0;
  /// Overrides the automatic orientation: the end nearer to this point is the rectum end.
  std::optional<Eigen::Vector3d> rectum_hint_lps;
};

/// One centerline per segment id in `segment_ids`, returned in rectum → cecum order (the first
/// segment holds the rectum; each next one starts nearest to where the previous one ended), each
/// oriented from its rectum-side end to its cecum-side end. The rectum end of the colon is its
/// inferior end near the midline: of all segments' ends, the one with the lowest rectum score
///     score(end) = z_LPS + 0.5 · |x_LPS − x_midline|   (mm; LPS: +x left, +z superior)
/// where x_midline is the LPS x of the volume's centre (the patient lies centred in the field of
/// view); options.rectum_hint_lps replaces the score by the distance to the hint. The next segment
/// is the one with an end nearest to the previous segment's last sample, oriented from that end.
/// A segment in several 26-connected pieces yields the centerline of its largest piece.
/// Throws InvalidInputError if the labels do not match the geometry, an id is not in 1..255, is
/// repeated or has no voxel, a segment is too small for a path (fewer than 3 voxels along it),
/// or the options are not finite and positive.
std::vector<Centerline> extract_centerlines(const LabelVolume& lumen,
                                            const std::vector<int>& segment_ids,
                                            const CenterlineOptions& options = {},
                                            const ProgressFn& progress = {});

}  // namespace colonflat
