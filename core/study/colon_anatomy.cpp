#include "core/study/colon_anatomy.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace colonflat {
using Eigen::Vector3d;

namespace {

constexpr std::array<std::string_view, 8> kRegionNames = {
    "rectum",     "sigmoid",         "descending", "splenic_flexure",
    "transverse", "hepatic_flexure", "ascending",  "cecum"};

// The rules' fractions of the colon's own size (see the header).
constexpr double kFlexureDropOfHeight = 0.10;
constexpr double kDescendingBandOfWidth = 0.10;
constexpr double kRectumSearchFrom = 0.05, kRectumAtMost = 0.15;
constexpr double kRectumChordOfLength = 0.01;
constexpr double kCecumOfLength = 0.05;
constexpr double kAnalEndAtMostOfHeight = 0.25, kAnalEndOffMidlineOfWidth = 0.25;
constexpr double kFlexureAtLeastOfHeight = 0.50, kFlexureOffMidlineOfWidth = 0.10;
constexpr double kCecumAtMostOfHeight = 0.50;
constexpr double kGapStepMm = 1.0;

// The whole colon's path: points at non-decreasing colon mm, with its extents.
struct WholePath {
  const std::vector<Vector3d>& points;
  const std::vector<double>& s;
  double x_min = 0, x_max = 0, z_min = 0, z_max = 0;

  WholePath(const std::vector<Vector3d>& p, const std::vector<double>& colon_mm)
      : points(p), s(colon_mm) {
    x_min = x_max = p.front().x();
    z_min = z_max = p.front().z();
    for (const Vector3d& q : p) {
      x_min = std::min(x_min, q.x());
      x_max = std::max(x_max, q.x());
      z_min = std::min(z_min, q.z());
      z_max = std::max(z_max, q.z());
    }
  }
  [[nodiscard]] size_t size() const { return points.size(); }
  [[nodiscard]] double length() const { return s.back(); }
  [[nodiscard]] double width() const { return x_max - x_min; }
  [[nodiscard]] double height() const { return z_max - z_min; }
  [[nodiscard]] double midline_x() const { return 0.5 * (x_min + x_max); }
  // Linear interpolation at colon mm t (clamped to [0, length]).
  [[nodiscard]] Vector3d at(double t) const {
    t = std::clamp(t, 0.0, length());
    const size_t hi = size_t(std::upper_bound(s.begin(), s.end(), t) - s.begin());
    if (hi >= size()) return points.back();
    const size_t lo = hi - 1;
    const double span = s[hi] - s[lo];
    const double f = span > 0 ? (t - s[lo]) / span : 0.0;
    return (1 - f) * points[lo] + f * points[hi];
  }
};

void check_path_inputs(const std::vector<Vector3d>& points, const std::vector<double>& colon_mm) {
  if (points.size() != colon_mm.size())
    throw InvalidInputError("colon anatomy: " + std::to_string(points.size()) + " points but " +
                            std::to_string(colon_mm.size()) + " arclengths");
  if (points.size() < 3) throw InvalidInputError("colon anatomy: a path needs at least 3 points");
  if (colon_mm.front() != 0.0 || !(colon_mm.back() > 0.0))
    throw InvalidInputError("colon anatomy: the path's arclength must run from 0 to a length > 0");
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite() || !std::isfinite(colon_mm[i]))
      throw InvalidInputError("colon anatomy: point " + std::to_string(i) + " is not finite");
    if (i > 0 && colon_mm[i] < colon_mm[i - 1])
      throw InvalidInputError("colon anatomy: arclength decreases at point " + std::to_string(i));
  }
}

// The highest point on one side of the midline (left: x > midline, LPS +x), if the path has any.
std::optional<size_t> highest_on_side(const WholePath& path, bool left) {
  std::optional<size_t> best;
  for (size_t i = 0; i < path.size(); ++i) {
    const double x = path.points[i].x();
    if (left ? x <= path.midline_x() : x >= path.midline_x()) continue;
    if (!best || path.points[i].z() > path.points[*best].z()) best = i;
  }
  return best;
}

struct IndexRange {
  size_t first = 0, last = 0;
};

// The unbroken stretch around `apex` no lower than the apex height minus `drop`.
IndexRange flexure_extent(const WholePath& path, size_t apex, double drop) {
  const double floor = path.points[apex].z() - drop;
  IndexRange r{apex, apex};
  while (r.first > 0 && path.points[r.first - 1].z() >= floor) --r.first;
  while (r.last + 1 < path.size() && path.points[r.last + 1].z() >= floor) ++r.last;
  return r;
}

