// The rendering service over real HTTP on loopback: a `colonflat serve` process, a study made
// from the small phantom through the API, then its tiles, links, views and errors; a restart.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/common/atomic_file.hpp"
#include "core/render/image_encoding.hpp"
#include "tests/support/phantom_cache.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing::ServerProcess;

render::RgbaImage decode(const std::string& body) {
  return render::decode_image(
      std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(body.data()), body.size()));
}

json body_json(const httplib::Result& r) { return json::parse(r->body); }

void expect_problem(const httplib::Result& r, int status, const std::string& needle) {
  ASSERT_TRUE(r) << "no response";
  EXPECT_EQ(r->status, status) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json") << r->body;
  const json p = json::parse(r->body, nullptr, false);
  ASSERT_FALSE(p.is_discarded()) << r->body;
  EXPECT_EQ(p["status"], status);
  EXPECT_NE(p["detail"].get<std::string>().find(needle), std::string::npos) << r->body;
}

// One server and one ready study for the whole suite. CTest runs each test in its own process,
// so the study is computed through the API once per build of the CLI (~10 s), its data directory
// kept in the test-data cache, and each process starts its server on a copy of it.
class Service : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    phantom_ = new fs::path(testing::small_phantom_dir());
    const fs::path cached = ready_data_cache();
    if (!fs::exists(cached)) compute_ready_data(cached);
    fs::copy(cached, dir_->path() / "data", fs::copy_options::recursive);
    start();
    auto list = server_->client().Get("/api/v1/studies");
    ASSERT_TRUE(list);
    const json studies = body_json(list)["studies"];
    ASSERT_EQ(studies.size(), 1u) << list->body;
    ASSERT_EQ(studies[0]["status"], "ready") << list->body;
    id_ = new std::string(studies[0]["id"].get<std::string>());
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
    delete phantom_;
    delete id_;
  }
  /// Named after the CLI's build time: a rebuilt server never starts on an older one's study.
  static fs::path ready_data_cache() {
    const auto built = fs::last_write_time(COLONFLAT_CLI).time_since_epoch().count();
    return fs::path(COLONFLAT_TEST_DATA_DIR) / ("service-ready-data-" + std::to_string(built));
  }
  /// Uploads the phantom through the API, waits until ready, stops the server (so the store is
  /// closed) and publishes its data directory at `cached` atomically.
  static void compute_ready_data(const fs::path& cached) {
    start();
    const json request = {{"path", phantom_->filename().string() + "/ct.nii.gz"}};
    auto r = server_->client().Post("/api/v1/studies", request.dump(), "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 202) << r->body;
    wait_ready(body_json(r)["id"].get<std::string>());
    delete server_;
    server_ = nullptr;
    testing::publish_cached_directory(dir_->path() / "data", cached);
  }
  static void start() {
    server_ = new ServerProcess({"--data", (dir_->path() / "data").string(), "--import-root",
                                 phantom_->parent_path().string(), "--backend", "cpu",
                                 "--no-access-log", "--max-open-studies", "1"});
  }
  static void wait_ready(const std::string& id) {
    auto c = server_->client();
    for (int i = 0; i < 600; ++i) {
      auto r = c.Get("/api/v1/studies/" + id);
      ASSERT_TRUE(r);
      const json s = body_json(r);
      if (s["status"] == "ready") return;
      ASSERT_NE(s["status"], "failed") << s.dump();
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    FAIL() << "the study did not become ready";
  }
  static std::string iiif(const std::string& rest) { return "/iiif/3/" + *id_ + "/" + rest; }
  static std::string api(const std::string& rest) { return "/api/v1/studies/" + *id_ + rest; }

  static testing::TempDir* dir_;
  static fs::path* phantom_;
  static ServerProcess* server_;
  static std::string* id_;
};
testing::TempDir* Service::dir_ = nullptr;
fs::path* Service::phantom_ = nullptr;
ServerProcess* Service::server_ = nullptr;
std::string* Service::id_ = nullptr;

TEST_F(Service, StudyRecordCarriesTheMapsMetrics) {
  auto r = server_->client().Get(api(""));
  ASSERT_TRUE(r);
  const json s = body_json(r);
  EXPECT_EQ(s["status"], "ready");
  EXPECT_EQ(s["progress"], 1.0);
  EXPECT_GT(s["rectangle"]["height"].get<double>(), 1000);
  EXPECT_EQ(s["distortion"]["flipped_faces"], 0);
  auto list = server_->client().Get("/api/v1/studies");
  EXPECT_EQ(body_json(list)["studies"].size(), 1u);
}

TEST_F(Service, InfoJsonDescribesAnImageService3AtFullResolution) {
  auto r = server_->client().Get(iiif("info.json"));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->get_header_value("Content-Type").find("application/ld+json"), std::string::npos);
  const json info = body_json(r);
  EXPECT_EQ(info["@context"], "http://iiif.io/api/image/3/context.json");
  EXPECT_EQ(info["type"], "ImageService3");
  EXPECT_EQ(info["protocol"], "http://iiif.io/api/image");
  EXPECT_GE(info["height"].get<int>(), 16000);
  EXPECT_GT(info["width"].get<int>(), 100);
  EXPECT_EQ(info["tiles"][0]["width"], 256);
  EXPECT_NE(info["id"].get<std::string>().find(*id_), std::string::npos);
  EXPECT_EQ(info["id"].get<std::string>().rfind("http://127.0.0.1:", 0), 0u) << info["id"];
  // Behind a TLS proxy the id must be the https URL the client used.
  auto proxied = server_->client().Get(
      iiif("info.json"), {{"X-Forwarded-Proto", "https"}, {"Host", "colon.example.org"}});
  ASSERT_TRUE(proxied);
  const std::string id = body_json(proxied)["id"];
  EXPECT_EQ(id.rfind("https://colon.example.org/iiif/3/" + *id_ + "-1~", 0), 0u) << id;
}

