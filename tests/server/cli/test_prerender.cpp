// `colonflat prerender` as a user runs it: the pyramid's files against the levels a IIIF or Deep
// Zoom client computes, resuming, bad input, and every tile byte for byte against what the real
// service returns for the same IIIF request. Partial pyramids (--max-level) keep it fast.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/common/atomic_file.hpp"
#include "core/render/flat_tiles.hpp"
#include "core/render/image_encoding.hpp"
#include "tests/support/json_file.hpp"
#include "tests/support/phantom_cache.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/study_cache.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_colonflat;
using testing::TempDir;

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }

render::RgbaImage decode_file(const fs::path& p) {
  const std::string bytes = read_file_bytes(p);
  return render::decode_image(
      std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
}

// Every tile file of a pyramid (descriptor and manifest excluded), by path relative to dir.
std::map<std::string, fs::file_time_type> tile_files(const fs::path& dir) {
  std::map<std::string, fs::file_time_type> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (!e.is_regular_file() || name == "info.json" || name.ends_with(".dzi") ||
        name == ".colonflat-pyramid.json" || name == "manifest.json")
      continue;
    files[fs::relative(e.path(), dir).generic_string()] = e.last_write_time();
  }
  return files;
}

testing::CommandResult prerender(const fs::path& study, const fs::path& out,
                                 const std::string& options) {
  return run_colonflat("prerender '" + study.string() + "' --out '" + out.string() + "' " +
                       options + " --backend cpu");
}

using testing::read_json;

// The first segment's pyramid in a prerendered study's directory (the phantom has one segment).
fs::path seg1(const fs::path& out) { return out / "segment-1"; }

// The IIIF tile paths of levels 0..max_level as a level-0 client derives them from info.json
// alone (scale factor s: a grid of 256·s full pixels, output ceil(region / s)).
std::map<std::string, std::pair<int, int>> expected_iiif_tiles(const json& info) {
  const int64_t w = info["width"], h = info["height"];
  std::map<std::string, std::pair<int, int>> tiles;
  for (const int64_t s : info["tiles"][0]["scaleFactors"]) {
    const int64_t side = 256 * s;
    for (int64_t y = 0; y < h; y += side)
      for (int64_t x = 0; x < w; x += side) {
        const int64_t rw = std::min(side, w - x), rh = std::min(side, h - y);
        const std::string region = rw == w && rh == h
                                       ? "full"
                                       : std::to_string(x) + "," + std::to_string(y) + "," +
                                             std::to_string(rw) + "," + std::to_string(rh);
        const int sw = int(ceil_div(rw, s)), sh = int(ceil_div(rh, s));
        tiles[region + "/" + std::to_string(sw) + "," + std::to_string(sh) + "/0/default.jpg"] = {
            sw, sh};
      }
  }
  return tiles;
}

void expect_failure(const testing::CommandResult& r, const std::string& needle) {
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos) << r.output;
}

