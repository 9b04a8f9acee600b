// Every segment of a collapsed colon over the API: the record's layout with the gap stated,
// each segment's IIIF image, ruler and links, locate finding the right segment, findings per
// segment placed along the whole colon, named by its anatomical region against the truth. The study
// is the collapsed phantom's, precomputed once (tests/support/study_cache.hpp) and entered into a
// fresh store as ready.
#include <gtest/gtest.h>

#include <algorithm>

#include <nlohmann/json.hpp>

#include "core/phantom/phantom_truth.hpp"
#include "server/store/study_store.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/study_cache.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

class WholeColon : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    {
      server::StudyStore store(dir_->path() / "data");
      const server::StudyRecord r = store.create("ct.nii.gz");
      fs::create_directories(store.study_dir(r.id).parent_path());
      fs::copy(testing::small_study_dir(1, 4, true), store.study_dir(r.id),
               fs::copy_options::recursive);
      ASSERT_TRUE(store.start(r.id) && store.set_ready(r.id));
      id_ = new std::string(r.id);
    }
    server_ = new testing::ServerProcess(
        {"--data", (dir_->path() / "data").string(), "--backend", "cpu", "--no-access-log"});
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
    delete id_;
  }
  static json get_json(const std::string& path) {
    auto r = server_->client().Get(path);
    EXPECT_TRUE(r) << path;
    if (!r) return nullptr;
    EXPECT_EQ(r->status, 200) << path << ": " << r->body;
    return json::parse(r->body, nullptr, false);
  }
  static std::string api(const std::string& rest) { return "/api/v1/studies/" + *id_ + rest; }

  static testing::TempDir* dir_;
  static testing::ServerProcess* server_;
  static std::string* id_;
};
testing::TempDir* WholeColon::dir_ = nullptr;
testing::ServerProcess* WholeColon::server_ = nullptr;
std::string* WholeColon::id_ = nullptr;

TEST_F(WholeColon, TheRecordListsEverySegmentInOrderAndStatesTheGap) {
  const json s = get_json(api(""));
  const json& layout = s["layout"];
  ASSERT_EQ(layout["segments"].size(), 2u) << s.dump();
  ASSERT_EQ(layout["gaps"].size(), 1u) << s.dump();
  EXPECT_EQ(layout["segments"][0]["id"], 1);
  EXPECT_EQ(layout["segments"][1]["id"], 2);
  EXPECT_LT(layout["segments"][0]["end_mm"].get<double>(),
            layout["segments"][1]["start_mm"].get<double>());
  const json& gap = layout["gaps"][0];
  EXPECT_NEAR(gap["start_mm"].get<double>(), layout["segments"][0]["end_mm"].get<double>(), 1e-9);
  EXPECT_NEAR(gap["end_mm"].get<double>(), layout["segments"][1]["start_mm"].get<double>(), 1e-9);
  EXPECT_NE(gap["note"].get<std::string>().find("not visible"), std::string::npos);
  // Against the phantom's truth: segments and gap add up to its colon.
  const auto truth = phantom::read_truth(testing::small_phantom_dir(1, 4, true) / "truth.json");
  EXPECT_NEAR(layout["length_mm"].get<double>(), truth.colon_length_mm,
              0.05 * truth.colon_length_mm);
  EXPECT_GT(s["coverage"].get<double>(), 0.9);
  EXPECT_LT(s["coverage"].get<double>(), 1.0);
  // What a fly-through would show of the wall: the study's figure, from both segments'.
  ASSERT_TRUE(s["flythrough"].is_object()) << s.dump();
  EXPECT_GT(s["flythrough"]["two_way"].get<double>(), s["flythrough"]["antegrade"].get<double>());
  for (const json& segment : s["segments"])
    if (segment["flattened"].get<bool>()) EXPECT_TRUE(segment["flythrough"].is_object());
}