TEST_F(Service, TilesDecodeAtTheirSizeAtSeveralLevelsAndFormats) {
  auto c = server_->client();
  for (const auto& [path, w, h] : std::vector<std::tuple<std::string, int, int>>{
           {"0,0,256,256/256,/0/default.jpg", 256, 256},
           {"0,4096,1024,1024/256,/0/default.png", 256, 256},
           {"full/!200,200/0/default.jpg", 0, 200},
           {"0,8000,512,512/128,128/0/translucent.webp", 128, 128},
           {"0,8000,512,512/128,/0/curvature.png", 128, 128}}) {
    auto r = c.Get(iiif(path));
    ASSERT_TRUE(r) << path;
    ASSERT_EQ(r->status, 200) << path << ": " << r->body;
    const render::RgbaImage image = decode(r->body);
    if (w > 0) {
      EXPECT_EQ(image.width, w) << path;
    }
    EXPECT_EQ(image.height, h) << path;
    EXPECT_EQ(r->get_header_value("Access-Control-Allow-Origin"), "*");
  }
}

TEST_F(Service, XyzPyramidServesTheSameTilesAsIiif) {
  auto c = server_->client();
  const json info = body_json(c.Get(iiif("info.json")));
  const int w = info["width"], h = info["height"];
  int z_max = 0;
  while ((256 << z_max) < std::max(w, h)) ++z_max;
  auto top = c.Get(api("/tiles/0/0/0.png"));  // the whole colon in one tile
  ASSERT_TRUE(top);
  ASSERT_EQ(top->status, 200) << top->body;
  EXPECT_EQ(decode(top->body).height, 256);
  auto finest = c.Get(api("/tiles/" + std::to_string(z_max) + "/0/3.jpg"));
  ASSERT_TRUE(finest);
  ASSERT_EQ(finest->status, 200) << finest->body;
  auto same = c.Get(iiif("0,768,256,256/256,/0/default.jpg"));
  EXPECT_EQ(finest->get_header_value("ETag"), same->get_header_value("ETag"));
  expect_problem(c.Get(api("/tiles/" + std::to_string(z_max + 1) + "/0/0.png")), 404, "level");
  expect_problem(c.Get(api("/tiles/0/5/0.png")), 404, "outside");
}

// The study's identifier alone: revalidated (no-cache, ETag, 304). With the content version that
// info.json names: the same tile and ETag, immutable.
TEST_F(Service, TilesCarryAnETagAndAnswer304) {
  auto c = server_->client();
  auto first = c.Get(iiif("0,0,256,256/256,/0/default.jpg"));
  ASSERT_TRUE(first);
  const std::string etag = first->get_header_value("ETag");
  ASSERT_FALSE(etag.empty());
  EXPECT_EQ(first->get_header_value("Cache-Control"), "public, no-cache");
  auto again = c.Get(iiif("0,0,256,256/256,/0/default.jpg"), {{"If-None-Match", etag}});
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 304);
  const std::string base = body_json(c.Get(iiif("info.json")))["id"];
  const std::string versioned =
      base.substr(base.find("/iiif/3/")) + "/0,0,256,256/256,/0/default.jpg";
  auto pinned = c.Get(versioned);
  ASSERT_TRUE(pinned);
  ASSERT_EQ(pinned->status, 200) << pinned->body;
  EXPECT_EQ(pinned->get_header_value("ETag"), etag);
  EXPECT_NE(pinned->get_header_value("Cache-Control").find("immutable"), std::string::npos);
  EXPECT_EQ(pinned->body, first->body);
  expect_problem(c.Get("/iiif/3/" + *id_ + "~0123456789abcdef/0,0,256,256/256,/0/default.jpg"), 404,
                 "is gone");
}

TEST_F(Service, IiifErrorsAreProblemsNotCrashes) {
  auto c = server_->client();
  // Unsupported values are 400 in IIIF Image 3.0 (§4.3, §4.5); 501 only for disabled upscaling.
  expect_problem(c.Get(iiif("0,0,256,256/256,/90/default.jpg")), 400, "rotation");
  expect_problem(c.Get(iiif("0,0,0,256/256,/0/default.jpg")), 400, "");
  expect_problem(c.Get(iiif("junk/256,/0/default.jpg")), 400, "");
  expect_problem(c.Get(iiif("0,0,256,256/256,/0/default.gif")), 400, "");
  expect_problem(c.Get(iiif("0,0,256,256/256,/0/sepia.jpg")), 400, "");
  expect_problem(c.Get("/iiif/3/0123456789abcdef/info.json"), 404, "no study");
}

