#include "core/render/flat_tiles.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/errors.hpp"

namespace colonflat::render {

namespace {

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }

RenderMode quality_mode(std::string_view quality) {
  if (quality == "default" || quality == "color") return RenderMode::kEndoluminal;
  return parse_render_mode(quality);  // InvalidInputError names the quality
}

}  // namespace

FlatImageSize flat_image_size(double width_mm, double height_mm) {
  if (!(width_mm > 0) || !(height_mm > 0) || !std::isfinite(width_mm) || !std::isfinite(height_mm))
    throw InvalidInputError("the flat rectangle " + std::to_string(width_mm) + " x " +
                            std::to_string(height_mm) + " mm has no area");
  const double image_mm = width_mm + 2 * flat_band_mm(width_mm);
  return {std::max<int64_t>(1, std::llround(double(kFlatFullHeight) * image_mm / height_mm)),
          kFlatFullHeight};
}

const std::vector<std::string>& flat_tile_qualities() {
  static const std::vector<std::string> qualities = {"endoluminal", "translucent", "curvature",
                                                     "distortion"};
  return qualities;
}

FlatRequest flat_tile_request(double width_mm, double height_mm, FlatImageSize full,
                              const FlatPixelRegion& region, int out_width, int out_height,
                              std::string_view quality) {
  if (region.x < 0 || region.y < 0 || region.w < 1 || region.h < 1 || region.x >= full.width ||
      region.y >= full.height)
    throw InvalidInputError(
        "tile region " + std::to_string(region.x) + "," + std::to_string(region.y) + "," +
        std::to_string(region.w) + "," + std::to_string(region.h) + " is not inside the " +
        std::to_string(full.width) + "x" + std::to_string(full.height) + " image");
  if (out_width < 1 || out_height < 1) throw InvalidInputError("a tile needs at least one pixel");
  FlatRequest f;
  const double band = flat_band_mm(width_mm);
  const double mm_u = (width_mm + 2 * band) / double(full.width);
  const double mm_v = height_mm / double(full.height);
  f.u0 = double(region.x) * mm_u - band;
  f.u1 = std::min(width_mm + band, double(region.x + region.w) * mm_u - band);
  f.v0 = double(region.y) * mm_v;
  f.v1 = std::min(height_mm, double(region.y + region.h) * mm_v);
  f.width = out_width;
  f.height = out_height;
  f.mode = quality_mode(quality);
  if (f.mode == RenderMode::kDistortion) f.shading.overlay = "log_area";
  return f;
}

Eigen::Vector2d flat_pixel_point(double width_mm, double height_mm, FlatImageSize full, double u,
                                 double v) {
  const double band = flat_band_mm(width_mm);
  return {(u + band) * double(full.width) / (width_mm + 2 * band),
          v * double(full.height) / height_mm};
}

FlatPixelRegion flat_pixel_region(double width_mm, double height_mm, FlatImageSize full, double u0,
                                  double v0, double u1, double v1) {
  const double band = flat_band_mm(width_mm);
  const double px_u = double(full.width) / (width_mm + 2 * band);
  const double px_v = double(full.height) / height_mm;
  const auto cut = [](double pixel, int64_t size) {
    return std::clamp<int64_t>(int64_t(pixel), 0, size);
  };
  const int64_t x0 = cut(std::floor((u0 + band) * px_u), full.width - 1),
                x1 = cut(std::ceil((u1 + band) * px_u), full.width),
                y0 = cut(std::floor(v0 * px_v), full.height - 1),
                y1 = cut(std::ceil(v1 * px_v), full.height);
  return {x0, y0, std::max<int64_t>(1, x1 - x0), std::max<int64_t>(1, y1 - y0)};
}

int flat_tile_levels(FlatImageSize full) {
  int z = 0;
  while ((kFlatTileSize << z) < std::max(full.width, full.height)) ++z;
  return z;
}

FlatImageSize flat_tile_grid(FlatImageSize full, int scale_log2) {
  const int64_t scale = int64_t(1) << scale_log2;
  return {ceil_div(ceil_div(full.width, scale), kFlatTileSize),
          ceil_div(ceil_div(full.height, scale), kFlatTileSize)};
}

std::optional<FlatTile> flat_tile(FlatImageSize full, int scale_log2, int64_t col, int64_t row) {
  const int64_t scale = int64_t(1) << scale_log2, side = kFlatTileSize * scale;
  if (col < 0 || row < 0 || col >= ceil_div(full.width, side) || row >= ceil_div(full.height, side))
    return std::nullopt;
  FlatTile t;
  t.region = {col * side, row * side, std::min(side, full.width - col * side),
              std::min(side, full.height - row * side)};
  t.width = int(ceil_div(t.region.w, scale));
  t.height = int(ceil_div(t.region.h, scale));
  return t;
}

}  // namespace colonflat::render
