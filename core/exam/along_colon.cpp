#include "core/exam/along_colon.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>

#include "core/common/errors.hpp"

namespace colonflat::exam {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double piecewise(const std::vector<double>& x, const std::vector<double>& y, double t) {
  size_t k = size_t(std::upper_bound(x.begin(), x.end(), t) - x.begin());
  k = std::clamp<size_t>(k, 1, x.size() - 1);
  const double dx = x[k] - x[k - 1];
  return y[k - 1] + (dx > 0 ? (y[k] - y[k - 1]) * (t - x[k - 1]) / dx : 0.0);
}

// The landmarks of one anatomy, in colon mm: the region boundaries and the flexures' middles.
std::vector<double> landmarks_of(const ColonAnatomy& anatomy) {
  std::vector<double> marks;
  for (size_t k = 0; k < anatomy.regions.size(); ++k) {
    const AnatomicalInterval& r = anatomy.regions[k];
    if (k > 0) marks.push_back(r.start_mm);
    if (r.region == ColonRegion::kSplenicFlexure || r.region == ColonRegion::kHepaticFlexure)
      marks.push_back(0.5 * (r.start_mm + r.end_mm));
  }
  return marks;
}

// Per row: the rotation-invariant signature of its relief — the row's mean and the magnitudes
// of its first circular harmonics — averaged over `window` rows; empty where the row is not
// covered.
std::vector<std::vector<double>> fold_signatures(const WallChart& chart, int harmonics,
                                                 int window) {
  const int rows = chart.rows(), cols = chart.columns();
  std::vector<std::vector<double>> raw(rows);
  for (int r = 0; r < rows; ++r) {
    if (!chart.covered(r, 0)) continue;
    std::vector<double> sig(size_t(harmonics) + 1, 0.0);
    for (int k = 0; k <= harmonics; ++k) {
      std::complex<double> sum = 0;
      for (int c = 0; c < cols; ++c)
        sum += double(chart.relief(r, c)) * std::polar(1.0, -2 * std::numbers::pi * k * c / cols);
      sig[k] = k == 0 ? sum.real() / cols : std::abs(sum) / cols;
    }
    raw[r] = std::move(sig);
  }
  std::vector<std::vector<double>> out(rows);
  for (int r = 0; r < rows; ++r) {
    if (raw[r].empty()) continue;
    std::vector<double> mean(raw[r].size(), 0.0);
    int n = 0;
    for (int q = std::max(0, r - window / 2); q <= std::min(rows - 1, r + window / 2); ++q) {
      if (raw[q].empty()) continue;
      for (size_t k = 0; k < mean.size(); ++k) mean[k] += raw[q][k];
      ++n;
    }
    for (double& m : mean) m /= n;
    out[r] = std::move(mean);
  }
  return out;
}

// Scales each signature dimension by its spread over both series, so that every harmonic
// counts alike.
void normalise(std::vector<std::vector<double>>& a, std::vector<std::vector<double>>& b) {
  const size_t dims = [&] {
    for (const auto* s : {&a, &b})
      for (const auto& v : *s)
        if (!v.empty()) return v.size();
    return size_t(0);
  }();
  for (size_t k = 0; k < dims; ++k) {
    double sum = 0, sq = 0;
    int n = 0;
    for (const auto* s : {&a, &b})
      for (const auto& v : *s)
        if (!v.empty()) sum += v[k], sq += v[k] * v[k], ++n;
    const double mean = sum / n, sd = std::sqrt(std::max(sq / n - mean * mean, 1e-18));
    for (auto* s : {&a, &b})
      for (auto& v : *s)
        if (!v.empty()) v[k] = (v[k] - mean) / sd;
  }
}

// Slope-constrained DTW of A's rows against B's within `band` rows of `guide` (B's row of each
// A row): steps (1,1), (1,2), (2,1), a row without wall costing as much as an average
// mismatch, a pull towards the guide. Returns B's row for every A row.
std::vector<double> warp_path(const std::vector<std::vector<double>>& sa,
                              const std::vector<std::vector<double>>& sb,
                              const std::vector<double>& guide, int band, double pull_weight) {
  const int na = int(sa.size()), nb = int(sb.size()), width = 2 * band + 1;
  auto cost = [&](int i, int j) {
    const double pull = pull_weight * std::pow((j - guide[i]) / band, 2);
    if (sa[i].empty() || sb[j].empty()) return 1.0 + pull;
    double d = 0;
    for (size_t k = 0; k < sa[i].size(); ++k) d += std::pow(sa[i][k] - sb[j][k], 2);
    return std::min(d / double(sa[i].size()), 4.0) + pull;
  };
  std::vector<double> acc(size_t(na) * width, kInf);
  std::vector<int8_t> step(size_t(na) * width, -1);  // 0: (1,1), 1: (1,2), 2: (2,1)
  auto lo = [&](int i) { return int(std::lround(guide[i])) - band; };
  auto at = [&](int i, int j) -> double& { return acc[size_t(i) * width + (j - lo(i))]; };
  auto inside = [&](int i, int j) {
    return i >= 0 && j >= 0 && j < nb && j - lo(i) >= 0 && j - lo(i) < width;
  };
  for (int j = 0; j < nb; ++j)
    if (inside(0, j) && j <= band) at(0, j) = cost(0, j) + 0.5 * j;  // B may start a little later
  for (int i = 1; i < na; ++i)
    for (int j = std::max(0, lo(i)); j < std::min(nb, lo(i) + width); ++j) {
      const double c = cost(i, j);
      double best = kInf;
      int8_t how = -1;
      if (inside(i - 1, j - 1) && at(i - 1, j - 1) + c < best) best = at(i - 1, j - 1) + c, how = 0;
      if (inside(i - 1, j - 2) && at(i - 1, j - 2) + c + cost(i, j - 1) < best)
        best = at(i - 1, j - 2) + c + cost(i, j - 1), how = 1;
      if (inside(i - 2, j - 1) && at(i - 2, j - 1) + c + cost(i - 1, j) < best)
        best = at(i - 2, j - 1) + c + cost(i - 1, j), how = 2;
      if (how < 0) continue;
      at(i, j) = best;
      step[size_t(i) * width + (j - lo(i))] = how;
    }
  int j = -1;
  double best = kInf;
  for (int q = std::max(0, lo(na - 1)); q < std::min(nb, lo(na - 1) + width); ++q)
    if (at(na - 1, q) + 0.5 * (nb - 1 - q) < best) best = at(na - 1, q) + 0.5 * (nb - 1 - q), j = q;
  if (j < 0) return guide;  // the band holds no path: keep the landmarks' map
  std::vector<double> path(na);
  for (int i = na - 1; i >= 0;) {
    path[i] = j;
    const int8_t how = step[size_t(i) * width + (j - lo(i))];
    if (i == 0 || how < 0) break;
    if (how == 2) path[i - 1] = j;  // the skipped A row maps to the same B row
    i -= how == 2 ? 2 : 1;
    j -= how == 1 ? 2 : 1;
  }
  return path;
}

}  // namespace

