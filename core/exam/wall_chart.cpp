#include "core/exam/wall_chart.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"

namespace colonflat::exam {
namespace {
using Eigen::Vector3d;
using Eigen::Vector3f;
constexpr double kTwoPi = 2 * std::numbers::pi;
const float kNaN = std::numeric_limits<float>::quiet_NaN();

float median_of(std::vector<float> v) {
  if (v.empty()) return kNaN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Arclength along the segment as a function of v: the vertices' camera arclengths binned by v
// (1 mm bins), each bin's median, made non-decreasing, empty bins interpolated. Returns the
// arclength at v = 0, 1, …, ceil(H) mm.
std::vector<double> arclength_of_v(const FlatMeshFile& flat) {
  const int bins = int(std::ceil(flat.height_mm)) + 1;
  std::vector<std::vector<float>> in_bin(bins);
  for (size_t i = 0; i < flat.uv.size(); ++i) {
    const int b = std::clamp(int(std::lround(flat.uv[i].y())), 0, bins - 1);
    in_bin[b].push_back(flat.arclength_mm[i]);
  }
  std::vector<double> s(bins, std::numeric_limits<double>::quiet_NaN());
  for (int b = 0; b < bins; ++b)
    if (!in_bin[b].empty()) s[b] = median_of(std::move(in_bin[b]));
  int last = -1;  // fill empty bins linearly between their neighbours (or hold the ends)
  for (int b = 0; b < bins; ++b) {
    if (std::isnan(s[b])) continue;
    for (int g = last + 1; g < b; ++g)
      s[g] = last < 0 ? s[b] : s[last] + (s[b] - s[last]) * double(g - last) / double(b - last);
    last = b;
  }
  if (last < 0) throw InvalidInputError("a flat mesh without vertices");
  for (int g = last + 1; g < bins; ++g) s[g] = s[last];
  for (int b = 1; b < bins; ++b) s[b] = std::max(s[b], s[b - 1]);
  return s;
}

double interpolate(const std::vector<double>& table, double x) {
  const double t = std::clamp(x, 0.0, double(table.size() - 1));
  const size_t i = std::min(size_t(t), table.size() - 2);
  return table[i] + (table[i + 1] - table[i]) * (t - double(i));
}

// The first x with table(x) ≥ y, linear between entries (table non-decreasing).
double invert(const std::vector<double>& table, double y) {
  if (y <= table.front()) return 0;
  if (y >= table.back()) return double(table.size() - 1);
  const size_t i = size_t(std::lower_bound(table.begin(), table.end(), y) - table.begin());
  const double a = table[i - 1], b = table[i];
  return double(i - 1) + (b > a ? (y - a) / (b - a) : 0.0);
}

struct VertexOnChart {
  double x, y;  // column and row coordinates (cell centres at integers)
  Vector3f position, axis;
  float radial;
};

}  // namespace

double wrap_angle(double theta) {
  double t = std::fmod(theta, kTwoPi);
  return t < 0 ? t + kTwoPi : t;
}

double ChartSegment::v_at_colon(double colon_mm) const {
  return interpolate(v_at, (colon_mm - start_mm) / step_mm);
}

double ChartSegment::colon_at_v(double v_mm) const {
  return start_mm + step_mm * invert(v_at, std::clamp(v_mm, 0.0, height_mm));
}

float WallChart::relief(int row, int column) const {
  return relief_[size_t(row) * size_t(columns_) + size_t(column)];
}

bool WallChart::covered(int row, int column) const { return !std::isnan(relief(row, column)); }

const ChartSegment* WallChart::segment_at(double colon_mm) const {
  for (const auto& s : segments_)
    if (colon_mm >= s.start_mm && colon_mm <= s.end_mm) return &s;
  return nullptr;
}

ChartPoint WallChart::chart_point(int id, double u_mm, double v_mm) const {
  return chart_point_of(segments_, id, u_mm, v_mm);
}

ChartPoint chart_point_of(const std::vector<ChartSegment>& segments, int id, double u_mm,
                          double v_mm) {
  if (!std::isfinite(u_mm) || !std::isfinite(v_mm))
    throw InvalidInputError("the point (u, v) is not finite");
  for (const auto& s : segments)
    if (s.id == id)
      return {kTwoPi * std::clamp(u_mm, 0.0, s.width_mm) / s.width_mm, s.colon_at_v(v_mm)};
  throw InvalidInputError("the series has no flattened segment " + std::to_string(id));
}

nlohmann::json to_json(const ChartSegment& s) {
  return {{"id", s.id},
          {"width_mm", s.width_mm},
          {"height_mm", s.height_mm},
          {"start_mm", s.start_mm},
          {"end_mm", s.end_mm},
          {"step_mm", s.step_mm},
          {"v_at", s.v_at}};
}

ChartSegment chart_segment_from_json(const nlohmann::json& json) {
  ChartSegment s;
  try {
    s = {json.at("id").get<int>(),           json.at("width_mm").get<double>(),
         json.at("height_mm").get<double>(), json.at("start_mm").get<double>(),
         json.at("end_mm").get<double>(),    json.at("v_at").get<std::vector<double>>(),
         json.at("step_mm").get<double>()};
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInputError(std::string("a chart segment: ") + e.what());
  }
  if (!(s.width_mm > 0) || !(s.height_mm > 0) || !(s.step_mm > 0) || s.v_at.size() < 2 ||
      !(s.end_mm >= s.start_mm))
    throw InvalidInputError("chart segment " + std::to_string(s.id) +
                            ": needs a positive rectangle and step, end ≥ start, ≥ 2 v values");
  return s;
}

double WallChart::row_with_wall(double colon_mm) const {
  const double y = std::clamp(colon_mm / row_mm_, 0.0, double(rows_ - 1));
  // A segment's end vertex lies on its last row or a fraction of a row before it: a point
  // within a row of the segment's end is its wall's last row.
  for (size_t k = 0; k < segments_.size() && k < wall_rows_.size(); ++k)
    if (y >= wall_rows_[k].first - 1 && y <= wall_rows_[k].second + 1)
      return std::clamp(y, double(wall_rows_[k].first), double(wall_rows_[k].second));
  return y;
}

std::optional<Vector3d> WallChart::bilinear(const std::vector<Vector3f>& field,
                                            const ChartPoint& p) const {
  if (field.empty()) return std::nullopt;
  const double x = wrap_angle(p.theta) / kTwoPi * columns_ - 0.5;
  const double y = row_with_wall(p.colon_mm);
  const int x0 = int(std::floor(x)), y0 = std::min(int(y), std::max(0, rows_ - 2));
  const double fx = x - x0, fy = rows_ > 1 ? y - y0 : 0;
  Vector3d sum = Vector3d::Zero();
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const double weight = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
      if (weight == 0) continue;  // a corner beyond the last row or column weighs nothing
      const int r = std::min(y0 + dy, rows_ - 1), c = ((x0 + dx) % columns_ + columns_) % columns_;
      const Vector3f& value = field[size_t(r) * size_t(columns_) + size_t(c)];
      if (std::isnan(value.x())) return std::nullopt;
      sum += weight * value.cast<double>();
    }
  return sum;
}

std::optional<Vector3d> WallChart::position_lps(const ChartPoint& p) const {
  return bilinear(position_, p);
}

std::optional<Vector3d> WallChart::inward_lps(const ChartPoint& p) const {
  const auto wall = bilinear(position_, p), axis = bilinear(axis_, p);
  if (!wall || !axis || (*axis - *wall).norm() == 0) return std::nullopt;
  return (*axis - *wall).normalized();
}

std::optional<Eigen::Matrix3d> WallChart::frame_lps(const ChartPoint& p) const {
  // The centerline's direction from its points a few rows either side: one-sided at a
  // segment's ends, where the rows beyond hold no wall.
  constexpr double kRows = 3;
  auto axis_at = [&](double c) {
    const auto q = bilinear(axis_, {p.theta, c});
    return q ? q : bilinear(axis_, p);
  };
  const auto ahead = axis_at(p.colon_mm + kRows * row_mm_),
             behind = axis_at(p.colon_mm - kRows * row_mm_), inward = inward_lps(p);
  if (!ahead || !behind || !inward) return std::nullopt;
  const Vector3d along = *ahead - *behind;
  const Vector3d normal = *inward - inward->dot(along.normalized()) * along.normalized();
  if (along.norm() == 0 || normal.norm() < 1e-6) return std::nullopt;
  Eigen::Matrix3d frame;
  frame.col(0) = along.normalized();
  frame.col(2) = normal.normalized();
  frame.col(1) = frame.col(2).cross(frame.col(0));
  return frame;
}

namespace {

// Fills each row's holes of up to `max_cells` cells (slivers the raster missed) from the nearest
// covered cell of the row, so that a bilinear lookup does not fail on them.
void fill_small_holes(std::vector<float>& radial, std::vector<Vector3f>& position,
                      std::vector<Vector3f>& axis, int rows, int columns, int max_cells) {
  for (int r = 0; r < rows; ++r) {
    const size_t base = size_t(r) * size_t(columns);
    std::vector<int> nearest(columns, -1);
    for (int c = 0; c < columns; ++c) {
      if (!std::isnan(radial[base + c])) continue;
      for (int d = 1; d <= max_cells && nearest[c] < 0; ++d)
        for (int c2 : {(c + d) % columns, (c - d + columns) % columns})
          if (!std::isnan(radial[base + c2]) && nearest[c] < 0) nearest[c] = c2;
    }
    for (int c = 0; c < columns; ++c)
      if (nearest[c] >= 0) {
        radial[base + c] = radial[base + nearest[c]];
        position[base + c] = position[base + nearest[c]];
        axis[base + c] = axis[base + nearest[c]];
      }
  }
}

// The first and last row of `segment`'s span that its raster put wall on.
std::pair<int, int> rows_with_wall(const std::vector<float>& radial, int columns,
                                   const ChartSegment& segment, double row_mm) {
  const int rows = int(radial.size() / size_t(columns));
  std::pair<int, int> out{std::max(0, int(std::floor(segment.start_mm / row_mm)) - 1),
                          std::min(rows - 1, int(std::ceil(segment.end_mm / row_mm)) + 1)};
  auto has_wall = [&](int r) {
    for (int c = 0; c < columns; ++c)
      if (!std::isnan(radial[size_t(r) * size_t(columns) + size_t(c)])) return true;
    return false;
  };
  while (out.first < out.second && !has_wall(out.first)) ++out.first;
  while (out.second > out.first && !has_wall(out.second)) --out.second;
  return out;
}

}  // namespace

WallChart wall_chart(const StudyWall& wall, const WallChartOptions& options) {
  if (!(options.row_mm > 0) || options.columns < 8)
    throw InvalidInputError("the wall chart needs row_mm > 0 and at least 8 columns");
  WallChart chart;
  chart.row_mm_ = options.row_mm;
  chart.columns_ = options.columns;
  chart.length_mm_ = wall.colon.layout.length_mm;
  chart.rows_ = int(std::floor(chart.length_mm_ / options.row_mm)) + 1;
  const size_t cells = size_t(chart.rows_) * size_t(chart.columns_);
  std::vector<float> radial(cells, kNaN);
  // NaN where the raster puts no wall; a ragged row's wall still answers position lookups.
  chart.position_.assign(cells, Vector3f::Constant(kNaN));
  chart.axis_.assign(cells, Vector3f::Constant(kNaN));

  for (const StudyWall::Segment& seg : wall.segments) {
    const FlatMeshFile& flat = seg.flat;
    if (flat.uv.empty() || flat.triangles.empty())
      throw InvalidInputError("flattened segment " + std::to_string(seg.id) + " has no wall");
    const ColonSpan& span = wall.colon.layout.span(seg.id);
    const std::vector<double> s_of_v = arclength_of_v(flat);
    ChartSegment cs{
        seg.id, flat.width_mm, flat.height_mm, span.start_mm, span.start_mm + s_of_v.back(),
        {},     options.row_mm};
    for (double c = cs.start_mm; c <= cs.end_mm + 1e-9; c += options.row_mm)
      cs.v_at.push_back(std::min(invert(s_of_v, c - cs.start_mm), flat.height_mm));
    if (cs.v_at.size() < 2) cs.v_at.push_back(flat.height_mm);

    std::vector<VertexOnChart> on_chart(flat.uv.size());
    for (size_t i = 0; i < flat.uv.size(); ++i) {
      const Vector3f axis = seg.centerline.point_at(flat.arclength_mm[i]).cast<float>();
      on_chart[i] = {flat.uv[i].x() / flat.width_mm * chart.columns_ - 0.5,
                     (span.start_mm + interpolate(s_of_v, flat.uv[i].y())) / options.row_mm,
                     flat.position_lps[i], axis, (flat.position_lps[i] - axis).norm()};
    }
    for (const auto& t : flat.triangles) {
      const VertexOnChart &a = on_chart[t[0]], &b = on_chart[t[1]], &c = on_chart[t[2]];
      const double det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
      if (std::abs(det) < 1e-12) continue;
      const int x0 = int(std::ceil(std::min({a.x, b.x, c.x}))),
                x1 = int(std::floor(std::max({a.x, b.x, c.x})));
      const int y0 = std::max(0, int(std::ceil(std::min({a.y, b.y, c.y})))),
                y1 = std::min(chart.rows_ - 1, int(std::floor(std::max({a.y, b.y, c.y}))));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const double wb = ((x - a.x) * (c.y - a.y) - (c.x - a.x) * (y - a.y)) / det;
          const double wc = ((b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y)) / det;
          const double wa = 1 - wb - wc;
          if (wa < -1e-9 || wb < -1e-9 || wc < -1e-9) continue;
          const size_t cell = size_t(y) * size_t(chart.columns_) +
                              size_t((x % chart.columns_ + chart.columns_) % chart.columns_);
          radial[cell] = float(wa * a.radial + wb * b.radial + wc * c.radial);
          chart.position_[cell] =
              float(wa) * a.position + float(wb) * b.position + float(wc) * c.position;
          chart.axis_[cell] = float(wa) * a.axis + float(wb) * b.axis + float(wc) * c.axis;
        }
    }
    chart.wall_rows_.push_back(rows_with_wall(radial, chart.columns_, cs, options.row_mm));
    chart.segments_.push_back(std::move(cs));
  }
  fill_small_holes(radial, chart.position_, chart.axis_, chart.rows_, chart.columns_, 3);

