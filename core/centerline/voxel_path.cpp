#include "core/centerline/voxel_path.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "core/centerline/polyline.hpp"
#include "core/common/errors.hpp"

namespace colonflat::centerline_detail {
namespace {

// Dial's bucket queue for Dijkstra on integer edge costs: every key in the queue lies within
// [current, current + max_edge], so max_edge + 1 circular buckets hold them all, and a push or
// a pop costs O(1) instead of a heap's O(log n).
class BucketQueue {
 public:
  explicit BucketQueue(uint64_t max_edge) : buckets_(size_t(max_edge) + 1) {}
  [[nodiscard]] bool empty() const { return count_ == 0; }
  void push(uint64_t key, int32_t node) {
    buckets_[size_t(key % buckets_.size())].push_back(node);
    ++count_;
  }
  std::pair<uint64_t, int32_t> pop() {
    while (buckets_[size_t(current_ % buckets_.size())].empty()) ++current_;
    auto& bucket = buckets_[size_t(current_ % buckets_.size())];
    const int32_t node = bucket.back();
    bucket.pop_back();
    --count_;
    return {current_, node};
  }

 private:
  std::vector<std::vector<int32_t>> buckets_;
  uint64_t current_ = 0;
  size_t count_ = 0;
};

int32_t farthest_reached(const ShortestPaths& paths) {
  int32_t best = -1;
  uint64_t best_cost = 0;
  for (size_t n = 0; n < paths.cost.size(); ++n)
    if (paths.cost[n] != ShortestPaths::kUnreached && (best < 0 || paths.cost[n] > best_cost))
      best_cost = paths.cost[n], best = int32_t(n);
  return best;
}

}  // namespace

ShortestPaths shortest_paths(const SegmentField& field, int32_t source,
                             const std::vector<float>& weight, int32_t target) {
  const bool weighted = !weight.empty();
  double min_step = std::numeric_limits<double>::infinity(), max_step = 0;
  for (const Step& step : field.steps())
    min_step = std::min(min_step, step.length_mm), max_step = std::max(max_step, step.length_mm);
  const double max_weight = weighted ? *std::max_element(weight.begin(), weight.end()) : 1.0;
  // Fine enough that rounding never changes which of two steps is shorter.
  const double unit = min_step / 16;
  std::array<double, 26> step_units{};
  for (size_t s = 0; s < step_units.size(); ++s) step_units[s] = field.steps()[s].length_mm / unit;
  ShortestPaths out{BigVector<uint64_t>(size_t(field.size()), ShortestPaths::kUnreached),
                    BigVector<int32_t>(size_t(field.size()), -1), unit};
  BucketQueue queue(uint64_t(std::ceil(max_step * max_weight / unit)) + 1);
  out.cost[size_t(source)] = 0;
  queue.push(0, source);
  while (!queue.empty()) {
    const auto [cost, u] = queue.pop();
    if (cost != out.cost[size_t(u)]) continue;  // a stale entry
    if (u == target) break;
    const int64_t b = field.box_index(u);
    const double w_u = weighted ? weight[size_t(u)] : 1.0;
    for (size_t s = 0; s < step_units.size(); ++s) {
      const int32_t v = field.lumen_node_at_box(b + field.steps()[s].offset);
      if (v < 0 || (weighted && weight[size_t(v)] == 0.0f)) continue;
      const double w = weighted ? 0.5 * (w_u + weight[size_t(v)]) : 1.0;
      const uint64_t c = cost + uint64_t(step_units[s] * w + 0.5);  // ≥ 8 units: never 0
      if (c >= out.cost[size_t(v)]) continue;
      out.cost[size_t(v)] = c;
      out.parent[size_t(v)] = u;
      queue.push(c, v);
    }
  }
  return out;
}

int32_t node_in_largest_piece(const SegmentField& field) {
  std::vector<int32_t> piece(size_t(field.size()), -1);
  std::vector<int32_t> stack;
  int32_t best_seed = 0, best_size = 0;
  for (int32_t seed = 0; seed < field.size(); ++seed) {
    if (piece[size_t(seed)] >= 0 || !field.lumen(seed)) continue;
    int32_t count = 0;
    piece[size_t(seed)] = seed;
    stack.push_back(seed);
    while (!stack.empty()) {
      const int32_t u = stack.back();
      stack.pop_back();
      ++count;
      const int64_t b = field.box_index(u);
      for (const Step& step : field.steps()) {
        const int32_t v = field.lumen_node_at_box(b + step.offset);
        if (v < 0 || piece[size_t(v)] >= 0) continue;
        piece[size_t(v)] = seed;
        stack.push_back(v);
      }
    }
    if (count > best_size) best_size = count, best_seed = seed;
  }
  return best_seed;
}

SegmentEnds segment_ends(const SegmentField& field) {
  int32_t seed = 0;
  while (!field.lumen(seed)) ++seed;
  ShortestPaths sweep = shortest_paths(field, seed);
  const auto reached = std::count_if(sweep.cost.begin(), sweep.cost.end(),
                                     [](uint64_t c) { return c != ShortestPaths::kUnreached; });
  if (reached < field.lumen_size()) {  // several pieces: sweep the largest instead
    seed = node_in_largest_piece(field);
    sweep = shortest_paths(field, seed);
  }
  SegmentEnds ends;
  ends.first = farthest_reached(sweep);
  ends.from_first = shortest_paths(field, ends.first);
  ends.second = farthest_reached(ends.from_first);
  return ends;
}

std::vector<float> wall_penalty(const SegmentField& field) {
  // Bounds the bucket queue's span; a colon's ratio of widest to narrowest DFB stays below 100.
  constexpr float kMaxPenalty = 1e4f;
  float max_dfb = 0;
  for (int32_t n = 0; n < field.size(); ++n)
    if (field.lumen(n)) max_dfb = std::max(max_dfb, field.closed_dfb(n));
  std::vector<float> weight(size_t(field.size()), 0.0f);  // only lumen nodes are ever visited
  for (int32_t n = 0; n < field.size(); ++n) {
    if (!field.lumen(n)) continue;
    const float r = max_dfb / field.closed_dfb(n);  // a lumen voxel is ≥ 1 voxel from the wall
    weight[size_t(n)] = std::min(r * r, kMaxPenalty);
  }
  return weight;
}

namespace {

// Zeroes the weight of nodes shallower than half the deepest node of their geodesic shell.
void keep_core(const SegmentField& field, const ShortestPaths& geodesic, double shell_mm,
               std::vector<float>& weight) {
  auto shell = [&](int32_t n) {
    return size_t(double(geodesic.cost[size_t(n)]) * geodesic.unit / shell_mm);
  };
  std::vector<float> deepest;
  for (int32_t n = 0; n < field.size(); ++n) {
    if (geodesic.cost[size_t(n)] == ShortestPaths::kUnreached) continue;
    const size_t s = shell(n);
    if (s >= deepest.size()) deepest.resize(s + 1, 0.0f);
    deepest[s] = std::max(deepest[s], field.closed_dfb(n));
  }
  for (int32_t n = 0; n < field.size(); ++n)
    if (geodesic.cost[size_t(n)] == ShortestPaths::kUnreached ||
        field.closed_dfb(n) < 0.5f * deepest[shell(n)])
      weight[size_t(n)] = 0.0f;
}

std::vector<int32_t> trace_back(const ShortestPaths& paths, int32_t to) {
  std::vector<int32_t> nodes;
  for (int32_t n = to; n >= 0; n = paths.parent[size_t(n)]) nodes.push_back(n);
  std::reverse(nodes.begin(), nodes.end());
  return nodes;
}

}  // namespace

std::vector<int32_t> centered_voxel_path(const SegmentField& field, const SegmentEnds& ends,
                                         int segment_id) {
  std::vector<float> weight = wall_penalty(field);
  std::vector<float> core = weight;
  keep_core(field, ends.from_first, field.steps().back().length_mm,
            core);                                          // shells one diagonal thick
  core[size_t(ends.second)] = weight[size_t(ends.second)];  // the ends lie on the wall
  ShortestPaths paths = shortest_paths(field, ends.first, core, ends.second);
  if (paths.cost[size_t(ends.second)] == ShortestPaths::kUnreached)
    paths = shortest_paths(field, ends.first, weight, ends.second);
  const std::vector<int32_t> nodes = trace_back(paths, ends.second);
  if (nodes.size() < 3 || nodes.front() != ends.first)
    throw InvalidInputError("centerline: segment " + std::to_string(segment_id) +
                            " is too small for a centerline (its longest path has " +
                            std::to_string(nodes.size()) + " voxels, at least 3 are needed)");
  return nodes;
}

namespace {

// How far the path climbs the DFB from its start: the index where the climb ends.
// The path is traversed from index 0; the caller reverses it for the other end.
size_t end_of_climb(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& dfb,
                    double window_mm, double tolerance_mm) {
  // A hemispherical cap climbs at slope 1, the diagonal from a flat end's rim at about 0.5, a
  // tube's axis at the rate its radius changes (≤ 0.1 in a colon) plus voxel noise.
  constexpr double kClimbSlope = 0.25;
  const size_t count = points.size();
  const std::vector<double> s = chord_lengths(points);
  size_t j = 0;  // one past the window (s_i, s_i + window]
  for (size_t i = 0; i < count; ++i) {
    while (j < count && s[j] <= s[i] + window_mm) ++j;
    if (j == count) return count;  // climbed all the way to the far end
    const double top = *std::max_element(dfb.begin() + long(i), dfb.begin() + long(j));
    if (top - dfb[i] >= kClimbSlope * window_mm + tolerance_mm) continue;
    // The window holds the top of the climb: stop at the first point within noise of it.
    size_t k = i;
    while (dfb[k] < top - tolerance_mm) ++k;
    return k;
  }
  return count;
}

}  // namespace

std::pair<size_t, size_t> trim_end_bulbs(const std::vector<Eigen::Vector3d>& points,
                                         const std::vector<double>& dfb, double window_mm,
                                         double tolerance_mm) {
  const size_t n = points.size();
  const size_t first = end_of_climb(points, dfb, window_mm, tolerance_mm);
  const std::vector<Eigen::Vector3d> rpoints(points.rbegin(), points.rend());
  const std::vector<double> rdfb(dfb.rbegin(), dfb.rend());
  const size_t from_back = end_of_climb(rpoints, rdfb, window_mm, tolerance_mm);
  if (first >= n || from_back >= n || first + from_back + 2 >= n) return {0, n - 1};
  return {first, n - 1 - from_back};
}

}  // namespace colonflat::centerline_detail