TEST_F(Service, MapAndLocateRoundTrip) {
  auto c = server_->client();
  auto m = c.Get(api("/map?u=20&v=300"));
  ASSERT_TRUE(m);
  ASSERT_EQ(m->status, 200) << m->body;
  const json point = body_json(m);
  const auto& p = point["point_lps"];
  auto l = c.Get(api("/locate?x=" + std::to_string(p[0].get<double>()) +
                     "&y=" + std::to_string(p[1].get<double>()) +
                     "&z=" + std::to_string(p[2].get<double>())));
  ASSERT_TRUE(l);
  ASSERT_EQ(l->status, 200) << l->body;
  const json back = body_json(l);
  const Eigen::Vector3d a(p[0], p[1], p[2]);
  const Eigen::Vector3d b(back["position_lps"][0], back["position_lps"][1],
                          back["position_lps"][2]);
  EXPECT_LT((a - b).norm(), 0.7);  // half a voxel of the small phantom
  EXPECT_LT(back["distance_mm"].get<double>(), 0.01);
  expect_problem(c.Get(api("/map?u=abc&v=3")), 400, "not a number");
  expect_problem(c.Get(api("/map?u=-500&v=3")), 400, "outside the rectangle and its overlap band");
  expect_problem(c.Get(api("/locate?x=1&y=2")), 400, "'z'");
}

// The image repeats the wall across the cut: info.json's full width is the rectangle's plus a
// band of b = max(15 mm, W / 10) on both sides, at the image's own mm per pixel.
TEST_F(Service, InfoJsonWidthGrowsByTheOverlapBand) {
  auto c = server_->client();
  const json rect = body_json(c.Get(api("")))["rectangle"];
  const double w = rect["width"], h = rect["height"], band = std::max(15.0, 0.1 * w);
  const json info = body_json(c.Get(iiif("info.json")));
  const double px_per_mm = info["height"].get<double>() / h;
  EXPECT_EQ(info["width"].get<int64_t>(), std::llround((w + 2 * band) * px_per_mm));
  EXPECT_NEAR(info["width"].get<double>() - w * px_per_mm, 2 * band * px_per_mm, 1.0);
  const json ruler = body_json(c.Get(api("/ruler?bands=8")));
  EXPECT_DOUBLE_EQ(ruler["band_mm"].get<double>(), band);
  EXPECT_DOUBLE_EQ(ruler["image_u_mm"][0].get<double>(), -band);
  EXPECT_DOUBLE_EQ(ruler["image_u_mm"][1].get<double>(), w + band);
  EXPECT_EQ(ruler["image_width"], info["width"]);
}

// map in the band is the map of its twin inside the rectangle; locate gives the canonical u and
// the twin; an annotation placed in the band is its twin's finding.
TEST_F(Service, TheBandMapsToItsTwinsWallPoint) {
  auto c = server_->client();
  const double w = body_json(c.Get(api("")))["rectangle"]["width"];
  const double band = std::max(15.0, 0.1 * w);
  const auto map = [&](double u, double v) {
    auto r = c.Get(api("/map?u=" + std::to_string(u) + "&v=" + std::to_string(v)));
    EXPECT_TRUE(r && r->status == 200) << (r ? r->body : "no response");
    return body_json(r);
  };
  int compared = 0;
  for (const double v : {150.0, 420.0, 777.0})
    for (const double u : {-band + 0.5, -7.25, -0.4, w + 0.4, w + 6.5, w + band - 0.5}) {
      const double twin = u < 0 ? u + w : u - w;
      const json a = map(u, v), b = map(twin, v);
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(a["point_lps"][k].get<double>(), b["point_lps"][k].get<double>(), 1e-4)
            << u << " " << v;
      EXPECT_NEAR(a["uv"][0].get<double>(), twin, 1e-4) << "the canonical u";
      const json back = body_json(
          c.Get(api("/locate?x=" + a["point_lps"][0].dump() + "&y=" + a["point_lps"][1].dump() +
                    "&z=" + a["point_lps"][2].dump())));
      EXPECT_NEAR(back["u"].get<double>(), twin, 0.05);
      ASSERT_TRUE(back["u_twin"].is_number()) << back.dump();
      EXPECT_NEAR(back["u_twin"].get<double>(), u, 0.05);
      ++compared;
    }
  EXPECT_EQ(compared, 18);
  const json finding = {{"u", -3.0}, {"v", 300.0}, {"label", "on the cut"}};
  auto r = c.Post(api("/annotations"), finding.dump(), "application/json");
  ASSERT_TRUE(r && r->status == 201) << (r ? r->body : "no response");
  const json a = body_json(r), twin = map(w - 3.0, 300.0);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(a["point_lps"][k].get<double>(), twin["point_lps"][k].get<double>(), 1e-4);
  EXPECT_EQ(c.Delete(api("/annotations/" + a["id"].get<std::string>()))->status, 204);
}

