// The flattened image's tile grid and tile requests (core/render/flat_tiles.hpp): every level is
// tiled exactly once, at the sizes Deep Zoom and IIIF clients compute on their own, and a tile's
// request covers exactly its part of the rectangle.
#include <gtest/gtest.h>

#include "core/common/errors.hpp"
#include "core/render/flat_tiles.hpp"

namespace colonflat::render {
namespace {

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }

// The image is the rectangle and its overlap band b = max(15 mm, W / 10) on both sides.
TEST(FlatTiles, FullSizeIs16384AlongTheColonKeepingTheAspectRatioOfTheBandedImage) {
  EXPECT_EQ(flat_image_size(100, 1200), (FlatImageSize{1775, 16384}));  // (100 + 30) / 1200
  EXPECT_EQ(flat_image_size(300, 1200), (FlatImageSize{4915, 16384}));  // (300 + 60) / 1200
  EXPECT_EQ(flat_image_size(1e-6, 1e9).width, 1);                       // never zero columns
  EXPECT_THROW((void)flat_image_size(0, 1000), InvalidInputError);
  EXPECT_THROW((void)flat_image_size(100, -1), InvalidInputError);
  EXPECT_THROW((void)flat_image_size(std::nan(""), 1000), InvalidInputError);
}

TEST(FlatTiles, LevelsEndWhereTheImageFitsOneTile) {
  EXPECT_EQ(flat_tile_levels({1365, 16384}), 6);  // 16384 / 2^6 = 256
  EXPECT_EQ(flat_tile_levels({200, 100}), 0);
  EXPECT_EQ(flat_tile_levels({257, 10}), 1);
}

// Each level's tiles cover the level image ceil(full / s) exactly, without overlap, and each
// tile's region is s times its output pixels (cut at the image's edge).
TEST(FlatTiles, EveryLevelIsTiledExactlyOnceAtTheLevelsSize) {
  const FlatImageSize full{1365, 16384};
  for (int s = 0; s <= flat_tile_levels(full); ++s) {
    const int64_t scale = int64_t(1) << s;
    const FlatImageSize grid = flat_tile_grid(full, s);
    const int64_t level_w = ceil_div(full.width, scale), level_h = ceil_div(full.height, scale);
    EXPECT_EQ(grid.width, ceil_div(level_w, 256)) << s;
    EXPECT_EQ(grid.height, ceil_div(level_h, 256)) << s;
    int64_t columns_px = 0, rows_px = 0, area = 0;
    for (int64_t row = 0; row < grid.height; ++row)
      for (int64_t col = 0; col < grid.width; ++col) {
        const auto t = flat_tile(full, s, col, row);
        ASSERT_TRUE(t) << s << " " << col << " " << row;
        EXPECT_EQ(t->region.x, col * 256 * scale);
        EXPECT_EQ(t->region.y, row * 256 * scale);
        EXPECT_EQ(t->width, std::min<int64_t>(256, level_w - col * 256)) << s;  // Deep Zoom's
        EXPECT_EQ(t->height, std::min<int64_t>(256, level_h - row * 256)) << s;
        area += t->region.w * t->region.h;
        if (row == 0) columns_px += t->width;
        if (col == 0) rows_px += t->height;
      }
    EXPECT_EQ(area, full.width * full.height) << s;
    EXPECT_EQ(columns_px, level_w) << s;
    EXPECT_EQ(rows_px, level_h) << s;
    EXPECT_FALSE(flat_tile(full, s, grid.width, 0));
    EXPECT_FALSE(flat_tile(full, s, 0, grid.height));
    EXPECT_FALSE(flat_tile(full, s, -1, 0));
  }
}

TEST(FlatTiles, ARequestCoversItsPartOfTheImage) {
  const FlatImageSize full{1000, 16384};
  const double w_mm = 70, h_mm = 1638.4;  // 70 + 2 · 15 mm of band: 0.1 mm per pixel both ways
  ASSERT_EQ(flat_image_size(w_mm, h_mm), full);
  const FlatRequest r =
      flat_tile_request(w_mm, h_mm, full, {512, 1024, 256, 512}, 128, 256, "default");
  EXPECT_DOUBLE_EQ(r.u0, 51.2 - 15);
  EXPECT_DOUBLE_EQ(r.u1, 76.8 - 15);
  EXPECT_DOUBLE_EQ(r.v0, 102.4);
  EXPECT_DOUBLE_EQ(r.v1, 153.6);
  EXPECT_EQ(r.width, 128);
  EXPECT_EQ(r.height, 256);
  EXPECT_EQ(r.mode, RenderMode::kEndoluminal);
  EXPECT_TRUE(r.shading.overlay.empty());
  // The first column is the band's start, the far edge of an edge tile the band's end, never
  // beyond it.
  EXPECT_DOUBLE_EQ(flat_tile_request(w_mm, h_mm, full, {0, 0, 8, 8}, 8, 8, "default").u0, -15);
  const FlatRequest edge =
      flat_tile_request(w_mm, h_mm, full, {768, 0, 256, 256}, 232, 256, "translucent");
  EXPECT_DOUBLE_EQ(edge.u1, w_mm + 15);
  EXPECT_EQ(edge.mode, RenderMode::kTranslucent);
  EXPECT_EQ(flat_tile_request(w_mm, h_mm, full, {0, 0, 1, 1}, 1, 1, "color").mode,
            RenderMode::kEndoluminal);
  const FlatRequest d = flat_tile_request(w_mm, h_mm, full, {0, 0, 1, 1}, 1, 1, "distortion");
  EXPECT_EQ(d.shading.overlay, "log_area");
  for (const auto& q : flat_tile_qualities())
    EXPECT_EQ(to_string(flat_tile_request(w_mm, h_mm, full, {0, 0, 8, 8}, 8, 8, q).mode), q);
}

// A part of the rectangle in mm names the pixels that show it: the inverse of the request's
// mapping, rounded outwards, cut to the image.
TEST(FlatTiles, APartOfTheRectangleNamesThePixelsThatShowIt) {
  const FlatImageSize full{1000, 16384};
  const double w_mm = 70, h_mm = 1638.4;  // 0.1 mm per pixel both ways, 15 mm of band
  EXPECT_EQ(flat_pixel_region(w_mm, h_mm, full, 36.5, 102.5, 61.5, 153.5),
            (FlatPixelRegion{515, 1025, 250, 510}));
  EXPECT_EQ(flat_pixel_region(w_mm, h_mm, full, 10.04, 5.06, 10.11, 5.07),
            (FlatPixelRegion{250, 50, 2, 1}));  // outwards: every pixel that shows some of it
  // Around a corner: cut to the image, never empty.
  EXPECT_EQ(flat_pixel_region(w_mm, h_mm, full, -40, -10, -20, 20),
            (FlatPixelRegion{0, 0, 1, 200}));
  EXPECT_EQ(flat_pixel_region(w_mm, h_mm, full, 80, 1630, 200, 1700),
            (FlatPixelRegion{950, 16300, 50, 84}));
  // The round trip covers the part asked for.
  const FlatPixelRegion r = flat_pixel_region(w_mm, h_mm, full, 3.33, 400.01, 23.37, 440.02);
  const FlatRequest back = flat_tile_request(w_mm, h_mm, full, r, 8, 8, "default");
  EXPECT_LE(back.u0, 3.33);
  EXPECT_GE(back.u1, 23.37);
  EXPECT_LE(back.v0, 400.01);
  EXPECT_GE(back.v1, 440.02);
}

TEST(FlatTiles, BadTileRequestsAreInvalidInput) {
  const FlatImageSize full{1000, 16384};
  EXPECT_THROW((void)flat_tile_request(100, 1000, full, {0, 0, 8, 8}, 8, 8, "sepia"),
               InvalidInputError);
  EXPECT_THROW((void)flat_tile_request(100, 1000, full, {1000, 0, 8, 8}, 8, 8, "default"),
               InvalidInputError);
  EXPECT_THROW((void)flat_tile_request(100, 1000, full, {0, 0, 0, 8}, 8, 8, "default"),
               InvalidInputError);
  EXPECT_THROW((void)flat_tile_request(100, 1000, full, {0, 0, 8, 8}, 0, 8, "default"),
               InvalidInputError);
}

}  // namespace
}  // namespace colonflat::render
