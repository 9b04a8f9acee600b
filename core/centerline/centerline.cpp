#include "core/centerline/centerline.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <string>

#include "core/centerline/polyline.hpp"
#include "core/centerline/segment_field.hpp"
#include "core/centerline/smooth_curve.hpp"
#include "core/centerline/voxel_path.hpp"
#include "core/common/errors.hpp"

namespace colonflat {
namespace {
using Eigen::Vector3d;
using namespace centerline_detail;

constexpr char kStage[] = "centerline";
constexpr double kKnotSpacingMm = 12.0;

// ---- Centerline helpers ----------------------------------------------------------------

// The segment [i, i+1] holding arc length s (clamped), and the fraction along it.
std::pair<size_t, double> locate(const std::vector<double>& arclength, double s) {
  if (arclength.size() < 2 || !(s > arclength.front())) return {0, 0.0};
  if (s >= arclength.back()) return {arclength.size() - 2, 1.0};
  const size_t hi =
      size_t(std::upper_bound(arclength.begin(), arclength.end(), s) - arclength.begin());
  const double len = arclength[hi] - arclength[hi - 1];
  return {hi - 1, len > 0 ? (s - arclength[hi - 1]) / len : 0.0};
}

void require_samples(const Centerline& line, const char* what) {
  if (line.size() == 0)
    throw InvalidInputError(std::string("centerline: ") + what + " of an empty centerline");
}

Vector3d json_point(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 3)
    throw InvalidInputError("centerline JSON: a point is not [x, y, z]");
  Vector3d p;
  for (int a = 0; a < 3; ++a) {
    if (!j[size_t(a)].is_number())
      throw InvalidInputError("centerline JSON: a coordinate is not a number");
    p[a] = j[size_t(a)].get<double>();
  }
  return p;
}

const nlohmann::json& json_array(const nlohmann::json& json, const char* key) {
  if (!json.is_object() || !json.contains(key) || !json[key].is_array())
    throw InvalidInputError(std::string("centerline JSON: '") + key +
                            "' is missing or not an array");
  return json[key];
}

// ---- extraction --------------------------------------------------------------------------

void validate_request(const LabelVolume& lumen, const std::vector<int>& ids,
                      const CenterlineOptions& options) {
  validate_geometry(lumen.geometry, "centerline: lumen label volume");
  if (lumen.labels.size() != lumen.geometry.voxel_count())
    throw InvalidInputError("centerline: the lumen label volume holds " +
                            std::to_string(lumen.labels.size()) + " labels for " +
                            std::to_string(lumen.geometry.voxel_count()) + " voxels");
  if (!(options.sample_spacing_mm > 0 && std::isfinite(options.sample_spacing_mm)))
    throw InvalidInputError("centerline: sample spacing must be a positive number of mm");
  if (options.rectum_hint_lps && !options.rectum_hint_lps->allFinite())
    throw InvalidInputError("centerline: the rectum hint is not a finite point");
  if (std::set<int>(ids.begin(), ids.end()).size() != ids.size())
    throw InvalidInputError("centerline: a segment id is listed twice");
}

// The voxel path between the segment's ends, less its end bulbs, with the open DFB at each point.
struct AxisPath {
  std::vector<Vector3d> points;
  std::vector<double> open_dfb;
};

AxisPath axis_voxel_path(const SegmentField& field, int id, double voxel_mm,
                         const std::function<void(double)>& progress) {
  const SegmentEnds ends = segment_ends(field);
  progress(0.6);
  const std::vector<int32_t> nodes = centered_voxel_path(field, ends, id);
  progress(0.8);
  AxisPath path;
  std::vector<double> closed;
  for (int32_t n : nodes) {
    path.points.push_back(field.lps(n));
    path.open_dfb.push_back(field.open_dfb(n));
    closed.push_back(field.closed_dfb(n));
  }
  // A pair, not a structured binding: lambdas capture those only from Clang 16 on.
  const auto kept =
      trim_end_bulbs(path.points, closed, std::max(5.0, 3 * voxel_mm), 0.5 * voxel_mm);
  const auto keep = [&](auto& v) {
    v = {v.begin() + long(kept.first), v.begin() + long(kept.second) + 1};
  };
  keep(path.points), keep(path.open_dfb);
  return path;
}

// One segment's centerline, oriented arbitrarily (ordering comes later).
Centerline segment_centerline(const LabelVolume& lumen, int id, const CenterlineOptions& options,
                              const std::function<void(double)>& progress) {
  const SegmentField field(lumen, id);
  progress(0.3);
  const AxisPath path = axis_voxel_path(field, id, lumen.geometry.spacing.maxCoeff(), progress);
  SmoothingOptions smoothing;
  smoothing.knot_spacing_mm = kKnotSpacingMm;
  smoothing.sample_spacing_mm = options.sample_spacing_mm;
  // The curve must stay inside the segment itself, not just its closing (no cutting through a
  // strand or a polyp); the radius is the closed lumen's, which folds and strands do not dent.
  auto clearance = [&field](const Vector3d& p) { return field.clearance(p); };
  std::vector<Vector3d> samples = smooth_path(path.points, path.open_dfb, clearance, smoothing);
  std::vector<double> radius;
  for (const Vector3d& p : samples) radius.push_back(field.sample_closed_dfb(p));
  progress(1.0);
  return {std::move(samples), std::move(radius)};
}

// ---- orientation and order -----------------------------------------------------------------

// Lower is more rectum-like: the rectum is the colon's inferior end and lies near the midline,
// while the cecum, the other low end, lies well to the patient's right.
double rectum_score(const Vector3d& end_lps, double midline_x) {
  return end_lps.z() + 0.5 * std::abs(end_lps.x() - midline_x);
}

Centerline reversed(const Centerline& line) {
  return {std::vector<Vector3d>(line.points().rbegin(), line.points().rend()),
          std::vector<double>(line.radii().rbegin(), line.radii().rend())};
}

// Where the rectum end is sought: the end minimising `score`.
struct EndChoice {
  size_t piece;
  bool at_back;  // the chosen end is the piece's last sample
};

template <typename Score>
EndChoice best_end(const std::vector<Centerline>& pieces, const std::vector<bool>& used,
                   Score score) {
  EndChoice best{0, false};
  double best_score = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < pieces.size(); ++i) {
    if (used[i]) continue;
    for (bool back : {false, true}) {
      const double v = score(back ? pieces[i].points().back() : pieces[i].points().front());
      if (v < best_score) best_score = v, best = {i, back};
    }
  }
  return best;
}

