#pragma once
// Measures of what a ray-cast image shows that the anatomy does not: the yardstick of render
// fidelity. A smooth wall must render smooth; voxel-grid terraces (rings that follow the CT's
// slices across an oblique wall) are fine structure on a smooth image, so they are measured as
// the energy left after a Gaussian low-pass.
#include <cstdint>
#include <vector>

#include "core/render/render_request.hpp"

namespace colonflat::render {

struct TerraceEnergy {
  /// Standard deviation of luma − its Gaussian low-pass over the measured pixels, as a
  /// percentage of their mean luma.
  double residual_percent = 0;
  /// 99th percentile of |luma − low-pass| over the measured pixels, as a percentage of the
  /// mean luma.
  double p99_percent = 0;
  double mean_luma = 0;  ///< 0..255
  int64_t pixels = 0;    ///< how many pixels were measured
};

/// Terrace energy of `image` (luma 0.299 R + 0.587 G + 0.114 B) on the pixels where `mask`
/// (width · height, row-major, non-zero = wall) is set. The low-pass is a normalised
/// convolution with a Gaussian of sigma_px (σ, pixels; kernel cut at 3σ) over the masked pixels
/// only, so the background does not leak in; a pixel is measured only where the masked
/// neighbourhood carries ≥ 99 % of the kernel's weight (away from the mask's and the image's
/// edges). Throws InvalidInputError if the mask's size differs from the image's, sigma_px is not
/// in (0, 256], or no pixel qualifies.
[[nodiscard]] TerraceEnergy terrace_energy(const RgbaImage& image, const std::vector<uint8_t>& mask,
                                           double sigma_px = 12);

/// The wall mask of an endoluminal view for terrace_energy: pixels with a finite depth, less
/// those within `margin_px` pixels of a depth discontinuity (a neighbour's depth differs by more
/// than max_relative_jump of the nearer one: an occluding fold or bend, a true edge of the
/// image). depth_mm: width · height, row-major, +infinity where no wall was hit. Throws
/// InvalidInputError if depth_mm's size is not width · height.
[[nodiscard]] std::vector<uint8_t> smooth_depth_mask(const std::vector<float>& depth_mm, int width,
                                                     int height, double max_relative_jump = 0.05,
                                                     int margin_px = 2);

}  // namespace colonflat::render
