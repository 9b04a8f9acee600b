// The prerendered pyramid's plan and file names against the clients that read them: the tile
// URLs OpenSeadragon computes for a IIIF Image 3.0 level-0 service (its IIIFTileSource
// algorithm, re-implemented here from its source), and the Deep Zoom layout.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "core/common/errors.hpp"
#include "core/study/tile_pyramid.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr render::FlatImageSize kFull{1365, 16384};

// OpenSeadragon's IIIFTileSource.getTileUrl for a version 3 service without "sizes" levels:
// maxLevel = log2(largest scale factor), level scale 2^-(maxLevel - level).
std::string osd_tile_url(int64_t width, int64_t height, int max_level, int level, int64_t x,
                         int64_t y, const std::string& format) {
  const double scale = std::pow(0.5, max_level - level);
  const auto level_w = int64_t(std::ceil(double(width) * scale));
  const auto level_h = int64_t(std::ceil(double(height) * scale));
  const int64_t tile = 256, region_side = std::llround(double(tile) / scale);
  std::string region, size;
  if (level_w < tile && level_h < tile) {
    region = "full";
    size = level_w == width && level_h == height
               ? "max"
               : std::to_string(level_w) + "," + std::to_string(level_h);
  } else {
    const int64_t rx = x * region_side, ry = y * region_side;
    const int64_t rw = std::min(region_side, width - rx), rh = std::min(region_side, height - ry);
    region = x == 0 && y == 0 && rw == width && rh == height
                 ? "full"
                 : std::to_string(rx) + "," + std::to_string(ry) + "," + std::to_string(rw) + "," +
                       std::to_string(rh);
    const int64_t sw = std::min(tile, level_w - x * tile), sh = std::min(tile, level_h - y * tile);
    size = sw == width && sh == height ? "max" : std::to_string(sw) + "," + std::to_string(sh);
  }
  return region + "/" + size + "/0/default." + format;
}

PyramidOptions iiif_options() {
  PyramidOptions o;
  o.format = PyramidFormat::kIiif;
  return o;
}

PyramidOptions dzi_options() {
  PyramidOptions o;
  o.format = PyramidFormat::kDzi;
  o.tile_format = "png";
  return o;
}

TEST(TilePyramid, IiifLevelsAreTheScaleFactorsDownToOneTile) {
  const PyramidPlan plan = plan_pyramid(kFull, iiif_options());
  EXPECT_EQ(plan.finest_level, 6);
  ASSERT_EQ(plan.levels.size(), 7u);
  const std::vector<std::pair<int64_t, int64_t>> grids = {{1, 1},  {1, 2},  {1, 4}, {1, 8},
                                                          {2, 16}, {3, 32}, {6, 64}};
  int64_t total = 0;
  for (size_t i = 0; i < grids.size(); ++i) {
    EXPECT_EQ(plan.levels[i].level, int(i));
    EXPECT_EQ(plan.levels[i].scale_log2, 6 - int(i));
    EXPECT_EQ(plan.levels[i].grid.width, grids[i].first) << i;
    EXPECT_EQ(plan.levels[i].grid.height, grids[i].second) << i;
    total += grids[i].first * grids[i].second;
  }
  EXPECT_EQ(plan.tiles, total);
}

TEST(TilePyramid, IiifTilePathsAreTheUrlsOpenSeadragonRequests) {
  const PyramidOptions o = iiif_options();
  const PyramidPlan plan = plan_pyramid(kFull, o);
  std::set<std::string> paths;
  for (const PyramidLevel& level : plan.levels)
    for (int64_t row = 0; row < level.grid.height; ++row)
      for (int64_t col = 0; col < level.grid.width; ++col) {
        const std::string path = pyramid_tile_path(o, plan, level, col, row).generic_string();
        EXPECT_EQ(path, osd_tile_url(kFull.width, kFull.height, plan.finest_level, level.level, col,
                                     row, "jpg"));
        paths.insert(path);
      }
  EXPECT_EQ(int64_t(paths.size()), plan.tiles);  // no two tiles share a file
  EXPECT_EQ(pyramid_tile_path(o, plan, plan.levels[0], 0, 0), "full/22,256/0/default.jpg");
  EXPECT_EQ(pyramid_tile_path(o, plan, plan.levels[6], 5, 63),
            "1280,16128,85,256/85,256/0/default.jpg");
}

