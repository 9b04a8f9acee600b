// The centerline against analytic tubes (exact axes) and against the phantom's ground truth.
#include "core/centerline/centerline.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <tuple>

#include "core/common/errors.hpp"
#include "core/io/nifti.hpp"
#include "core/phantom/anatomy.hpp"
#include "core/phantom/phantom_truth.hpp"
#include "tests/support/phantom_cache.hpp"

namespace colonflat {
namespace {
using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

// ---- analytic tubes ------------------------------------------------------------------------

// A grid of `spacing` covering the box [lo, hi] (LPS mm), identity direction.
VolumeGeometry grid_around(const Vector3d& lo, const Vector3d& hi, const Vector3d& spacing) {
  VolumeGeometry g;
  g.spacing = spacing;
  g.origin = lo;
  for (int a = 0; a < 3; ++a)
    g.dims[size_t(a)] = int64_t(std::ceil((hi[a] - lo[a]) / spacing[a])) + 1;
  return g;
}

// Sets `label` wherever `inside` holds at the voxel centre.
void paint(LabelVolume& v, const std::function<bool(const Vector3d&)>& inside, uint8_t label = 1) {
  const VolumeGeometry& g = v.geometry;
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i)
        if (inside(g.index_to_lps(Vector3d(double(i), double(j), double(k)))))
          v.at(i, j, k) = label;
}

LabelVolume rasterize(const VolumeGeometry& g, const std::function<bool(const Vector3d&)>& inside) {
  LabelVolume v(g);
  paint(v, inside);
  return v;
}

double distance_to_segment(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - a - t * ab).norm();
}

double distance_to_line(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d u = (b - a).normalized();
  return (p - a - (p - a).dot(u) * u).norm();
}

// A straight tube of radius r from a to b on an anisotropic grid, with flat or rounded ends.
struct StraightTube {
  Vector3d a, b;
  double radius;
  bool rounded;
  LabelVolume mask;
};

StraightTube straight_tube(const Vector3d& a, const Vector3d& b, double radius, bool rounded) {
  const Vector3d margin = Vector3d::Constant(radius + 5);
  const VolumeGeometry g =
      grid_around(a.cwiseMin(b) - margin, a.cwiseMax(b) + margin, Vector3d(0.8, 0.8, 1.2));
  const Vector3d u = (b - a).normalized();
  const double length = (b - a).norm();
  auto inside = [&](const Vector3d& p) {
    if (rounded) return distance_to_segment(p, a, b) <= radius;
    const double t = (p - a).dot(u);
    return t >= 0 && t <= length && (p - a - t * u).norm() <= radius;
  };
  return {a, b, radius, rounded, rasterize(g, inside)};
}

// An arc of a circle (centre c, radius R, in the plane spanned by e1, e2, from angle 0 to phi)
// thickened to a tube of radius r with rounded ends.
struct ArcTube {
  Vector3d c, e1, e2;
  double R, phi, r;
  [[nodiscard]] Vector3d at(double angle) const {
    return c + R * (std::cos(angle) * e1 + std::sin(angle) * e2);
  }
  [[nodiscard]] double distance_to_axis(const Vector3d& p) const {
    const Vector3d q = p - c;
    double angle = std::atan2(q.dot(e2), q.dot(e1));
    if (angle < 0) angle += 2 * kPi;
    if (angle > phi) angle = (angle - phi < 2 * kPi - angle) ? phi : 0.0;
    return (p - at(angle)).norm();
  }
};

LabelVolume rasterize_arc(const ArcTube& arc) {
  const Vector3d margin = Vector3d::Constant(arc.R + arc.r + 5);
  const VolumeGeometry g = grid_around(arc.c - margin, arc.c + margin, Vector3d(0.9, 0.9, 1.1));
  return rasterize(g, [&](const Vector3d& p) { return arc.distance_to_axis(p) <= arc.r; });
}

double mean_radius(const Centerline& line) {
  double sum = 0;
  for (double r : line.radii()) sum += r;
  return sum / double(line.size());
}