  chart.radius_.assign(chart.rows_, kNaN);
  chart.relief_.assign(cells, kNaN);
  for (int r = 0; r < chart.rows_; ++r) {
    const auto row = radial.begin() + ptrdiff_t(r) * chart.columns_;
    std::vector<float> covered;
    for (auto it = row; it != row + chart.columns_; ++it)
      if (!std::isnan(*it)) covered.push_back(*it);
    // A row the raster met only in part (a segment's ragged end) is no wall to match by.
    if (covered.size() < size_t(chart.columns_) * 3 / 4) {
      std::fill(row, row + chart.columns_, kNaN);
      continue;
    }
    const float radius = median_of(covered);
    chart.radius_[r] = radius;
    for (int c = 0; c < chart.columns_; ++c)
      chart.relief_[size_t(r) * chart.columns_ + c] = (row[c] - radius) / radius;
  }
  return chart;
}

WallChart wall_chart_from_relief(std::vector<float> relief, int rows, int columns, double row_mm) {
  if (rows < 2 || columns < 8 || !(row_mm > 0) || relief.size() != size_t(rows) * size_t(columns))
    throw InvalidInputError(
        "a relief chart needs rows ≥ 2, columns ≥ 8, row_mm > 0 and "
        "rows × columns values");
  WallChart chart;
  chart.rows_ = rows;
  chart.columns_ = columns;
  chart.row_mm_ = row_mm;
  chart.length_mm_ = (rows - 1) * row_mm;
  chart.relief_ = std::move(relief);
  chart.radius_.assign(rows, 1.0f);
  ChartSegment s{1, kTwoPi, chart.length_mm_, 0, chart.length_mm_, {}, row_mm};
  for (int r = 0; r < rows; ++r) s.v_at.push_back(r * row_mm);
  chart.wall_rows_.push_back({0, rows - 1});
  chart.segments_.push_back(std::move(s));
  return chart;
}

}  // namespace colonflat::exam
