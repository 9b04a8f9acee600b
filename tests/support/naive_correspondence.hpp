#pragma once
// The naive correspondence between the supine and the prone scan that issue 16's registration
// must beat by half: a polyp's supine offset from the truth centerline, in the local frame,
// carried to the same fraction of the prone colon's length — no landmarks, no rotation, no
// folds. Computed on the phantoms' truth.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/phantom/phantom_truth.hpp"

namespace colonflat::testing {

// The truth centerline's point at arclength s (linear between its 1 mm samples).
inline Eigen::Vector3d centerline_at(const phantom::PhantomTruth& t, double s) {
  const auto& c = t.centerline;
  const size_t i = std::min<size_t>(size_t(std::max(s, 0.0)), c.size() - 2);
  const double f = std::clamp(s - c[i].arclength_mm, 0.0, 1.0);
  return (1 - f) * c[i].point_lps + f * c[i + 1].point_lps;
}

// A frame along the truth centerline by parallel transport from its rectum end (each step's
// smallest rotation between consecutive tangents): the frame a reader of one scan alone has.
inline std::vector<Eigen::Matrix3d> transported_frames(const phantom::PhantomTruth& t) {
  const auto& c = t.centerline;
  std::vector<Eigen::Matrix3d> frames(c.size());
  Eigen::Vector3d tangent = (c[1].point_lps - c[0].point_lps).normalized();
  Eigen::Vector3d normal = tangent.cross(Eigen::Vector3d::UnitX()).normalized();
  for (size_t i = 0; i < c.size(); ++i) {
    const size_t a = i == 0 ? 0 : i - 1, b = std::min(i + 1, c.size() - 1);
    const Eigen::Vector3d next = (c[b].point_lps - c[a].point_lps).normalized();
    normal = Eigen::Quaterniond::FromTwoVectors(tangent, next) * normal;
    tangent = next;
    frames[i].col(0) = tangent;
    frames[i].col(1) = (normal - normal.dot(tangent) * tangent).normalized();
    frames[i].col(2) = tangent.cross(frames[i].col(1));
  }
  return frames;
}

// The baseline of issue 16: a polyp's supine offset from the centerline, in the local frame,
// carried to the same fraction of the prone colon's length. Errors (mm) per polyp.
inline std::vector<double> naive_errors(const phantom::PhantomTruth& s,
                                        const phantom::PhantomTruth& p) {
  const auto fs = transported_frames(s), fp = transported_frames(p);
  std::vector<double> errors;
  for (size_t k = 0; k < s.polyps.size(); ++k) {
    const double ss = s.polyps[k].arclength_mm, sp = ss * p.colon_length_mm / s.colon_length_mm;
    const Eigen::Vector3d local =
        fs[size_t(std::lround(ss))].transpose() * (s.polyps[k].center_lps - centerline_at(s, ss));
    const Eigen::Vector3d predicted = centerline_at(p, sp) + fp[size_t(std::lround(sp))] * local;
    errors.push_back((predicted - p.polyps[k].center_lps).norm());
  }
  return errors;
}

}  // namespace colonflat::testing