TEST(CenterlineTube, FlatEndedCylinderFollowsItsAxis) {
  // Flat ends: the curve ends about one radius in from each end face, where the largest
  // inscribed ball touches it, so its length is L - 2r. It joins the axis over its first and
  // last few mm, coming in from the rim where the double sweep found the ends.
  const StraightTube tube = straight_tube({-80, -20, -10}, {100, 40, 60}, 10.0, false);
  const auto lines = extract_centerlines(tube.mask, {1});
  ASSERT_EQ(lines.size(), 1u);
  const Centerline& line = lines[0];
  const double length = (tube.b - tube.a).norm();
  EXPECT_NEAR(line.length_mm(), length - 2 * tube.radius, 4.0);
  EXPECT_NEAR(mean_radius(line), tube.radius, 0.6);
  double worst_inside = 0, worst_end = 0;
  for (size_t i = 0; i < line.size(); ++i) {
    const double d = distance_to_line(line.points()[i], tube.a, tube.b);
    const double s = line.arclengths()[i];
    const bool end = s < tube.radius || s > line.length_mm() - tube.radius;
    (end ? worst_end : worst_inside) = std::max(end ? worst_end : worst_inside, d);
  }
  std::printf(
      "[ metrics  ] flat cylinder: length %.1f mm (L - 2r %.1f), radius %.2f, off axis %.2f "
      "(ends %.2f) mm\n",
      line.length_mm(), length - 2 * tube.radius, mean_radius(line), worst_inside, worst_end);
  EXPECT_LT(worst_inside, 0.5);
  EXPECT_LT(worst_end, 2.0);
  for (size_t i = 1; i < line.size(); ++i)
    EXPECT_NEAR(line.arclengths()[i] - line.arclengths()[i - 1], 1.0, 0.02);
}

TEST(CenterlineTube, CapsuleEndsAtTheCapCentres) {
  // Rounded (hemispherical) ends, like the phantom's closed rectum and cecum: the curve runs
  // from one cap centre to the other.
  const StraightTube tube = straight_tube({-100, 0, 0}, {100, 0, 30}, 10.0, true);
  const Centerline line = extract_centerlines(tube.mask, {1}).at(0);
  const double length = (tube.b - tube.a).norm();
  double worst = 0;
  for (const Vector3d& p : line.points())
    worst = std::max(worst, distance_to_line(p, tube.a, tube.b));
  std::printf("[ metrics  ] capsule: length %.1f mm (axis %.1f), radius %.2f, off axis %.2f mm\n",
              line.length_mm(), length, mean_radius(line), worst);
  EXPECT_NEAR(line.length_mm(), length, 3.0);
  EXPECT_NEAR(mean_radius(line), tube.radius, 0.6);
  EXPECT_LT(worst, 0.5);
  // Default orientation: a is the lower end (rectum score z + 0.5 |x - midline|).
  EXPECT_LT((line.points().front() - tube.a).norm(), 2.0);
  EXPECT_LT((line.points().back() - tube.b).norm(), 2.0);
}

TEST(CenterlineTube, RectumHintFlipsTheOrientation) {
  const StraightTube tube = straight_tube({-100, 0, 0}, {100, 0, 30}, 10.0, true);
  const Centerline plain = extract_centerlines(tube.mask, {1}).at(0);
  CenterlineOptions options;
  options.rectum_hint_lps = tube.b + Vector3d(0, 0, 20);
  const Centerline hinted = extract_centerlines(tube.mask, {1}, options).at(0);
  EXPECT_LT((hinted.points().front() - tube.b).norm(), 2.0);
  ASSERT_EQ(hinted.size(), plain.size());
  for (size_t i = 0; i < plain.size(); ++i)
    EXPECT_LT((hinted.points()[i] - plain.points()[plain.size() - 1 - i]).norm(), 1e-6);
}

TEST(CenterlineTube, CurvedTubeStaysOnItsAxis) {
  ArcTube arc{{0, 0, 0}, Vector3d(1, 0, 0.3).normalized(), Vector3d(0, 1, 0), 50.0, 1.5 * kPi, 8.0};
  const Centerline line = extract_centerlines(rasterize_arc(arc), {1}).at(0);
  double worst = 0, sum = 0;
  for (const Vector3d& p : line.points()) {
    const double d = arc.distance_to_axis(p);
    worst = std::max(worst, d), sum += d;
  }
  std::printf("[ metrics  ] arc tube: length %.1f mm (axis %.1f), mean %.2f, max %.2f mm off\n",
              line.length_mm(), arc.R * arc.phi, sum / double(line.size()), worst);
  EXPECT_LT(worst, 1.0);
  EXPECT_NEAR(line.length_mm(), arc.R * arc.phi, 3.0);
  EXPECT_NEAR(mean_radius(line), arc.r, 0.6);
}

