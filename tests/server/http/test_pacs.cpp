// The PACS round trip against a real Orthanc with its DICOMweb plugin: the small phantom's CT
// series is uploaded to Orthanc, ingested through our API (WADO-RS on the job worker), flattened,
// and exported back (STOW-RS) as Secondary Captures under the same study; the failures (PACS
// unreachable, unknown series, not CT, missing slices) end as failed studies with their reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "core/io/dicom.hpp"
#include "core/io/volume_io.hpp"
#include "core/study/findings_sr.hpp"
#include "tests/support/dciodvfy.hpp"
#include "tests/support/orthanc_process.hpp"
#include "tests/support/phantom_cache.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/sr_reader.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing::OrthancProcess;
using testing::ServerProcess;

constexpr const char* kSecondaryCapture = "1.2.840.10008.5.1.4.1.1.7";

class Pacs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!testing::orthanc_installed()) return;
    dir_ = new testing::TempDir();
    fs::create_directories(dir_->path() / "orthanc");
    orthanc_ = new OrthancProcess(dir_->path() / "orthanc");
    const fs::path dicom = testing::small_phantom_dir() / "dicom";
    const Volume ct = read_volume(dicom);
    study_ = new std::string(ct.metadata().study_instance_uid);
    series_ = new std::string(ct.metadata().series_instance_uid);
    uploaded_ = orthanc_->upload_directory(dicom);
    server_ = new ServerProcess(
        {"--data", (dir_->path() / "data").string(), "--backend", "cpu", "--no-access-log",
         "--dicomweb", "pacs=" + orthanc_->dicomweb_url(), "--dicomweb",
         "closed=http://127.0.0.1:" + std::to_string(testing::free_port()) + "/dicom-web"});
  }
  static void TearDownTestSuite() {
    delete server_;
    delete orthanc_;
    delete dir_;
    delete study_;
    delete series_;
  }
  void SetUp() override {
    if (!testing::orthanc_installed())
      GTEST_SKIP() << "Orthanc (/usr/sbin/Orthanc) is not installed";
  }

  static json create(const std::string& server, const std::string& study, const std::string& series,
                     int expected_status = 202) {
    const json request = {
        {"source", {{"dicomweb", {{"server", server}, {"study", study}, {"series", series}}}}}};
    auto r = server_->client().Post("/api/v1/studies", request.dump(), "application/json");
    EXPECT_TRUE(r);
    if (!r) return nullptr;
    EXPECT_EQ(r->status, expected_status) << r->body;
    return json::parse(r->body);
  }
  // Polls until the study is ready or failed; returns its record.
  static json wait_done(const std::string& id) {
    auto c = server_->client();
    json s;
    for (int i = 0; i < 1200; ++i) {
      auto r = c.Get("/api/v1/studies/" + id);
      if (!r) break;
      s = json::parse(r->body);
      if (s["status"] == "ready" || s["status"] == "failed") return s;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    ADD_FAILURE() << "study " << id << " did not finish: " << s.dump();
    return s;
  }
  // A small CT series of the phantom's study under a new series UID, written to `dir`.
  static void write_small_series(const fs::path& dir) {
    VolumeGeometry g;
    g.dims = {32, 32, 8};
    g.spacing = {1, 1, 2};
    Volume v(g, int16_t{-1000});
    v.metadata().study_instance_uid = *study_;
    v.metadata().series_instance_uid = new_dicom_uid();
    write_dicom_series(v, dir);
  }
  // The SeriesInstanceUID of the files in `dir`, as DCMTK's dcmdump prints it.
  static std::string series_uid_of(const fs::path& dir) {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string command = "dcmdump +P SeriesInstanceUID '" + e.path().string() + "'";
      FILE* pipe = ::popen(command.c_str(), "r");
      char line[512] = {};
      std::string out = std::fgets(line, sizeof line, pipe) ? line : "";
      ::pclose(pipe);
      const size_t a = out.find('['), b = out.find(']');
      if (a != std::string::npos && b != std::string::npos) return out.substr(a + 1, b - a - 1);
    }
    return {};
  }
  static void expect_failed_with(const json& created, const std::string& needle) {
    const json s = wait_done(created["id"]);
    EXPECT_EQ(s["status"], "failed") << s.dump();
    EXPECT_NE(s["error"].get<std::string>().find(needle), std::string::npos) << s.dump();
    auto health = server_->client().Get("/healthz");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 200);
  }

  // The file Orthanc stores as instance `iid`, downloaded.
  static fs::path orthanc_file(const std::string& iid) {
    auto file = orthanc_->client().Get("/instances/" + iid + "/file");
    EXPECT_TRUE(file && file->status == 200);
    const fs::path local = dir_->path() / (iid + ".dcm");
    std::ofstream(local, std::ios::binary) << (file ? file->body : std::string());
    return local;
  }
  // The SR as Orthanc stores it: valid, and its findings those annotated (count, order, where
  // along the colon, size, C-RADS category, comment) with their two key images each.
  static void expect_report_matches(const fs::path& file, const std::vector<json>& annotated,
                                    double coverage) {
    if (testing::dciodvfy_installed()) {
      std::string output;
      EXPECT_EQ(testing::dciodvfy_errors(file, &output), "") << output;
    }
    const testing::ReadSrItem sr = testing::read_structured_report(file);
    const auto findings = sr.all("121071", "DCM");
    ASSERT_EQ(findings.size(), annotated.size());
    std::vector<CRadsFinding> sizes;
    for (size_t k = 0; k < annotated.size(); ++k) {
      const json& a = annotated[k];
      const testing::ReadSrItem& f = *findings[k];
      SCOPED_TRACE("finding " + std::to_string(k + 1));
      const double from_verge = a.value("from_anal_verge_mm", a["colon_mm"].get<double>());
      ASSERT_TRUE(f.one("112233", "DCM"));
      EXPECT_NEAR(*f.one("112233", "DCM")->number, from_verge, 1e-6);
      const std::optional<double> size =
          a.contains("size") ? std::optional<double>(a["size"]["mm"].get<double>()) : std::nullopt;
      ASSERT_EQ(f.one("81827009", "SCT") != nullptr, size.has_value());
      if (size) {
        EXPECT_NEAR(*f.one("81827009", "SCT")->number, *size, 1e-6);
      }
      const auto category = c_rads_category({size, false});
      ASSERT_EQ(f.one("CRADS", "99COLONFLAT") != nullptr, category.has_value());
      if (category) {
        EXPECT_EQ(f.one("CRADS", "99COLONFLAT")->code, c_rads_code(*category).value);
      }
      const std::string comment = a.value("comment", "");
      EXPECT_EQ(f.one("121106", "DCM") ? f.one("121106", "DCM")->text : "", comment);
      EXPECT_NE(f.one("112039", "DCM")->text.find(a["id"].get<std::string>()), std::string::npos);
      EXPECT_EQ(f.all("121080", "DCM").size(), 2u);
      sizes.push_back({size, false});
    }
    ASSERT_TRUE(sr.one("112222", "DCM"));
    EXPECT_EQ(sr.one("112222", "DCM")->code,
              c_rads_code(c_rads_exam(sizes, coverage).category).value);
  }

  static testing::TempDir* dir_;
  static OrthancProcess* orthanc_;
  static ServerProcess* server_;
  static std::string *study_, *series_;
  static int uploaded_;
};
testing::TempDir* Pacs::dir_ = nullptr;
OrthancProcess* Pacs::orthanc_ = nullptr;
ServerProcess* Pacs::server_ = nullptr;
std::string* Pacs::study_ = nullptr;
std::string* Pacs::series_ = nullptr;
int Pacs::uploaded_ = 0;

