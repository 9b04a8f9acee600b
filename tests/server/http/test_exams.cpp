// An exam over real HTTP: the small phantom's supine and prone DICOM series (one patient, one
// StudyInstanceUID) imported into a `colonflat serve`, flattened, grouped into one exam and
// registered in the background; then each series' position, the registration's steps, a truth
// polyp of the supine scan carried to the prone one (and back) against the prone truth, and the
// errors of the correspond resource.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/common/atomic_file.hpp"
#include "core/phantom/phantom_truth.hpp"
#include "tests/support/phantom_cache.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using phantom::PatientPosition;
using testing::ServerProcess;

json body_json(const httplib::Result& r) { return json::parse(r->body, nullptr, false); }

void expect_problem(const httplib::Result& r, int status, const std::string& needle) {
  ASSERT_TRUE(r) << "no response";
  EXPECT_EQ(r->status, status) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json") << r->body;
  const json p = body_json(r);
  ASSERT_TRUE(p.is_object()) << r->body;
  EXPECT_EQ(p["status"], status);
  EXPECT_NE(p["detail"].get<std::string>().find(needle), std::string::npos) << r->body;
}

std::string query_point(const Eigen::Vector3d& p) {
  return "x=" + std::to_string(p.x()) + "&y=" + std::to_string(p.y()) +
         "&z=" + std::to_string(p.z());
}