TEST(CenterlineTube, SampleSpacingFollowsTheOption) {
  const StraightTube tube = straight_tube({-60, 0, 0}, {60, 0, 10}, 8.0, true);
  CenterlineOptions options;
  options.sample_spacing_mm = 2.5;
  const Centerline line = extract_centerlines(tube.mask, {1}, options).at(0);
  const double step = line.length_mm() / double(line.size() - 1);
  EXPECT_NEAR(step, 2.5, 0.1);
  for (size_t i = 1; i < line.size(); ++i)
    EXPECT_NEAR(line.arclengths()[i] - line.arclengths()[i - 1], step, 0.02);
}

TEST(CenterlineTube, SegmentInPiecesUsesTheLargest) {
  StraightTube tube = straight_tube({-60, 0, 0}, {60, 0, 0}, 8.0, true);
  const Vector3d blob(0, 0, 20);  // the same label, not connected to the tube
  paint(tube.mask, [&](const Vector3d& p) { return (p - blob).norm() <= 3.0; });
  const Centerline line = extract_centerlines(tube.mask, {1}).at(0);
  EXPECT_NEAR(line.length_mm(), 120.0, 3.0);
  for (const Vector3d& p : line.points()) EXPECT_LT(distance_to_line(p, tube.a, tube.b), 0.5);
}

TEST(CenterlineOrder, SegmentsChainFromTheRectumEnd) {
  // Three pieces of one vertical tube with 15 mm gaps, labelled out of order: the lowest end is
  // the rectum; each next piece starts at the end nearest to where the previous one stopped.
  struct Piece {
    double z0, z1;
    uint8_t label;
  };
  const Piece pieces[] = {{-90, -50, 2}, {-35, 5, 3}, {20, 60, 1}};
  LabelVolume mask(grid_around({-15, -15, -105}, {15, 15, 75}, Vector3d(1.0, 1.0, 1.5)));
  for (const Piece& piece : pieces) {
    const Vector3d a(0, 0, piece.z0), b(0, 0, piece.z1);
    paint(
        mask, [&](const Vector3d& p) { return distance_to_segment(p, a, b) <= 8.0; }, piece.label);
  }
  auto expect_chain = [&](const std::vector<Centerline>& lines, bool upwards) {
    ASSERT_EQ(lines.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
      const Piece& piece = pieces[upwards ? i : 2 - i];
      const double start = upwards ? piece.z0 : piece.z1, end = upwards ? piece.z1 : piece.z0;
      EXPECT_LT((lines[i].points().front() - Vector3d(0, 0, start)).norm(), 2.0) << i;
      EXPECT_LT((lines[i].points().back() - Vector3d(0, 0, end)).norm(), 2.0) << i;
    }
  };
  expect_chain(extract_centerlines(mask, {1, 2, 3}), true);
  CenterlineOptions options;
  options.rectum_hint_lps = Vector3d(0, 0, 70);
  expect_chain(extract_centerlines(mask, {3, 1, 2}, options), false);
}

// ---- the Centerline type -----------------------------------------------------------------

Centerline straight_line(int n) {
  std::vector<Vector3d> points;
  std::vector<double> radii;
  for (int i = 0; i < n; ++i) points.emplace_back(0, 0, i), radii.push_back(5.0 + i);
  return {points, radii};
}

TEST(CenterlineType, InterpolatesByArcLength) {
  const Centerline line = straight_line(11);
  EXPECT_DOUBLE_EQ(line.length_mm(), 10.0);
  EXPECT_TRUE(line.point_at(2.5).isApprox(Vector3d(0, 0, 2.5)));
  EXPECT_TRUE(line.point_at(-3).isApprox(Vector3d(0, 0, 0)));
  EXPECT_TRUE(line.point_at(99).isApprox(Vector3d(0, 0, 10)));
  EXPECT_DOUBLE_EQ(line.radius_at(2.5), 7.5);
  EXPECT_TRUE(line.tangent_at(0).isApprox(Vector3d(0, 0, 1)));
  EXPECT_TRUE(line.tangent_at(10).isApprox(Vector3d(0, 0, 1)));
  const auto [s, d] = line.nearest(Vector3d(3, 0, 4.2));
  EXPECT_DOUBLE_EQ(s, 4.0);
  EXPECT_NEAR(d, std::hypot(3.0, 0.2), 1e-12);
}