TEST(Prerender, IiifPyramidHasEveryTileAtItsSizeAndALevel0InfoJson) {
  TempDir dir;
  const fs::path out = dir / "colon-iiif";
  const auto r =
      prerender(testing::small_study_dir(), out, "--format iiif --max-level 2 --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("tiles/s"), std::string::npos) << "progress and rate: " << r.output;
  EXPECT_NE(r.output.find("ETA"), std::string::npos) << r.output;
  const json info = read_json(seg1(out) / "info.json");
  EXPECT_EQ(info["@context"], "http://iiif.io/api/image/3/context.json");
  EXPECT_EQ(info["profile"], "level0");
  EXPECT_EQ(info["type"], "ImageService3");
  EXPECT_EQ(info["id"], "colon-iiif/segment-1");
  // The Presentation 3 manifest lists the study's segments in order (the phantom has one).
  const json manifest = read_json(out / "manifest.json");
  EXPECT_EQ(manifest["type"], "Manifest");
  ASSERT_EQ(manifest["items"].size(), 1u);
  const json& body = manifest["items"][0]["items"][0]["items"][0]["body"];
  EXPECT_EQ(body["service"][0]["id"], "colon-iiif/segment-1");
  EXPECT_EQ(body["width"], info["width"]);
  EXPECT_EQ(info["height"], 16384);  // the service's full size
  // ... whose columns include the overlap band across the cut on both sides.
  const json rect = read_json(testing::small_study_dir() / "study.json")["rectangle"];
  const double w_mm = rect["width"], h_mm = rect["height"];
  EXPECT_EQ(info["width"], render::flat_image_size(w_mm, h_mm).width);
  EXPECT_EQ(info["width"], std::llround(16384 * (w_mm + 2 * render::flat_band_mm(w_mm)) / h_mm));
  EXPECT_EQ(info["tiles"][0]["width"], 256);
  EXPECT_EQ(info["tiles"][0]["scaleFactors"], json::array({16, 32, 64}));  // levels 0-2 of 0-6
  const auto expected = expected_iiif_tiles(info);
  const auto files = tile_files(seg1(out));
  EXPECT_EQ(files.size(), expected.size());
  for (const auto& [path, size] : expected) {
    ASSERT_TRUE(files.count(path)) << path;
    const render::RgbaImage image = decode_file(seg1(out) / path);
    EXPECT_EQ(image.width, size.first) << path;
    EXPECT_EQ(image.height, size.second) << path;
  }
  const int64_t w = info["width"];
  const auto& sizes = info["sizes"];
  ASSERT_EQ(sizes.size(), 1u);
  EXPECT_TRUE(
      fs::exists(seg1(out) / ("full/" + std::to_string(sizes[0]["width"].get<int>()) + "," +
                              std::to_string(sizes[0]["height"].get<int>()) + "/0/default.jpg")));
  EXPECT_EQ(sizes[0]["width"], ceil_div(w, 64));
}

// A collapsed colon: one pyramid per segment, and a manifest that lists them in order and says
// what no pyramid shows.
TEST(Prerender, EverySegmentOfACollapsedColonHasItsPyramidInTheManifest) {
  TempDir dir;
  const fs::path out = dir / "colon";
  const auto r = prerender(testing::small_study_dir(1, 4, true), out,
                           "--format iiif --max-level 0 --base-url https://pacs.example.org/colon");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 segments"), std::string::npos) << r.output;
  const json manifest = read_json(out / "manifest.json");
  EXPECT_EQ(manifest["@context"], "http://iiif.io/api/presentation/3/context.json");
  EXPECT_EQ(manifest["id"], "https://pacs.example.org/colon/manifest.json");
  ASSERT_EQ(manifest["items"].size(), 2u);
  for (int k = 1; k <= 2; ++k) {
    const json& canvas = manifest["items"][size_t(k - 1)];
    EXPECT_NE(canvas["label"]["en"][0].get<std::string>().find("Segment " + std::to_string(k)),
              std::string::npos)
        << canvas["label"];
    const json info = read_json(out / ("segment-" + std::to_string(k)) / "info.json");
    EXPECT_EQ(info["id"], "https://pacs.example.org/colon/segment-" + std::to_string(k));
    const json& body = canvas["items"][0]["items"][0]["body"];
    EXPECT_EQ(body["service"][0]["id"], info["id"]);
    EXPECT_EQ(canvas["width"], info["width"]);
    EXPECT_EQ(canvas["height"], info["height"]);
  }
  EXPECT_NE(manifest["summary"]["en"][0].get<std::string>().find("mm not visible"),
            std::string::npos)
      << manifest["summary"];
}

TEST(Prerender, DziPyramidHasEveryLevelDownToOnePixel) {
  TempDir dir;
  const fs::path out = dir / "dzi";
  const auto r = prerender(testing::small_study_dir(), out,
                           "--format dzi --max-level 9 --tile-format png --name flat");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string xml = read_file_bytes(seg1(out) / "flat.dzi");
  EXPECT_NE(xml.find("xmlns=\"http://schemas.microsoft.com/deepzoom/2008\""), std::string::npos);
  EXPECT_NE(xml.find("TileSize=\"256\""), std::string::npos) << xml;
  EXPECT_NE(xml.find("Overlap=\"0\""), std::string::npos) << xml;
  EXPECT_NE(xml.find("Format=\"png\""), std::string::npos) << xml;
  const auto at = xml.find("Width=\"");
  ASSERT_NE(at, std::string::npos);
  const int64_t w = std::stoll(xml.substr(at + 7)), h = 16384;
  EXPECT_NE(xml.find("Height=\"16384\""), std::string::npos) << xml;
  size_t expected = 0;
  for (int level = 0; level <= 9; ++level) {  // finest is 14: 2^14 = 16384
    const int64_t lw = ceil_div(w, int64_t(1) << (14 - level)), lh = h >> (14 - level);
    for (int64_t row = 0; row * 256 < lh; ++row)
      for (int64_t col = 0; col * 256 < lw; ++col, ++expected) {
        const fs::path tile = seg1(out) / "flat_files" / std::to_string(level) /
                              (std::to_string(col) + "_" + std::to_string(row) + ".png");
        ASSERT_TRUE(fs::exists(tile)) << tile;
        const render::RgbaImage image = decode_file(tile);
        EXPECT_EQ(image.width, std::min<int64_t>(256, lw - col * 256)) << tile;
        EXPECT_EQ(image.height, std::min<int64_t>(256, lh - row * 256)) << tile;
      }
  }
  EXPECT_EQ(tile_files(seg1(out)).size(), expected);
}

TEST(Prerender, ResumingRewritesExactlyTheMissingTiles) {
  TempDir dir;
  const fs::path out = dir / "dzi", study = testing::small_study_dir();
  ASSERT_EQ(prerender(study, out, "--format dzi --max-level 10").exit_code, 0);
  const auto before = tile_files(seg1(out));
  ASSERT_GT(before.size(), 5u);
  std::vector<std::string> removed;
  std::map<std::string, std::string> bytes;
  for (auto it = before.rbegin(); removed.size() < 3; ++it) {
    removed.push_back(it->first);
    bytes[it->first] = read_file_bytes(seg1(out) / it->first);
    fs::remove(seg1(out) / it->first);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(20));  // a rewrite would change mtimes
  const auto again = prerender(study, out, "--format dzi --max-level 10");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("(3 rendered, " + std::to_string(before.size() - 3)),
            std::string::npos)
      << again.output;
  const auto after = tile_files(seg1(out));
  EXPECT_EQ(after.size(), before.size());
  for (const auto& [path, time] : before) {
    ASSERT_TRUE(after.count(path)) << path;
    const bool was_removed = std::find(removed.begin(), removed.end(), path) != removed.end();
    if (was_removed)
      EXPECT_EQ(read_file_bytes(seg1(out) / path), bytes[path]) << path;  // the same tile again
    else
      EXPECT_EQ(after.at(path), time) << path << " was rewritten";
  }
  // Other options on the same directory would mix two pyramids: refused.
  expect_failure(prerender(study, out, "--format dzi --max-level 10 --mode curvature"),
                 "other options");
}

