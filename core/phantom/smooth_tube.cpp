#include "core/phantom/smooth_tube.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "core/common/errors.hpp"

namespace colonflat::phantom {
namespace {

// The arc's plane: chosen so that the tangent, over the whole arc, and the plane's normal stay
// oblique to every grid axis (no component below 0.27 for the default 140 mm arc of radius 160),
// the hard case for voxel reconstruction.
struct ArcPlane {
  Eigen::Vector3d e1, e2, n;
};

const ArcPlane& arc_plane() {
  static const ArcPlane plane = [] {
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.954, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(2.067, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(0.874, Eigen::Vector3d::UnitY()))
                                  .toRotationMatrix();
    return ArcPlane{r.col(0), r.col(1), r.col(2)};
  }();
  return plane;
}

double arc_angle(const SmoothTubeSpec& spec, double s) {
  return std::clamp(s, 0.0, spec.length_mm) / spec.bend_radius_mm;
}

void validate(const SmoothTubeSpec& spec) {
  auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  if (!positive(spec.radius_mm) || !positive(spec.length_mm) || !positive(spec.wall_mm) ||
      !positive(spec.psf_mm) || !positive(spec.margin_mm) || !positive(spec.spacing.x()) ||
      !positive(spec.spacing.y()) || !positive(spec.spacing.z()))
    throw InvalidInputError("smooth tube: sizes and spacing must be positive and finite");
  if (!(spec.bend_radius_mm > spec.radius_mm + spec.wall_mm) || !std::isfinite(spec.bend_radius_mm))
    throw InvalidInputError("smooth tube: the bend radius " + std::to_string(spec.bend_radius_mm) +
                            " mm must exceed the tube's radius plus its wall");
  if (!(spec.noise_hu >= 0) || !std::isfinite(spec.noise_hu))
    throw InvalidInputError("smooth tube: the noise must be a finite, non-negative HU value");
}

// Nearest point of the arc to `lps`.
Eigen::Vector3d nearest_axis_point(const SmoothTubeSpec& spec, const Eigen::Vector3d& lps) {
  const ArcPlane& a = arc_plane();
  const double angle = std::atan2(lps.dot(a.e2), lps.dot(a.e1));
  const double s = std::clamp(angle * spec.bend_radius_mm, 0.0, spec.length_mm);
  Eigen::Vector3d best = smooth_tube_centerline(spec, s);
  for (double end : {0.0, spec.length_mm}) {  // beyond an end, or across the arc's gap
    const Eigen::Vector3d e = smooth_tube_centerline(spec, end);
    if ((e - lps).squaredNorm() < (best - lps).squaredNorm()) best = e;
  }
  return best;
}

// Cumulative normal distribution.
double phi(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

}  // namespace

Eigen::Vector3d smooth_tube_centerline(const SmoothTubeSpec& spec, double s_mm) {
  const ArcPlane& a = arc_plane();
  const double t = arc_angle(spec, s_mm);
  return spec.bend_radius_mm * (std::cos(t) * a.e1 + std::sin(t) * a.e2);
}

Eigen::Matrix3d smooth_tube_frame(const SmoothTubeSpec& spec, double s_mm) {
  const ArcPlane& a = arc_plane();
  const double t = arc_angle(spec, s_mm);
  Eigen::Matrix3d f;
  f.col(0) = -std::sin(t) * a.e1 + std::cos(t) * a.e2;    // T
  f.col(1) = -(std::cos(t) * a.e1 + std::sin(t) * a.e2);  // N, towards the bend's centre
  f.col(2) = f.col(0).cross(f.col(1));                    // B = n
  return f;
}

Eigen::Vector3d smooth_tube_wall_point(const SmoothTubeSpec& spec, double s_mm, double theta) {
  const Eigen::Matrix3d f = smooth_tube_frame(spec, s_mm);
  return smooth_tube_centerline(spec, s_mm) +
         spec.radius_mm * (std::cos(theta) * f.col(1) + std::sin(theta) * f.col(2));
}

double smooth_tube_axis_distance(const SmoothTubeSpec& spec, const Eigen::Vector3d& lps) {
  return (lps - nearest_axis_point(spec, lps)).norm();
}

Volume make_smooth_tube_volume(const SmoothTubeSpec& spec) {
  validate(spec);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  const double reach = spec.radius_mm + spec.wall_mm + spec.margin_mm;
  for (int i = 0; i <= 64; ++i) {
    const Eigen::Vector3d c = smooth_tube_centerline(spec, spec.length_mm * i / 64.0);
    lo = lo.cwiseMin(c - Eigen::Vector3d::Constant(reach));
    hi = hi.cwiseMax(c + Eigen::Vector3d::Constant(reach));
  }
  VolumeGeometry g;
  g.spacing = spec.spacing;
  g.origin = lo;
  g.direction = Eigen::Matrix3d::Identity();
  for (int a = 0; a < 3; ++a) g.dims[a] = int64_t(std::ceil((hi[a] - lo[a]) / g.spacing[a])) + 1;
  if (g.dims[0] * g.dims[1] * g.dims[2] > (int64_t(1) << 26))
    throw InvalidInputError("smooth tube: the grid would exceed 64 Mvoxel; use coarser spacing");
  Volume ct(g, int16_t(0));
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i) {
        const Eigen::Vector3d x = g.index_to_lps(Eigen::Vector3d(double(i), double(j), double(k)));
        const Eigen::Vector3d away = x - nearest_axis_point(spec, x);
        const double d = away.norm();
        const Eigen::Vector3d n = d > 1e-9 ? Eigen::Vector3d(away / d) : Eigen::Vector3d::UnitX();
        const double box = n.cwiseProduct(spec.spacing).squaredNorm() / 12.0;
        const double sigma = std::sqrt(spec.psf_mm * spec.psf_mm + box);
        double hu = spec.air_hu + (spec.wall_hu - spec.air_hu) * phi((d - spec.radius_mm) / sigma);
        hu += (spec.fat_hu - spec.wall_hu) * phi((d - spec.radius_mm - spec.wall_mm) / sigma);
        if (spec.noise_hu > 0) hu += spec.noise_hu * noise(rng);
        ct.at(i, j, k) = clamp_to_int16(hu);
      }
  return ct;
}

}  // namespace colonflat::phantom
