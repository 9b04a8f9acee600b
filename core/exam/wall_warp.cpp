#include "core/exam/wall_warp.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "core/common/errors.hpp"

namespace colonflat::exam {
namespace {
constexpr double kTwoPi = 2 * std::numbers::pi;

struct Match {
  double d_theta = 0, d_colon = 0, ncc = 0;
};

// The patch of A around (row0, col0) against B around (predicted row of each A row + dr,
// col + shift + dk): the NCC of every offset, the best one refined by a parabola per axis.
std::optional<Match> match_patch(const WallChart& a, const WallChart& b, const ArcMap& along,
                                 int row0, int col0, double shift_cols, int patch_rows,
                                 int patch_cols, int search_rows, int search_cols) {
  const int cols = a.columns(), base_shift = int(std::lround(shift_cols));
  struct Cell {
    float va;
    int rb, cb;
  };
  std::vector<Cell> patch;
  for (int r = row0 - patch_rows; r <= row0 + patch_rows; ++r) {
    if (r < 0 || r >= a.rows() || !a.covered(r, 0)) continue;
    const int rb = int(std::lround(along(r * a.row_mm()) / b.row_mm()));
    for (int q = col0 - patch_cols; q <= col0 + patch_cols; ++q) {
      const int c = (q % cols + cols) % cols;
      patch.push_back({a.relief(r, c), rb, c + base_shift});
    }
  }
  const size_t full = size_t(2 * patch_rows + 1) * size_t(2 * patch_cols + 1);
  if (patch.size() < full * 7 / 10) return std::nullopt;
  double ma = 0, sa = 0;
  for (const Cell& p : patch) ma += p.va;
  ma /= double(patch.size());
  for (const Cell& p : patch) sa += (p.va - ma) * (p.va - ma);
  if (sa / double(patch.size()) < 1e-4) return std::nullopt;  // a smooth wall: nothing to match

  const int w = 2 * search_cols + 1;
  std::vector<double> ncc(size_t(2 * search_rows + 1) * size_t(w), -1.0);
  for (int dr = -search_rows; dr <= search_rows; ++dr)
    for (int dk = -search_cols; dk <= search_cols; ++dk) {
      double sb = 0, sbb = 0, sab = 0;
      int n = 0;
      for (const Cell& p : patch) {
        const int rb = p.rb + dr;
        if (rb < 0 || rb >= b.rows() || !b.covered(rb, 0)) continue;
        const double vb = b.relief(rb, ((p.cb + dk) % cols + cols) % cols);
        sb += vb, sbb += vb * vb, sab += (p.va - ma) * vb, ++n;
      }
      if (n < int(patch.size()) * 7 / 10) continue;
      const double var_b = sbb - sb * sb / n;
      if (var_b <= 0) continue;
      ncc[size_t(dr + search_rows) * w + size_t(dk + search_cols)] = sab / std::sqrt(sa * var_b);
    }
  const size_t best = size_t(std::max_element(ncc.begin(), ncc.end()) - ncc.begin());
  const int br = int(best / w) - search_rows, bk = int(best % w) - search_cols;
  auto refine = [&](int r, int k, int dr, int dk, int limit_r, int limit_k) {
    if (std::abs(r + dr) > limit_r || std::abs(k + dk) > limit_k || std::abs(r - dr) > limit_r ||
        std::abs(k - dk) > limit_k)
      return 0.0;
    const auto at = [&](int rr, int kk) {
      return ncc[size_t(rr + search_rows) * w + size_t(kk + search_cols)];
    };
    const double l = at(r - dr, k - dk), m = at(r, k), h = at(r + dr, k + dk);
    const double denom = l - 2 * m + h;
    return denom < 0 ? std::clamp(0.5 * (l - h) / denom, -0.5, 0.5) : 0.0;
  };
  const double fr = br + refine(br, bk, 1, 0, search_rows, search_cols);
  const double fk = bk + refine(br, bk, 0, 1, search_rows, search_cols);
  return Match{kTwoPi * (base_shift + fk - shift_cols) / cols, fr * b.row_mm(), ncc[best]};
}

}  // namespace

WallWarp::WallWarp(int rows, int columns, double row_step_mm, std::vector<double> d_theta,
                   std::vector<double> d_colon_mm, std::vector<double> sigma_mm)
    : rows_(rows),
      columns_(columns),
      row_step_mm_(row_step_mm),
      d_theta_(std::move(d_theta)),
      d_colon_(std::move(d_colon_mm)),
      sigma_(std::move(sigma_mm)) {
  const size_t n = size_t(std::max(rows, 0)) * size_t(std::max(columns, 0));
  if (rows < 1 || columns < 1 || !(row_step_mm > 0) || d_theta_.size() != n ||
      d_colon_.size() != n || sigma_.size() != n)
    throw InvalidInputError("a warp needs rows, columns ≥ 1, a positive step and a value per node");
  for (size_t k = 0; k < n; ++k)
    if (!std::isfinite(d_theta_[k]) || !std::isfinite(d_colon_[k]) || !std::isfinite(sigma_[k]))
      throw InvalidInputError("a warp's values must be finite (node " + std::to_string(k) + ")");
}

double WallWarp::bilinear(const std::vector<double>& field, const ChartPoint& a) const {
  if (field.empty()) return 0;
  const double y = std::clamp(a.colon_mm / row_step_mm_, 0.0, double(rows_ - 1));
  const double x = wrap_angle(a.theta) / kTwoPi * columns_ - 0.5;
  const int y0 = std::min(int(y), std::max(rows_ - 2, 0)), x0 = int(std::floor(x));
  const double fy = rows_ > 1 ? y - y0 : 0, fx = x - x0;
  double sum = 0;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const int r = std::min(y0 + dy, rows_ - 1), c = ((x0 + dx) % columns_ + columns_) % columns_;
      sum += (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * field[size_t(r) * columns_ + c];
    }
  return sum;
}

ChartPoint WallWarp::correction(const ChartPoint& a) const {
  return {bilinear(d_theta_, a), bilinear(d_colon_, a)};
}

double WallWarp::sigma_mm(const ChartPoint& a) const { return bilinear(sigma_, a); }

nlohmann::json WallWarp::to_json() const {
  return {{"rows", rows_},       {"columns", columns_},    {"row_step_mm", row_step_mm_},
          {"d_theta", d_theta_}, {"d_colon_mm", d_colon_}, {"sigma_mm", sigma_}};
}

WallWarp WallWarp::from_json(const nlohmann::json& json) {
  try {
    return WallWarp(json.at("rows").get<int>(), json.at("columns").get<int>(),
                    json.at("row_step_mm").get<double>(),
                    json.at("d_theta").get<std::vector<double>>(),
                    json.at("d_colon_mm").get<std::vector<double>>(),
                    json.at("sigma_mm").get<std::vector<double>>());
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInputError(std::string("a warp: ") + e.what());
  }
}

namespace {

// The node field's neighbours of (i, j): 3 × 3, periodic around, clamped along.
template <typename F>
void for_neighbours(int rows, int cols, int i, int j, F&& f) {
  for (int di = -1; di <= 1; ++di)
    for (int dj = -1; dj <= 1; ++dj) {
      const int r = i + di;
      if ((di == 0 && dj == 0) || r < 0 || r >= rows) continue;
      f(size_t(r) * cols + size_t((j + dj + cols) % cols));
    }
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

WarpResult refine_warp(const WallChart& a, const WallChart& b, const ArcMap& along,
                       const RotationProfile& around, double radius_mm,
                       const WarpOptions& options) {
  if (a.columns() != b.columns())
    throw InvalidInputError("the two series' charts have different columns");
  const int rows = std::max(1, int(std::floor(a.length_mm() / options.node_mm)) + 1);
  const int cols = options.node_columns, n = rows * cols;
  const double deg = a.columns() / 360.0;  // chart columns per degree
  const int patch_rows = int(std::lround(options.patch_mm / a.row_mm()));
  const int patch_cols = int(std::lround(options.patch_deg * deg));
  const int search_rows = int(std::lround(options.search_mm / b.row_mm()));
  const int search_cols = int(std::lround(options.search_deg * deg));

  std::vector<double> dt(n, 0), dc(n, 0), sigma(n, 0);
  std::vector<bool> matched(n, false);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      const double c = i * options.node_mm, theta = kTwoPi * (j + 0.5) / cols;
      const int row0 = int(std::lround(c / a.row_mm()));
      const int col0 = int(std::lround(theta / kTwoPi * a.columns() - 0.5));
      const double shift = around(c) / kTwoPi * a.columns();
      const auto m = match_patch(a, b, along, row0, col0, shift, patch_rows, patch_cols,
                                 search_rows, search_cols);
      if (!m || m->ncc < options.min_ncc) continue;
      const size_t k = size_t(i) * cols + j;
      dt[k] = m->d_theta, dc[k] = m->d_colon, matched[k] = true;
    }

  // Outliers: a match far from its matched neighbours' median is a fold matched to another.
  const auto distance_mm = [&](double t0, double c0, double t1, double c1) {
    return std::hypot((t0 - t1) * radius_mm, c0 - c1);
  };
  std::vector<bool> good = matched;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      const size_t k = size_t(i) * cols + j;
      if (!matched[k]) continue;
      std::vector<double> nt, nc;
      for_neighbours(rows, cols, i, j, [&](size_t q) {
        if (matched[q]) nt.push_back(dt[q]), nc.push_back(dc[q]);
      });
      if (nt.size() >= 3 && distance_mm(dt[k], dc[k], median(nt), median(nc)) > options.outlier_mm)
        good[k] = false;
    }
  // Fill what did not match from the neighbours, outwards, then average 3 × 3.
  std::vector<bool> known = good;
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<bool> next = known;
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) {
        const size_t k = size_t(i) * cols + j;
        if (known[k]) continue;
        double st = 0, sc = 0;
        int m = 0;
        for_neighbours(rows, cols, i, j, [&](size_t q) {
          if (known[q]) st += dt[q], sc += dc[q], ++m;
        });
        if (m == 0) continue;
        dt[k] = st / m, dc[k] = sc / m, next[k] = changed = true;
      }
    known.swap(next);
  }
  std::vector<double> st(n), sc(n);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      const size_t k = size_t(i) * cols + j;
      double t = dt[k], c = dc[k];
      int m = 1;
      for_neighbours(rows, cols, i, j, [&](size_t q) { t += dt[q], c += dc[q], ++m; });
      st[k] = t / m, sc[k] = c / m;
    }
  WarpResult result;
  result.nodes = n;
  double sq = 0;
  for (size_t k = 0; k < size_t(n); ++k)
    if (good[k]) {
      sigma[k] = std::max(1.0, distance_mm(dt[k], dc[k], st[k], sc[k]));
      sq += sigma[k] * sigma[k], ++result.matched;
    }
  // A node without its own match is as uncertain as twice its neighbours (at least 4 mm),
  // outwards from the matched ones; with no match anywhere, as uncertain as the search range.
  std::vector<bool> has = good;
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<bool> next = has;
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) {
        const size_t k = size_t(i) * cols + j;
        if (has[k]) continue;
        double s = 0;
        int m = 0;
        for_neighbours(rows, cols, i, j, [&](size_t q) {
          if (has[q]) s += sigma[q], ++m;
        });
        if (m == 0) continue;
        sigma[k] = std::max(4.0, 2 * s / m), next[k] = changed = true;
      }
    has.swap(next);
  }
  for (size_t k = 0; k < size_t(n); ++k)
    if (!has[k]) sigma[k] = std::hypot(options.search_mm, options.search_deg / 57.3 * radius_mm);
  result.residual_mm = result.matched > 0 ? std::sqrt(sq / result.matched) : 0;
  result.warp =
      WallWarp(rows, cols, options.node_mm, std::move(st), std::move(sc), std::move(sigma));
  return result;
}

}  // namespace colonflat::exam