ArcMap::ArcMap(std::vector<double> from, std::vector<double> to)
    : from_(std::move(from)), to_(std::move(to)) {
  if (from_.size() != to_.size() || from_.size() < 2)
    throw InvalidInputError("an arc map needs at least two knots, as many in `from` as in `to`");
  for (size_t k = 0; k < from_.size(); ++k) {
    if (!std::isfinite(from_[k]) || !std::isfinite(to_[k]))
      throw InvalidInputError("an arc map's knots must be finite");
    if (k > 0 && (from_[k] <= from_[k - 1] || to_[k] < to_[k - 1]))
      throw InvalidInputError("an arc map's knots must increase (knot " + std::to_string(k) + ")");
  }
}

double ArcMap::operator()(double from_mm) const { return piecewise(from_, to_, from_mm); }

double ArcMap::inverse(double to_mm) const {
  // `to` may hold equal neighbours: take the first knot pair that brackets to_mm.
  size_t k = size_t(std::upper_bound(to_.begin(), to_.end(), to_mm) - to_.begin());
  k = std::clamp<size_t>(k, 1, to_.size() - 1);
  const double dy = to_[k] - to_[k - 1];
  return from_[k - 1] + (dy > 0 ? (from_[k] - from_[k - 1]) * (to_mm - to_[k - 1]) / dy : 0.0);
}

