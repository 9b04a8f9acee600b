#pragma once
// A rendered image as a Secondary Capture's pixels: RGBA → RGB (the renderer's alpha is opaque).
#include <algorithm>

#include "core/io/secondary_capture.hpp"
#include "core/render/render_request.hpp"

namespace colonflat {

inline SecondaryCaptureImage capture_image(const render::RgbaImage& image) {
  SecondaryCaptureImage out{image.width, image.height, {}};
  out.rgb.resize(size_t(image.width) * size_t(image.height) * 3);
  for (size_t p = 0, n = size_t(image.width) * size_t(image.height); p < n; ++p)
    std::copy_n(image.pixels.data() + p * 4, 3, out.rgb.data() + p * 3);
  return out;
}

}  // namespace colonflat