TEST_F(Service, LinkedViewsArePngs) {
  auto c = server_->client();
  for (const std::string q : {"/view3d?u=20&v=300&width=128&height=96&fov=80",
                              "/mpr?u=20&v=300&plane=coronal&window=lung&size=200",
                              "/overview?u=20&v=300&width=200&height=300"}) {
    auto r = c.Get(api(q));
    ASSERT_TRUE(r) << q;
    ASSERT_EQ(r->status, 200) << q << ": " << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "image/png");
    const render::RgbaImage image = decode(r->body);
    EXPECT_GT(image.width, 0) << q;
  }
  expect_problem(c.Get(api("/mpr?u=20&v=300&plane=oblique")), 400, "oblique");
  expect_problem(c.Get(api("/view3d?u=20&v=300&width=0")), 400, "");
}

TEST_F(Service, DataEndpointsServeTheStudysFiles) {
  auto c = server_->client();
  auto study = c.Get(api("/study"));
  ASSERT_TRUE(study);
  EXPECT_EQ(body_json(study)["format"], "colonflat-study/1");
  auto centerline = c.Get(api("/centerline"));
  EXPECT_EQ(body_json(centerline)["format"], "colonflat-centerline/1");
  auto mesh = c.Get(api("/mesh?kind=flat"));
  ASSERT_TRUE(mesh);
  EXPECT_EQ(mesh->body.rfind("ply\n", 0), 0u);
  expect_problem(c.Get(api("/mesh?kind=teapot")), 400, "teapot");
}

TEST_F(Service, EventsStreamEndsWithReady) {
  auto c = server_->client();
  std::string events;
  auto r = c.Get(api("/events"), [&](const char* data, size_t n) {
    events.append(data, n);
    return true;
  });
  ASSERT_TRUE(r);
  EXPECT_NE(events.find("event: ready"), std::string::npos) << events;
}

TEST_F(Service, BadCreateRequestsAreRefusedAndLeaveNothing) {
  auto c = server_->client();
  expect_problem(c.Post("/api/v1/studies", R"({"path": "../../etc/passwd"})", "application/json"),
                 403, "outside the import root");
  expect_problem(c.Post("/api/v1/studies", R"({"path": "nothing-here.nii"})", "application/json"),
                 404, "does not exist");
  expect_problem(c.Post("/api/v1/studies", "{nope", "application/json"), 400, "");
  httplib::MultipartFormDataItems wrong = {{"file", "hello", "notes.txt", "text/plain"}};
  expect_problem(c.Post("/api/v1/studies", wrong), 400, "not a .nii");
  httplib::MultipartFormDataItems traversal = {
      {"file", "x", "../../evil.nii", "application/octet-stream"}};
  auto t = c.Post("/api/v1/studies", traversal);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->status, 400) << t->body;  // the name is reduced to evil.nii, which is no NIfTI
  EXPECT_EQ(body_json(c.Get("/api/v1/studies"))["studies"].size(), 1u);
  expect_problem(c.Get("/api/v1/studies/0123456789abcdef"), 404, "no study");
}

TEST_F(Service, UploadedVolumeBecomesAStudy) {
  auto c = server_->client();
  const std::string ct = read_file_bytes(*phantom_ / "ct.nii.gz");
  httplib::MultipartFormDataItems upload = {{"file", ct, "ct.nii.gz", "application/gzip"}};
  auto r = c.Post("/api/v1/studies", upload);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  const std::string id = body_json(r)["id"];
  // Cancelled while queued or running, then deleted: the record is gone at once, and the files
  // as soon as the job has stopped (at its next progress report, if it was running).
  c.Post("/api/v1/studies/" + id + "/cancel", "", "application/json");
  auto d = c.Delete("/api/v1/studies/" + id);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->status, 204);
  expect_problem(c.Get("/api/v1/studies/" + id), 404, "no study");
  const fs::path files = dir_->path() / "data" / "studies" / id;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (fs::exists(files) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(fs::exists(files));
}

TEST_F(Service, ZippedDicomSeriesIsUnpackedValidatedAndQueued) {
  // A zip of the phantom's DICOM series, made with the zip tool the test finds: libzip's own
  // is used by the server; here any independent zipper will do.
  const fs::path zip = dir_->path() / "series.zip";
  const std::string command = "cd '" + (*phantom_ / "dicom").string() + "' && zip -q -r '" +
                              zip.string() + "' . > /dev/null 2>&1";
  if (std::system(command.c_str()) != 0) GTEST_SKIP() << "no zip tool";
  auto c = server_->client();
  httplib::MultipartFormDataItems upload = {
      {"file", read_file_bytes(zip), "series.zip", "application/zip"}};
  auto r = c.Post("/api/v1/studies", upload);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  const std::string id = body_json(r)["id"];
  c.Post("/api/v1/studies/" + id + "/cancel", "", "application/json");
  EXPECT_EQ(c.Delete("/api/v1/studies/" + id)->status, 204);
  httplib::MultipartFormDataItems bomb = {
      {"file", "PK\x03\x04 not a zip", "evil.zip", "application/zip"}};
  expect_problem(c.Post("/api/v1/studies", bomb), 400, "zip");
  EXPECT_EQ(body_json(c.Get("/api/v1/studies"))["studies"].size(), 1u);
}

