#pragma once
// The smooth reconstruction's normals: the exact gradient of the cubic B-spline through the CT
// at every voxel, encoded in 8 bits per axis for a texture that the ray casters interpolate
// trilinearly.
//
// Why: trilinear interpolation of the CT is only C0 and its central-difference gradient changes
// abruptly at every voxel face, so a wall oblique to the grid shows the grid as rings
// ("terraces") — worst at thick slices and at grazing incidence. The tricubic B-spline is C2,
// but evaluated per pixel its gradient costs 24–48 trilinear fetches: 4–7× slower tiles on
// llvmpipe. At the voxels its weights are constants — (1, 4, 1) / 6 and the derivative
// (−1, 0, 1) / 2 — so the gradient there is a separable filter computed once per scene, and
// each pixel reads it with one fetch (tiles got faster than the trilinear gradient's six).
// Measured on the smooth tube (tests/core/render/render_fidelity_test.cpp, 1.4 × 1.4 × 2.0 mm):
// terrace energy 0.47–0.89 % → 0.01–0.07 % of the luma in the flattened image, 1.8 % → 0.25 % in
// the endoluminal view; the phantom's polyps ≥ 6 mm keep their contrast on average
// (tests/core/study/test_study_views.cpp); docs/BENCHMARKS.md has the tables.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/io/volume.hpp"

namespace colonflat::render {

/// Gradients of this magnitude (HU/mm) or more are stored as unit vectors, weaker ones shorter
/// (g / kGradientReferenceHuPerMm): the wall (≈ 500 HU/mm) keeps a precise direction, and noise
/// in flat tissue weighs little when the texture interpolates across the wall.
inline constexpr float kGradientReferenceHuPerMm = 50;

/// One RGBA8 signed-normalised texel per CT voxel (i fastest, like the Volume): x, y, z of the
/// encoded LPS gradient direction (value / 127), w = 0.
struct GradientVolume {
  Eigen::Vector3i dims{0, 0, 0};
  std::vector<int8_t> texels;  ///< dims.prod() · 4
};

/// The encoded gradient of `ct` at each voxel: the gradient of the cubic B-spline through the
/// voxels (voxels outside the grid read −1024 HU, as the ray casters' textures do), taken to LPS
/// through the grid's direction and spacing, then g / max(|g|, kGradientReferenceHuPerMm)
/// rounded to 1/127. Parallel over slices; about 1 s for
/// a 512 × 512 × 460 CT on 2 cores, 4 bytes per voxel. Throws InvalidInputError for an empty CT.
[[nodiscard]] GradientVolume make_gradient_volume(const Volume& ct);

}  // namespace colonflat::render
