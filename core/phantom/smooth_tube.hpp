#pragma once
// The render fidelity yardstick: a perfectly smooth, curved colon-like tube whose centerline is
// oblique to every axis of an anisotropic voxel grid, partial-volume blurred, optionally noisy.
// Every ray-cast image of it should be smooth: whatever fine structure an image of this tube
// shows (rings, terraces, staircases) is an artifact of the reconstruction, never anatomy.
//
// Geometry (LPS mm): the centerline c(s), s ∈ [0, L], is a circular arc of radius bend_radius
// about the LPS origin in the plane spanned by the orthonormal e1, e2 (normal n = e1 × e2):
//   c(s) = bend_radius · (cos(s / bend_radius) e1 + sin(s / bend_radius) e2).
// The lumen (air) is every point within `radius` of the arc (spherical caps at both ends), the
// wall a wall_mm shell of soft tissue around it, fat beyond, filling the whole grid (the body).
#include <Eigen/Core>
#include <cstdint>

#include "core/io/volume.hpp"

namespace colonflat::phantom {

struct SmoothTubeSpec {
  double radius_mm = 12;        ///< lumen radius
  double length_mm = 140;       ///< L, along the centerline
  double bend_radius_mm = 160;  ///< the centerline arc's radius (> radius_mm)
  double wall_mm = 3;           ///< soft-tissue wall thickness
  double air_hu = -1000, wall_hu = 40, fat_hu = -100;
  /// The scanner's point spread (mm, Gaussian σ). Each voxel also averages over its own box,
  /// so the edge blur across a wall of unit normal n is σ² = psf² + Σₐ (nₐ·spacingₐ)² / 12:
  /// anisotropic, widest across walls facing the thick-slice axis, as in a real CT.
  double psf_mm = 0.6;
  double noise_hu = 0;  ///< standard deviation of Gaussian noise added per voxel (0: none)
  uint32_t seed = 1;    ///< of the noise
  Eigen::Vector3d spacing{1.4, 1.4, 2.0};  ///< voxel size (i, j, k), mm
  double margin_mm = 12;                   ///< grid margin around the wall's bounding box
};

/// The centerline's frame at arc length s (clamped to [0, L]): unit tangent T (towards s = L),
/// unit normal N (towards the bend's centre) and binormal B = T × N, as matrix columns.
[[nodiscard]] Eigen::Matrix3d smooth_tube_frame(const SmoothTubeSpec& spec, double s_mm);

/// c(s), LPS mm (s clamped to [0, L]).
[[nodiscard]] Eigen::Vector3d smooth_tube_centerline(const SmoothTubeSpec& spec, double s_mm);

/// The lumen's boundary at arc length s and angle θ (radians) around the centerline:
/// c(s) + radius · (cos θ N + sin θ B).
[[nodiscard]] Eigen::Vector3d smooth_tube_wall_point(const SmoothTubeSpec& spec, double s_mm,
                                                     double theta);

/// Distance (mm) from `lps` to the centerline arc (to its end points beyond its ends).
[[nodiscard]] double smooth_tube_axis_distance(const SmoothTubeSpec& spec,
                                               const Eigen::Vector3d& lps);

/// The CT of the tube: an axis-aligned LPS grid (identity direction) of `spacing` covering the
/// wall with `margin_mm` to spare, each voxel the analytic partial-volume value at its centre
/// (plus noise), int16 HU. Throws InvalidInputError for non-positive or non-finite sizes, a
/// bend radius not above the tube's radius, or a grid over 64 Mvoxel.
[[nodiscard]] Volume make_smooth_tube_volume(const SmoothTubeSpec& spec);

}  // namespace colonflat::phantom
