#include "core/exam/around_colon.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"

namespace colonflat::exam {
namespace {
constexpr double kPi = std::numbers::pi;

struct WindowPeak {
  double colon_mm = 0, phi = 0, peak = 0;
};

// The circular cross-correlation of A's rows in [c0, c1] with B's rows through `along`,
// normalised; its peak (parabolic between columns) as an angle, or peak 0 if no row pairs.
WindowPeak correlate_window(const WallChart& a, const WallChart& b, const ArcMap& along, double c0,
                            double c1) {
  const int cols = a.columns();
  std::vector<double> score(cols, 0.0);
  double ea = 0, eb = 0;
  for (int r = std::max(0, int(std::ceil(c0 / a.row_mm()))); r * a.row_mm() <= c1 && r < a.rows();
       ++r) {
    const int rb = int(std::lround(along(r * a.row_mm()) / b.row_mm()));
    if (!a.covered(r, 0) || rb < 0 || rb >= b.rows() || !b.covered(rb, 0)) continue;
    for (int j = 0; j < cols; ++j) {
      const double va = a.relief(r, j);
      ea += va * va;
      eb += double(b.relief(rb, j)) * b.relief(rb, j);
      for (int k = 0; k < cols; ++k) score[k] += va * b.relief(rb, (j + k) % cols);
    }
  }
  WindowPeak w{0.5 * (c0 + c1), 0, 0};
  if (ea <= 0 || eb <= 0) return w;
  const int k = int(std::max_element(score.begin(), score.end()) - score.begin());
  const double l = score[(k + cols - 1) % cols], m = score[k], r = score[(k + 1) % cols];
  const double denom = l - 2 * m + r;
  const double offset = denom < 0 ? std::clamp(0.5 * (l - r) / denom, -0.5, 0.5) : 0.0;
  w.phi = 2 * kPi * (k + offset) / cols;
  w.peak = m / std::sqrt(ea * eb);
  return w;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

RotationProfile::RotationProfile(std::vector<double> colon_mm, std::vector<double> phi)
    : colon_mm_(std::move(colon_mm)), phi_(std::move(phi)) {
  if (colon_mm_.empty() || colon_mm_.size() != phi_.size())
    throw InvalidInputError("a rotation profile needs at least one knot, an angle for each");
  for (size_t k = 0; k < colon_mm_.size(); ++k)
    if (!std::isfinite(colon_mm_[k]) || !std::isfinite(phi_[k]) ||
        (k > 0 && colon_mm_[k] <= colon_mm_[k - 1]))
      throw InvalidInputError("a rotation profile's knots must be finite and increase");
}

double RotationProfile::operator()(double c) const {
  if (phi_.empty()) return 0;
  if (c <= colon_mm_.front()) return phi_.front();
  if (c >= colon_mm_.back()) return phi_.back();
  const size_t k =
      size_t(std::upper_bound(colon_mm_.begin(), colon_mm_.end(), c) - colon_mm_.begin());
  const double t = (c - colon_mm_[k - 1]) / (colon_mm_[k] - colon_mm_[k - 1]);
  return phi_[k - 1] + t * (phi_[k] - phi_[k - 1]);
}

nlohmann::json RotationProfile::to_json() const {
  return {{"colon_mm", colon_mm_}, {"phi_rad", phi_}};
}

RotationProfile RotationProfile::from_json(const nlohmann::json& json) {
  try {
    return RotationProfile(json.at("colon_mm").get<std::vector<double>>(),
                           json.at("phi_rad").get<std::vector<double>>());
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInputError(std::string("a rotation profile: ") + e.what());
  }
}

AroundResult align_around_colon(const WallChart& a, const WallChart& b, const ArcMap& along,
                                double radius_mm, const AroundOptions& options) {
  if (a.columns() != b.columns())
    throw InvalidInputError("the two series' charts have different columns");
  AroundResult result;
  std::vector<WindowPeak> accepted;
  for (double c = 0.5 * options.window_mm; c <= a.length_mm() - 0.25 * options.window_mm;
       c += options.step_mm) {
    ++result.windows;
    const WindowPeak w =
        correlate_window(a, b, along, c - 0.5 * options.window_mm, c + 0.5 * options.window_mm);
    if (w.peak < options.min_peak) continue;
    accepted.push_back(w);
  }
  if (accepted.empty()) {  // nothing to correlate: no rotation, and say so by the residual
    result.profile = RotationProfile({0.0}, {0.0});
    result.residual_mm = kPi * radius_mm / 2;
    return result;
  }
  for (size_t k = 1; k < accepted.size(); ++k)  // unwrap: each angle nearest its predecessor
    accepted[k].phi -= 2 * kPi * std::round((accepted[k].phi - accepted[k - 1].phi) / (2 * kPi));

  // A window that disagrees with the median of its neighbourhood by more than 30° is wrong
  // (a peak on the wrong fold); the smoothing skips it.
  std::vector<bool> keep(accepted.size(), true);
  for (size_t k = 0; k < accepted.size(); ++k) {
    std::vector<double> near;
    for (size_t q = k >= 2 ? k - 2 : 0; q < std::min(accepted.size(), k + 3); ++q)
      near.push_back(accepted[q].phi);
    keep[k] = std::abs(accepted[k].phi - median(near)) < kPi / 6;
  }
  std::vector<double> knots, phi;
  const double sigma = 0.5 * options.smooth_mm;
  for (size_t k = 0; k < accepted.size(); ++k) {
    double sum = 0, weight = 0;
    for (size_t q = 0; q < accepted.size(); ++q) {
      if (!keep[q]) continue;
      const double w =
          accepted[q].peak *
          std::exp(-0.5 * std::pow((accepted[q].colon_mm - accepted[k].colon_mm) / sigma, 2));
      sum += w * accepted[q].phi;
      weight += w;
    }
    if (weight <= 0) continue;
    knots.push_back(accepted[k].colon_mm);
    phi.push_back(sum / weight);
  }
  if (knots.empty()) knots = {0.0}, phi = {accepted.front().phi};
  result.profile = RotationProfile(knots, phi);
  double sq = 0;
  for (size_t k = 0; k < accepted.size(); ++k)
    if (keep[k])
      sq += std::pow(accepted[k].phi - result.profile(accepted[k].colon_mm), 2), ++result.accepted;
  result.residual_mm = radius_mm * std::sqrt(sq / std::max(1, result.accepted));
  return result;
}

}  // namespace colonflat::exam