TEST(CenterlineType, JsonRoundTrip) {
  const StraightTube tube = straight_tube({-40, 0, 0}, {40, 10, 5}, 6.0, true);
  const Centerline line = extract_centerlines(tube.mask, {1}).at(0);
  const nlohmann::json json = line.to_json();
  for (const char* key : {"points_lps", "radius_mm", "arclength_mm", "length_mm"})
    EXPECT_TRUE(json.contains(key)) << key;
  const Centerline back = Centerline::from_json(nlohmann::json::parse(json.dump()));
  ASSERT_EQ(back.size(), line.size());
  EXPECT_DOUBLE_EQ(back.length_mm(), line.length_mm());
  for (size_t i = 0; i < line.size(); ++i) {
    EXPECT_EQ(back.points()[i], line.points()[i]);
    EXPECT_EQ(back.radii()[i], line.radii()[i]);
    EXPECT_EQ(back.arclengths()[i], line.arclengths()[i]);
  }
}

TEST(CenterlineType, MalformedJsonThrows) {
  const nlohmann::json good = straight_line(4).to_json();
  EXPECT_NO_THROW(Centerline::from_json(good));
  for (const char* key : {"points_lps", "radius_mm"}) {
    nlohmann::json bad = good;
    bad.erase(key);
    EXPECT_THROW(Centerline::from_json(bad), InvalidInputError) << key;
  }
  nlohmann::json bad = good;
  bad["radius_mm"].push_back(1.0);
  EXPECT_THROW(Centerline::from_json(bad), InvalidInputError);
  bad = good;
  bad["points_lps"][1] = {1.0, 2.0};
  EXPECT_THROW(Centerline::from_json(bad), InvalidInputError);
  bad = good;
  bad["arclength_mm"][2] = 17.0;
  EXPECT_THROW(Centerline::from_json(bad), InvalidInputError);
  EXPECT_THROW(Centerline::from_json(nlohmann::json::array()), InvalidInputError);
}

TEST(CenterlineType, BadInputsThrow) {
  EXPECT_THROW(Centerline({Vector3d::Zero(), Vector3d::Ones()}, {1.0}), InvalidInputError);
  EXPECT_THROW(Centerline({Vector3d::Zero()}, {-1.0}), InvalidInputError);
  EXPECT_THROW((void)Centerline().point_at(0), InvalidInputError);

  const StraightTube tube = straight_tube({-20, 0, 0}, {20, 0, 0}, 5.0, true);
  EXPECT_THROW(extract_centerlines(tube.mask, {2}), InvalidInputError);  // no voxel
  EXPECT_THROW(extract_centerlines(tube.mask, {0}), InvalidInputError);
  EXPECT_THROW(extract_centerlines(tube.mask, {256}), InvalidInputError);
  EXPECT_THROW(extract_centerlines(tube.mask, {1, 1}), InvalidInputError);
  CenterlineOptions zero;
  zero.sample_spacing_mm = 0;
  EXPECT_THROW(extract_centerlines(tube.mask, {1}, zero), InvalidInputError);
  LabelVolume truncated = tube.mask;
  truncated.labels.pop_back();
  EXPECT_THROW(extract_centerlines(truncated, {1}), InvalidInputError);

  LabelVolume speck(tube.mask.geometry);  // two voxels: no path of 3
  speck.at(5, 5, 5) = speck.at(6, 5, 5) = 3;
  EXPECT_THROW(extract_centerlines(speck, {3}), InvalidInputError);
  speck.at(7, 5, 5) = 3;  // three: just enough
  const Centerline tiny = extract_centerlines(speck, {3}).at(0);
  EXPECT_NEAR(tiny.length_mm(), 2 * tube.mask.geometry.spacing.x(), 0.2);
  EXPECT_GE(tiny.size(), 2u);
}

// ---- the phantom ---------------------------------------------------------------------------

struct PhantomCase {
  LabelVolume lumen;  // air ∪ tagged fluid = 1
  phantom::PhantomTruth truth;
};

const PhantomCase& phantom_case(uint32_t seed, int strands, bool collapsed) {
  static std::map<std::tuple<uint32_t, int, bool>, PhantomCase> cache;
  const auto key = std::make_tuple(seed, strands, collapsed);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const auto dir = testing::small_phantom_dir(seed, strands, collapsed);
  const Volume labels = read_nifti(dir / "labels.nii.gz");
  PhantomCase c{LabelVolume(labels.geometry()), phantom::read_truth(dir / "truth.json")};
  for (size_t n = 0; n < c.lumen.labels.size(); ++n) {
    const int16_t l = labels.voxels()[n];
    c.lumen.labels[n] = (l == phantom::kColonAir || l == phantom::kTaggedFluid) ? 1 : 0;
  }
  return cache[key] = std::move(c);
}