TEST_F(Service, AnnotationsAreFindingsWithA3dPointAndSize) {
  auto c = server_->client();
  const json finding = {
      {"u", 20.0},
      {"v", 300.0},
      {"label", "sessile polyp"},
      {"author", "reader-1"},
      {"size", {{"from", {{"u", 19.0}, {"v", 299.0}}}, {"to", {{"u", 21.0}, {"v", 301.0}}}}}};
  auto r = c.Post(api("/annotations"), finding.dump(), "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const json a = body_json(r);
  EXPECT_EQ(a["label"], "sessile polyp");
  EXPECT_EQ(a["point_lps"].size(), 3u);
  EXPECT_GT(a["size"]["mm"].get<double>(), 0.5);
  EXPECT_EQ(a["size"]["kind"], "straight_3d");
  const std::string aid = a["id"];
  json changed = finding;
  changed["label"] = "flat polyp";
  auto put = c.Put(api("/annotations/" + aid), changed.dump(), "application/json");
  ASSERT_TRUE(put);
  EXPECT_EQ(body_json(put)["label"], "flat polyp");
  expect_problem(c.Post(api("/annotations"), R"({"label": "no place"})", "application/json"), 400,
                 "u and v");
  expect_problem(c.Get(api("/annotations/0123456789abcdef")), 404, "no annotation");
  auto list = c.Get(api("/annotations"));
  EXPECT_EQ(body_json(list)["annotations"].size(), 1u);
}

// The report resource is the typed findings report of the stored annotations: a reader-declared
// mass is C4 whatever its size, the comment comes back, and bad fields are 400 problems.
TEST_F(Service, TheReportResourceCategorisesTheStoredFindings) {
  auto c = server_->client();
  const json mass = {
      {"u", 10.0},
      {"v", 200.0},
      {"label", "mass"},
      {"comment", "annular, shouldering"},
      {"mass", true},
      {"size", {{"from", {{"u", 9.0}, {"v", 199.0}}}, {"to", {{"u", 11.0}, {"v", 201.0}}}}}};
  auto posted = c.Post(api("/annotations"), mass.dump(), "application/json");
  ASSERT_TRUE(posted);
  ASSERT_EQ(posted->status, 201) << posted->body;
  const json a = body_json(posted);
  EXPECT_EQ(a["comment"], "annular, shouldering");
  EXPECT_EQ(a["mass"], true);
  const json report = body_json(c.Get(api("/report")));
  EXPECT_EQ(report["findings"].size(), body_json(c.Get(api("/annotations")))["annotations"].size());
  json ours;
  for (const json& f : report["findings"])
    if (f["id"] == a["id"]) ours = f;
  ASSERT_TRUE(ours.is_object()) << report.dump();
  EXPECT_EQ(ours["c_rads"]["category"], "C4");
  EXPECT_NEAR(ours["size_mm"].get<double>(), a["size"]["mm"].get<double>(), 1e-9);
  EXPECT_NEAR(ours["from_anal_verge_mm"].get<double>(), a["colon_mm"].get<double>(), 1e-9);
  EXPECT_EQ(ours["comment"], "annular, shouldering");
  // The finding's region of the colon, as the annotation names it, with its name in words.
  EXPECT_EQ(ours["anatomy"], a["anatomy"]);
  ASSERT_TRUE(ours["anatomy"].is_string()) << ours.dump();
  EXPECT_TRUE(ours["anatomy_name"].is_string()) << ours.dump();
  EXPECT_EQ(report["exam"]["category"], "C4");
  // The page marks the finding on its flattened key image: near the crop's centre, inside it.
  const json& mark = ours["key_images"]["flat_mark"];
  for (const char* axis : {"x", "y"}) {
    EXPECT_GT(mark[axis].get<double>(), 0.3) << mark.dump();
    EXPECT_LT(mark[axis].get<double>(), 0.7) << mark.dump();
  }
  EXPECT_EQ(report["text"][0], "colonflat findings: " + std::to_string(report["findings"].size()));
  EXPECT_EQ(c.Delete(api("/annotations/" + a["id"].get<std::string>()))->status, 204);
  json bad = mass;
  bad["mass"] = "yes";
  expect_problem(c.Post(api("/annotations"), bad.dump(), "application/json"), 400, "mass");
  bad = mass;
  bad["comment"] = 7;
  expect_problem(c.Post(api("/annotations"), bad.dump(), "application/json"), 400, "comment");
}

TEST_F(Service, RepeatedTilesComeFromTheCacheAndShowInTheMetrics) {
  auto c = server_->client();
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(c.Get(iiif("0,2048,256,256/128,/0/default.jpg")));
  auto m = c.Get("/metrics");
  ASSERT_TRUE(m);
  EXPECT_NE(m->body.find("colonflat_tile_cache_hits_total"), std::string::npos);
  EXPECT_NE(m->body.find("colonflat_http_request_seconds_bucket{route=\"iiif_tile\""),
            std::string::npos);
  const std::string sample = "\ncolonflat_tile_cache_hits_total ";
  const auto at = m->body.find(sample);
  ASSERT_NE(at, std::string::npos);
  EXPECT_GE(std::stod(m->body.substr(at + sample.size())), 2.0);
}

TEST_F(Service, SixtyFourKeepAliveClientsAllGetAnswersPromptly) {
  std::vector<std::thread> clients;
  std::atomic<int> ok{0};
  std::atomic<double> worst{0};
  for (int i = 0; i < 64; ++i)
    clients.emplace_back([&] {
      auto c = server_->client();
      c.set_keep_alive(true);
      for (int k = 0; k < 3; ++k) {
        const auto start = std::chrono::steady_clock::now();
        auto r = c.Get(api(""));
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        double w = worst.load();
        while (s > w && !worst.compare_exchange_weak(w, s)) {
        }
        if (r && r->status == 200) ++ok;
      }
    });
  for (auto& t : clients) t.join();
  EXPECT_EQ(ok.load(), 64 * 3);
  EXPECT_LT(worst.load(), 3.0);  // no 5 s keep-alive stalls
}

TEST_F(Service, ReadyStudiesAndAnnotationsServeAgainAfterARestart) {
  const json finding = {{"u", 30.0}, {"v", 500.0}, {"label", "kept"}};
  auto posted = server_->client().Post(api("/annotations"), finding.dump(), "application/json");
  ASSERT_TRUE(posted);
  ASSERT_EQ(posted->status, 201) << posted->body;
  const std::string aid = body_json(posted)["id"];
  delete server_;
  server_ = nullptr;
  start();
  auto r = server_->client().Get(iiif("0,0,256,256/128,/0/default.png"));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  auto kept = server_->client().Get(api("/annotations/" + aid));
  ASSERT_TRUE(kept);
  EXPECT_EQ(kept->status, 200);  // acknowledged, so kept
  EXPECT_EQ(body_json(kept)["label"], "kept");
}

double metric(const std::string& text, const std::string& name) {
  const size_t at = text.find("\n" + name + " ");
  return at == std::string::npos ? -1 : std::stod(text.substr(at + name.size() + 2));
}

// Flattened again, a study gets a new content version: info.json names it, its tiles' ETags
// change (a browser's old validator gets the new tile, not a 304), and the old version's URLs
// are gone, so no stale tile is served from either the service's cache or a browser's.
TEST_F(Service, AStudyFlattenedAgainChangesItsTilesValidators) {
  auto c = server_->client();
  const json request = {{"path", phantom_->filename().string() + "/ct.nii.gz"}};
  const std::string id =
      body_json(c.Post("/api/v1/studies", request.dump(), "application/json"))["id"];
  wait_ready(id);
  const std::string tile = "/0,0,256,256/128,/0/default.jpg";
  const auto base_of = [&] {
    const std::string b = body_json(c.Get("/iiif/3/" + id + "/info.json"))["id"];
    return b.substr(b.find("/iiif/3/"));
  };
  const std::string before = base_of();
  auto old_tile = c.Get("/iiif/3/" + id + tile);
  ASSERT_TRUE(old_tile);
  ASSERT_EQ(old_tile->status, 200);
  const std::string old_etag = old_tile->get_header_value("ETag");
  expect_problem(c.Post("/api/v1/studies/0123456789abcdef/reflatten", "", "application/json"), 404,
                 "no study");
  auto again = c.Post("/api/v1/studies/" + id + "/reflatten", "", "application/json");
  ASSERT_TRUE(again);
  ASSERT_EQ(again->status, 202) << again->body;
  const std::string status = body_json(again)["status"];
  EXPECT_TRUE(status == "queued" || status == "running") << status;
  expect_problem(c.Post("/api/v1/studies/" + id + "/reflatten", "", "application/json"), 409,
                 "only a ready");
  wait_ready(id);
  const std::string after = base_of();
  EXPECT_NE(after, before);
  auto new_tile = c.Get("/iiif/3/" + id + tile, {{"If-None-Match", old_etag}});
  ASSERT_TRUE(new_tile);
  EXPECT_EQ(new_tile->status, 200) << "the old validator must not match";
  EXPECT_NE(new_tile->get_header_value("ETag"), old_etag);
  expect_problem(c.Get(before + tile), 404, "is gone");
  EXPECT_EQ(c.Get(after + tile)->status, 200);
  EXPECT_EQ(c.Delete("/api/v1/studies/" + id)->status, 204);
}

TEST_F(Service, StudiesBeyondTheOpenLimitCloseAndReopenOnTheirNextRequest) {
  auto c = server_->client();
  const json request = {{"path", phantom_->filename().string() + "/ct.nii.gz"}};
  auto created = c.Post("/api/v1/studies", request.dump(), "application/json");
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 202) << created->body;
  const std::string other = body_json(created)["id"];
  wait_ready(other);
  ASSERT_EQ(c.Get(iiif("0,0,256,256/64,/0/default.jpg"))->status, 200);
  const double closed_before = metric(c.Get("/metrics")->body, "colonflat_studies_closed_total");
  auto theirs = c.Get("/iiif/3/" + other + "/0,256,256,256/64,/0/default.jpg");
  ASSERT_TRUE(theirs);
  EXPECT_EQ(theirs->status, 200) << theirs->body;
  auto ours = c.Get(iiif("0,512,256,256/64,/0/default.png"));  // not cached: reopens ours
  ASSERT_TRUE(ours);
  ASSERT_EQ(ours->status, 200) << ours->body;
  EXPECT_EQ(decode(ours->body).width, 64);
  const std::string after = c.Get("/metrics")->body;
  EXPECT_EQ(metric(after, "colonflat_open_studies"), 1);  // --max-open-studies 1
  EXPECT_EQ(metric(after, "colonflat_studies_closed_total"), closed_before + 2);
  // Eight requests at once for the study just closed: one load serves them all.
  const double opened_before = metric(after, "colonflat_studies_opened_total");
  std::atomic<int> served{0};
  std::vector<std::thread> readers;
  for (int k = 0; k < 8; ++k)
    readers.emplace_back([&, k] {
      auto r = server_->client().Get("/iiif/3/" + other + "/0," + std::to_string(768 + 256 * k) +
                                     ",256,256/32,/0/default.jpg");
      if (r && r->status == 200) ++served;
    });
  for (auto& t : readers) t.join();
  EXPECT_EQ(served.load(), 8);
  EXPECT_EQ(metric(c.Get("/metrics")->body, "colonflat_studies_opened_total"), opened_before + 1);
  EXPECT_EQ(c.Delete("/api/v1/studies/" + other)->status, 204);
}

