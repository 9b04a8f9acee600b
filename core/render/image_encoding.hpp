#pragma once
// Encoding rendered images for the wire (PNG, JPEG, WebP) and decoding them back, in memory,
// through OpenImageIO's IOProxy (no temporary files).
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/render/render_request.hpp"

namespace colonflat::render {

enum class ImageFormat { kPng, kJpeg, kWebp };

/// "png", "jpg" or "jpeg", "webp" (case-insensitive). Throws InvalidInputError otherwise.
ImageFormat parse_image_format(std::string_view name);
/// "image/png", "image/jpeg", "image/webp".
std::string mime_type(ImageFormat format);

struct EncodeOptions {
  int quality = 90;  ///< JPEG and (lossy) WebP, 1..100
  /// zlib level 0..9. 3: a 256² tile in ~8 ms, 2× faster than 6 for ~20% more bytes.
  int png_compression = 3;
  bool keep_alpha = true;  ///< PNG only, and only when some pixel is not opaque
};

/// The encoded file. Rendered images are opaque and encode as RGB (a quarter fewer bytes); a
/// PNG keeps a non-opaque alpha channel. JPEG and WebP are always RGB: JPEG has no alpha, and
/// OpenImageIO 2.4's WebP plugin does not round-trip partial alpha. Throws InvalidInputError
/// for an empty or inconsistent image or options out of range, Error if the encoder fails.
std::vector<uint8_t> encode_image(const RgbaImage& image, ImageFormat format,
                                  const EncodeOptions& options = {});

/// Decodes a PNG, JPEG or WebP file (recognised by its signature) to RGBA (alpha 255 where the
/// file has none). Throws InvalidInputError for anything else or a corrupt file.
RgbaImage decode_image(std::span<const uint8_t> bytes);

}  // namespace colonflat::render