TEST(TilePyramid, IiifInfoJsonIsLevel0WithTheWrittenScaleFactors) {
  PyramidOptions o = iiif_options();
  o.max_level = 4;
  const PyramidPlan plan = plan_pyramid(kFull, o);
  const json info = json::parse(pyramid_descriptor(o, plan, "/srv/tiles/colon-1"));
  EXPECT_EQ(info["@context"], "http://iiif.io/api/image/3/context.json");
  EXPECT_EQ(info["type"], "ImageService3");
  EXPECT_EQ(info["protocol"], "http://iiif.io/api/image");
  EXPECT_EQ(info["profile"], "level0");
  EXPECT_EQ(info["id"], "colon-1");  // relative to a page beside the pyramid
  EXPECT_EQ(info["width"], kFull.width);
  EXPECT_EQ(info["height"], kFull.height);
  EXPECT_EQ(info["tiles"][0]["width"], 256);
  EXPECT_EQ(info["tiles"][0]["scaleFactors"], json::array({4, 8, 16, 32, 64}));
  EXPECT_EQ(info["sizes"], json::parse(R"([{"width": 22, "height": 256}])"));
  EXPECT_FALSE(info.contains("extraFormats"));
  o.base_url = "https://example.org/iiif/colon-1";
  o.tile_format = "png";
  const json png = json::parse(pyramid_descriptor(o, plan, "/srv/tiles/colon-1/"));
  EXPECT_EQ(png["id"], o.base_url);
  EXPECT_EQ(png["preferredFormats"], json::array({"png"}));
  EXPECT_EQ(json::parse(pyramid_descriptor(iiif_options(), plan, "/srv/tiles/colon-1/"))["id"],
            "colon-1");
}

TEST(TilePyramid, DziLevelsGoDownToOnePixel) {
  const PyramidOptions o = dzi_options();
  const PyramidPlan plan = plan_pyramid(kFull, o);
  EXPECT_EQ(plan.finest_level, 14);  // 2^14 = 16384
  ASSERT_EQ(plan.levels.size(), 15u);
  int64_t total = 0;
  for (const PyramidLevel& level : plan.levels) {
    const int64_t divisor = int64_t(1) << (14 - level.level);
    const int64_t w = (kFull.width + divisor - 1) / divisor, h = kFull.height / divisor;
    EXPECT_EQ(level.grid.width, (w + 255) / 256) << level.level;
    EXPECT_EQ(level.grid.height, (h + 255) / 256) << level.level;
    total += level.grid.width * level.grid.height;
  }
  EXPECT_EQ(plan.tiles, total);
  EXPECT_EQ(pyramid_tile_path(o, plan, plan.levels[14], 5, 63), "colon_files/14/5_63.png");
  EXPECT_EQ(pyramid_descriptor_path(o), "colon.dzi");
  const std::string xml = pyramid_descriptor(o, plan, "out");
  for (const char* needle :
       {"xmlns=\"http://schemas.microsoft.com/deepzoom/2008\"", "Format=\"png\"", "Overlap=\"0\"",
        "TileSize=\"256\"", "<Size Width=\"1365\" Height=\"16384\"/>"})
    EXPECT_NE(xml.find(needle), std::string::npos) << needle << " in " << xml;
}

TEST(TilePyramid, BadOptionsAreInvalidInputNamingTheProblem) {
  const auto message = [](const PyramidOptions& o) {
    try {
      (void)plan_pyramid(kFull, o);
    } catch (const InvalidInputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  PyramidOptions o = iiif_options();
  o.max_level = 7;
  EXPECT_NE(message(o).find("outside 0..6"), std::string::npos) << message(o);
  o.max_level = -2;
  EXPECT_NE(message(o).find("max level"), std::string::npos);
  o = iiif_options();
  o.mode = "sepia";
  EXPECT_NE(message(o).find("sepia"), std::string::npos);
  o = iiif_options();
  o.tile_format = "gif";
  EXPECT_NE(message(o).find("gif"), std::string::npos);
  o = iiif_options();
  o.threads = 0;
  EXPECT_NE(message(o).find("threads"), std::string::npos);
  o = dzi_options();
  o.name = "../up";
  EXPECT_NE(message(o).find("plain file name"), std::string::npos);
  EXPECT_THROW((void)parse_pyramid_format("tiff"), InvalidInputError);
}

}  // namespace
}  // namespace colonflat