TEST(ServiceConfigFile, TokensAndOptionsComeFromTheFileAndTheCommandLineWins) {
  testing::TempDir dir;
  const fs::path config = dir.path() / "colonflat.json";
  std::ofstream(config) << R"({"read-token": ["r-secret"], "write-token": "w-secret",
                               "port": 1, "access-log": false})";
  // ServerProcess puts its own --port on the command line: it must win over the file's 1.
  ServerProcess server({"--data", (dir.path() / "data").string(), "--config", config.string()});
  auto c = server.client();
  expect_problem(c.Get("/api/v1/studies"), 401, "bearer token");
  EXPECT_EQ(c.Get("/api/v1/studies", {{"Authorization", "Bearer r-secret"}})->status, 200);
  expect_problem(
      c.Post("/api/v1/studies", {{"Authorization", "Bearer r-secret"}}, "{}", "application/json"),
      403, "only read");
}

TEST(ServiceConfigFile, ABadConfigStopsTheStartNamingTheKey) {
  testing::TempDir dir;
  const fs::path config = dir.path() / "colonflat.json";
  for (const auto& [text, needle] :
       std::vector<std::pair<std::string, std::string>>{{R"({"prot": 8080})", "\"prot\" is not"},
                                                        {R"({"port": "x"})", "\"port\""},
                                                        {R"({"port": [1, 2]})", "one value"},
                                                        {R"([1])", "JSON object"},
                                                        {R"({"port":)", "not JSON"}}) {
    std::ofstream(config) << text;
    const auto run = testing::run_colonflat("serve --data '" + (dir.path() / "data").string() +
                                            "' --config '" + config.string() + "'");
    EXPECT_EQ(run.exit_code, 2) << text;
    EXPECT_NE(run.output.find(needle), std::string::npos) << text << ": " << run.output;
  }
}

