// The command line as a user meets it: real process, real files, exit codes and messages.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/common/atomic_file.hpp"
#include "core/io/dicom.hpp"
#include "core/io/nifti.hpp"
#include "core/render/image_encoding.hpp"
#include "tests/support/phantom_cache.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/study_cache.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/volumes.hpp"

namespace colonflat {
namespace {
using testing::run_colonflat;
using testing::TempDir;
namespace fs = std::filesystem;

void expect_failure(const testing::CommandResult& r, int code, const std::string& needle) {
  EXPECT_EQ(r.exit_code, code) << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
}

TEST(Cli, NoSubcommandPrintsUsageAndFails) {
  const auto r = run_colonflat("");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("subcommand"), std::string::npos) << r.output;
}

TEST(Cli, PhantomWritesAllArtifacts) {
  TempDir dir;
  const auto r = run_colonflat("phantom --out '" + (dir / "p").string() +
                               "' --size small --seed 3 --strands 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"ct.nii.gz", "labels.nii.gz", "truth.json", "dicom"})
    EXPECT_TRUE(fs::exists(dir / "p" / f)) << f;
  EXPECT_NE(r.output.find("2 strands"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("phantom: anatomy"), std::string::npos)
      << "progress is shown: " << r.output;
  // Nothing temporary is left next to the outputs.
  for (const auto& e : fs::directory_iterator(dir / "p"))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

// The prone scan of the same patient: another series of the same study, its DICOM saying so.
TEST(Cli, PhantomWritesTheProneScanOfTheSamePatient) {
  TempDir dir;
  for (const char* position : {"supine", "prone"}) {
    const auto r = run_colonflat("phantom --out '" + (dir / position).string() + "' --position " +
                                 position);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(position), std::string::npos) << r.output;
  }
  const auto meta = [&](const char* position) {
    return read_dicom_series(dir / position / "dicom").metadata();
  };
  EXPECT_EQ(meta("supine").patient_position, "HFS");
  EXPECT_EQ(meta("prone").patient_position, "HFP");
  EXPECT_EQ(meta("supine").study_instance_uid, meta("prone").study_instance_uid);
  EXPECT_NE(meta("supine").series_instance_uid, meta("prone").series_instance_uid);
  std::ifstream truth(dir / "prone" / "truth.json");
  EXPECT_EQ(nlohmann::json::parse(truth)["position"], "prone");
  expect_failure(run_colonflat("phantom --out '" + (dir / "x").string() + "' --position left"), 2,
                 "position");
}

TEST(Cli, PhantomRejectsBadOptions) {
  TempDir dir;
  EXPECT_NE(run_colonflat("phantom --out '" + dir.path().string() + "' --size huge").exit_code, 0);
  EXPECT_NE(run_colonflat("phantom --out '" + dir.path().string() + "' --strands 99").exit_code, 0);
  EXPECT_NE(run_colonflat("phantom --size small").exit_code, 0);  // --out is required
}

// Every option of serve is checked before anything starts: a wrong value stops it, naming the
// option and what it accepts (a wrongly cased backend once silently meant "auto").
TEST(Cli, ServeRefusesBadOptionsSayingWhatEachAccepts) {
  TempDir dir;
  const std::string serve = "serve --data '" + (dir / "data").string() + "' ";
  const auto refused = [&](const std::string& options, const std::string& needle) {
    const auto r = run_colonflat(serve + options);
    EXPECT_NE(r.exit_code, 0) << options << ": " << r.output;
    EXPECT_NE(r.output.find(needle), std::string::npos) << options << ": " << r.output;
    EXPECT_EQ(r.output.find("listening"), std::string::npos) << options << ": " << r.output;
  };
  refused("--backend GPU", "{auto,gpu,cpu}");
  refused("--port 70000", "not in range 0 to 65535");
  refused("--workers 0", "not in range 1 to 64");
  refused("--render-slots 0", "not in range 1 to 256");
  refused("--tile-cache-mb 0", "--tile-cache-mb");
  refused("--max-open-studies 0", "not in range 1 to 1024");
  refused("--http-threads 2", "not in range 8 to 4096");
  refused("--software-cpu-tiles-from -1", "--software-cpu-tiles-from");
  const fs::path config = dir / "serve.json";
  std::ofstream(config) << R"({"render-queue": -5})";
  refused("--config '" + config.string() + "'", "\"render-queue\"");
  std::ofstream(config) << R"({"colour": "blue"})";
  refused("--config '" + config.string() + "'", "is not an option of colonflat serve");
}

TEST(Cli, InfoSummarisesNiftiAndDicomAlike) {
  const fs::path dir = testing::small_phantom_dir();
  const auto nifti = run_colonflat("info --json '" + (dir / "ct.nii.gz").string() + "'");
  const auto dicom = run_colonflat("info --json '" + (dir / "dicom").string() + "'");
  ASSERT_EQ(nifti.exit_code, 0) << nifti.output;
  ASSERT_EQ(dicom.exit_code, 0) << dicom.output;
  const auto a = nlohmann::json::parse(nifti.output), b = nlohmann::json::parse(dicom.output);
  EXPECT_EQ(a["dims"], b["dims"]);
  EXPECT_EQ(a["hu"], b["hu"]);
  for (const char* key : {"origin_lps", "far_corner_lps"})
    for (int n = 0; n < 3; ++n)
      EXPECT_NEAR(a[key][n].get<double>(), b[key][n].get<double>(), 1e-3) << key;
  EXPECT_EQ(a["format"], "nifti");
  EXPECT_EQ(b["format"], "dicom");
  // No patient identifiers in output that ends up in logs.
  EXPECT_EQ(dicom.output.find("PHANTOM-1"), std::string::npos);
  EXPECT_EQ(dicom.output.find("PHANTOM^COLON"), std::string::npos);
}

TEST(Cli, InfoOnBadInputsExitsNonZeroWithTheReason) {
  TempDir dir;
  expect_failure(run_colonflat("info '" + (dir / "missing.nii").string() + "'"), 2, "no such file");
  std::ofstream(dir / "garbage.nii") << std::string(400, 'x');
  expect_failure(run_colonflat("info '" + (dir / "garbage.nii").string() + "'"), 2,
                 "not a NIfTI-1 file");
  std::ofstream(dir / "notes.txt") << "hello";
  expect_failure(run_colonflat("info '" + (dir / "notes.txt").string() + "'"), 2,
                 "unknown volume format");
  write_nifti(testing::make_test_volume(40, 40, 40), dir / "v.nii.gz");
  const auto size = fs::file_size(dir / "v.nii.gz");
  fs::resize_file(dir / "v.nii.gz", size / 2);
  const auto truncated = run_colonflat("info '" + (dir / "v.nii.gz").string() + "'");
  EXPECT_EQ(truncated.exit_code, 2) << truncated.output;
  fs::create_directories(dir / "empty");
  expect_failure(run_colonflat("info '" + (dir / "empty").string() + "'"), 2, "no DICOM files");
}

TEST(Cli, FlattenWritesTheStudyWithItsMapAndSaysHowGoodItIs) {
  TempDir dir;
  const fs::path phantom = testing::small_phantom_dir();
  const auto r = run_colonflat("flatten '" + (phantom / "ct.nii.gz").string() + "' --out '" +
                               (dir / "study").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("rectangle"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0 flipped faces"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "study" / "flat-1.ply"));
}

TEST(Cli, FlattenMeshFlattensARealColonSurface) {
  TempDir dir;
  const fs::path mesh = fs::path(COLONFLAT_GCA_DATA) / "edin00020-hepatic-flexure-small-tube.vtk";
  const auto r = run_colonflat("flatten-mesh '" + mesh.string() + "' --out '" +
                               (dir / "study").string() + "' --cut 0,1,0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("0 flipped faces"), std::string::npos) << r.output;
  std::ifstream in(dir / "study" / "study.json");
  const auto study = nlohmann::json::parse(in);
  EXPECT_GT(study["rectangle"]["width"].get<double>(), 0);
  EXPECT_TRUE(fs::exists(dir / "study" / "flat-1.ply"));
}

TEST(Cli, FlattenMeshOnBadInputsExitsNonZeroWithTheReason) {
  TempDir dir;
  expect_failure(run_colonflat("flatten-mesh '" + (dir / "missing.vtk").string() + "' --out '" +
                               (dir / "s").string() + "'"),
                 3, "cannot open");
  std::ofstream(dir / "tetra.obj")
      << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n";
  const auto tetra = run_colonflat("flatten-mesh '" + (dir / "tetra.obj").string() + "' --out '" +
                                   (dir / "s").string() + "'");
  EXPECT_NE(tetra.exit_code, 0) << tetra.output;
  EXPECT_EQ(tetra.output.find("internal error"), std::string::npos) << tetra.output;
  std::ofstream(dir / "notes.txt") << "hello";
  expect_failure(run_colonflat("flatten-mesh '" + (dir / "notes.txt").string() + "' --out '" +
                               (dir / "s").string() + "'"),
                 2, "unsupported mesh format");
  EXPECT_FALSE(fs::exists(dir / "s"));
}

TEST(Cli, RenderWritesTheFlattenedImageAndRegionsOfIt) {
  TempDir dir;
  const fs::path study = testing::small_study_dir();
  const auto whole = run_colonflat("render '" + study.string() + "' --out '" +
                                   (dir / "flat.png").string() + "' --width 64 --backend cpu");
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  const auto bytes = read_file_bytes(dir / "flat.png");
  const render::RgbaImage image = render::decode_image(
      std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
  EXPECT_EQ(image.width, 64);
  EXPECT_GT(image.height, 64 * 5);  // the colon is ~10× longer than around
  const auto region =
      run_colonflat("render '" + study.string() + "' --out '" + (dir / "part.jpg").string() +
                    "' --region 0,100,50,150 --width 100 --mode translucent");
  ASSERT_EQ(region.exit_code, 0) << region.output;
  EXPECT_TRUE(fs::exists(dir / "part.jpg"));
}

// A collapsed colon is two segments: render writes both (the wall of the second is 80 % of the
// colon), each named after its segment; --segment picks one; a region needs a segment.
TEST(Cli, RenderWritesEverySegmentOfACollapsedColon) {
  TempDir dir;
  const fs::path study = testing::small_study_dir(1, 4, true);
  const auto both = run_colonflat("render '" + study.string() + "' --out '" +
                                  (dir / "flat.png").string() + "' --width 32 --backend cpu");
  ASSERT_EQ(both.exit_code, 0) << both.output;
  EXPECT_FALSE(fs::exists(dir / "flat.png"));
  for (const char* name : {"flat-segment-1.png", "flat-segment-2.png"}) {
    EXPECT_TRUE(fs::exists(dir / name)) << name << "\n" << both.output;
    EXPECT_NE(both.output.find((dir / name).string()), std::string::npos) << both.output;
  }
  const auto one = run_colonflat("render '" + study.string() + "' --segment 2 --out '" +
                                 (dir / "two.png").string() + "' --width 32 --backend cpu");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  EXPECT_TRUE(fs::exists(dir / "two.png"));
  expect_failure(run_colonflat("render '" + study.string() + "' --out '" +
                               (dir / "r.png").string() + "' --region 0,0,10,10"),
                 2, "give --segment");
}

TEST(Cli, RenderRefusesBadRequestsSayingWhy) {
  TempDir dir;
  const fs::path study = testing::small_study_dir();
  const std::string out = " --out '" + (dir / "x.png").string() + "'";
  expect_failure(run_colonflat("render '" + study.string() + "'" + out + " --region 0,0,9999,10"),
                 2, "outside the rectangle");
  expect_failure(run_colonflat("render '" + study.string() + "'" + out + " --mode sepia"), 2,
                 "sepia");
  expect_failure(run_colonflat("render '" + study.string() + "'" + out + " --width 0"), 2,
                 "output size");
  expect_failure(
      run_colonflat("render '" + study.string() + "' --out '" + (dir / "x.gif").string() + "'"), 2,
      "gif");
  expect_failure(run_colonflat("render '" + dir.path().string() + "'" + out), 2,
                 "not a colonflat study");
  EXPECT_FALSE(fs::exists(dir / "x.png"));
}

TEST(Cli, ViewsWritesTheLinkedViewsOfAPolypAndItsLink) {
  TempDir dir;
  const fs::path study = testing::small_study_dir();
  std::ifstream in(testing::small_phantom_dir() / "truth.json");
  const auto truth = nlohmann::json::parse(in);
  const auto& polyp = truth["polyps"][0];
  const auto c = polyp["center_lps"];
  const std::string lps = std::to_string(c[0].get<double>()) + "," +
                          std::to_string(c[1].get<double>()) + "," +
                          std::to_string(c[2].get<double>());
  const auto r = run_colonflat("views '" + study.string() + "' --lps " + lps + " --out '" +
                               (dir / "v").string() + "' --window lung --backend cpu");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"endoluminal.png", "axial.png", "coronal.png", "sagittal.png",
                        "overview.png", "point.json"})
    EXPECT_TRUE(fs::exists(dir / "v" / f)) << f;
  std::ifstream link_in(dir / "v" / "point.json");
  const auto link = nlohmann::json::parse(link_in);
  const Eigen::Vector3d at(link["position_lps"][0], link["position_lps"][1],
                           link["position_lps"][2]);
  const Eigen::Vector3d centre(c[0], c[1], c[2]);
  EXPECT_LT((at - centre).norm(), polyp["radius_mm"].get<double>() + 1.0);
  // And from the rectangle: the same point's (u, v) leads to the same views.
  const std::string uv = std::to_string(link["uv"][0].get<double>()) + "," +
                         std::to_string(link["uv"][1].get<double>());
  const auto again = run_colonflat("views '" + study.string() + "' --at " + uv + " --out '" +
                                   (dir / "w").string() + "' --backend cpu");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  expect_failure(
      run_colonflat("views '" + study.string() + "' --out '" + (dir / "x").string() + "'"), 2,
      "exactly one of");
  expect_failure(run_colonflat("views '" + study.string() + "' --at 1,1 --window sepia --out '" +
                               (dir / "x").string() + "'"),
                 2, "sepia");
}

}  // namespace
}  // namespace colonflat
