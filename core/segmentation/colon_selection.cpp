#include "core/segmentation/colon_selection.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"
#include "core/segmentation/text.hpp"
#include "core/segmentation/voxel_classes.hpp"

namespace colonflat::segmentation {
namespace {
using Eigen::Vector3d;

// The colon-selection rule, documented in segmentation.hpp.
constexpr double kMinGasMm3 = 20.0;        // smaller gas is noise or a bubble, never counted
constexpr double kOutsideSideShare = 0.5;  // this share in slice blobs that reach the side edges
constexpr double kMaxColonAirHu = -900.0;  // lung parenchyma reads about -850 HU
constexpr double kMinColonLengthMm = 100.0;
// volume / (pi r_max^2 length): at most about 1 for a tube (less where it narrows, a little more
// where the geodesic cuts bends); a flat gas cap (stomach) or a wide blob reads 1.7 and more.
constexpr double kMaxTubeFill = 1.25;

// Per run: how many air voxels and their HU sum (in parallel; the runs are independent).
void run_air(const Volume& ct, const std::vector<uint8_t>& classes, const RunComponents& rc,
             std::vector<uint32_t>& air, std::vector<double>& air_hu) {
  air.assign(rc.runs.size(), 0);
  air_hu.assign(rc.runs.size(), 0.0);
  const auto hu = ct.voxels();
  const auto rows = int64_t(rc.rows());
#pragma omp parallel for schedule(dynamic, 64)
  for (int64_t r = 0; r < rows; ++r) {
    const size_t row = size_t(r * rc.dims[0]);
    for (size_t n = rc.row_begin[r]; n < rc.row_begin[r + 1]; ++n) {
      int64_t sum = 0;
      for (int32_t i = rc.runs[n].i0; i <= rc.runs[n].i1; ++i)
        if (voxel_class(classes[row + size_t(i)]) == kAir) ++air[n], sum += hu[row + size_t(i)];
      air_hu[n] = double(sum);
    }
  }
}

// Air outside the body surrounds it in every slice, so in-slice it reaches the side edges
// nearly everywhere; a colon cut by the field of view reaches them only where it is cut.
bool outside_body(const ComponentStats& s) {
  return double(s.side_voxels) >= kOutsideSideShare * double(s.voxels);
}

Candidate evaluate(const RunComponents& rc, uint32_t c, const ComponentStats& s,
                   const VolumeGeometry& g) {
  Candidate out;
  out.component = c;
  out.volume_mm3 = double(s.voxels) * g.spacing.prod();
  if (double(s.air) * g.spacing.prod() < kMinGasMm3) return out;
  if (outside_body(s)) return out.verdict = Verdict::kOutsideBody, out;
  if (s.air_hu_sum / double(s.air) > kMaxColonAirHu) return out.verdict = Verdict::kLungLike, out;
  out.shape = measure_shape(rc, c, s.box, g);
  const double r = out.shape.max_radius_mm, length = out.shape.extent_mm;
  const double fill = out.volume_mm3 / (std::numbers::pi * r * r * length);
  if (length < kMinColonLengthMm)
    out.verdict = Verdict::kTooShort;
  else if (fill > kMaxTubeFill)
    out.verdict = Verdict::kNotTubular;
  else
    out.verdict = Verdict::kColonLike;
  return out;
}

[[noreturn]] void throw_edge(const ComponentStats& s, const VolumeGeometry& g) {
  const auto& v = s.edge_voxel;
  throw InvalidInputError(
      "segmentation: the colon touches the volume edge at slice " + std::to_string(v[2]) +
      " (voxel " + std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " +
      std::to_string(v[2]) + "; LPS " +
      format_lps(g.index_to_lps(Vector3d(double(v[0]), double(v[1]), double(v[2])))) +
      " mm): the scan does not cover the whole colon");
}

std::vector<Candidate> select_automatic(const RunComponents& rc,
                                        const std::vector<ComponentStats>& stats,
                                        const VolumeGeometry& g,
                                        std::vector<std::string>& warnings) {
  std::vector<Candidate> colon;
  size_t gas = 0;
  double longest = 0;
  for (uint32_t c = 0; c < rc.count; ++c) {
    if (stats[c].air == 0) continue;
    const Candidate cand = evaluate(rc, c, stats[c], g);
    gas += cand.verdict != Verdict::kNoGas && cand.verdict != Verdict::kOutsideBody;
    longest = std::max(longest, cand.shape.extent_mm);
    if (cand.verdict == Verdict::kColonLike) colon.push_back(cand);
  }
  if (colon.empty())
    throw InvalidInputError(
        "segmentation: no colon-like gas component found: " + std::to_string(gas) +
        " gas components, largest " + format_mm(longest) +
        " mm long (a colon segment is gas inside the body, below " + format_mm(kMaxColonAirHu) +
        " HU on average, tube-shaped and at least " + format_mm(kMinColonLengthMm) + " mm long)");
  for (const Candidate& c : colon)
    if (stats[c.component].touches_edge) throw_edge(stats[c.component], g);
  if (colon.size() > 255) {  // more than the labels hold: keep the longest
    std::sort(colon.begin(), colon.end(), [](const Candidate& a, const Candidate& b) {
      return a.shape.extent_mm > b.shape.extent_mm;
    });
    warnings.push_back(std::to_string(colon.size()) +
                       " colon-like gas components; only the 255 longest are segmented");
    colon.resize(255);
  }
  return colon;
}

std::string why_not_colon(Verdict v) {
  switch (v) {
    case Verdict::kNoGas:
      return "a bubble";
    case Verdict::kOutsideBody:
      return "outside the body";
    case Verdict::kLungLike:
      return "lung-like, above " + format_mm(kMaxColonAirHu) + " HU on average";
    case Verdict::kTooShort:
      return "shorter than " + format_mm(kMinColonLengthMm) + " mm";
    case Verdict::kNotTubular:
      return "not tube-shaped";
    case Verdict::kColonLike:
      break;
  }
  return "colon-like";
}

std::vector<Candidate> select_seeded(const Vector3d& seed, const Volume& ct,
                                     const RunComponents& rc,
                                     const std::vector<ComponentStats>& stats,
                                     std::vector<std::string>& warnings) {
  const auto& g = ct.geometry();
  const Vector3d ijk = g.lps_to_index(seed);
  const std::array<int64_t, 3> v{std::lround(ijk.x()), std::lround(ijk.y()), std::lround(ijk.z())};
  const std::string where = "segmentation: seed_lps " + format_lps(seed) + " mm";
  if (!ct.contains(v[0], v[1], v[2])) throw InvalidInputError(where + " lies outside the volume");
  const auto run = rc.find_run(v[0], size_t(v[1] + v[2] * rc.dims[1]));
  const std::optional<uint32_t> c = run ? std::optional(rc.component[*run]) : std::nullopt;
  if (!c || stats[*c].air == 0)
    throw InvalidInputError(where + " is not in gas or in tagged fluid under gas (voxel " +
                            std::to_string(v[0]) + ", " + std::to_string(v[1]) + ", " +
                            std::to_string(v[2]) + " reads " +
                            std::to_string(ct.at(v[0], v[1], v[2])) + " HU)");
  Candidate cand = evaluate(rc, *c, stats[*c], g);
  if (cand.verdict == Verdict::kOutsideBody)
    throw InvalidInputError(where + " lies in the air outside the body");
  if (stats[*c].touches_edge) throw_edge(stats[*c], g);
  if (cand.verdict != Verdict::kColonLike) {
    cand.shape = measure_shape(rc, *c, stats[*c].box, g);  // evaluate may have stopped short
    warnings.push_back("the gas component at seed_lps " + format_lps(seed) +
                       " mm is not colon-like (" + why_not_colon(cand.verdict) + ": " +
                       format_mm(cand.shape.extent_mm) + " mm long); segmenting it as asked");
  }
  return {cand};
}

// Rectum first: the segment with the most inferior end (the rectum is the colon's lowest
// part), then each next segment is the one with an end nearest to the previous one's far end.
// The centerline stage orders precisely; this only has to be reasonable.
void order_rectum_first(std::vector<Candidate>& segments, const VolumeGeometry& g) {
  auto end_lps = [&](const Candidate& c, int e) { return g.index_to_lps(c.shape.ends_ijk[e]); };
  auto lowest = [&](const Candidate& c) { return std::min(end_lps(c, 0).z(), end_lps(c, 1).z()); };
  std::vector<Candidate> ordered;
  auto first = std::min_element(segments.begin(), segments.end(),
                                [&](auto& a, auto& b) { return lowest(a) < lowest(b); });
  Vector3d exit = end_lps(*first, end_lps(*first, 0).z() <= end_lps(*first, 1).z() ? 1 : 0);
  ordered.push_back(*first);
  segments.erase(first);
  while (!segments.empty()) {
    size_t best = 0;
    int best_end = 0;
    double best_d = std::numeric_limits<double>::max();
    for (size_t s = 0; s < segments.size(); ++s)
      for (int e = 0; e < 2; ++e)
        if (const double d = (end_lps(segments[s], e) - exit).norm(); d < best_d)
          best = s, best_end = e, best_d = d;
    exit = end_lps(segments[best], 1 - best_end);
    ordered.push_back(segments[best]);
    segments.erase(segments.begin() + ptrdiff_t(best));
  }
  segments = std::move(ordered);
}

}  // namespace

std::vector<ComponentStats> component_stats(const Volume& ct, const std::vector<uint8_t>& classes,
                                            const RunComponents& rc) {
  std::vector<uint32_t> air;
  std::vector<double> air_hu;
  run_air(ct, classes, rc, air, air_hu);
  const std::vector<uint8_t> side = reaches_side_in_slice(rc);
  std::vector<ComponentStats> stats(rc.count);
  const auto& d = rc.dims;
  size_t n = 0;
  rc.for_each_run([&](int64_t j, int64_t k, const Run& run, uint32_t c) {
    ComponentStats& s = stats[c];
    s.voxels += size_t(run.i1 - run.i0 + 1);
    s.side_voxels += side[n] ? size_t(run.i1 - run.i0 + 1) : 0;
    s.air += air[n];
    s.air_hu_sum += air_hu[n++];
    const int64_t lo[3] = {run.i0, j, k}, hi[3] = {run.i1, j, k};
    for (int a = 0; a < 3; ++a) s.box.lo[a] = std::min(s.box.lo[a], lo[a]);
    for (int a = 0; a < 3; ++a) s.box.hi[a] = std::max(s.box.hi[a], hi[a]);
    const bool edge =
        run.i0 == 0 || run.i1 == d[0] - 1 || j == 0 || j == d[1] - 1 || k == 0 || k == d[2] - 1;
    if (edge && !s.touches_edge)
      s.touches_edge = true, s.edge_voxel = {run.i0 == 0 ? 0 : run.i1, j, k};
  });
  return stats;
}

std::vector<Candidate> select_colon(const Volume& ct, const RunComponents& rc,
                                    const std::vector<ComponentStats>& stats,
                                    const std::optional<Eigen::Vector3d>& seed,
                                    std::vector<std::string>& warnings) {
  std::vector<Candidate> colon = seed ? select_seeded(*seed, ct, rc, stats, warnings)
                                      : select_automatic(rc, stats, ct.geometry(), warnings);
  order_rectum_first(colon, ct.geometry());
  return colon;
}

// The bounding box of the labelled components.
VoxelBox segments_box(const std::vector<Candidate>& segments,
                      const std::vector<ComponentStats>& stats) {
  VoxelBox all = stats[segments.front().component].box;
  for (const Candidate& c : segments)
    for (int a = 0; a < 3; ++a) {
      all.lo[a] = std::min(all.lo[a], stats[c.component].box.lo[a]);
      all.hi[a] = std::max(all.hi[a], stats[c.component].box.hi[a]);
    }
  return all;
}

}  // namespace colonflat::segmentation
