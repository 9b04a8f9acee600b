#pragma once
// Procedural relief charts for the registration's tests: a wall with folds (sectors of
// negative relief at random places along and around), seen once as it is (series A) and once
// moved by a known map (series B): a monotone stretch along the colon, a rotation that varies
// along it and, optionally, a local shift — the truth every step is checked against.
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <vector>

#include "core/exam/wall_chart.hpp"

namespace colonflat::exam::testing {

struct Fold {
  double s_mm, theta, half_width_rad, depth;
};

inline std::vector<Fold> random_folds(double length_mm, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> gap(12, 30), angle(0, 2 * std::numbers::pi),
      width(0.6, 1.6), depth(0.15, 0.4);
  std::vector<Fold> folds;
  for (double s = gap(rng); s < length_mm; s += gap(rng)) {
    folds.push_back({s, angle(rng), width(rng), depth(rng)});
    if (rng() % 3 == 0) folds.push_back({s + 2, angle(rng), width(rng), depth(rng)});
  }
  return folds;
}

/// The relief of the folds at material coordinates (θ, s).
inline double fold_relief(const std::vector<Fold>& folds, double theta, double s) {
  double r = 0;
  for (const Fold& f : folds) {
    const double ds = (s - f.s_mm) / 2.0;
    if (std::abs(ds) > 4) continue;
    double dt = std::remainder(theta - f.theta, 2 * std::numbers::pi) / f.half_width_rad;
    if (std::abs(dt) >= 1) continue;
    r -= f.depth * std::exp(-ds * ds) * (0.5 + 0.5 * std::cos(std::numbers::pi * dt));
  }
  return r;
}

/// A truth map from A's chart to B's: colon mm through `along`, θ + `around`(c).
struct TruthMap {
  std::function<double(double)> along;   ///< monotone
  std::function<double(double)> around;  ///< radians
};

/// The chart of a wall `length_mm` long seen through `map` (the identity for series A):
/// B's cell (θ_b, c_b) shows the material point (θ_b − around(s), s) with along(s) = c_b.
inline WallChart chart_through(const std::vector<Fold>& folds, double length_mm, int columns,
                               const TruthMap& map) {
  const double end = map.along(length_mm);
  const int rows = int(std::floor(end)) + 1;
  std::vector<float> relief(size_t(rows) * columns);
  double s = 0;
  for (int r = 0; r < rows; ++r) {
    while (s < length_mm && map.along(s) < r) s += 0.01;  // along is monotone: walk up to c_b
    for (int c = 0; c < columns; ++c) {
      const double theta = 2 * std::numbers::pi * (c + 0.5) / columns;
      relief[size_t(r) * columns + c] = float(fold_relief(folds, theta - map.around(s), s));
    }
  }
  return wall_chart_from_relief(std::move(relief), rows, columns, 1.0);
}

inline TruthMap identity_map() {
  return {[](double s) { return s; }, [](double) { return 0.0; }};
}

/// The colon stretched by `stretch` over [a, b] (smoothly), rolled by `roll` there on top of a
/// constant `offset` (a different cut).
inline TruthMap moved_map(double a, double b, double stretch, double offset, double roll) {
  auto bump = [a, b](double s) {  // 0 before a, 1 after b, a smooth step between
    const double t = std::clamp((s - a) / (b - a), 0.0, 1.0);
    return t - std::sin(2 * std::numbers::pi * t) / (2 * std::numbers::pi);
  };
  return {[=](double s) { return s + (stretch - 1) * (b - a) * bump(s); },
          [=](double s) {
            const double t = std::clamp((s - a) / (b - a), 0.0, 1.0);
            return offset + roll * std::pow(std::sin(std::numbers::pi * t), 2);
          }};
}

}  // namespace colonflat::exam::testing
