#include "core/exam/series_registration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"

namespace colonflat::exam {
namespace {
constexpr double kTwoPi = 2 * std::numbers::pi;
constexpr const char* kFormat = "colonflat-registration/1";

double angle_difference(double a, double b) {  // a − b in (−π, π]
  double d = std::fmod(a - b, kTwoPi);
  if (d > std::numbers::pi) d -= kTwoPi;
  if (d <= -std::numbers::pi) d += kTwoPi;
  return d;
}

double median_radius(const WallChart& chart) {
  std::vector<float> r;
  for (float v : chart.radius())
    if (!std::isnan(v)) r.push_back(v);
  if (r.empty()) throw InvalidInputError("a series' chart holds no wall");
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  return r[r.size() / 2];
}

class StepClock {
 public:
  StepClock() : start_(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

// The wall within which the true point lies: the warp's node uncertainty and what the three
// steps leave below the chart's resolution, about two standard deviations.
constexpr double kResolutionMm = 1.5;
constexpr double kCoverageFactor = 2.0;

}  // namespace

ChartPoint SeriesRegistration::map_a_to_b(const ChartPoint& a) const {
  const ChartPoint d = warp_.correction(a);
  // B's colon ends where its flattened wall ends: the map does not run past them.
  return {a.theta + around_(a.colon_mm) + d.theta,
          std::clamp(along_(a.colon_mm) + d.colon_mm, segments_b_.front().start_mm,
                     segments_b_.back().end_mm)};
}

ChartPoint SeriesRegistration::map_b_to_a(const ChartPoint& b) const {
  // The inverse by fixed-point iteration: the map is near a rotation and a monotone stretch,
  // so the correction of each step shrinks fast.
  ChartPoint x{0, along_.inverse(b.colon_mm)};
  x.theta = b.theta - around_(x.colon_mm);
  for (int k = 0; k < 12; ++k) {
    const ChartPoint y = map_a_to_b(x);
    x.theta += angle_difference(b.theta, y.theta);
    x.colon_mm += 0.8 * (b.colon_mm - y.colon_mm);
  }
  x.colon_mm = std::clamp(x.colon_mm, segments_a_.front().start_mm, segments_a_.back().end_mm);
  return x;
}

double SeriesRegistration::uncertainty_at_a(const ChartPoint& a) const {
  // Within a radius of either end of the colon the wall closes into its cap, and the angle
  // around the pole is ill-conditioned: the nearer the end, the more of the radius it leaves.
  const double to_end =
      std::min(a.colon_mm - segments_a_.front().start_mm, segments_a_.back().end_mm - a.colon_mm);
  const double cap = 0.5 * radius_mm_ * std::clamp(1 - to_end / radius_mm_, 0.0, 1.0);
  return kCoverageFactor * std::hypot(std::hypot(warp_.sigma_mm(a), kResolutionMm), cap);
}

CorrespondingPoint SeriesRegistration::corresponding(const ChartPoint& to, double uncertainty,
                                                     const std::vector<ChartSegment>& in) const {
  CorrespondingPoint out;
  out.colon_mm = to.colon_mm;
  out.uncertainty_mm = uncertainty;
  for (const ChartSegment& s : in)
    if (to.colon_mm >= s.start_mm && to.colon_mm <= s.end_mm)
      out.point =
          SeriesPoint{s.id, wrap_angle(to.theta) / kTwoPi * s.width_mm, s.v_at_colon(to.colon_mm)};
  return out;
}

CorrespondingPoint SeriesRegistration::a_to_b(const SeriesPoint& p) const {
  const ChartPoint a = chart_point_of(segments_a_, p.segment, p.u_mm, p.v_mm);
  return corresponding(map_a_to_b(a), uncertainty_at_a(a), segments_b_);
}

CorrespondingPoint SeriesRegistration::b_to_a(const SeriesPoint& p) const {
  const ChartPoint a = map_b_to_a(chart_point_of(segments_b_, p.segment, p.u_mm, p.v_mm));
  return corresponding(a, uncertainty_at_a(a), segments_a_);
}

nlohmann::json SeriesRegistration::to_json() const {
  nlohmann::json steps = nlohmann::json::array(), sa = nlohmann::json::array(),
                 sb = nlohmann::json::array();
  for (const auto& s : steps_)
    steps.push_back({{"name", s.name}, {"residual_mm", s.residual_mm}, {"seconds", s.seconds}});
  for (const auto& s : segments_a_) sa.push_back(exam::to_json(s));
  for (const auto& s : segments_b_) sb.push_back(exam::to_json(s));
  return {{"format", kFormat},
          {"steps", steps},
          {"segments_a", sa},
          {"segments_b", sb},
          {"radius_mm", radius_mm_},
          {"along", along_.to_json()},
          {"around", around_.to_json()},
          {"warp", warp_.to_json()}};
}

SeriesRegistration SeriesRegistration::from_json(const nlohmann::json& json) {
  if (!json.is_object() || json.value("format", "") != kFormat)
    throw InvalidInputError(std::string("not a registration: expected format ") + kFormat);
  SeriesRegistration r;
  try {
    for (const auto& s : json.at("steps"))
      r.steps_.push_back({s.at("name").get<std::string>(), s.at("residual_mm").get<double>(),
                          s.at("seconds").get<double>()});
    for (const auto& s : json.at("segments_a")) r.segments_a_.push_back(chart_segment_from_json(s));
    for (const auto& s : json.at("segments_b")) r.segments_b_.push_back(chart_segment_from_json(s));
    r.radius_mm_ = json.at("radius_mm").get<double>();
    r.along_ = ArcMap::from_json(json.at("along"));
    r.around_ = RotationProfile::from_json(json.at("around"));
    r.warp_ = WallWarp::from_json(json.at("warp"));
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInputError(std::string("a registration: ") + e.what());
  }
  if (r.segments_a_.empty() || r.segments_b_.empty())
    throw InvalidInputError("a registration without the segments of both series");
  return r;
}

SeriesRegistration register_series(const WallChart& a, const ColonAnatomy& anatomy_a,
                                   const WallChart& b, const ColonAnatomy& anatomy_b,
                                   const ProgressFn& progress) {
  if (a.columns() != b.columns())
    throw InvalidInputError("the two series' charts have different columns");
  SeriesRegistration r;
  r.segments_a_ = a.segments();
  r.segments_b_ = b.segments();
  r.radius_mm_ = 0.5 * (median_radius(a) + median_radius(b));
  report_progress(progress, "register", 0.0);

  StepClock clock;
  const AlongResult along = align_along_colon(a, anatomy_a, b, anatomy_b);
  r.along_ = along.map;
  r.steps_.push_back({"landmarks", along.landmark_residual_mm, 0});
  r.steps_.push_back({"along", along.along_residual_mm, clock.seconds()});
  report_progress(progress, "register", 0.3);

  StepClock around_clock;
  const AroundResult around = align_around_colon(a, b, r.along_, r.radius_mm_);
  if (around.accepted == 0)
    throw InvalidInputError("the two series share no wall whose folds could be matched");
  r.around_ = around.profile;
  r.steps_.push_back({"around", around.residual_mm, around_clock.seconds()});
  report_progress(progress, "register", 0.5);

  StepClock warp_clock;
  const WarpResult warp = refine_warp(a, b, r.along_, r.around_, r.radius_mm_);
  r.warp_ = warp.warp;
  r.steps_.push_back({"warp", warp.residual_mm, warp_clock.seconds()});
  report_progress(progress, "register", 1.0);
  return r;
}

SeriesRegistration register_series(const std::filesystem::path& study_a,
                                   const std::filesystem::path& study_b,
                                   const ProgressFn& progress) {
  const ProgressFn reading = [&](std::string_view, double f) {
    report_progress(progress, "register", 0.1 * f);
  };
  StepClock clock;
  const StudyWall wa = read_study_wall(study_a);
  const WallChart ca = wall_chart(wa);
  reading("", 0.5);
  const StudyWall wb = read_study_wall(study_b);
  const WallChart cb = wall_chart(wb);
  reading("", 1.0);
  const double charting = clock.seconds();
  SeriesRegistration r = register_series(
      ca, wa.colon.anatomy, cb, wb.colon.anatomy,
      [&](std::string_view stage, double f) { report_progress(progress, stage, 0.1 + 0.9 * f); });
  r.steps_.insert(r.steps_.begin(), {"chart", 0, charting});
  return r;
}

}  // namespace colonflat::exam