std::vector<Centerline> order_rectum_to_cecum(const std::vector<Centerline>& pieces,
                                              const CenterlineOptions& options, double midline_x) {
  std::vector<bool> used(pieces.size(), false);
  std::vector<Centerline> ordered;
  auto take = [&](EndChoice c) {
    used[c.piece] = true;
    ordered.push_back(c.at_back ? reversed(pieces[c.piece]) : pieces[c.piece]);
  };
  if (options.rectum_hint_lps) {
    const Vector3d hint = *options.rectum_hint_lps;
    take(best_end(pieces, used, [&](const Vector3d& p) { return (p - hint).norm(); }));
  } else {
    take(best_end(pieces, used, [&](const Vector3d& p) { return rectum_score(p, midline_x); }));
  }
  while (ordered.size() < pieces.size()) {
    const Vector3d previous_end = ordered.back().points().back();
    take(best_end(pieces, used, [&](const Vector3d& p) { return (p - previous_end).norm(); }));
  }
  return ordered;
}

}  // namespace

// ---- Centerline ----------------------------------------------------------------------------

Centerline::Centerline(std::vector<Vector3d> points_lps, std::vector<double> radius_mm)
    : points_(std::move(points_lps)), radius_(std::move(radius_mm)) {
  if (points_.size() != radius_.size())
    throw InvalidInputError("centerline: " + std::to_string(points_.size()) + " points but " +
                            std::to_string(radius_.size()) + " radii");
  for (size_t i = 0; i < points_.size(); ++i)
    if (!points_[i].allFinite() || !std::isfinite(radius_[i]) || radius_[i] < 0)
      throw InvalidInputError("centerline: sample " + std::to_string(i) +
                              " has a non-finite point or a negative radius");
  arclength_ = chord_lengths(points_);
}