double distance(const json& lps, const Eigen::Vector3d& p) {
  return (Eigen::Vector3d(lps[0].get<double>(), lps[1].get<double>(), lps[2].get<double>()) - p)
      .norm();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

// The share of the polyps carried onto the other series' images.
double share_shown(const std::vector<double>& errors) {
  return double(
             std::count_if(errors.begin(), errors.end(), [](double e) { return e < INFINITY; })) /
         double(std::max<size_t>(errors.size(), 1));
}

// One server on one exam for the suite. CTest runs each test in its own process, so the exam is
// computed through the API once per build of the CLI — both series imported and flattened, their
// registration done — and kept in the test-data cache; each process starts its server on a copy,
// which finds the stored registration at start (the restart path).
class Exams : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const fs::path cached = ready_data_cache();
    if (!fs::exists(cached)) compute_ready_data(cached);
    fs::copy(cached, dir_->path() / "data", fs::copy_options::recursive);
    start();
    const json list = get_json("/api/v1/exams");
    ASSERT_EQ(list["exams"].size(), 1u) << list.dump();
    exam_ = new json(list["exams"][0]);
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
    delete exam_;
  }
  static fs::path phantom(PatientPosition position) {
    return testing::small_phantom_dir(1, 4, false, position);
  }
  static fs::path ready_data_cache() {
    const auto built = fs::last_write_time(COLONFLAT_CLI).time_since_epoch().count();
    return fs::path(COLONFLAT_TEST_DATA_DIR) / ("exam-ready-data-" + std::to_string(built));
  }
  static void start() {
    server_ = new ServerProcess({"--data", (dir_->path() / "data").string(), "--import-root",
                                 COLONFLAT_TEST_DATA_DIR, "--backend", "cpu", "--no-access-log"});
  }
  static json get_json(const std::string& path) {
    auto r = server_->client().Get(path);
    EXPECT_TRUE(r) << path;
    if (!r) return nullptr;
    EXPECT_EQ(r->status, 200) << path << ": " << r->body;
    return body_json(r);
  }
  static std::string import(PatientPosition position) {
    const json request = {{"path", phantom(position).filename().string() + "/dicom"}};
    auto r = server_->client().Post("/api/v1/studies", request.dump(), "application/json");
    EXPECT_TRUE(r && r->status == 202) << (r ? r->body : "no response");
    return r ? body_json(r)["id"].get<std::string>() : "";
  }
  // Polls `path` until `done(document)`; fails after `seconds`.
  static json wait_for(const std::string& path, const std::function<bool(const json&)>& done,
                       int seconds) {
    json doc;
    for (int i = 0; i < 4 * seconds; ++i) {
      doc = get_json(path);
      if (done(doc)) return doc;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    ADD_FAILURE() << path << " not done in " << seconds << " s: " << doc.dump();
    return doc;
  }
  // Imports both series, waits for both flattenings and the registration, stops the server and
  // publishes its data directory at `cached` atomically.
  static void compute_ready_data(const fs::path& cached) {
    start();
    const std::string supine = import(PatientPosition::kSupine);
    const std::string prone = import(PatientPosition::kProne);
    const auto ready = [](const json& s) {
      EXPECT_NE(s["status"], "failed") << s.dump();
      return s["status"] == "ready" || s["status"] == "failed";
    };
    wait_for("/api/v1/studies/" + supine, ready, 600);
    const json record = wait_for("/api/v1/studies/" + prone, ready, 600);
    const std::string exam = "/api/v1/exams/" + record["exam"].get<std::string>();
    // Before it is done, correspond says so (409); once it answers, the registration is done.
    auto early = server_->client().Get(exam + "/correspond?from=" + supine + "&segment=1&u=1&v=1");
    ASSERT_TRUE(early);
    if (early->status == 409)
      expect_problem(early, 409, "registration");
    else
      EXPECT_EQ(get_json(exam)["registrations"][0]["status"], "done") << early->body;
    wait_for(
        exam, [](const json& e) { return e["status"] != "registering"; }, 600);
    delete server_;
    server_ = nullptr;
    testing::publish_cached_directory(dir_->path() / "data", cached);
  }
  // The series of the exam scanned in `position_name` ("supine", "prone").
  static std::string series(const std::string& position_name) {
    for (const json& s : (*exam_)["series"])
      if (s["position_name"] == position_name) return s["id"];
    ADD_FAILURE() << "no " << position_name << " series in " << exam_->dump();
    return "";
  }
  static std::string api(const std::string& rest) {
    return "/api/v1/exams/" + (*exam_)["id"].get<std::string>() + rest;
  }
  // Carries each truth polyp of `from_position`'s scan to the other series; the distance from
  // each answer's wall position to the same polyp's centre in the other scan's truth, infinite
  // where the answer is not on the other series' images (every polyp's wall is flattened in both).
  static std::vector<double> polyp_errors(PatientPosition from_position,
                                          PatientPosition to_position) {
    const auto from_truth = phantom::read_truth(phantom(from_position) / "truth.json");
    const auto to_truth = phantom::read_truth(phantom(to_position) / "truth.json");
    const std::string from = series(from_position == PatientPosition::kSupine ? "supine" : "prone");
    std::vector<double> errors;
    for (const phantom::PolypTruth& polyp : from_truth.polyps) {
      const auto twin = std::find_if(to_truth.polyps.begin(), to_truth.polyps.end(),
                                     [&](const auto& p) { return p.id == polyp.id; });
      if (twin == to_truth.polyps.end()) continue;
      // The polyp's place on the flattened image, as a reader's click there gives it.
      const json at =
          get_json("/api/v1/studies/" + from + "/locate?" + query_point(polyp.center_lps));
      const json q = get_json(api("/correspond?from=" + from + "&segment=" + at["segment"].dump() +
                                  "&u=" + at["u"].dump() + "&v=" + at["v"].dump()));
      EXPECT_GT(q["uncertainty_mm"].get<double>(), 0.0) << q.dump();
      const bool on_images = q["visible"].get<bool>() && !q["position_lps"].is_null();
      errors.push_back(on_images ? distance(q["position_lps"], twin->center_lps) : INFINITY);
      if (on_images)
        std::cout << "polyp " << polyp.id << ": " << errors.back() << " mm from the true centre, "
                  << "uncertainty " << q["uncertainty_mm"].get<double>() << " mm\n";
      else
        std::cout << "polyp " << polyp.id << ": not on the images: " << q.dump() << "\n";
    }
    return errors;
  }

  static testing::TempDir* dir_;
  static ServerProcess* server_;
  static json* exam_;
};
testing::TempDir* Exams::dir_ = nullptr;
ServerProcess* Exams::server_ = nullptr;
json* Exams::exam_ = nullptr;

TEST_F(Exams, EachSeriesShowsItsPositionAndItsExam) {
  ASSERT_EQ((*exam_)["series"].size(), 2u) << exam_->dump();
  for (const auto& [name, code] : {std::pair{"supine", "HFS"}, std::pair{"prone", "HFP"}}) {
    const json record = get_json("/api/v1/studies/" + series(name));
    EXPECT_EQ(record["position"], code) << record.dump();
    EXPECT_EQ(record["position_name"], name);
    EXPECT_EQ(record["input"]["patient_position"], code);
    EXPECT_EQ(record["exam"], (*exam_)["id"]);
  }
  const json e = get_json(api(""));
  EXPECT_EQ(e["id"], (*exam_)["id"]);
  EXPECT_EQ(e["series"], (*exam_)["series"]);
}