// Killed mid-run (SIGKILL, no chance to clean up): what is there is whole tiles and no
// descriptor; the next run completes the pyramid and leaves no temporary file.
TEST(Prerender, ACrashLeavesOnlyCompleteTilesAndNoDescriptor) {
  TempDir dir;
  const fs::path out = dir / "iiif", study = testing::small_study_dir();
  // Killed once a few tiles are on disk, whatever the machine's speed (a timed kill could land
  // before the first tile or after the last).
  const std::string command =
      "'" + std::string(COLONFLAT_CLI) + "' prerender '" + study.string() + "' --out '" +
      out.string() + "' --format iiif --max-level 5 --backend cpu > /dev/null 2>&1 & pid=$!; " +
      "while kill -0 $pid 2>/dev/null && [ \"$(find '" + out.string() +
      "' -name '*.jpg' 2>/dev/null | wc -l)\" -lt 8 ]; do sleep 0.02; done; " +
      "kill -KILL $pid 2>/dev/null && wait $pid; exit 0";
  ASSERT_EQ(std::system(command.c_str()), 0);
  ASSERT_TRUE(fs::exists(out));
  if (fs::exists(seg1(out) / "info.json")) GTEST_SKIP() << "the run finished before the kill";
  EXPECT_FALSE(fs::exists(seg1(out) / "info.json"));
  for (const auto& [path, time] : tile_files(seg1(out))) {
    if (path.find(".tmp-") != std::string::npos) continue;  // the interrupted write's
    EXPECT_NO_THROW((void)decode_file(seg1(out) / path)) << path;
  }
  const auto r = prerender(study, out, "--format iiif --max-level 5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto expected = expected_iiif_tiles(read_json(seg1(out) / "info.json"));
  const auto files = tile_files(seg1(out));
  EXPECT_EQ(files.size(), expected.size());  // every tile, and no temporary left
  for (const auto& [path, size] : expected) EXPECT_TRUE(files.count(path)) << path;
}

TEST(Prerender, BadInputExitsWithTheReasonAndWritesNothing) {
  TempDir dir;
  const fs::path study = testing::small_study_dir(), out = dir / "out";
  expect_failure(prerender(dir / "missing", out, "--format iiif"), "study");
  expect_failure(prerender(study, out, "--format tiff"), "iiif or dzi");
  expect_failure(prerender(study, out, "--format iiif --mode sepia"), "sepia");
  expect_failure(prerender(study, out, "--format iiif --max-level 99"), "outside 0..6");
  expect_failure(prerender(study, out, "--format dzi --tile-format gif"), "gif");
  expect_failure(prerender(study, out, "--format dzi --threads 0"), "threads");
  EXPECT_FALSE(fs::exists(out));
  fs::create_directories(dir / "busy");
  std::ofstream(dir / "busy" / "notes.txt") << "mine";
  expect_failure(prerender(study, dir / "busy", "--format iiif --max-level 0"), "not empty");
  EXPECT_EQ(tile_files(dir / "busy").size(), 1u);
}

// The independent truth: the service itself. A study made through its API from the phantom,
// then its own study directory prerendered, and every tile fetched under the same IIIF path.
TEST(Prerender, TilesAreByteIdenticalToTheServices) {
  TempDir dir;
  const fs::path phantom = testing::small_phantom_dir();
  testing::ServerProcess server({"--data", (dir / "data").string(), "--import-root",
                                 phantom.parent_path().string(), "--backend", "cpu",
                                 "--no-access-log"});
  auto c = server.client();
  const json request = {{"path", phantom.filename().string() + "/ct.nii.gz"}};
  auto created = c.Post("/api/v1/studies", request.dump(), "application/json");
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 202) << created->body;
  const std::string id = json::parse(created->body)["id"];
  for (int i = 0;; ++i) {
    ASSERT_LT(i, 2400) << "the study did not become ready";
    const json s = json::parse(c.Get("/api/v1/studies/" + id)->body);
    ASSERT_NE(s["status"], "failed") << s.dump();
    if (s["status"] == "ready") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  const json served = json::parse(c.Get("/iiif/3/" + id + "/info.json")->body);
  const fs::path study = dir / "data" / "studies" / id / "study";
  for (const auto& [mode, quality, format, level] :
       std::vector<std::tuple<std::string, std::string, std::string, int>>{
           {"endoluminal", "default", "jpg", 2}, {"translucent", "translucent", "png", 3}}) {
    const fs::path out = dir / ("pyramid-" + mode);
    const auto r = prerender(study, out,
                             "--format iiif --mode " + mode + " --tile-format " + format +
                                 " --max-level " + std::to_string(level));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const json info = read_json(seg1(out) / "info.json");
    EXPECT_EQ(info["width"], served["width"]);
    EXPECT_EQ(info["height"], served["height"]);
    const auto files = tile_files(seg1(out));
    ASSERT_GE(files.size(), 7u);
    for (const auto& [path, time] : files) {
      // The pyramid's one mode is its default quality; the service names it.
      const std::string url =
          "/iiif/3/" + id + "/" + path.substr(0, path.rfind('/') + 1) + quality + "." + format;
      auto tile = c.Get(url);
      ASSERT_TRUE(tile) << url;
      ASSERT_EQ(tile->status, 200) << url << ": " << tile->body;
      EXPECT_TRUE(tile->body == read_file_bytes(seg1(out) / path))
          << url << " differs from " << path;
    }
  }
}

}  // namespace
}  // namespace colonflat