nlohmann::json ArcMap::to_json() const { return {{"from", from_}, {"to", to_}}; }

ArcMap ArcMap::from_json(const nlohmann::json& json) {
  try {
    return ArcMap(json.at("from").get<std::vector<double>>(),
                  json.at("to").get<std::vector<double>>());
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInputError(std::string("an arc map: ") + e.what());
  }
}

ArcMap landmark_map(const ColonAnatomy& a, double length_a_mm, const ColonAnatomy& b,
                    double length_b_mm) {
  std::vector<double> from{0}, to{0};
  const std::vector<double> ma = landmarks_of(a), mb = landmarks_of(b);
  if (ma.size() == mb.size())
    for (size_t k = 0; k < ma.size(); ++k)
      if (ma[k] > from.back() && mb[k] >= to.back() && ma[k] < length_a_mm && mb[k] < length_b_mm)
        from.push_back(ma[k]), to.push_back(mb[k]);
  from.push_back(std::max(length_a_mm, from.back() + 1e-6));
  to.push_back(std::max(length_b_mm, to.back()));
  return ArcMap(std::move(from), std::move(to));
}

AlongResult align_along_colon(const WallChart& a, const ColonAnatomy& anatomy_a, const WallChart& b,
                              const ColonAnatomy& anatomy_b, const AlongOptions& options) {
  if (a.rows() < 2 || b.rows() < 2) throw InvalidInputError("a series' chart has no rows");
  AlongResult result;
  const ArcMap guide_map = landmark_map(anatomy_a, a.length_mm(), anatomy_b, b.length_mm());
  result.landmarks = int(guide_map.from().size());

  const int window = std::max(1, int(std::lround(options.signature_mm / a.row_mm())));
  auto sa = fold_signatures(a, options.harmonics, window);
  auto sb = fold_signatures(b, options.harmonics, window);
  normalise(sa, sb);
  std::vector<double> guide(a.rows());
  for (int i = 0; i < a.rows(); ++i)
    guide[i] = std::clamp(guide_map(i * a.row_mm()) / b.row_mm(), 0.0, double(b.rows() - 1));
  const int band = std::max(2, int(std::lround(options.band_mm / b.row_mm())));
  const std::vector<double> path =
      warp_path(sa, sb, guide, band, result.landmarks > 2 ? options.pull : options.pull_ends_only);

  // Smooth the path by a local straight-line fit (unbiased at the colon's ends, where a moving
  // average would lag), keep it monotone, and knot it every few mm.
  const int half = std::max(1, int(std::lround(0.5 * options.smooth_mm / a.row_mm())));
  std::vector<double> smooth(a.rows());
  for (int i = 0; i < a.rows(); ++i) {
    double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int q = std::max(0, i - half); q <= std::min(a.rows() - 1, i + half); ++q) {
      const double x = q - i;
      n += 1, sx += x, sy += path[q], sxx += x * x, sxy += x * path[q];
    }
    const double det = n * sxx - sx * sx;
    const double at_i = det > 0 ? (sy * sxx - sx * sxy) / det : sy / n;  // the fit's intercept
    smooth[i] = std::clamp(at_i, 0.0, double(b.rows() - 1)) * b.row_mm();
    if (i > 0) smooth[i] = std::max(smooth[i], smooth[i - 1]);
  }
  std::vector<double> from, to;
  double sq = 0;
  for (int i = 0; i < a.rows(); ++i) {
    sq += std::pow(path[i] * b.row_mm() - smooth[i], 2);
    if (i % 5 == 0 || i == a.rows() - 1) from.push_back(i * a.row_mm()), to.push_back(smooth[i]);
  }
  result.map = ArcMap(std::move(from), std::move(to));
  result.along_residual_mm = std::sqrt(sq / a.rows());

  double lsq = 0;
  int n = 0;
  for (size_t k = 1; k + 1 < guide_map.from().size(); ++k, ++n)
    lsq += std::pow(guide_map.to()[k] - result.map(guide_map.from()[k]), 2);
  result.landmark_residual_mm = n > 0 ? std::sqrt(lsq / n) : 0;
  return result;
}

}  // namespace colonflat::exam