// Where the path stops rising from the anal end: the first chord in the search window that is
// closer to horizontal than to vertical.
double rectum_end(const WholePath& path) {
  const double length = path.length(), half_chord = kRectumChordOfLength * length;
  const double last = kRectumAtMost * length, step = 0.1 * half_chord;
  for (double t = kRectumSearchFrom * length; t < last; t += step) {
    const Vector3d chord = path.at(t + half_chord) - path.at(t - half_chord);
    if (chord.z() < chord.head<2>().norm()) return t;
  }
  return last;
}

// The start of the descending colon: back from the splenic flexure's first point, the last
// unbroken run of points within the band of the left wall (the largest x before the flexure).
double descending_start(const WholePath& path, size_t splenic_first) {
  double wall_x = path.points.front().x();
  for (size_t i = 0; i <= splenic_first; ++i) wall_x = std::max(wall_x, path.points[i].x());
  const double band = wall_x - kDescendingBandOfWidth * path.width();
  size_t i = splenic_first;
  while (i > 0 && path.points[i].x() < band) --i;  // the flexure may begin medial to the wall
  while (i > 0 && path.points[i - 1].x() >= band) --i;
  return path.s[i];
}

void check_frame(const WholePath& path) {
  const double height = path.height();
  if (!(path.width() > 0) || !(height > 0))
    throw AnatomyUndecidedError("colon anatomy: the path spans no width or no height");
  if (path.points.front().z() > path.z_min + kAnalEndAtMostOfHeight * height)
    throw AnatomyUndecidedError(
        "colon anatomy: the path's first point (its anal end) is not in the lowest quarter of its "
        "height: not a whole colon from the rectum, or not in LPS (+z superior)");
  if (std::abs(path.points.front().x() - path.midline_x()) >
      kAnalEndOffMidlineOfWidth * path.width())
    throw AnatomyUndecidedError(
        "colon anatomy: the path's first point (its anal end) is not near the middle of its "
        "width: not a whole colon from the rectum");
}

// The cecum lies low in the right iliac fossa: a path ending elsewhere is not a whole colon in
// LPS.
void check_cecal_end(const WholePath& path) {
  const Vector3d& end = path.points.back();
  if (end.x() >= path.midline_x() || end.z() > path.z_min + kCecumAtMostOfHeight * path.height())
    throw AnatomyUndecidedError(
        "colon anatomy: the path's last point (its cecal end) is not low on the right (right of "
        "its midline, in the lower half of its height): not a whole colon to the cecum, or not "
        "in LPS");
}

size_t flexure_apex(const WholePath& path, bool left) {
  const char* name = left ? "splenic flexure (highest point on the patient's left)"
                          : "hepatic flexure (highest point on the patient's right)";
  const std::optional<size_t> apex = highest_on_side(path, left);
  if (!apex || path.points[*apex].z() < path.z_min + kFlexureAtLeastOfHeight * path.height() ||
      std::abs(path.points[*apex].x() - path.midline_x()) <
          kFlexureOffMidlineOfWidth * path.width())
    throw AnatomyUndecidedError(std::string("colon anatomy: no ") + name +
                                " in the upper half of the colon and off its midline: not a whole "
                                "colon, or not LPS");
  return *apex;
}

std::vector<AnatomicalInterval> intervals_between(const std::array<double, 9>& bounds) {
  std::vector<AnatomicalInterval> regions;
  for (size_t k = 0; k < kRegionNames.size(); ++k) {
    if (!(bounds[k + 1] > bounds[k]))
      throw AnatomyUndecidedError("colon anatomy: the " + std::string(kRegionNames[k]) +
                                  " gets no length (" + std::to_string(bounds[k]) + " to " +
                                  std::to_string(bounds[k + 1]) +
                                  " mm): the regions do not follow each other along this path");
    regions.push_back({ColonRegion(k), bounds[k], bounds[k + 1]});
  }
  return regions;
}

// Straight samples strictly between two centerline ends, every ~kGapStepMm.
void bridge_gap(const ColonGap& gap, std::vector<Vector3d>& points, std::vector<double>& s) {
  const int steps = int(std::ceil(gap.length_mm() / kGapStepMm));
  for (int k = 1; k < steps; ++k) {
    const double f = double(k) / steps;
    points.push_back((1 - f) * gap.from_lps + f * gap.to_lps);
    s.push_back(gap.start_mm + f * gap.length_mm());
  }
}

}  // namespace

std::string_view to_string(ColonRegion region) { return kRegionNames.at(size_t(region)); }