TEST_F(Exams, ThePairIsRegisteredWithEachStepsResidual) {
  const json e = get_json(api(""));
  EXPECT_EQ(e["status"], "ready") << e.dump();
  ASSERT_EQ(e["registrations"].size(), 1u) << e.dump();
  const json& r = e["registrations"][0];
  EXPECT_EQ(r["status"], "done") << r.dump();
  EXPECT_EQ(r["progress"], 1.0);
  ASSERT_FALSE(r["steps"].empty()) << r.dump();
  for (const json& step : r["steps"]) {
    EXPECT_FALSE(step["name"].get<std::string>().empty()) << step.dump();
    EXPECT_TRUE(std::isfinite(step["residual_mm"].get<double>())) << step.dump();
  }
  // The pair's series are the exam's, the earlier import first.
  EXPECT_EQ(r["a"], series("supine"));
  EXPECT_EQ(r["b"], series("prone"));
}

TEST_F(Exams, ASupinePolypCorrespondsToTheSamePolypProne) {
  const std::vector<double> errors =
      polyp_errors(PatientPosition::kSupine, PatientPosition::kProne);
  ASSERT_GE(errors.size(), 3u);
  EXPECT_LE(median(errors),
            6.0);  // the wall point under the click: off the centre by up to a radius
  EXPECT_EQ(share_shown(errors), 1.0);  // every polyp's wall is flattened in both
}

TEST_F(Exams, APronePolypCorrespondsToTheSamePolypSupine) {
  const std::vector<double> errors =
      polyp_errors(PatientPosition::kProne, PatientPosition::kSupine);
  ASSERT_GE(errors.size(), 3u);
  EXPECT_LE(median(errors),
            6.0);  // the wall point under the click: off the centre by up to a radius
  EXPECT_EQ(share_shown(errors), 1.0);  // every polyp's wall is flattened in both
}

TEST_F(Exams, BadQueriesAreProblemsThatSayWhatIsWrong) {
  auto c = server_->client();
  const std::string supine = series("supine");
  const std::string point = "&segment=1&u=10&v=100";
  expect_problem(c.Get(api("/correspond?segment=1&u=10&v=100")), 400, "'from'");
  expect_problem(c.Get(api("/correspond?from=0123456789abcdef" + point)), 404, "has no series");
  expect_problem(c.Get(api("/correspond?from=" + supine + "&segment=1&u=abc&v=100")), 400, "'u'");
  expect_problem(c.Get(api("/correspond?from=" + supine + "&segment=1&u=10")), 400, "'v'");
  expect_problem(c.Get(api("/correspond?from=" + supine + "&segment=1.5&u=10&v=100")), 400,
                 "'segment'");
  expect_problem(c.Get(api("/correspond?from=" + supine + "&to=" + supine + point)), 400,
                 "same series");
  expect_problem(c.Get(api("/correspond?from=" + supine + "&segment=7&u=10&v=100")), 400,
                 "segment");
  expect_problem(c.Get("/api/v1/exams/0123456789abcdef"), 404, "no exam");
  expect_problem(c.Get("/api/v1/exams/0123456789abcdef/correspond?from=" + supine + point), 404,
                 "no exam");
}