Vector3d Centerline::point_at(double s) const {
  require_samples(*this, "point");
  if (size() == 1) return points_.front();
  const auto [i, t] = locate(arclength_, s);
  return (1 - t) * points_[i] + t * points_[i + 1];
}

Vector3d Centerline::tangent_at(double s) const {
  require_samples(*this, "tangent");
  if (size() == 1) return Vector3d::Zero();
  // A central difference over one sample spacing either side smooths the polyline's corners.
  const double h = length_mm() / double(size() - 1);
  const Vector3d d = point_at(std::min(s + h, length_mm())) - point_at(std::max(s - h, 0.0));
  return d.norm() > 0 ? Vector3d(d.normalized()) : Vector3d::Zero();
}

double Centerline::radius_at(double s) const {
  require_samples(*this, "radius");
  if (size() == 1) return radius_.front();
  const auto [i, t] = locate(arclength_, s);
  return (1 - t) * radius_[i] + t * radius_[i + 1];
}

std::pair<double, double> Centerline::nearest(const Vector3d& p) const {
  require_samples(*this, "nearest sample");
  size_t best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < points_.size(); ++i)
    if (const double d2 = (points_[i] - p).squaredNorm(); d2 < best_d2) best_d2 = d2, best = i;
  return {arclength_[best], std::sqrt(best_d2)};
}

nlohmann::json Centerline::to_json() const {
  nlohmann::json points = nlohmann::json::array();
  for (const Vector3d& p : points_) points.push_back({p.x(), p.y(), p.z()});
  return {{"points_lps", points},
          {"radius_mm", radius_},
          {"arclength_mm", arclength_},
          {"length_mm", length_mm()}};
}

Centerline Centerline::from_json(const nlohmann::json& json) {
  std::vector<Vector3d> points;
  for (const auto& p : json_array(json, "points_lps")) points.push_back(json_point(p));
  std::vector<double> radii;
  for (const auto& r : json_array(json, "radius_mm")) {
    if (!r.is_number()) throw InvalidInputError("centerline JSON: a radius is not a number");
    radii.push_back(r.get<double>());
  }
  // Arc lengths are derived from the points; a stored list must agree with them.
  Centerline line(std::move(points), std::move(radii));
  if (json.contains("arclength_mm")) {
    const auto& stored = json_array(json, "arclength_mm");
    bool agrees = stored.size() == line.size();
    for (size_t i = 0; agrees && i < stored.size(); ++i)
      agrees =
          stored[i].is_number() && std::abs(stored[i].get<double>() - line.arclength_[i]) < 1e-6;
    if (!agrees)
      throw InvalidInputError("centerline JSON: 'arclength_mm' disagrees with the points");
  }
  return line;
}

// ---- extraction ------------------------------------------------------------------------------

std::vector<Centerline> extract_centerlines(const LabelVolume& lumen,
                                            const std::vector<int>& segment_ids,
                                            const CenterlineOptions& options,
                                            const ProgressFn& progress) {
  validate_request(lumen, segment_ids, options);
  report_progress(progress, kStage, 0.0);
  std::vector<Centerline> pieces;
  const double n = double(segment_ids.size());
  for (size_t i = 0; i < segment_ids.size(); ++i) {
    auto sub = [&](double f) { report_progress(progress, kStage, (double(i) + f) / n); };
    pieces.push_back(segment_centerline(lumen, segment_ids[i], options, sub));
  }
  if (pieces.empty()) return pieces;
  const auto& d = lumen.geometry.dims;
  const Vector3d centre(0.5 * double(d[0] - 1), 0.5 * double(d[1] - 1), 0.5 * double(d[2] - 1));
  return order_rectum_to_cecum(pieces, options, lumen.geometry.index_to_lps(centre).x());
}

}  // namespace colonflat