ColonRegion parse_colon_region(std::string_view name) {
  for (size_t k = 0; k < kRegionNames.size(); ++k)
    if (kRegionNames[k] == name) return ColonRegion(k);
  throw InvalidInputError("not a colon region: \"" + std::string(name) + "\"");
}

std::optional<ColonRegion> ColonAnatomy::region_at(double colon_mm) const {
  if (regions.empty() || colon_mm < regions.front().start_mm || colon_mm > regions.back().end_mm)
    return std::nullopt;
  for (const AnatomicalInterval& r : regions)
    if (colon_mm < r.end_mm) return r.region;
  return regions.back().region;  // the colon's very end
}

std::vector<AnatomicalInterval> ColonAnatomy::within(double start_mm, double end_mm) const {
  std::vector<AnatomicalInterval> out;
  for (const AnatomicalInterval& r : regions)
    if (r.end_mm > start_mm && r.start_mm < end_mm)
      out.push_back({r.region, std::max(r.start_mm, start_mm), std::min(r.end_mm, end_mm)});
  return out;
}

nlohmann::json to_json(const std::vector<AnatomicalInterval>& regions) {
  nlohmann::json out = nlohmann::json::array();
  for (const AnatomicalInterval& r : regions)
    out.push_back({{"name", to_string(r.region)}, {"start_mm", r.start_mm}, {"end_mm", r.end_mm}});
  return out;
}

nlohmann::json region_name_json(const ColonAnatomy& anatomy, double colon_mm) {
  const std::optional<ColonRegion> region = anatomy.region_at(colon_mm);
  return region ? nlohmann::json(to_string(*region)) : nlohmann::json(nullptr);
}

nlohmann::json undecided_json(const ColonAnatomy& anatomy) {
  return anatomy.undecided.empty() ? nlohmann::json(nullptr) : nlohmann::json(anatomy.undecided);
}

ColonAnatomy colon_path_anatomy(const std::vector<Vector3d>& points_lps,
                                const std::vector<double>& colon_mm) {
  check_path_inputs(points_lps, colon_mm);
  const WholePath path(points_lps, colon_mm);
  check_frame(path);
  const size_t splenic_apex = flexure_apex(path, true), hepatic_apex = flexure_apex(path, false);
  if (colon_mm[splenic_apex] >= colon_mm[hepatic_apex])
    throw AnatomyUndecidedError(
        "colon anatomy: the highest point on the patient's left (the splenic flexure in LPS) does "
        "not come before the highest on the right (the hepatic flexure): a mirrored colon, or "
        "not in LPS (+x left)");
  check_cecal_end(path);
  const double drop = kFlexureDropOfHeight * path.height();
  const IndexRange splenic = flexure_extent(path, splenic_apex, drop);
  const IndexRange hepatic = flexure_extent(path, hepatic_apex, drop);
  const double length = path.length();
  ColonAnatomy anatomy;
  anatomy.regions =
      intervals_between({0.0, rectum_end(path), descending_start(path, splenic.first),
                         colon_mm[splenic.first], colon_mm[splenic.last], colon_mm[hepatic.first],
                         colon_mm[hepatic.last], (1 - kCecumOfLength) * length, length});
  return anatomy;
}

ColonAnatomy colon_anatomy(const std::vector<Centerline>& centerlines, const ColonLayout& layout) {
  if (centerlines.size() != layout.segments.size() ||
      layout.gaps.size() + 1 != std::max<size_t>(1, layout.segments.size()))
    throw InvalidInputError("colon anatomy: " + std::to_string(centerlines.size()) +
                            " centerlines for a layout of " +
                            std::to_string(layout.segments.size()) + " segments");
  std::vector<Vector3d> points;
  std::vector<double> s;
  for (size_t k = 0; k < centerlines.size(); ++k) {
    const Centerline& c = centerlines[k];
    const ColonSpan& span = layout.segments[k];
    if (std::abs(c.length_mm() - (span.end_mm - span.start_mm)) > 1e-6 * (1 + c.length_mm()))
      throw InvalidInputError("colon anatomy: segment " + std::to_string(span.id) +
                              "'s centerline is not as long as its place in the layout");
    if (k > 0) bridge_gap(layout.gaps[k - 1], points, s);
    for (size_t i = 0; i < c.size(); ++i) {
      points.push_back(c.points()[i]);
      s.push_back(span.start_mm + c.arclengths()[i]);
    }
  }
  if (!s.empty()) s.front() = 0.0;  // the layout starts the first centerline at exactly 0
  return colon_path_anatomy(points, s);
}

}  // namespace colonflat
