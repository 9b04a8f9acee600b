#pragma once
// How well a registration finds each polyp of one scan in the other scan of the same phantom
// patient (issue 16's measure): the wall point of the supine flattened images nearest to the
// polyp's foot (where it sits on the wall) is carried to the prone images; the prone wall
// there, with the supine head's offset from that wall point carried in the local wall frame
// (along, around, normal), is the predicted polyp centre, and its distance to the true prone
// centre the error. The foot, not the head: a head on a stalk or a large one is a small patch
// of the flattened image, where a fraction of a millimetre on the image is millimetres in the
// body. Beside it, the naive baseline (naive_correspondence.hpp).
#include <limits>
#include <vector>

#include "core/exam/series_registration.hpp"
#include "core/phantom/phantom_truth.hpp"
#include "tests/support/naive_correspondence.hpp"

namespace colonflat::testing {

struct PolypMatch {
  int id = 0;
  double error_mm = 0, naive_mm = 0, uncertainty_mm = 0;
  bool submerged_supine = false, submerged_prone = false;
};

/// The supine wall's (segment, u, v) nearest to `lps` and that wall point.
inline std::pair<exam::SeriesPoint, Eigen::Vector3d> nearest_series_point(
    const StudyWall& wall, const Eigen::Vector3d& lps) {
  double best = std::numeric_limits<double>::infinity();
  std::pair<exam::SeriesPoint, Eigen::Vector3d> out;
  for (const auto& seg : wall.segments)
    for (size_t i = 0; i < seg.flat.uv.size(); ++i) {
      const double d = (seg.flat.position_lps[i].cast<double>() - lps).squaredNorm();
      if (d >= best) continue;
      best = d;
      out = {{seg.id, seg.flat.uv[i].x(), seg.flat.uv[i].y()},
             seg.flat.position_lps[i].cast<double>()};
    }
  return out;
}

/// Every polyp of `supine` (matched by id in `prone`) carried by `registration`.
inline std::vector<PolypMatch> polyp_matches(const exam::SeriesRegistration& registration,
                                             const StudyWall& supine_wall,
                                             const exam::WallChart& supine_chart,
                                             const exam::WallChart& prone_chart,
                                             const phantom::PhantomTruth& supine,
                                             const phantom::PhantomTruth& prone) {
  const std::vector<double> naive = naive_errors(supine, prone);
  std::vector<PolypMatch> out;
  for (size_t k = 0; k < supine.polyps.size(); ++k) {
    const auto& ps = supine.polyps[k];
    const auto pp = std::find_if(prone.polyps.begin(), prone.polyps.end(),
                                 [&](const auto& p) { return p.id == ps.id; });
    if (pp == prone.polyps.end()) continue;
    const auto [point, wall_point] = nearest_series_point(supine_wall, ps.base_lps);
    const exam::ChartPoint a = supine_chart.chart_point(point.segment, point.u_mm, point.v_mm);
    const exam::ChartPoint b = registration.map_a_to_b(a);
    const auto frame_a = supine_chart.frame_lps(a), frame_b = prone_chart.frame_lps(b);
    const auto at_b = prone_chart.position_lps(b);
    PolypMatch m{ps.id,        std::numeric_limits<double>::infinity(),
                 naive[k],     registration.uncertainty_at_a(a),
                 ps.submerged, pp->submerged};
    if (frame_a && frame_b && at_b) {
      const Eigen::Vector3d head = ps.center_lps - wall_point;
      m.error_mm = (*at_b + *frame_b * (frame_a->transpose() * head) - pp->center_lps).norm();
    }
    out.push_back(m);
  }
  return out;
}

inline double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

}  // namespace colonflat::testing
