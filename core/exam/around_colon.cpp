#include "core/exam/around_colon.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"

namespace colonflat::exam {
namespace {
constexpr double kPi = std::numbers::pi;

// One window's normalised circular cross-correlation: score[k] for B's rotation by k columns;
// empty if the window holds no row pair.
struct WindowScores {
  double colon_mm = 0;
  std::vector<double> score;
};

// The circular cross-correlation of A's rows in [c0, c1] with B's rows through `along`,
// normalised by both windows' energies.
WindowScores correlate_window(const WallChart& a, const WallChart& b, const ArcMap& along,
                              double c0, double c1) {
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
  WindowScores w{0.5 * (c0 + c1), {}};
  if (ea <= 0 || eb <= 0) return w;
  for (double& v : score) v /= std::sqrt(ea * eb);
  w.score = std::move(score);
  return w;
}

// The rotation, in columns, that each window takes: the path through the windows' scores that
// maximises their sum less `stiffness` · (its change between windows, radians)². The wall's roll
// between positions varies slowly along the colon, so a strong peak in one window at an angle
// its neighbours do not support (the end caps, where the relief is the centerline's offset from
// the lumen's centre and not the folds) does not pull the profile: dynamic programming over the
// columns (windows × columns², a few hundred thousand steps).
std::vector<int> smoothest_strong_path(const std::vector<WindowScores>& windows, int cols,
                                       double stiffness) {
  const double column_rad = 2 * kPi / cols;
  std::vector<double> penalty(cols);  // by the circular distance between two columns
  for (int d = 0; d < cols; ++d)
    penalty[d] = stiffness * std::pow(std::min(d, cols - d) * column_rad, 2);
  std::vector<double> cost(cols, 0.0), next(cols);
  std::vector<std::vector<int>> from(windows.size(), std::vector<int>(cols));
  for (size_t k = 0; k < windows.size(); ++k) {
    for (int j = 0; j < cols; ++j) {
      int best = j;
      double best_cost = cost[j];
      for (int i = 0; i < cols; ++i)
        if (const double c = cost[i] + penalty[(j - i + cols) % cols]; c < best_cost)
          best = i, best_cost = c;
      from[k][j] = best;
      next[j] = best_cost - windows[k].score[j];
    }
    std::swap(cost, next);
  }
  std::vector<int> path(windows.size());
  path.back() = int(std::min_element(cost.begin(), cost.end()) - cost.begin());
  for (size_t k = windows.size() - 1; k > 0; --k) path[k - 1] = from[k][path[k]];
  return path;
}

// The window's peak on the lobe its path column k lies on: the path holds the lobe, the
// window's own correlation its crest (climbed from k, at most `max_climb` columns, so a path
// held off a strong wrong peak is not drawn onto it), parabolic between columns. Its angle and
// its score.
std::pair<double, double> lobe_peak(const WindowScores& w, int k, int max_climb) {
  const int cols = int(w.score.size());
  auto at = [&](int j) { return w.score[size_t((j % cols + cols) % cols)]; };
  int crest = k;
  for (int step = 0; step < max_climb; ++step) {
    if (at(crest + 1) > at(crest) && at(crest + 1) >= at(crest - 1))
      ++crest;
    else if (at(crest - 1) > at(crest))
      --crest;
    else
      break;
  }
  const double l = at(crest - 1), m = at(crest), r = at(crest + 1);
  const double denom = l - 2 * m + r;
  const double offset =
      denom < 0 && m >= l && m >= r ? std::clamp(0.5 * (l - r) / denom, -0.5, 0.5) : 0.0;
  return {2 * kPi * (crest + offset) / cols, m};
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
  std::vector<WindowScores> windows;
  for (double c = 0.5 * options.window_mm; c <= a.length_mm() - 0.25 * options.window_mm;
       c += options.step_mm) {
    ++result.windows;
    WindowScores w =
        correlate_window(a, b, along, c - 0.5 * options.window_mm, c + 0.5 * options.window_mm);
    if (!w.score.empty()) windows.push_back(std::move(w));
  }
  struct WindowPeak {
    double colon_mm, phi, peak;
  };
  std::vector<WindowPeak> accepted;
  if (!windows.empty()) {
    const std::vector<int> path = smoothest_strong_path(windows, a.columns(), options.stiffness);
    for (size_t k = 0; k < windows.size(); ++k) {
      const auto [phi, peak] = lobe_peak(windows[k], path[k], a.columns() / 16);
      // A window whose own best peak lies off the path disagrees with its neighbours: it
      // gives way to them.
      const double best = *std::max_element(windows[k].score.begin(), windows[k].score.end());
      if (peak >= options.min_peak && peak >= options.path_peak_fraction * best)
        accepted.push_back({windows[k].colon_mm, phi, peak});
    }
  }
  if (accepted.empty()) {  // nothing to correlate: no rotation, and say so by the residual
    result.profile = RotationProfile({0.0}, {0.0});
    result.residual_mm = kPi * radius_mm / 2;
    return result;
  }
  for (size_t k = 1; k < accepted.size(); ++k)  // unwrap: each angle nearest its predecessor
    accepted[k].phi -= 2 * kPi * std::round((accepted[k].phi - accepted[k - 1].phi) / (2 * kPi));
  std::vector<double> knots, phi;
  const double sigma = 0.5 * options.smooth_mm;
  for (size_t k = 0; k < accepted.size(); ++k) {
    double sum = 0, weight = 0;
    for (size_t q = 0; q < accepted.size(); ++q) {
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
  for (const WindowPeak& w : accepted)
    sq += std::pow(w.phi - result.profile(w.colon_mm), 2), ++result.accepted;
  result.residual_mm = radius_mm * std::sqrt(sq / std::max(1, result.accepted));
  return result;
}

}  // namespace colonflat::exam
