#include "core/phantom/colon_path.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/errors.hpp"

namespace colonflat::phantom {
namespace {

struct DensePoint {
  Eigen::Vector3d point;
  double radius;
};

// Uniform cubic B-spline with the end control points tripled, so the curve starts and ends
// exactly at the first and last control point.
std::vector<DensePoint> evaluate_bspline(const std::vector<PathControlPoint>& c, int per_span) {
  std::vector<const PathControlPoint*> p;
  p.push_back(&c.front());
  p.push_back(&c.front());
  for (const auto& cp : c) p.push_back(&cp);
  p.push_back(&c.back());
  p.push_back(&c.back());
  std::vector<DensePoint> out;
  for (size_t span = 0; span + 3 < p.size(); ++span) {
    for (int n = 0; n < per_span; ++n) {
      const double t = static_cast<double>(n) / per_span;
      const double t2 = t * t, t3 = t2 * t;
      const double w[4] = {(1 - 3 * t + 3 * t2 - t3) / 6, (4 - 6 * t2 + 3 * t3) / 6,
                           (1 + 3 * t + 3 * t2 - 3 * t3) / 6, t3 / 6};
      DensePoint d{Eigen::Vector3d::Zero(), 0.0};
      for (int k = 0; k < 4; ++k) {
        d.point += w[k] * p[span + k]->position;
        d.radius += w[k] * p[span + k]->radius_mm;
      }
      out.push_back(d);
    }
  }
  out.push_back({c.back().position, c.back().radius_mm});
  return out;
}

// Double-reflection rotation-minimising frame (Wang, Jüttler, Zheng, Liu 2008).
void propagate_frames(std::vector<PathSample>& samples) {
  const Eigen::Vector3d t0 = samples.front().tangent;
  Eigen::Vector3d seed =
      std::abs(t0.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  samples.front().normal = (seed - seed.dot(t0) * t0).normalized();
  for (size_t i = 0; i + 1 < samples.size(); ++i) {
    const PathSample& a = samples[i];
    PathSample& b = samples[i + 1];
    const Eigen::Vector3d v1 = b.point - a.point;
    const double c1 = v1.squaredNorm();
    if (c1 < 1e-20) {
      b.normal = a.normal;
      continue;
    }
    const Eigen::Vector3d rL = a.normal - (2 / c1) * v1.dot(a.normal) * v1;
    const Eigen::Vector3d tL = a.tangent - (2 / c1) * v1.dot(a.tangent) * v1;
    const Eigen::Vector3d v2 = b.tangent - tL;
    const double c2 = v2.squaredNorm();
    b.normal = c2 < 1e-20 ? rL : Eigen::Vector3d(rL - (2 / c2) * v2.dot(rL) * v2);
    b.normal = (b.normal - b.normal.dot(b.tangent) * b.tangent).normalized();
  }
  for (auto& s : samples) s.binormal = s.tangent.cross(s.normal);
}

}  // namespace

ColonPath::ColonPath(const std::vector<PathControlPoint>& controls, double step_mm)
    : step_(step_mm) {
  if (controls.size() < 4) throw InvalidInputError("ColonPath: needs at least 4 control points");
  const std::vector<DensePoint> dense = evaluate_bspline(controls, 400);
  std::vector<double> cumulative(dense.size(), 0.0);
  for (size_t i = 1; i < dense.size(); ++i)
    cumulative[i] = cumulative[i - 1] + (dense[i].point - dense[i - 1].point).norm();
  length_ = cumulative.back();

  const auto count = static_cast<size_t>(std::floor(length_ / step_)) + 1;
  size_t cursor = 0;
  for (size_t n = 0; n < count; ++n) {
    const double s = static_cast<double>(n) * step_;
    while (cursor + 2 < dense.size() && cumulative[cursor + 1] < s) ++cursor;
    const double span = cumulative[cursor + 1] - cumulative[cursor];
    const double f = span > 0 ? std::clamp((s - cumulative[cursor]) / span, 0.0, 1.0) : 0.0;
    PathSample sample;
    sample.s = s;
    sample.point = (1 - f) * dense[cursor].point + f * dense[cursor + 1].point;
    sample.radius_mm = (1 - f) * dense[cursor].radius + f * dense[cursor + 1].radius;
    samples_.push_back(sample);
  }
  for (size_t i = 0; i < samples_.size(); ++i) {
    const size_t lo = i == 0 ? 0 : i - 1, hi = std::min(i + 1, samples_.size() - 1);
    samples_[i].tangent = (samples_[hi].point - samples_[lo].point).normalized();
  }
  propagate_frames(samples_);

  for (const auto& cp : controls) {
    double best = std::numeric_limits<double>::max(), best_s = 0;
    for (const auto& smp : samples_)
      if (double d = (smp.point - cp.position).squaredNorm(); d < best) best = d, best_s = smp.s;
    control_s_.push_back(best_s);
    if (!cp.landmark.empty()) landmarks_.emplace_back(cp.landmark, best_s);
  }
}

void ColonPath::reframe(const std::function<Eigen::Vector3d(const PathSample&)>& normal) {
  for (PathSample& smp : samples_) {
    const Eigen::Vector3d n = normal(smp);
    smp.normal = (n - n.dot(smp.tangent) * smp.tangent).normalized();
    smp.binormal = smp.tangent.cross(smp.normal);
  }
}

PathSample ColonPath::at(double s) const {
  const double x = std::clamp(s, 0.0, samples_.back().s) / step_;
  const size_t i = std::min(static_cast<size_t>(x), samples_.size() - 2);
  const double f = std::clamp(x - static_cast<double>(i), 0.0, 1.0);
  const PathSample &a = samples_[i], &b = samples_[i + 1];
  PathSample r;
  r.s = std::clamp(s, 0.0, samples_.back().s);
  r.point = (1 - f) * a.point + f * b.point;
  r.radius_mm = (1 - f) * a.radius_mm + f * b.radius_mm;
  r.tangent = ((1 - f) * a.tangent + f * b.tangent).normalized();
  const Eigen::Vector3d n = (1 - f) * a.normal + f * b.normal;
  r.normal = (n - n.dot(r.tangent) * r.tangent).normalized();
  r.binormal = r.tangent.cross(r.normal);
  return r;
}

double ColonPath::landmark(const std::string& name) const {
  for (const auto& [n, s] : landmarks_)
    if (n == name) return s;
  throw InvalidInputError("ColonPath: no landmark named " + name);
}

double ColonPath::min_curvature_radius() const {
  double best = std::numeric_limits<double>::max();
  const size_t k = std::max<size_t>(1, static_cast<size_t>(std::round(3.0 / step_)));
  for (size_t i = k; i + k < samples_.size(); ++i) {
    const double angle =
        std::acos(std::clamp(samples_[i - k].tangent.dot(samples_[i + k].tangent), -1.0, 1.0));
    if (angle > 1e-9) best = std::min(best, 2.0 * k * step_ / angle);
  }
  return best;
}

namespace {

// The share of the path's height span below a flexure's apex that still counts as the bend, and
// the share of the length that is the cecum (the rules colon_anatomy applies to a study).
constexpr double kFlexureDropOfHeight = 0.10;
constexpr double kCecumOfLength = 0.05;

// The flexure around the highest sample between two landmarks: [first, last] arc length.
std::pair<double, double> flexure_between(const ColonPath& path, const std::string& after,
                                          const std::string& before) {
  const std::vector<PathSample>& samples = path.samples();
  double z_min = samples.front().point.z(), z_max = z_min;
  for (const PathSample& p : samples) {
    z_min = std::min(z_min, p.point.z());
    z_max = std::max(z_max, p.point.z());
  }
  const double from = path.landmark(after), to = path.landmark(before);
  size_t apex = std::min(samples.size() - 1, size_t(std::lround(from / path.step())));
  for (size_t i = apex; i < samples.size() && samples[i].s <= to; ++i)
    if (samples[i].point.z() > samples[apex].point.z()) apex = i;
  const double floor = samples[apex].point.z() - kFlexureDropOfHeight * (z_max - z_min);
  size_t first = apex, last = apex;
  while (first > 0 && samples[first - 1].point.z() >= floor) --first;
  while (last + 1 < samples.size() && samples[last + 1].point.z() >= floor) ++last;
  return {samples[first].s, samples[last].s};
}

}  // namespace

std::vector<PathRegion> anatomical_regions(const ColonPath& path) {
  const auto [splenic_first, splenic_last] = flexure_between(path, "descending", "transverse");
  const auto [hepatic_first, hepatic_last] = flexure_between(path, "transverse", "ascending");
  const double cecum = (1 - kCecumOfLength) * path.length();
  const std::string bend = "10 % of the height below the flexure's apex";
  std::vector<PathRegion> regions = {
      {"rectum", 0, path.landmark("rectosigmoid"), "anal end", "landmark rectosigmoid"},
      {"sigmoid", path.landmark("rectosigmoid"), path.landmark("sigmoid_descending"),
       "landmark rectosigmoid", "landmark sigmoid_descending"},
      {"descending", path.landmark("sigmoid_descending"), splenic_first,
       "landmark sigmoid_descending", "splenic flexure"},
      {"splenic_flexure", splenic_first, splenic_last, bend, bend},
      {"transverse", splenic_last, hepatic_first, "splenic flexure", "hepatic flexure"},
      {"hepatic_flexure", hepatic_first, hepatic_last, bend, bend},
      {"ascending", hepatic_last, cecum, "hepatic flexure", "cecum"},
      {"cecum", cecum, path.length(), "the last 5 % of the length", "cecal end"}};
  for (const PathRegion& r : regions)
    if (!(r.end_mm > r.start_mm))
      throw InvalidInputError("ColonPath: the " + r.name + " gets no length");
  return regions;
}

std::vector<PathControlPoint> anatomical_colon_controls() {
  // Phantom-local mm: x towards the patient's left, y posterior, z superior; z = 0 is the
  // bottom of the scanned range, the body is centred on x = y = 0.
  return {
      {{0, 38, 26}, 17, "anorectal"},
      {{0, 44, 52}, 20, ""},
      {{3, 50, 80}, 22, "rectal_ampulla"},
      {{5, 48, 108}, 21, ""},
      {{0, 36, 134}, 17, ""},
      {{-10, 20, 152}, 14, "rectosigmoid"},
      {{-30, 2, 158}, 13, ""},
      {{-40, -20, 176}, 13, ""},
      {{-38, -46, 194}, 13, ""},
      {{-12, -62, 204}, 14, "sigmoid_apex"},
      {{18, -60, 198}, 14, ""},
      {{34, -42, 184}, 14, ""},
      {{38, -20, 154}, 14, ""},
      {{32, 0, 124}, 14, ""},
      {{38, 14, 94}, 14, ""},
      {{60, 26, 86}, 15, ""},
      {{84, 32, 106}, 15, ""},
      {{96, 34, 140}, 15, "sigmoid_descending"},
      {{102, 38, 190}, 16, ""},
      {{104, 38, 240}, 17, "descending"},
      {{100, 34, 284}, 18, ""},
      {{94, 22, 318}, 19, ""},
      {{82, 0, 342}, 20, "splenic_flexure"},
      {{64, -28, 338}, 21, ""},
      {{50, -46, 312}, 21, ""},
      {{34, -54, 280}, 22, ""},
      {{12, -56, 262}, 22, ""},
      {{-16, -56, 258}, 22, "transverse"},
      {{-40, -54, 276}, 23, ""},
      {{-56, -50, 310}, 24, ""},
      {{-74, -36, 330}, 25, ""},
      {{-90, -12, 328}, 25, ""},
      {{-98, 8, 312}, 26, "hepatic_flexure"},
      {{-100, 22, 284}, 27, ""},
      {{-98, 26, 246}, 28, "ascending"},
      {{-96, 22, 208}, 29, ""},
      {{-94, 12, 174}, 30, ""},
      {{-90, -2, 128}, 30, "cecum"},
  };
}

}  // namespace colonflat::phantom
