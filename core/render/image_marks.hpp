#pragma once
// The mark that says "here" on a rendered image: a ring with four ticks around a point, opaque
// yellow (255, 220, 0), drawn over the pixels. The endoluminal view marks its target with it, and
// a finding's flattened key image marks the finding, so both key images point at the same wall.
#include <Eigen/Core>

#include "core/render/render_request.hpp"

namespace colonflat::render {

/// Draws the mark centred at `center_px` (pixel (i, j) covers [i, i + 1) × [j, j + 1)), its ring
/// radius max(6, min(width, height) / 40) pixels; the parts outside the image are left out (a
/// centre outside it draws what falls inside, or nothing).
void draw_target_mark(RgbaImage& image, const Eigen::Vector2d& center_px);

}  // namespace colonflat::render
