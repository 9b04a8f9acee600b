#pragma once
// The flattened colon as one big image and its tiles: the full size in pixels, the grid of
// 256-pixel tiles at each power-of-two scale, and the render request of any pixel region at any
// output size. The image shows u ∈ [−b, W + b] (columns) × v ∈ [0, H] (rows): the rectangle and
// the overlap band of flat_band.hpp on either side of the cut, so column x is at
// u = x · (W + 2b) / width − b. The service's IIIF and XYZ tiles and the prerendered pyramids
// (tile_pyramid.hpp) all come from here, so a tile rendered by either is the same request, hence
// the same bytes.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/render/flat_band.hpp"
#include "core/render/render_request.hpp"

namespace colonflat::render {

/// Pixels along the colon (v) of the full image: ≥ 4× the paper's 4000, so that the finest
/// level shows CT detail (~0.1 mm per pixel on a 1.5 m colon).
inline constexpr int64_t kFlatFullHeight = 16384;
/// The side of a pyramid tile, in output pixels.
inline constexpr int64_t kFlatTileSize = 256;

struct FlatImageSize {
  int64_t width = 0, height = 0;
  friend bool operator==(const FlatImageSize&, const FlatImageSize&) = default;
};

/// A rectangle of the full image in its pixels: 0 ≤ x, 0 ≤ y, w ≥ 1, h ≥ 1.
struct FlatPixelRegion {
  int64_t x = 0, y = 0, w = 0, h = 0;
  friend bool operator==(const FlatPixelRegion&, const FlatPixelRegion&) = default;
};

/// One tile of the pyramid: the region of the full image it shows and its output size.
struct FlatTile {
  FlatPixelRegion region;
  int width = 0, height = 0;
};

/// The full image of a width_mm × height_mm rectangle with its overlap band b =
/// flat_band_mm(width_mm) on both sides: kFlatFullHeight rows, and as many columns as keep the
/// aspect ratio of (W + 2b) × H (rounded, at least 1). Throws InvalidInputError unless both
/// sides are positive and finite.
[[nodiscard]] FlatImageSize flat_image_size(double width_mm, double height_mm);

/// The qualities a flat tile may have besides "default" and "color" (which are endoluminal):
/// "endoluminal", "translucent", "curvature", "distortion" — every RenderMode.
[[nodiscard]] const std::vector<std::string>& flat_tile_qualities();

/// The render request of `region` of the full image `full` (flat_image_size(width_mm,
/// height_mm)) of a width_mm × height_mm rectangle at out_width × out_height pixels in
/// `quality` ("default" and "color" are endoluminal; else a RenderMode name; distortion colours
/// the flat mesh's log_area). Pixel column x is u = x · (W + 2b) / full.width − b, row y is
/// v = y · H / full.height, so a region in the band asks for u < 0 or u > W (the renderers
/// show the wall there periodically). The region's far edges are clamped to the image, u ≤ W +
/// b and v ≤ H. Throws InvalidInputError for an unknown quality, a region outside
/// the image or a size under one pixel (the renderer checks the size limits).
[[nodiscard]] FlatRequest flat_tile_request(double width_mm, double height_mm, FlatImageSize full,
                                            const FlatPixelRegion& region, int out_width,
                                            int out_height, std::string_view quality);

/// The inverse: the region of the full image `full` (flat_image_size(width_mm, height_mm)) that
/// shows the part [u0, u1] × [v0, v1] of the rectangle (mm; u may reach into the band, −b … W +
/// b), rounded outwards to whole pixels and cut to the image, at least one pixel a side. For a
/// IIIF region that names a part of the wall in mm (a finding's key image).
[[nodiscard]] FlatPixelRegion flat_pixel_region(double width_mm, double height_mm,
                                                FlatImageSize full, double u0, double v0, double u1,
                                                double v1);

/// Where (u, v) (mm of the rectangle, u in the band allowed) lies in the full image, in its
/// continuous pixel coordinates (column x, row y; pixel (i, j) covers [i, i + 1) × [j, j + 1)).
[[nodiscard]] Eigen::Vector2d flat_pixel_point(double width_mm, double height_mm,
                                               FlatImageSize full, double u, double v);

/// The number of pyramid levels above full resolution: the smallest z with
/// kFlatTileSize · 2^z ≥ max(width, height), so that at scale 2^z the image fits one tile.
[[nodiscard]] int flat_tile_levels(FlatImageSize full);

/// Columns and rows of tiles at scale 2^scale_log2: ceil(ceil(full / 2^s) / kFlatTileSize).
[[nodiscard]] FlatImageSize flat_tile_grid(FlatImageSize full, int scale_log2);

/// The tile (col, row) at scale 2^scale_log2 (0 ≤ scale_log2 < 62): the region of
/// kFlatTileSize · 2^s full pixels a side at (col, row) · that side, cut at the image's edge, at
/// ceil(region / 2^s) output pixels (so the tiles of a level tile the image at
/// ceil(full / 2^s)); nullopt if the tile starts outside the image or col, row < 0.
[[nodiscard]] std::optional<FlatTile> flat_tile(FlatImageSize full, int scale_log2, int64_t col,
                                                int64_t row);

}  // namespace colonflat::render