// Issue 16's done-when: a polyp submerged in one scan is found in the other and the report says
// so. A reader marks a truth polyp that is in air on the supine scan and under fluid on the prone
// one, looks where correspond predicts it on the prone images — the same polyp's wall lies there —
// and confirms it; the report of the supine series then says it was seen in both positions.
TEST_F(Exams, APolypSubmergedProneIsConfirmedAndTheReportSaysSeenOnBoth) {
  auto c = server_->client();
  const auto supine_truth = phantom::read_truth(phantom(PatientPosition::kSupine) / "truth.json");
  const auto prone_truth = phantom::read_truth(phantom(PatientPosition::kProne) / "truth.json");
  const phantom::PolypTruth* polyp = nullptr;
  const phantom::PolypTruth* twin = nullptr;
  for (const phantom::PolypTruth& p : supine_truth.polyps)
    for (const phantom::PolypTruth& q : prone_truth.polyps)
      if (!polyp && p.id == q.id && !p.submerged && q.submerged) polyp = &p, twin = &q;
  ASSERT_TRUE(polyp) << "seed 1 has no polyp in air supine and submerged prone";
  const std::string supine = series("supine"), prone = series("prone");
  const std::string annotations = "/api/v1/studies/" + supine + "/annotations";

  const json at =
      get_json("/api/v1/studies/" + supine + "/locate?" + query_point(polyp->center_lps));
  json finding = {{"segment", at["segment"]},
                  {"u", at["u"]},
                  {"v", at["v"]},
                  {"label", "polyp " + std::to_string(polyp->id)}};
  auto r = c.Post(annotations, finding.dump(), "application/json");
  ASSERT_TRUE(r && r->status == 201) << (r ? r->body : "no response");
  const json marked = body_json(r);
  EXPECT_EQ(marked["position"], "supine");
  EXPECT_FALSE(marked.contains("other_position"));

  // The predicted region on the prone images holds the submerged polyp.
  const json q = get_json(api("/correspond?from=" + supine + "&segment=" + at["segment"].dump() +
                              "&u=" + at["u"].dump() + "&v=" + at["v"].dump()));
  ASSERT_TRUE(q["visible"].get<bool>()) << q.dump();
  EXPECT_LE(distance(q["position_lps"], twin->center_lps), 10.0) << q.dump();

  finding["other_position"] = {{"series", prone}, {"seen", true}};
  const std::string one = annotations + "/" + marked["id"].get<std::string>();
  r = c.Put(one, finding.dump(), "application/json");
  ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "no response");
  EXPECT_EQ(body_json(r)["other_position"],
            json({{"series", prone}, {"position", "prone"}, {"seen", true}}));

  const json report = get_json("/api/v1/studies/" + supine + "/report");
  const auto f = std::find_if(report["findings"].begin(), report["findings"].end(),
                              [&](const json& x) { return x["id"] == marked["id"]; });
  ASSERT_NE(f, report["findings"].end()) << report.dump();
  EXPECT_EQ((*f)["positions"], "seen on supine and prone");
  EXPECT_EQ((*f)["position"], "supine");
  EXPECT_EQ((*f)["other_position"]["seen"], true);
  const std::string line = report["text"][(*f)["number"].get<int>()];
  EXPECT_NE(line.find("seen on supine and prone"), std::string::npos) << line;

  // Rejected instead: "one position only", in the same words everywhere.
  finding["other_position"]["seen"] = false;
  r = c.Put(one, finding.dump(), "application/json");
  ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "no response");
  const json rejected = get_json("/api/v1/studies/" + supine + "/report");
  for (const json& x : rejected["findings"])
    if (x["id"] == marked["id"]) EXPECT_EQ(x["positions"], "supine only: not seen prone");
  EXPECT_EQ(c.Delete(one)->status, 204);
}

// A bad verdict is a 400 problem that names the field and what is wrong with it.
TEST_F(Exams, ABadOtherPositionIsAProblemNamingTheField) {
  auto c = server_->client();
  const std::string supine = series("supine"), prone = series("prone");
  const std::string annotations = "/api/v1/studies/" + supine + "/annotations";
  const json at =
      get_json("/api/v1/studies/" + supine + "/locate?" +
               query_point(phantom::read_truth(phantom(PatientPosition::kSupine) / "truth.json")
                               .polyps.front()
                               .center_lps));
  const size_t stored = get_json(annotations)["annotations"].size();
  const auto post = [&](const json& other_position) {
    const json body = {{"segment", at["segment"]},
                       {"u", at["u"]},
                       {"v", at["v"]},
                       {"other_position", other_position}};
    return c.Post(annotations, body.dump(), "application/json");
  };
  expect_problem(post("prone"), 400, "other_position must be an object");
  expect_problem(post({{"seen", true}}), 400, "other_position must be an object");
  expect_problem(post({{"series", "prone"}, {"seen", true}}), 400,
                 "other_position.series must be a study id");
  expect_problem(post({{"series", supine}, {"seen", true}}), 400,
                 "other_position.series is this series");
  expect_problem(post({{"series", "0123456789abcdef"}, {"seen", true}}), 400,
                 "not a ready series of the exam");
  expect_problem(post({{"series", prone}, {"seen", "yes"}}), 400,
                 "other_position.seen must be true or false");
  EXPECT_EQ(get_json(annotations)["annotations"].size(), stored) << "nothing stored";
}

// A series flattened again leaves its exam until it is ready again (its registration, of the old
// flattening, dropped at once), then its pair is registered anew and corresponds as before.
TEST_F(Exams, ASeriesFlattenedAgainIsRegisteredAgain) {
  auto c = server_->client();
  const std::string supine = series("supine"), prone = series("prone");
  const std::string query = "/correspond?from=" + supine + "&segment=1&u=10&v=100";
  const json before = get_json(api(query));
  auto r = c.Post("/api/v1/studies/" + prone + "/reflatten", "", "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  expect_problem(c.Get(api(query)), 409, "one series ready");
  const json again = wait_for(
      api(""),
      [](const json& e) { return e["series"].size() == 2 && e["status"] != "registering"; }, 600);
  EXPECT_EQ(again["registrations"][0]["status"], "done") << again.dump();
  const json after = get_json(api(query));
  EXPECT_EQ(after["segment"], before["segment"]);
  EXPECT_NEAR(after["v"].get<double>(), before["v"].get<double>(), 1.0) << "the same flattening";
}

}  // namespace
}  // namespace colonflat