TEST_F(Pacs, QueryListsThePhantomSeriesWithoutPatientFields) {
  EXPECT_EQ(uploaded_, 230);
  auto r = server_->client().Get("/api/v1/dicomweb/pacs/series?modality=CT");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json list = json::parse(r->body)["series"];
  bool found = false;
  for (const json& s : list) {
    EXPECT_FALSE(s.contains("patient_name") || s.contains("patient_id")) << s.dump();
    if (s["series_uid"] == *series_) {
      found = true;
      EXPECT_EQ(s["study_uid"], *study_);
      EXPECT_EQ(s["modality"], "CT");
      EXPECT_EQ(s["instances"], 230) << s.dump();
    }
  }
  EXPECT_TRUE(found) << r->body;
  auto unknown = server_->client().Get("/api/v1/dicomweb/nowhere/series");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 404);
  auto closed = server_->client().Get("/api/v1/dicomweb/closed/series");
  ASSERT_TRUE(closed);
  EXPECT_EQ(closed->status, 502) << closed->body;
  EXPECT_EQ(closed->get_header_value("Content-Type"), "application/problem+json");
}

TEST_F(Pacs, IngestFlattenAndExportSecondaryCapturesIntoTheSameStudy) {
  const json created = create("pacs", *study_, *series_);
  EXPECT_TRUE(created["status"] == "queued" || created["status"] == "running") << created.dump();
  const std::string id = created["id"];
  const json done = wait_done(id);
  ASSERT_EQ(done["status"], "ready") << done.dump();
  auto c = server_->client();
  const json finding = {{"u", done["rectangle"]["width"].get<double>() / 2},
                        {"v", 300.0},
                        {"label", "sessile polyp"},
                        {"author", "test"}};
  auto a = c.Post("/api/v1/studies/" + id + "/annotations", finding.dump(), "application/json");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->status, 201) << a->body;
  // A second finding, measured between two wall points and commented: the SR must carry both.
  const double u = done["rectangle"]["width"].get<double>() / 3;
  const json measured = {
      {"u", u},
      {"v", 150.0},
      {"label", "polyp"},
      {"author", "test"},
      {"comment", "pedunculated"},
      {"size", {{"from", {{"u", u - 3}, {"v", 147.0}}}, {"to", {{"u", u + 3}, {"v", 153.0}}}}}};
  auto b = c.Post("/api/v1/studies/" + id + "/annotations", measured.dump(), "application/json");
  ASSERT_TRUE(b);
  ASSERT_EQ(b->status, 201) << b->body;
  const std::vector<json> annotated = {json::parse(a->body), json::parse(b->body)};

  // The report resource: the typed report the printable page, the SC page and the SR come from.
  auto got = c.Get("/api/v1/studies/" + id + "/report");
  ASSERT_TRUE(got && got->status == 200) << (got ? got->body : "");
  const json report = json::parse(got->body);
  ASSERT_EQ(report["findings"].size(), 2u) << report.dump();
  EXPECT_TRUE(report["findings"][0]["size_mm"].is_null());
  EXPECT_TRUE(report["findings"][0]["c_rads"].is_null());  // unmeasured: not categorised
  EXPECT_NEAR(report["findings"][1]["size_mm"].get<double>(),
              annotated[1]["size"]["mm"].get<double>(), 1e-9);
  EXPECT_EQ(report["findings"][1]["comment"], "pedunculated");
  EXPECT_EQ(report["exam"]["unmeasured_findings"], 1);
  for (const char* view : {"flat", "endoluminal"}) {
    auto image = c.Get(report["findings"][1]["key_images"][view].get<std::string>());
    ASSERT_TRUE(image);
    EXPECT_EQ(image->status, 200) << view << ": " << image->body;
    EXPECT_EQ(image->get_header_value("Content-Type"), "image/png") << view;
  }
  EXPECT_EQ(c.Get("/api/v1/studies/0123456789abcdef/report")->status, 404);

  // An export is a job: 202 at once, its events show the stages, its record the result.
  auto r = c.Post("/api/v1/studies/" + id + "/exports", "", "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  const std::string url = r->get_header_value("Location");
  EXPECT_EQ(url, json::parse(r->body)["url"]);
  std::string events;
  ASSERT_TRUE(c.Get(url + "/events", [&](const char* data, size_t n) {
    events.append(data, n);
    return true;
  }));
  EXPECT_NE(events.find("\"stage\":\"render\""), std::string::npos) << events;
  EXPECT_NE(events.find("\"stage\":\"send\""), std::string::npos) << events;
  EXPECT_NE(events.find("event: done"), std::string::npos) << events;
  const json record = json::parse(c.Get(url)->body);
  ASSERT_EQ(record["status"], "done") << record.dump();
  EXPECT_EQ(record["progress"], 1.0);
  const json exported = record["result"];
  EXPECT_EQ(exported["study_uid"], *study_);
  // The flattened parts, the findings page, the key images (two per finding) and the SR.
  ASSERT_EQ(exported["series"].size(), 4u) << record.dump();
  std::vector<std::string> kinds, series_uids;
  for (const json& series : exported["series"]) {
    kinds.push_back(series["kind"]);
    series_uids.push_back(series["series_uid"]);
  }
  EXPECT_EQ(kinds, (std::vector<std::string>{"flat", "report", "key_image", "sr"}));
  ASSERT_GE(exported["stored"].size(), 2u + 4u + 1u) << record.dump();
  EXPECT_TRUE(exported["failed"].empty()) << record.dump();
  const json listed = json::parse(c.Get("/api/v1/studies/" + id + "/exports")->body);
  ASSERT_EQ(listed["exports"].size(), 1u);
  EXPECT_EQ(listed["exports"][0]["id"], record["id"]);

  // A PACS that does not answer fails the export job, which says so as a 502 problem; an
  // unknown one is refused before any job.
  auto closed =
      c.Post("/api/v1/studies/" + id + "/exports", R"({"server": "closed"})", "application/json");
  ASSERT_TRUE(closed);
  ASSERT_EQ(closed->status, 202) << closed->body;
  const std::string closed_url = closed->get_header_value("Location");
  json failed;
  for (int i = 0; i < 600; ++i) {
    failed = json::parse(c.Get(closed_url)->body);
    if (failed["status"] == "done" || failed["status"] == "failed") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(failed["status"], "failed") << failed.dump();
  EXPECT_EQ(failed["error"]["status"], 502) << failed.dump();
  EXPECT_TRUE(failed["error"]["pacs_status"].is_null()) << failed.dump();
  auto unknown =
      c.Post("/api/v1/studies/" + id + "/exports", R"({"server": "nowhere"})", "application/json");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 404) << unknown->body;
  EXPECT_EQ(unknown->get_header_value("Content-Type"), "application/problem+json");
  EXPECT_EQ(c.Get("/api/v1/studies/" + id + "/exports/0123456789abcdef")->status, 404);

  // In Orthanc: the new series sit under the source study, with the SC SOP class.
  const json lookup = orthanc_->get_json("/studies?expand");
  std::string orthanc_study;
  for (const json& s : lookup)
    if (s["MainDicomTags"]["StudyInstanceUID"] == *study_) orthanc_study = s["ID"];
  ASSERT_FALSE(orthanc_study.empty());
  int checked = 0;
  std::vector<fs::path> reports;
  for (const json& series : orthanc_->get_json("/studies/" + orthanc_study + "/series")) {
    const std::string uid = series["MainDicomTags"]["SeriesInstanceUID"];
    const std::string modality = series["MainDicomTags"].value("Modality", "");
    if (modality == "SR") {
      EXPECT_EQ(uid, series_uids[3]);
      for (const json& instance : series["Instances"])
        reports.push_back(orthanc_file(instance.get<std::string>()));
      continue;
    }
    if (uid == *series_ || modality != "OT") continue;
    EXPECT_NE(std::find(series_uids.begin(), series_uids.end(), uid), series_uids.end()) << uid;
    for (const json& instance : series["Instances"]) {
      const std::string iid = instance;
      const json tags = orthanc_->get_json("/instances/" + iid + "/simplified-tags");
      EXPECT_EQ(tags["SOPClassUID"], kSecondaryCapture);
      EXPECT_EQ(tags["StudyInstanceUID"], *study_);
      EXPECT_EQ(tags["ImageType"], "DERIVED\\SECONDARY");
      const fs::path local = orthanc_file(iid);
      if (testing::dciodvfy_installed()) {
        std::string output;
        EXPECT_EQ(testing::dciodvfy_errors(local, &output), "") << output;
      }
      ++checked;
    }
  }
  EXPECT_EQ(size_t(checked) + reports.size(), exported["stored"].size());
  ASSERT_EQ(reports.size(), 1u);
  expect_report_matches(reports.front(), annotated, report["coverage"].get<double>());

  // Our own Secondary Captures are not a CT series: ingesting one fails and says why.
  expect_failed_with(create("pacs", *study_, exported["series"][1]["series_uid"]), "no CT series");
}