TEST_F(WholeColon, EachSegmentHasItsOwnImageRulerAndLinks) {
  const json s = get_json(api(""));
  for (const json& segment : s["layout"]["segments"]) {
    const std::string k = std::to_string(segment["id"].get<int>());
    const json info = get_json(segment["iiif"].get<std::string>());
    EXPECT_NE(info["id"].get<std::string>().find(*id_ + "-" + k + "~"), std::string::npos)
        << info.dump();
    auto tile =
        server_->client().Get("/iiif/3/" + *id_ + "-" + k + "/0,0,256,256/64,/0/default.png");
    ASSERT_TRUE(tile);
    EXPECT_EQ(tile->status, 200) << tile->body;
    const json ruler = get_json(api("/ruler?bands=16&segment=" + k));
    EXPECT_EQ(ruler["segment"], segment["id"]);
    EXPECT_NEAR(ruler["colon_mm"][0].get<double>() - ruler["arclength_mm"][0].get<double>(),
                segment["start_mm"].get<double>(), 1e-6);
    const double w = ruler["width_mm"], h = ruler["height_mm"];
    const json at = get_json(
        api("/map?segment=" + k + "&u=" + std::to_string(w / 2) + "&v=" + std::to_string(h / 2)));
    EXPECT_EQ(at["segment"], segment["id"]);
    // The way back: the wall point's position is found on this segment, at this (u, v).
    const json& p = at["point_lps"];
    const json back =
        get_json(api("/locate?x=" + p[0].dump() + "&y=" + p[1].dump() + "&z=" + p[2].dump()));
    EXPECT_EQ(back["segment"], segment["id"]) << back.dump();
    EXPECT_NEAR(back["v"].get<double>(), h / 2, 1.0);
    auto view = server_->client().Get(api("/view3d?width=64&height=64&segment=" + k + "&u=" +
                                          std::to_string(w / 2) + "&v=" + std::to_string(h / 2)));
    ASSERT_TRUE(view);
    EXPECT_EQ(view->status, 200);
  }
  auto missing = server_->client().Get("/iiif/3/" + *id_ + "-7/info.json");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_NE(missing->body.find("segments: 1, 2"), std::string::npos) << missing->body;
}

TEST_F(WholeColon, AFindingInTheSecondSegmentIsPlacedAlongTheWholeColon) {
  const json ruler = get_json(api("/ruler?bands=16&segment=2"));
  const json finding = {
      {"segment", 2}, {"u", ruler["width_mm"].get<double>() / 2}, {"v", 100.0}, {"label", "polyp"}};
  auto r = server_->client().Post(api("/annotations"), finding.dump(), "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const json a = json::parse(r->body);
  EXPECT_EQ(a["segment"], 2);
  const double start = get_json(api(""))["layout"]["segments"][1]["start_mm"];
  EXPECT_NEAR(a["colon_mm"].get<double>(), start + a["arclength_mm"].get<double>(), 1e-6);
  const json bad = {{"segment", 9}, {"u", 1.0}, {"v", 1.0}};
  auto refused = server_->client().Post(api("/annotations"), bad.dump(), "application/json");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 404) << refused->body;
}

// The record names the colon's regions end to end over the layout, in the truth's order (where
// each lies against the truth: tests/core/study/test_colon_anatomy.cpp).
TEST_F(WholeColon, TheRecordNamesTheColonsRegionsAlongItsLayout) {
  const json s = get_json(api(""));
  EXPECT_TRUE(s["anatomy_undecided"].is_null()) << s["anatomy_undecided"].dump();
  const json& regions = s["anatomy"];
  const auto truth = phantom::read_truth(testing::small_phantom_dir(1, 4, true) / "truth.json");
  ASSERT_EQ(regions.size(), truth.anatomy.size()) << s.dump();
  EXPECT_EQ(regions.front()["start_mm"].get<double>(), 0.0);
  EXPECT_NEAR(regions.back()["end_mm"].get<double>(), s["layout"]["length_mm"].get<double>(), 1e-9);
  for (size_t k = 0; k < regions.size(); ++k) {
    EXPECT_EQ(regions[k]["name"], truth.anatomy[k].name);
    if (k > 0) {
      EXPECT_EQ(regions[k]["start_mm"], regions[k - 1]["end_mm"]);
    }
  }
}