TEST(ServiceAccess, TokensGuardEveryRouteButHealth) {
  testing::TempDir dir;
  ServerProcess server({"--data", (dir.path() / "data").string(), "--read-token", "r-secret",
                        "--write-token", "w-secret"});
  auto c = server.client();
  expect_problem(c.Get("/api/v1/studies"), 401, "bearer token");
  EXPECT_EQ(c.Get("/healthz")->status, 200);
  EXPECT_EQ(c.Get("/api/v1/studies", {{"Authorization", "Bearer r-secret"}})->status, 200);
  expect_problem(
      c.Post("/api/v1/studies", {{"Authorization", "Bearer r-secret"}}, "{}", "application/json"),
      403, "only read");
  auto w = c.Post("/api/v1/studies", {{"Authorization", "Bearer w-secret"}}, R"({"path": "x"})",
                  "application/json");
  ASSERT_TRUE(w);
  EXPECT_EQ(w->status, 403) << w->body;  // past the token check: no import root configured
  EXPECT_NE(w->body.find("import"), std::string::npos);
  expect_problem(c.Get("/api/v1/studies", {{"Authorization", "Bearer wrong"}}), 401, "");
}

}  // namespace
}  // namespace colonflat

namespace colonflat {
namespace {

TEST(ServiceRecovery, AJobKilledMidwayRunsAgainAfterTheRestart) {
  testing::TempDir dir;
  const fs::path phantom = testing::small_phantom_dir();
  const std::vector<std::string> args = {"--data",         (dir.path() / "data").string(),
                                         "--import-root",  phantom.parent_path().string(),
                                         "--backend",      "cpu",
                                         "--no-access-log"};
  auto server = std::make_unique<ServerProcess>(args);
  auto c = server->client();
  const json request = {{"path", phantom.filename().string() + "/ct.nii.gz"}};
  auto r = c.Post("/api/v1/studies", request.dump(), "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  const std::string id = json::parse(r->body)["id"];
  for (int i = 0; i < 400; ++i) {  // until the precompute is under way
    const json s = json::parse(c.Get("/api/v1/studies/" + id)->body);
    if (s["status"] == "running" && s["progress"].get<double>() > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  server->kill(SIGKILL);  // a crash, mid-job
  server = std::make_unique<ServerProcess>(args);
  auto again = server->client();
  json s;
  for (int i = 0; i < 600; ++i) {
    s = json::parse(again.Get("/api/v1/studies/" + id)->body);
    if (s["status"] == "ready" || s["status"] == "failed") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  EXPECT_EQ(s["status"], "ready") << s.dump();
  size_t entries = 0;  // input/ and study/: the killed run's staging directory is gone
  for ([[maybe_unused]] const auto& e :
       fs::directory_iterator(dir.path() / "data" / "studies" / id))
    ++entries;
  EXPECT_EQ(entries, 2u);
  auto tile = again.Get("/iiif/3/" + id + "/0,0,256,256/64,/0/default.jpg");
  ASSERT_TRUE(tile);
  EXPECT_EQ(tile->status, 200);
}

TEST(ServiceTls, ServesHttpsWithTheConfiguredCertificate) {
  testing::TempDir dir;
  const std::string cert = (dir.path() / "cert.pem").string(),
                    key = (dir.path() / "key.pem").string();
  const std::string make =
      "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost "
      "-keyout '" +
      key + "' -out '" + cert + "' > /dev/null 2>&1";
  if (std::system(make.c_str()) != 0) GTEST_SKIP() << "no openssl tool to make a certificate";
  ServerProcess server({"--data", (dir.path() / "data").string(), "--tls-cert", cert, "--tls-key",
                        key, "--no-access-log"},
                       true);
  auto r = server.client().Get("/api/v1/studies");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  httplib::Client plain("127.0.0.1", server.port());
  plain.set_read_timeout(2, 0);
  auto p = plain.Get("/api/v1/studies");
  EXPECT_TRUE(!p || p->status != 200);  // no plain HTTP on the TLS port
}

TEST(ServiceLimits, OversizedTruncatedAndUnroutedRequestsAreProblems) {
  testing::TempDir dir;
  ServerProcess server(
      {"--data", (dir.path() / "data").string(), "--max-upload-mb", "1", "--no-access-log"});
  auto c = server.client();
  httplib::MultipartFormDataItems big = {
      {"file", std::string(2 << 20, 'x'), "big.nii", "application/octet-stream"}};
  expect_problem(c.Post("/api/v1/studies", big), 413, "upload limit");
  const std::string ct = read_file_bytes(testing::small_phantom_dir() / "ct.nii.gz");
  httplib::MultipartFormDataItems cut = {
      {"file", ct.substr(0, 100000), "ct.nii.gz", "application/gzip"}};
  auto truncated = c.Post("/api/v1/studies", cut);
  ASSERT_TRUE(truncated);
  EXPECT_EQ(truncated->status, 400) << truncated->body;
  expect_problem(c.Get("/api/v1/nothing"), 404, "no route");
  EXPECT_EQ(json::parse(c.Get("/api/v1/studies")->body)["studies"].size(), 0u);
  EXPECT_TRUE(fs::is_empty(dir.path() / "data" / "studies"));
}

TEST(ServiceTls, ABadCertificateStopsTheStartWithAReason) {
  testing::TempDir dir;
  std::ofstream(dir.path() / "cert.pem") << "not a certificate";
  const testing::CommandResult r =
      testing::run_colonflat("serve --data '" + (dir.path() / "data").string() +
                             "' --port 0 --tls-cert '" + (dir.path() / "cert.pem").string() +
                             "' --tls-key '" + (dir.path() / "cert.pem").string() + "'");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("TLS"), std::string::npos) << r.output;
}

// Every option is checked at the start against its accepted values, on the command line and in
// the config file: a wrong case is no silent "auto", and the message lists what is accepted.
TEST(ServiceConfigFile, UnknownOptionValuesStopTheStartListingTheAcceptedOnes) {
  testing::TempDir dir;
  const std::string data = " --data '" + (dir.path() / "data").string() + "' --port 0";
  const fs::path config = dir.path() / "colonflat.json";
  std::ofstream(config) << R"({"backend": "GPU"})";
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--backend GPU", "{auto,gpu,cpu}"},
           {"--config '" + config.string() + "'", "{auto,gpu,cpu}"},
           {"--render-slots 0", "render-slots"}}) {
    const auto run = testing::run_colonflat("serve" + data + " " + args);
    EXPECT_NE(run.exit_code, 0) << args;
    EXPECT_NE(run.output.find(needle), std::string::npos) << args << ": " << run.output;
  }
}

}  // namespace
}  // namespace colonflat