TEST_F(Pacs, BadSourcesAreRefusedBeforeAnyJob) {
  create("nowhere", *study_, *series_, 400);
  create("pacs", "1.2.x", *series_, 400);
  create("pacs", *study_, "01.2", 400);
  auto r = server_->client().Post("/api/v1/studies", R"({"source": {"dicomweb": "pacs"}})",
                                  "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400);
}

// The exam of a PACS study: its supine and prone CT series imported by one request, each
// flattened, the pair registered; the same request again queues nothing twice.
TEST_F(Pacs, AnExamImportsEveryCtSeriesOfTheStudyAndRegistersThem) {
  const fs::path prone =
      testing::small_phantom_dir(1, 4, false, phantom::PatientPosition::kProne) / "dicom";
  ASSERT_EQ(read_volume(prone).metadata().study_instance_uid, *study_);
  ASSERT_GT(orthanc_->upload_directory(prone), 0);
  auto c = server_->client();
  const std::string request =
      json{{"source", {{"dicomweb", {{"server", "pacs"}, {"study", *study_}}}}}}.dump();
  auto r = c.Post("/api/v1/exams", request, "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  const json exam = json::parse(r->body);
  EXPECT_EQ(r->get_header_value("Location"), exam["url"]);
  ASSERT_EQ(exam["studies"].size(), 2u) << exam.dump();
  EXPECT_EQ(exam["studies"][0]["series_instance_uid"], *series_);  // series number 1 first
  auto again = c.Post("/api/v1/exams", request, "application/json");
  ASSERT_TRUE(again && again->status == 202);
  std::set<std::string> ids, same;
  for (const json& s : exam["studies"]) ids.insert(s["id"].get<std::string>());
  const json repeated = json::parse(again->body);
  for (const json& s : repeated["studies"]) same.insert(s["id"].get<std::string>());
  EXPECT_EQ(same, ids);
  for (const std::string& id : ids) ASSERT_EQ(wait_done(id)["status"], "ready") << id;

  json got = json::object();
  for (int i = 0; i < 600 && got.value("status", "") != "ready"; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    auto e = c.Get(exam["url"].get<std::string>());
    ASSERT_TRUE(e);
    if (e->status == 200) got = json::parse(e->body);
  }
  ASSERT_EQ(got.value("status", ""), "ready") << got.dump();
  std::set<std::string> positions;
  for (const json& s : got["series"]) positions.insert(s["position_name"].get<std::string>());
  EXPECT_EQ(positions, (std::set<std::string>{"supine", "prone"}));
  ASSERT_EQ(got["registrations"].size(), 1u);
  EXPECT_EQ(got["registrations"][0]["status"], "done") << got.dump();
}

TEST_F(Pacs, AnExamOfNoCtSeriesOrABadSourceIsAProblem) {
  auto c = server_->client();
  const auto studies = [&] {
    auto list = c.Get("/api/v1/studies");
    return list ? json::parse(list->body)["studies"].size() : size_t(0);
  };
  const size_t before = studies();
  const auto post = [&](const json& body) {
    auto r = c.Post("/api/v1/exams", body.dump(), "application/json");
    EXPECT_TRUE(r);
    EXPECT_EQ(r ? r->get_header_value("Content-Type") : "", "application/problem+json");
    return r ? r->status : 0;
  };
  const auto source = [](const json& dicomweb) {
    return json{{"source", {{"dicomweb", dicomweb}}}};
  };
  EXPECT_EQ(post(source({{"server", "pacs"}, {"study", new_dicom_uid()}})), 404);
  EXPECT_EQ(post(source({{"server", "nowhere"}, {"study", *study_}})), 400);
  EXPECT_EQ(post(source({{"server", "pacs"}, {"study", "1.2.x"}})), 400);
  EXPECT_EQ(post(source({{"server", "pacs"}})), 400);
  EXPECT_EQ(post(json{{"path", "x"}}), 400);
  EXPECT_EQ(post(source({{"server", "closed"}, {"study", *study_}})), 502);
  EXPECT_EQ(studies(), before);  // nothing was queued
}

TEST_F(Pacs, AnUnreachablePacsFailsTheStudy) {
  expect_failed_with(create("closed", *study_, *series_), "unreachable");
}

TEST_F(Pacs, AnUnknownSeriesFailsTheStudy) {
  expect_failed_with(create("pacs", *study_, "1.2.826.0.1.3680043.10.999.1"), "has no series");
}

TEST_F(Pacs, ANonCtSeriesFailsTheStudy) {
  const fs::path mr = dir_->path() / "mr";
  write_small_series(mr);
  ASSERT_EQ(std::system(("dcmodify -nb -m Modality=MR '" + mr.string() + "'/*.dcm").c_str()), 0);
  ASSERT_EQ(orthanc_->upload_directory(mr), 8);
  expect_failed_with(create("pacs", *study_, series_uid_of(mr)), "no CT series");
}

TEST_F(Pacs, ASeriesWithAMissingSliceFailsTheStudy) {
  const fs::path gap = dir_->path() / "gap";
  write_small_series(gap);
  fs::remove(gap / "IM00004.dcm");
  ASSERT_EQ(orthanc_->upload_directory(gap), 7);
  expect_failed_with(create("pacs", *study_, series_uid_of(gap)), "missing slice");
}

TEST_F(Pacs, EndpointsComeFromTheConfigFileAndBadOnesStopTheStartWithoutThePassword) {
  const fs::path config = dir_->path() / "serve.json";
  std::ofstream(config) << json{
      {"data", (dir_->path() / "data-config").string()},
      {"dicomweb", {"cfg=" + orthanc_->dicomweb_url()}},
      {"access-log", false}}.dump();
  {
    ServerProcess configured({"--config", config.string(), "--backend", "cpu"});
    auto r = configured.client().Get("/api/v1/dicomweb/cfg/series?modality=CT");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << r->body;
    EXPECT_FALSE(json::parse(r->body)["series"].empty()) << r->body;
  }
  const auto bad = testing::run_colonflat("serve --data '" + (dir_->path() / "data-bad").string() +
                                          "' --port 0 --dicomweb-auth nowhere=user:hunter2");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--dicomweb-auth"), std::string::npos) << bad.output;
  EXPECT_EQ(bad.output.find("hunter2"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace colonflat