// Each segment's ruler lists the regions it shows, in its own arclength, with the v where each
// begins and ends; together the rulers cover the record's regions but the gap.
TEST_F(WholeColon, EachRulerNamesTheRegionsItsSegmentShows) {
  const json s = get_json(api(""));
  std::vector<std::string> seen;
  for (const json& segment : s["layout"]["segments"]) {
    const json ruler = get_json(api("/ruler?bands=64&segment=" + segment["id"].dump()));
    const double start = segment["start_mm"], length = segment["length_mm"];
    const json& regions = ruler["anatomy"];
    ASSERT_FALSE(regions.empty()) << ruler.dump();
    EXPECT_NEAR(regions.front()["start_mm"].get<double>(), 0.0, 1e-9);
    EXPECT_NEAR(regions.back()["end_mm"].get<double>(), length, 1e-6);
    for (const json& r : regions) {
      EXPECT_NEAR(r["colon_start_mm"].get<double>() - r["start_mm"].get<double>(), start, 1e-6);
      EXPECT_LE(r["v_start_mm"].get<double>(), r["v_end_mm"].get<double>());
      EXPECT_GE(r["v_start_mm"].get<double>(), 0.0);
      EXPECT_LE(r["v_end_mm"].get<double>(), ruler["height_mm"].get<double>());
      if (seen.empty() || seen.back() != r["name"]) seen.push_back(r["name"]);
    }
  }
  std::vector<std::string> all;
  for (const json& r : s["anatomy"]) all.push_back(r["name"]);
  EXPECT_EQ(seen, all) << "the gap lies inside the sigmoid, so no region is lost";
}

// A finding placed at each of the phantom's polyps (found through locate, the way back from 3D)
// is named by the polyp's true region, and its distance from the anal verge is its colon mm.
// Polyps within 15 mm of a true boundary are left out: there the label may fall either side.
TEST_F(WholeColon, AFindingAtAPolypGetsThePolypsTrueRegion) {
  const auto truth = phantom::read_truth(testing::small_phantom_dir(1, 4, true) / "truth.json");
  int checked = 0;
  for (const phantom::PolypTruth& polyp : truth.polyps) {
    const auto region = std::find_if(truth.anatomy.begin(), truth.anatomy.end(), [&](auto& r) {
      return polyp.arclength_mm >= r.start_mm && polyp.arclength_mm < r.end_mm;
    });
    ASSERT_NE(region, truth.anatomy.end());
    if (polyp.arclength_mm - region->start_mm < 15 || region->end_mm - polyp.arclength_mm < 15)
      continue;
    const Eigen::Vector3d& c = polyp.center_lps;
    const json at = get_json(api("/locate?x=" + std::to_string(c.x()) +
                                 "&y=" + std::to_string(c.y()) + "&z=" + std::to_string(c.z())));
    EXPECT_EQ(at["anatomy"], region->name) << "locate, polyp " << polyp.id;
    const json finding = {{"segment", at["segment"]},
                          {"u", at["u"]},
                          {"v", at["v"]},
                          {"label", "polyp " + std::to_string(polyp.id)}};
    auto r = server_->client().Post(api("/annotations"), finding.dump(), "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 201) << r->body;
    const json a = json::parse(r->body);
    EXPECT_EQ(a["anatomy"], region->name) << "polyp " << polyp.id << " at " << a.dump();
    EXPECT_EQ(a["from_anal_verge_mm"], a["colon_mm"]);
    ++checked;
  }
  EXPECT_GE(checked, 3) << "of " << truth.polyps.size() << " polyps";
}

}  // namespace
}  // namespace colonflat
