#include "core/centerline/smooth_curve.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <set>

#include "core/centerline/polyline.hpp"

namespace colonflat::centerline_detail {
namespace {
using Eigen::Vector3d;

constexpr int kDegree = 3;

// Linear interpolation of `values` given at increasing `at`, clamped at both ends.
template <typename T>
T interpolate(const std::vector<double>& at, const std::vector<T>& values, double x) {
  if (x <= at.front()) return values.front();
  if (x >= at.back()) return values.back();
  const size_t hi = size_t(std::upper_bound(at.begin(), at.end(), x) - at.begin());
  const double t = (x - at[hi - 1]) / std::max(at[hi] - at[hi - 1], 1e-12);
  return values[hi - 1] + t * (values[hi] - values[hi - 1]);
}

// Clamped knot vector on [0, length] with interior knots spaced about `spacing` apart.
std::vector<double> uniform_knots(double length, double spacing) {
  const int spans = std::max(1, int(std::lround(length / spacing)));
  std::vector<double> knots(kDegree, 0.0);
  for (int i = 0; i <= spans; ++i) knots.push_back(length * i / spans);
  knots.insert(knots.end(), kDegree, length);
  return knots;
}

// The curve densely evaluated, then resampled at uniform arc length; `param` is each sample's
// spline parameter.
struct Resampled {
  std::vector<Vector3d> points;
  std::vector<double> param;
};

Resampled resample(const CubicBSpline& curve, double spacing) {
  const double end = curve.knots().back();
  const int dense_n = std::max(2, int(std::ceil(end / std::min(0.2, spacing / 5)))) + 1;
  std::vector<Vector3d> dense(static_cast<size_t>(dense_n));
  std::vector<double> u(static_cast<size_t>(dense_n));
  for (int i = 0; i < dense_n; ++i) {
    u[size_t(i)] = end * i / (dense_n - 1);
    dense[size_t(i)] = curve(u[size_t(i)]);
  }
  const std::vector<double> s = chord_lengths(dense);
  const int n = std::max(1, int(std::lround(s.back() / spacing)));
  Resampled out;
  for (int k = 0; k <= n; ++k) {
    const double sk = s.back() * k / n;
    out.points.push_back(interpolate(s, dense, sk));
    out.param.push_back(interpolate(s, u, sk));
  }
  return out;
}

// Splits the knot spans around each parameter in `where` (and their neighbours) in two, unless
// they are already shorter than `min_span`. Returns false if no span could be split.
bool refine_knots(std::vector<double>& knots, const std::vector<double>& where, double min_span) {
  const size_t last = knots.size() - kDegree - 2;  // the last non-empty span
  std::set<double> added;
  for (double u : where) {
    const size_t s = CubicBSpline::span(knots, u);
    for (size_t t = std::max<size_t>(kDegree, s - 1); t <= std::min(last, s + 1); ++t)
      if (knots[t + 1] - knots[t] >= 2 * min_span) added.insert(0.5 * (knots[t] + knots[t + 1]));
  }
  if (added.empty()) return false;
  knots.insert(knots.end(), added.begin(), added.end());
  std::sort(knots.begin(), knots.end());
  return true;
}

}  // namespace

CubicBSpline::CubicBSpline(std::vector<double> knots, std::vector<Vector3d> control)
    : knots_(std::move(knots)), control_(std::move(control)) {}

size_t CubicBSpline::span(const std::vector<double>& knots, double u) {
  const size_t last = knots.size() - kDegree - 2;  // the last non-empty span
  if (u >= knots[last + 1]) return last;
  if (u <= knots[kDegree]) return kDegree;
  return size_t(std::upper_bound(knots.begin() + kDegree, knots.begin() + long(last) + 1, u) -
                knots.begin()) -
         1;
}

void CubicBSpline::basis(const std::vector<double>& knots, size_t s, double u, double n[4]) {
  double left[kDegree + 1], right[kDegree + 1];
  n[0] = 1.0;
  for (int j = 1; j <= kDegree; ++j) {
    left[j] = u - knots[s + 1 - size_t(j)];
    right[j] = knots[s + size_t(j)] - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      const double tmp = n[r] / (right[r + 1] + left[j - r]);
      n[r] = saved + right[r + 1] * tmp;
      saved = left[j - r] * tmp;
    }
    n[j] = saved;
  }
}

Vector3d CubicBSpline::operator()(double u) const {
  const size_t s = span(knots_, u);
  double n[4];
  basis(knots_, s, u, n);
  Vector3d p = Vector3d::Zero();
  for (int a = 0; a <= kDegree; ++a) p += n[a] * control_[s - kDegree + size_t(a)];
  return p;
}

CubicBSpline fit_bspline(const std::vector<double>& knots, const std::vector<double>& u,
                         const std::vector<Vector3d>& points) {
  const Eigen::Index nc = Eigen::Index(knots.size()) - kDegree - 1;
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(nc, nc);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nc, 3);
  for (size_t i = 0; i < u.size(); ++i) {
    const size_t s = CubicBSpline::span(knots, u[i]);
    double n[4];
    CubicBSpline::basis(knots, s, u[i], n);
    const Eigen::Index first = Eigen::Index(s) - kDegree;
    for (int a = 0; a <= kDegree; ++a) {
      rhs.row(first + a) += n[a] * points[i].transpose();
      for (int b = 0; b <= kDegree; ++b) normal(first + a, first + b) += n[a] * n[b];
    }
  }
  // Faint enough not to bias a fit that has data everywhere; it only fills empty spans.
  const double lambda = 1e-4 * double(u.size()) / double(nc);
  for (Eigen::Index i = 1; i + 1 < nc; ++i) {
    const Eigen::Index idx[3] = {i - 1, i, i + 1};
    const double w[3] = {1.0, -2.0, 1.0};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) normal(idx[a], idx[b]) += lambda * w[a] * w[b];
  }
  const Eigen::MatrixXd c = normal.ldlt().solve(rhs);
  std::vector<Vector3d> control(static_cast<size_t>(nc));
  for (Eigen::Index i = 0; i < nc; ++i) control[size_t(i)] = c.row(i).transpose();
  return {knots, std::move(control)};
}

std::vector<Vector3d> smooth_path(const std::vector<Vector3d>& points,
                                  const std::vector<double>& point_dfb,
                                  const std::function<double(const Vector3d&)>& dfb,
                                  const SmoothingOptions& options) {
  const std::vector<double> u = chord_lengths(points);
  const double mean_step = u.back() / double(points.size() - 1);
  std::vector<double> knots = uniform_knots(u.back(), options.knot_spacing_mm);
  Resampled samples;
  for (int round = 0;; ++round) {
    samples = resample(fit_bspline(knots, u, points), options.sample_spacing_mm);
    std::vector<double> leaving;
    for (size_t k = 0; k < samples.points.size(); ++k) {
      const double needed =
          options.min_clearance_fraction * interpolate(u, point_dfb, samples.param[k]);
      if (dfb(samples.points[k]) < needed) leaving.push_back(samples.param[k]);
    }
    if (leaving.empty() || round == options.max_refinements) break;
    if (!refine_knots(knots, leaving, mean_step)) break;
  }
  return samples.points;
}

}  // namespace colonflat::centerline_detail