// The 26-connected pieces of label 1: a piece number per voxel (-1 elsewhere) and their sizes.
std::pair<std::vector<int32_t>, std::vector<size_t>> pieces_of(const LabelVolume& in) {
  std::vector<int32_t> piece(in.labels.size(), -1);
  std::vector<size_t> sizes;
  const auto& d = in.geometry.dims;
  for (size_t seed = 0; seed < in.labels.size(); ++seed) {
    if (in.labels[seed] != 1 || piece[seed] >= 0) continue;
    const auto id = int32_t(sizes.size());
    std::vector<size_t> stack{seed};
    piece[seed] = id;
    sizes.push_back(0);
    while (!stack.empty()) {
      const auto n = int64_t(stack.back());
      stack.pop_back();
      ++sizes.back();
      const int64_t i = n % d[0], j = n / d[0] % d[1], k = n / (d[0] * d[1]);
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            if (!in.contains(i + di, j + dj, k + dk)) continue;
            const size_t m = in.linear_index(i + di, j + dj, k + dk);
            if (in.labels[m] != 1 || piece[m] >= 0) continue;
            piece[m] = id;
            stack.push_back(m);
          }
    }
  }
  return {piece, sizes};
}

// Relabels the pieces of label 1: the largest becomes 1, the next 2, the others 0.
LabelVolume two_largest_pieces(const LabelVolume& in) {
  const auto [piece, sizes] = pieces_of(in);
  std::vector<int32_t> order(sizes.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = int32_t(i);
  std::sort(order.begin(), order.end(),
            [&](int32_t a, int32_t b) { return sizes[size_t(a)] > sizes[size_t(b)]; });
  LabelVolume out(in.geometry);
  for (size_t n = 0; n < piece.size(); ++n)
    for (size_t rank = 0; rank < std::min<size_t>(2, order.size()); ++rank)
      if (piece[n] == order[rank]) out.labels[n] = uint8_t(rank + 1);
  return out;
}

struct TruthPolyline {
  std::vector<Vector3d> points;
  std::vector<double> radius, s;
  explicit TruthPolyline(const phantom::PhantomTruth& t) {
    for (const auto& c : t.centerline)
      points.push_back(c.point_lps), radius.push_back(c.radius_mm), s.push_back(c.arclength_mm);
  }
  // Distance to the polyline and the truth index of the nearest vertex of the nearest segment.
  [[nodiscard]] std::pair<double, size_t> nearest(const Vector3d& p) const {
    double best = std::numeric_limits<double>::infinity();
    size_t at = 0;
    for (size_t i = 0; i + 1 < points.size(); ++i) {
      const double d = distance_to_segment(p, points[i], points[i + 1]);
      if (d < best) best = d, at = i;
    }
    return {best, at};
  }
};

struct Agreement {
  double mean_mm = 0, max_mm = 0, mean_radius_error = 0, mean_radius_ratio = 0;
  size_t outside_lumen = 0;  // samples whose nearest voxel is not lumen
};

Agreement compare(const Centerline& line, const TruthPolyline& truth, const LabelVolume& lumen) {
  Agreement a;
  for (size_t i = 0; i < line.size(); ++i) {
    const Vector3d ijk = lumen.geometry.lps_to_index(line.points()[i]);
    const int64_t vi = std::lround(ijk.x()), vj = std::lround(ijk.y()), vk = std::lround(ijk.z());
    a.outside_lumen += !lumen.contains(vi, vj, vk) || lumen.at(vi, vj, vk) == 0;
    const auto [d, at] = truth.nearest(line.points()[i]);
    a.mean_mm += d, a.max_mm = std::max(a.max_mm, d);
    a.mean_radius_error += std::abs(line.radii()[i] - truth.radius[at]) / truth.radius[at];
    a.mean_radius_ratio += line.radii()[i] / truth.radius[at];
  }
  const double n = double(line.size());
  a.mean_mm /= n, a.mean_radius_error /= n, a.mean_radius_ratio /= n;
  return a;
}

template <typename F>
double seconds(F&& work) {
  const auto start = std::chrono::steady_clock::now();
  work();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

class CenterlinePhantom : public ::testing::TestWithParam<std::tuple<uint32_t, int>> {};

TEST_P(CenterlinePhantom, MatchesTheTrueCenterline) {
  const auto [seed, strands] = GetParam();
  const PhantomCase& p = phantom_case(seed, strands, false);
  std::vector<Centerline> lines;
  const double t = seconds([&] { lines = extract_centerlines(p.lumen, {1}); });
  ASSERT_EQ(lines.size(), 1u);
  const Centerline& line = lines[0];
  const TruthPolyline truth(p.truth);
  const Agreement a = compare(line, truth, p.lumen);
  const double length_error = line.length_mm() / p.truth.colon_length_mm - 1;
  std::printf(
      "[ metrics  ] phantom seed %u, %d strands: %.2f s, length %.1f mm (truth %.1f, %+.2f%%), "
      "distance mean %.2f max %.2f mm, radius error %.1f%% (ratio %.3f)\n",
      seed, strands, t, line.length_mm(), p.truth.colon_length_mm, 100 * length_error, a.mean_mm,
      a.max_mm, 100 * a.mean_radius_error, a.mean_radius_ratio);
  EXPECT_LT(std::abs(length_error), 0.03);
  EXPECT_LT(a.mean_mm, 2.0);
  EXPECT_LT(a.max_mm, 8.0);
  EXPECT_LT(a.mean_radius_error, 0.2);
  EXPECT_EQ(a.outside_lumen, 0u);
  // Oriented from the rectum: both ends within a radius of the truth's ends.
  const auto& rectum = p.truth.centerline.front();
  const auto& cecum = p.truth.centerline.back();
  EXPECT_LT((line.points().front() - rectum.point_lps).norm(), rectum.radius_mm);
  EXPECT_LT((line.points().back() - cecum.point_lps).norm(), cecum.radius_mm);
  // The arc length of the curve tracks the truth's along the whole colon.
  for (size_t i = 0; i < line.size(); i += 50)
    EXPECT_NEAR(truth.s[truth.nearest(line.points()[i]).second], line.arclengths()[i],
                0.03 * p.truth.colon_length_mm)
        << "sample " << i;
}

INSTANTIATE_TEST_SUITE_P(SeedsAndStrands, CenterlinePhantom,
                         ::testing::Values(std::make_tuple(1u, 4), std::make_tuple(2u, 4),
                                           std::make_tuple(1u, 10), std::make_tuple(1u, 0)));

TEST(CenterlineCollapsedPhantom, GivesTwoSegmentsFromTheRectum) {
  const PhantomCase& p = phantom_case(1, 4, true);
  ASSERT_EQ(p.truth.segments.size(), 2u);
  const LabelVolume pieces = two_largest_pieces(p.lumen);
  // Whatever the id order, the result is ordered rectum → cecum.
  const auto lines = extract_centerlines(pieces, {2, 1});
  ASSERT_EQ(lines.size(), 2u);
  const TruthPolyline truth(p.truth);
  const auto& rectum = p.truth.centerline.front();
  EXPECT_LT((lines[0].points().front() - rectum.point_lps).norm(), rectum.radius_mm);
  const double gap = p.truth.segments[1].start_mm - p.truth.segments[0].end_mm;
  const double sum = lines[0].length_mm() + lines[1].length_mm();
  std::printf("[ metrics  ] collapsed: lengths %.1f + %.1f mm (truth %.1f + %.1f, gap %.1f)\n",
              lines[0].length_mm(), lines[1].length_mm(), p.truth.segments[0].length_mm(),
              p.truth.segments[1].length_mm(), gap);
  for (size_t i = 0; i < 2; ++i) {
    const Agreement a = compare(lines[i], truth, pieces);
    EXPECT_LT(a.mean_mm, 2.0) << "segment " << i;
    EXPECT_EQ(a.outside_lumen, 0u) << "segment " << i;
    // Each piece ends where its collapsed end tapers out: within ~2 radii of the truth's end.
    EXPECT_NEAR(lines[i].length_mm(), p.truth.segments[i].length_mm(),
                0.03 * p.truth.segments[i].length_mm() + 30.0);
  }
  EXPECT_NEAR(sum, p.truth.colon_length_mm - gap, 0.03 * p.truth.colon_length_mm + 30.0);
  // The second starts next to where the first ended, across the gap.
  EXPECT_LT((lines[1].points().front() - lines[0].points().back()).norm(), gap + 60.0);
}

}  // namespace
}  // namespace colonflat
