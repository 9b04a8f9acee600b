// The IIIF Image API 3.0 rules of server/http/iiif: every region and size form with its numbers
// (the spec's own examples on its 300x200 image), the tile requests a viewer makes, each error
// with its status, info.json, and random input that must only ever raise IiifError.
#include "server/http/iiif.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <string>
#include <vector>

namespace colonflat::server {
namespace {

using nlohmann::json;

// The flattened colon: 16384 pixels along it, 1520 around it.
constexpr int64_t kColonW = 1520, kColonH = 16384;
const std::vector<std::string> kExtra = {"endoluminal", "translucent", "curvature", "distortion"};

struct Call {
  std::string region = "full", size = "max", rotation = "0", quality_format = "default.jpg";
  int64_t width = 300, height = 200;  // the spec's example image
  IiifLimits limits{};
};

IiifImageRequest parse(const Call& c) {
  return parse_image_request(c.region, c.size, c.rotation, c.quality_format, c.width, c.height,
                             c.limits, kExtra);
}

IiifImageRequest parse_region(const std::string& region, int64_t w = 300, int64_t h = 200) {
  return parse({.region = region, .width = w, .height = h});
}

IiifImageRequest parse_size(const std::string& size, IiifLimits limits = {}) {
  return parse({.size = size, .limits = limits});
}

// The status of the IiifError the call throws; 0 if it succeeds. Any other exception fails.
int status_of(const Call& c) {
  try {
    (void)parse(c);
    return 0;
  } catch (const IiifError& e) {
    EXPECT_FALSE(std::string(e.what()).empty());
    return e.status();
  }
}

void expect_region(const IiifImageRequest& r, IiifRegion region, int w, int h) {
  EXPECT_EQ(r.region, region) << r.region.x << "," << r.region.y << "," << r.region.w << ","
                              << r.region.h;
  EXPECT_EQ(r.width, w);
  EXPECT_EQ(r.height, h);
}

// ---- region (§4.1) ----

TEST(IiifRegion, FullIsTheWholeImage) {
  expect_region(parse_region("full", kColonW, kColonH), {0, 0, kColonW, kColonH}, 1520, 16384);
}

TEST(IiifRegion, SquareIsCentredInTheLongerDimension) {
  expect_region(parse_region("square"), {50, 0, 200, 200}, 200, 200);
  expect_region(parse_region("square", kColonW, kColonH), {0, 7432, 1520, 1520}, 1520, 1520);
  expect_region(parse_region("square", 5, 2), {1, 0, 2, 2}, 2, 2);
}

TEST(IiifRegion, PixelsAsGivenAndClippedAtTheEdge) {
  expect_region(parse_region("125,15,120,140"), {125, 15, 120, 140}, 120, 140);
  // The spec's example 5: "Returned image is 175,185 px".
  expect_region(parse_region("125,15,200,200"), {125, 15, 175, 185}, 175, 185);
  expect_region(parse_region("299,199,1,1"), {299, 199, 1, 1}, 1, 1);
  expect_region(parse_region("0,0,9223372036854775807,9223372036854775807"), {0, 0, 300, 200}, 300,
                200);
  expect_region(parse_region("007,0,10,10"), {7, 0, 10, 10}, 10, 10);
}

TEST(IiifRegion, PercentMatchesTheSpecExamples) {
  // Examples 4 and 6 are the pct equivalents of examples 3 and 5.
  expect_region(parse_region("pct:41.6,7.5,40,70"), {125, 15, 120, 140}, 120, 140);
  expect_region(parse_region("pct:41.6,7.5,66.6,100"), {125, 15, 175, 185}, 175, 185);
  expect_region(parse_region("pct:0,0,100,100"), {0, 0, 300, 200}, 300, 200);
  expect_region(parse_region("pct:50,50,1000,1000"), {150, 100, 150, 100}, 150, 100);
  expect_region(parse_region("pct:.5,0.,1,1"), {2, 0, 3, 2}, 3, 2);
}

TEST(IiifRegion, PercentEdgesAreSharedAndNeverEmpty) {
  const auto a = parse_region("pct:0,0,33.3,100").region;
  const auto b = parse_region("pct:33.3,0,33.3,100").region;
  EXPECT_EQ(a.x + a.w, b.x);
  expect_region(parse_region("pct:0,0,0.01,0.01"), {0, 0, 1, 1}, 1, 1);
  expect_region(parse_region("pct:99.99,99.99,1,1"), {299, 199, 1, 1}, 1, 1);
}

TEST(IiifRegion, ErrorsAre400) {
  for (const std::string bad : {"0,0,0,10",
                                "0,0,10,0",
                                "300,0,10,10",
                                "0,200,1,1",
                                "9223372036854775807,0,1,1",
                                "pct:100,0,1,1",
                                "pct:0,100,1,1",
                                "pct:0,0,0,5",
                                "pct:0,0,5,0",
                                "",
                                "ful",
                                "Full",
                                "FULL",
                                "full ",
                                "1,2,3",
                                "1,2,3,4,5",
                                "1,2,3,",
                                ",1,2,3",
                                "-1,0,10,10",
                                "+1,0,10,10",
                                " 1,0,10,10",
                                "1.5,0,10,10",
                                "0x10,0,1,1",
                                "1e2,0,1,1",
                                "99999999999999999999,0,1,1",
                                "pct:",
                                "pct:1,2,3",
                                "pct:nan,0,1,1",
                                "pct:inf,0,1,1",
                                "pct:1e2,0,1,1",
                                "pct:-1,0,1,1",
                                "pct:+1,0,1,1",
                                "pct:1..2,0,1,1",
                                "pct:.,0,1,1",
                                "pct:1.2.3,0,1,1",
                                "PCT:0,0,1,1",
                                "pct:0,0,1e0,1",
                                "square,",
                                "0,0,10,10 ",
                                "0;0;10;10"}) {
    EXPECT_EQ(status_of({.region = bad}), 400) << "region '" << bad << "'";
  }
  const std::string huge_pct = "pct:0,0," + std::string(400, '9') + ",1";
  EXPECT_EQ(status_of({.region = huge_pct}), 400);
}

// ---- size (§4.2), the spec's examples on the 300x200 image ----

TEST(IiifSize, MaxIsTheRegionWithinTheLimits) {
  expect_region(parse({.width = kColonW, .height = kColonH}), {0, 0, kColonW, kColonH}, 1520,
                16384);
  // Example 1: "Assuming that the image has a maxWidth of 200px" (maxHeight = maxWidth).
  EXPECT_EQ(parse_size("max", {.max_width = 200, .max_height = 200}).width, 200);
  EXPECT_EQ(parse_size("max", {.max_width = 200, .max_height = 200}).height, 133);
  const auto by_area = parse({.width = 2000, .height = 1000, .limits = {.max_area = 1000000}});
  EXPECT_EQ(by_area.width, 1414);
  EXPECT_EQ(by_area.height, 707);
  const auto narrow = parse({.width = kColonW, .height = kColonH, .limits = {.max_width = 1000}});
  EXPECT_EQ(narrow.width, 1000);
  EXPECT_EQ(narrow.height, 10779);
  // A sliver still gets a pixel rather than an error: max always has an answer.
  const auto sliver = parse({.width = 100000, .height = 1, .limits = {.max_width = 16384}});
  EXPECT_EQ(sliver.width, 16384);
  EXPECT_EQ(sliver.height, 1);
}

TEST(IiifSize, UpMaxScalesToTheLimits) {
  const auto r = parse_size("^max", {.max_width = 360, .max_height = 360});
  EXPECT_EQ(r.width, 360);
  EXPECT_EQ(r.height, 240);
  EXPECT_EQ(parse_size("^max", {.max_width = 360, .max_height = 360, .max_area = 30000}).width,
            212);
}

TEST(IiifSize, EveryFormWithAndWithoutUpscaling) {
  struct Case {
    std::string size;
    int w, h;
  };
  for (const Case& c : std::vector<Case>{{"150,", 150, 100},
                                         {"^360,", 360, 240},
                                         {",150", 225, 150},
                                         {"^,240", 360, 240},
                                         {"pct:50", 150, 100},
                                         {"pct:100", 300, 200},
                                         {"pct:33.3", 100, 67},
                                         {"^pct:120", 360, 240},
                                         {"^pct:50", 150, 100},
                                         {"225,100", 225, 100},
                                         {"300,200", 300, 200},
                                         {"^360,360", 360, 360},
                                         {"^150,", 150, 100},
                                         {"!225,100", 150, 100},
                                         {"!2000,3000", 300, 200},
                                         {"^!360,360", 360, 240},
                                         {"^!100,1000", 100, 67},
                                         {"max", 300, 200}}) {
    const auto r = parse_size(c.size);
    EXPECT_EQ(r.width, c.w) << c.size;
    EXPECT_EQ(r.height, c.h) << c.size;
    EXPECT_EQ(r.region, (IiifRegion{0, 0, 300, 200})) << c.size;
  }
}

TEST(IiifSize, ConfinedSizeRespectsTheLimits) {
  const auto r = parse_size("^!100000,100000", {.max_width = 600, .max_height = 600});
  EXPECT_EQ(r.width, 600);
  EXPECT_EQ(r.height, 400);
}

TEST(IiifSize, ErrorsAre400) {
  for (const std::string bad : {"301,",
                                ",201",
                                "360,",
                                "pct:101",
                                "pct:100.1",
                                "301,200",
                                "300,201",
                                "0,",
                                ",0",
                                "0,0",
                                "!0,10",
                                "!10,0",
                                "pct:0",
                                "^pct:0",
                                "full",
                                "",
                                "^",
                                "^^max",
                                ",^240",
                                "max,",
                                "Max",
                                "-1,",
                                "+1,",
                                "1,2,3",
                                "10,10,",
                                ",",
                                "!",
                                "!10",
                                "!,10",
                                "pct:",
                                "pct:abc",
                                "pct:-5",
                                "pct:1e1",
                                "pct:inf",
                                "^pct:nan",
                                "99999999999999999999,",
                                " 10,",
                                "10 ,",
                                "^16385,",
                                "^,16385",
                                "^10000,10000",
                                "^pct:1000000",
                                "1.5,",
                                "pct:50%"}) {
    EXPECT_EQ(status_of({.size = bad}), 400) << "size '" << bad << "'";
  }
  EXPECT_EQ(status_of({.size = "^pct:" + std::string(400, '9')}), 400);
  // A derived side that rounds to zero is an image under one pixel.
  EXPECT_EQ(status_of({.size = "1,", .width = 10000, .height = 1}), 400);
  EXPECT_EQ(status_of({.size = "pct:0.1", .width = 100, .height = 100}), 400);
}

TEST(IiifSize, UpscalingDisabledIs501OnlyWhenUpscalingIsNeeded) {
  const IiifLimits no_up{.allow_upscaling = false};
  for (const std::string up : {"^360,", "^,201", "^max", "^!360,360", "^pct:120", "^301,200"})
    EXPECT_EQ(status_of({.size = up, .limits = no_up}), 501) << up;
  EXPECT_EQ(parse_size("^150,", no_up).width, 150);
  EXPECT_EQ(parse_size("^!1000,100", no_up).width, 150);
  EXPECT_EQ(status_of({.size = "360,", .limits = no_up}), 400);  // no ^: still a client error
  const auto shrunk =
      parse_size("^max", {.max_width = 200, .max_height = 200, .allow_upscaling = false});
  EXPECT_EQ(shrunk.width, 200);
  EXPECT_EQ(shrunk.height, 133);
}

// ---- tile requests as OpenSeadragon makes them (implementation notes §3) ----

struct TileRequest {
  std::string region, size_wh, size_w;
  IiifRegion expected_region;
  int w, h;
};

// The spec's tile algorithm with OpenSeadragon's spelling: "full" for a tile that is the whole
// image, otherwise x,y,w,h, clipped to the image, and a ceil-rounded output size.
TileRequest tile_request(int64_t width, int64_t height, int64_t s, int64_t n, int64_t m,
                         int64_t tile = 256) {
  const int64_t x = n * tile * s, y = m * tile * s;
  const int64_t w = std::min(tile * s, width - x), h = std::min(tile * s, height - y);
  const int ws = int((w + s - 1) / s), hs = int((h + s - 1) / s);
  const bool whole = x == 0 && y == 0 && w == width && h == height;
  const std::string region = whole ? "full"
                                   : std::to_string(x) + "," + std::to_string(y) + "," +
                                         std::to_string(w) + "," + std::to_string(h);
  return {region,
          std::to_string(ws) + "," + std::to_string(hs),
          std::to_string(ws) + ",",
          IiifRegion{x, y, w, h},
          ws,
          hs};
}

void expect_tile(int64_t width, int64_t height, int64_t s, int64_t n, int64_t m,
                 const std::string& region, int w, int h) {
  const TileRequest t = tile_request(width, height, s, n, m);
  ASSERT_EQ(t.region, region);
  for (const std::string& size : {t.size_wh, t.size_w}) {
    const auto r = parse({.region = t.region, .size = size, .width = width, .height = height});
    EXPECT_EQ(r.region, t.expected_region) << region << " " << size;
    EXPECT_EQ(r.width, w) << region << " " << size;
    EXPECT_EQ(r.height, h) << region << " " << size;
  }
}

TEST(IiifTiles, PartialTilesAtTheRightEdgeOfTheColon) {
  expect_tile(kColonW, kColonH, 1, 0, 0, "0,0,256,256", 256, 256);
  expect_tile(kColonW, kColonH, 1, 5, 63, "1280,16128,240,256", 240, 256);
  expect_tile(kColonW, kColonH, 2, 2, 0, "1024,0,496,512", 248, 256);
  expect_tile(kColonW, kColonH, 2, 2, 31, "1024,15872,496,512", 248, 256);
  expect_tile(kColonW, kColonH, 4, 1, 15, "1024,15360,496,1024", 124, 256);
  expect_tile(kColonW, kColonH, 4, 0, 3, "0,3072,1024,1024", 256, 256);
}

TEST(IiifTiles, PartialTilesAtTheBottomAndTheCorner) {
  expect_tile(1520, 1000, 1, 0, 3, "0,768,256,232", 256, 232);
  expect_tile(1520, 1000, 1, 5, 3, "1280,768,240,232", 240, 232);
  expect_tile(1520, 1000, 2, 2, 1, "1024,512,496,488", 248, 244);
  expect_tile(1520, 1000, 4, 1, 0, "1024,0,496,1000", 124, 250);
  expect_tile(1000, 1000, 4, 0, 0, "full", 250, 250);
}

// Every tile the colon's info.json implies (w,h form, as OpenSeadragon 3+ sends for IIIF 3)
// must be served at exactly the size the viewer expects (compliance §3.2).
TEST(IiifTiles, EveryTileOfEveryScaleFactorParses) {
  const json info = info_json("http://x/iiif/3/c", kColonW, kColonH, {}, kExtra);
  int tiles = 0;
  for (const int64_t s : info["tiles"][0]["scaleFactors"].get<std::vector<int64_t>>()) {
    const int64_t span = 256 * s;
    for (int64_t m = 0; m * span < kColonH; ++m) {
      for (int64_t n = 0; n * span < kColonW; ++n, ++tiles) {
        const TileRequest t = tile_request(kColonW, kColonH, s, n, m);
        const auto r =
            parse({.region = t.region, .size = t.size_wh, .width = kColonW, .height = kColonH});
        ASSERT_EQ(r.region, t.expected_region) << t.region;
        ASSERT_EQ(r.width, t.w) << t.region << " " << t.size_wh;
        ASSERT_EQ(r.height, t.h) << t.region << " " << t.size_wh;
      }
    }
  }
  EXPECT_EQ(tiles, 384 + 3 * 32 + 2 * 16 + 8 + 4 + 2 + 1);
}

// ---- rotation, quality, format (§4.3-§4.5) ----

TEST(IiifRotation, OnlyTheIdentityIsOffered) {
  for (const std::string ok : {"0", "0.0", "00", "360", "360.000"})
    EXPECT_EQ(status_of({.rotation = ok}), 0) << ok;
  for (const std::string bad :
       {"90", "180", "270", "22.5", "!0", "!90", "!360", "-5",  "400", "360.1", "abc",  "",
        "!",  "!!0", "+0",  "1e2",  "0 ", " 0",  "nan",  "inf", "0x0", ".",     "0..0", "0,0"})
    EXPECT_EQ(status_of({.rotation = bad}), 400) << "rotation '" << bad << "'";
}

TEST(IiifQualityFormat, OfferedValuesParse) {
  struct Case {
    std::string text, quality, format;
  };
  for (const Case& c : std::vector<Case>{{"default.jpg", "default", "jpg"},
                                         {"color.png", "color", "png"},
                                         {"endoluminal.webp", "endoluminal", "webp"},
                                         {"translucent.jpg", "translucent", "jpg"},
                                         {"curvature.png", "curvature", "png"},
                                         {"distortion.jpg", "distortion", "jpg"}}) {
    const auto r = parse({.quality_format = c.text});
    EXPECT_EQ(r.quality, c.quality);
    EXPECT_EQ(r.format, c.format);
  }
}

TEST(IiifQualityFormat, EverythingElseIs400) {
  for (const std::string bad :
       {"gray.jpg", "bitonal.jpg", "Default.jpg", "foo.jpg", "default.tif", "default.gif",
        "default.jp2", "default.pdf", "default.JPG", "default.jpeg", "default", "default.", ".jpg",
        "default.jpg.png", "", ".", "default..jpg", " default.jpg", "default.jpg "})
    EXPECT_EQ(status_of({.quality_format = bad}), 400) << "'" << bad << "'";
}

// ---- percent-encoding (§9) ----

TEST(IiifEncoding, EscapesAreDecodedOnce) {
  expect_region(parse({.region = "125%2C15%2C120%2C140"}), {125, 15, 120, 140}, 120, 140);
  EXPECT_EQ(parse({.size = "%5E360,"}).width, 360);
  EXPECT_EQ(parse({.size = "%21225%2c100"}).width, 150);
  EXPECT_EQ(parse({.rotation = "%30"}).region.w, 300);
  EXPECT_EQ(parse({.quality_format = "color%2Epng"}).format, "png");
  for (const std::string bad : {"%", "%2", "%zz", "0%2", "%2G", "full%00", "%25", "%252C"})
    EXPECT_EQ(status_of({.region = bad}), 400) << bad;
}

TEST(IiifEncoding, DetailsAreSafeToSendAsJson) {
  try {
    (void)parse({.region = "%FF%00\x01" + std::string(200, 'a')});
    FAIL() << "accepted";
  } catch (const IiifError& e) {
    const std::string body = json{{"detail", e.what()}}.dump();  // throws on invalid UTF-8
    EXPECT_NE(body.find("\\\\xFF"), std::string::npos) << body;
    EXPECT_LT(std::string(e.what()).size(), 150u);
  }
}

// ---- arguments ----

TEST(IiifArguments, CallerBugsAreInvalidArgument) {
  EXPECT_THROW((void)parse({.width = 0}), std::invalid_argument);
  EXPECT_THROW((void)parse({.height = -1}), std::invalid_argument);
  EXPECT_THROW((void)parse({.width = (int64_t(1) << 40) + 1}), std::invalid_argument);
  EXPECT_THROW((void)parse({.limits = {.max_width = 0}}), std::invalid_argument);
  EXPECT_THROW((void)parse({.limits = {.max_area = 0}}), std::invalid_argument);
  EXPECT_THROW((void)info_json("x", 0, 1, {}, {}), std::invalid_argument);
  // The largest image accepted works without overflow.
  const int64_t big = int64_t(1) << 40;
  const auto r = parse({.region = "square", .width = big, .height = big});
  EXPECT_EQ(r.width, 8192);  // sqrt(maxArea)
  EXPECT_EQ(r.height, 8192);
}

// ---- info.json (§5) ----

TEST(IiifInfo, DescribesTheColon) {
  const json info = info_json("https://h/iiif/3/abc", kColonW, kColonH, {}, kExtra);
  EXPECT_EQ(info["@context"], "http://iiif.io/api/image/3/context.json");
  EXPECT_EQ(info.dump().rfind("{\"@context\":", 0), 0u);  // §5.2: SHOULD be the first key
  EXPECT_EQ(info["id"], "https://h/iiif/3/abc");
  EXPECT_EQ(info["type"], "ImageService3");
  EXPECT_EQ(info["protocol"], "http://iiif.io/api/image");
  EXPECT_EQ(info["profile"], "level1");
  EXPECT_EQ(info["width"], 1520);
  EXPECT_EQ(info["height"], 16384);
  EXPECT_EQ(info["maxWidth"], 16384);
  EXPECT_EQ(info["maxHeight"], 16384);
  EXPECT_EQ(info["maxArea"], int64_t(1) << 26);
  ASSERT_EQ(info["tiles"].size(), 1u);
  EXPECT_EQ(info["tiles"][0]["width"], 256);
  EXPECT_FALSE(info["tiles"][0].contains("height"));  // square tiles
  EXPECT_EQ(info["tiles"][0]["scaleFactors"], json({1, 2, 4, 8, 16, 32, 64}));
  EXPECT_EQ(info["sizes"], json::parse(R"([{"width":24,"height":256},{"width":48,"height":512},
      {"width":95,"height":1024},{"width":190,"height":2048},{"width":380,"height":4096},
      {"width":760,"height":8192},{"width":1520,"height":16384}])"));
  EXPECT_EQ(info["extraQualities"],
            json({"color", "endoluminal", "translucent", "curvature", "distortion"}));
  EXPECT_EQ(info["extraFormats"], json({"png", "webp"}));
  EXPECT_EQ(info["preferredFormats"], json({"jpg"}));
  EXPECT_EQ(info["extraFeatures"],
            json({"regionByPct", "sizeByConfinedWh", "sizeByPct", "sizeUpscaling"}));
}

// §5.3: a w,h request for each listed size on the full region must be served at that size.
TEST(IiifInfo, EveryListedSizeIsServed) {
  const json info = info_json("x", kColonW, kColonH, {}, kExtra);
  for (const auto& s : info["sizes"]) {
    const int w = s["width"], h = s["height"];
    const auto r = parse(
        {.size = std::to_string(w) + "," + std::to_string(h), .width = kColonW, .height = kColonH});
    EXPECT_EQ(r.width, w);
    EXPECT_EQ(r.height, h);
  }
}

TEST(IiifInfo, SmallImagesTinyLimitsAndHugeImages) {
  const json small = info_json("x", 100, 50, {}, {});
  EXPECT_EQ(small["tiles"][0]["scaleFactors"], json({1}));
  EXPECT_EQ(small["sizes"], json::parse(R"([{"width":100,"height":50}])"));
  EXPECT_EQ(small["extraQualities"], json({"color"}));
  const json tiny = info_json("x", 1000, 1000, {.max_width = 100, .max_height = 200}, {});
  EXPECT_EQ(tiny["tiles"][0]["width"], 100);  // §5.2: tiles within the limits
  EXPECT_EQ(tiny["tiles"][0]["scaleFactors"], json({1, 2, 4, 8, 16}));
  EXPECT_EQ(tiny["sizes"][tiny["sizes"].size() - 1], json::parse(R"({"width":63,"height":63})"));
  const json wide = info_json("x", 40000, 100, {}, {"default", "color", "endoluminal", ""});
  EXPECT_EQ(wide["sizes"].back(), json::parse(R"({"width":10000,"height":25})"));  // 40000 > max
  EXPECT_EQ(wide["extraQualities"], json({"color", "endoluminal"}));
  const json no_up = info_json("x", 10, 10, {.allow_upscaling = false}, {});
  EXPECT_EQ(no_up["extraFeatures"], json({"regionByPct", "sizeByConfinedWh", "sizeByPct"}));
}

TEST(IiifInfo, MediaTypes) {
  EXPECT_EQ(info_content_type(),
            "application/ld+json;profile=\"http://iiif.io/api/image/3/context.json\"");
  EXPECT_EQ(format_media_type("jpg"), "image/jpeg");
  EXPECT_EQ(format_media_type("png"), "image/png");
  EXPECT_EQ(format_media_type("webp"), "image/webp");
  EXPECT_THROW((void)format_media_type("tif"), IiifError);
}

// ---- canonical form (§4.8) ----

TEST(IiifCanonical, EquivalentRequestsShareOneForm) {
  const auto canonical = [](const Call& c) {
    return canonical_request_path(parse(c), c.width, c.height, c.limits);
  };
  EXPECT_EQ(canonical({}), "full/max/0/default.jpg");
  EXPECT_EQ(canonical({.region = "0,0,300,200", .size = "300,"}), "full/max/0/default.jpg");
  EXPECT_EQ(canonical({.region = "pct:41.6,7.5,40,70", .size = "pct:50"}),
            "125,15,120,140/60,70/0/default.jpg");
  EXPECT_EQ(canonical({.region = "125%2C15%2C120%2C140", .size = "!60,1000"}),
            "125,15,120,140/60,70/0/default.jpg");
  EXPECT_EQ(canonical({.size = "^360,", .quality_format = "color.png"}),
            "full/^360,240/0/color.png");
  EXPECT_EQ(canonical({.size = "^360,", .limits = {.max_width = 360, .max_height = 360}}),
            "full/^max/0/default.jpg");
  EXPECT_EQ(canonical({.region = "square", .size = "max", .width = 200, .height = 200}),
            "full/max/0/default.jpg");
  EXPECT_EQ(canonical({.size = "150,100", .rotation = "360"}), "full/150,100/0/default.jpg");
}

// ---- properties: random input only ever raises IiifError, and results obey their contract ----

void expect_contract(const IiifImageRequest& r, int64_t width, int64_t height,
                     const IiifLimits& limits) {
  ASSERT_GE(r.region.x, 0);
  ASSERT_GE(r.region.y, 0);
  ASSERT_GE(r.region.w, 1);
  ASSERT_GE(r.region.h, 1);
  ASSERT_LE(r.region.w, width - r.region.x);
  ASSERT_LE(r.region.h, height - r.region.y);
  ASSERT_GE(r.width, 1);
  ASSERT_GE(r.height, 1);
  ASSERT_LE(r.width, limits.max_width);
  ASSERT_LE(r.height, limits.max_height);
  ASSERT_LE(int64_t(r.width) * r.height, limits.max_area);
}

// Calls the parser; true if it accepted. Fails the test on any exception but IiifError.
bool survives(const std::vector<std::string>& seg, int64_t width, int64_t height,
              const IiifLimits& limits) {
  try {
    const auto r =
        parse_image_request(seg[0], seg[1], seg[2], seg[3], width, height, limits, kExtra);
    expect_contract(r, width, height, limits);
    return true;
  } catch (const IiifError& e) {
    EXPECT_TRUE(e.status() == 400 || e.status() == 501) << e.status();
    EXPECT_NO_THROW((void)json::object({{"detail", e.what()}}).dump());
    return false;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "non-IIIF exception " << e.what() << " for " << seg[0] << "/" << seg[1] << "/"
                  << seg[2] << "/" << seg[3];
    return false;
  }
}

// Random strings over the characters IIIF uses, and valid segments with random edits (so that
// some requests get past the first segment and some are accepted).
TEST(IiifProperty, RandomIiifishStringsOnlyRaiseIiifError) {
  std::mt19937_64 rng(20240611);
  const std::string alphabet = "0123456789,,,..:!^%%2CEe-+ pctfulmaxsqrdejgwnb\xff";
  const std::vector<std::vector<std::string>> seeds = {
      {"full", "square", "0,0,10,10", "5,5,100000,100000", "pct:0,0,50,50", "pct:10.5,2,30,40.2",
       "0%2C0%2C1%2C1", "9223372036854775807,0,1,1"},
      {"max", "^max", "10,", ",10", "^20,20", "!5,5", "^!9,9", "pct:50", "^pct:150", "%5Emax"},
      {"0", "360", "!0", "0.0"},
      {"default.jpg", "color.png", "curvature.webp", "gray.jpg"}};
  const auto random_segment = [&](size_t position) {
    const auto& pool = seeds[position];
    std::string s = rng() % 2 ? pool[rng() % pool.size()] : "";
    switch (rng() % 6) {
      case 0:  // one character replaced
        if (!s.empty()) s[rng() % s.size()] = alphabet[rng() % alphabet.size()];
        break;
      case 1:  // one character removed
        if (!s.empty()) s.erase(rng() % s.size(), 1);
        break;
      case 2:  // random characters appended
        for (size_t i = 0, n = rng() % 24; i < n; ++i) s += alphabet[rng() % alphabet.size()];
        break;
      default:  // as it is
        break;
    }
    return s;
  };
  int accepted = 0;
  for (int i = 0; i < 40000; ++i) {
    const int64_t width = 1 + int64_t(rng() % (i % 2 ? 100 : 1000000));
    const int64_t height = 1 + int64_t(rng() % 20000);
    const IiifLimits limits{.max_width = 1 + int(rng() % 20000),
                            .max_height = 1 + int(rng() % 20000),
                            .max_area = 1 + int64_t(rng() % (int64_t(1) << 28)),
                            .allow_upscaling = rng() % 2 == 0};
    const std::vector<std::string> seg = {random_segment(0), random_segment(1),
                                          rng() % 2 ? "0" : random_segment(2),
                                          rng() % 2 ? "default.jpg" : random_segment(3)};
    accepted += survives(seg, width, height, limits);
    if (HasFailure()) return;
  }
  EXPECT_GT(accepted, 100);  // the success path was exercised too
  RecordProperty("accepted", accepted);
}

// Valid requests with random numbers, including huge ones, against random images and limits:
// the fitted forms always succeed within the limits, the others succeed or fail cleanly.
TEST(IiifProperty, RandomValidFormsKeepTheirContract) {
  std::mt19937_64 rng(7);
  const auto number = [&] {
    switch (rng() % 4) {
      case 0:
        return std::to_string(rng() % 10);
      case 1:
        return std::to_string(rng() % 3000);
      case 2:
        return std::to_string(rng() % 100000);
      default:
        return std::to_string(rng() >> 1);  // up to int64 max
    }
  };
  const auto positive = [&] { return std::to_string(1 + (rng() >> 2)); };
  const auto decimal = [&] {
    return std::to_string(rng() % 200) + "." + std::to_string(rng() % 1000);
  };
  const std::vector<std::function<std::string()>> regions = {
      [] { return std::string("full"); }, [] { return std::string("square"); },
      [&] { return number() + "," + number() + "," + number() + "," + number(); },
      [&] { return "pct:" + decimal() + "," + decimal() + "," + decimal() + "," + decimal(); }};
  const std::vector<std::function<std::string()>> fitted = {
      [] { return std::string("max"); }, [] { return std::string("^max"); },
      [&] {
        return "!" + std::to_string(1 + rng() % 5000) + "," + std::to_string(1 + rng() % 5000);
      },
      [&] { return "^!" + positive() + "," + positive(); }};
  const std::vector<std::function<std::string()>> explicit_sizes = {
      [&] { return number() + ","; }, [&] { return "," + number(); },
      [&] { return "^" + number() + "," + number(); }, [&] { return "pct:" + decimal(); },
      [&] { return "^pct:" + decimal(); }};
  for (int i = 0; i < 20000; ++i) {
    const int64_t width = 1 + int64_t(rng() % 50000), height = 1 + int64_t(rng() % 50000);
    const IiifLimits limits{.max_width = 1 + int(rng() % 20000),
                            .max_height = 1 + int(rng() % 20000),
                            .max_area = 1 + int64_t(rng() % (int64_t(1) << 28))};
    const std::string region = regions[rng() % regions.size()]();
    const bool fit = rng() % 2;
    const std::string size =
        fit ? fitted[rng() % fitted.size()]() : explicit_sizes[rng() % explicit_sizes.size()]();
    const bool ok = survives({region, size, "0", "default.png"}, width, height, limits);
    const bool region_valid = region == "full" || region == "square";
    if (fit && region_valid) {
      ASSERT_TRUE(ok) << region << "/" << size << " on " << width << "x" << height;
    }
    if (HasFailure()) return;
  }
}

}  // namespace
}  // namespace colonflat::server
