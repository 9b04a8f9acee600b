// study.json as a typed document: a precomputed study and a hand-made one survive a write and a
// read unchanged, a schema-1 file with only its format tag reads, and every file that is not a
// study this build can read is refused with the file, the field and the reason named.
#include "core/study/study_document.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <initializer_list>

#include "core/common/errors.hpp"
#include "tests/support/json_file.hpp"
#include "tests/support/study_cache.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

using testing::read_json;

fs::path write_text(const testing::TempDir& dir, const std::string& text) {
  const fs::path p = dir.path() / "study.json";
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// What read_study_document says about `path`: the message of its InvalidInputError.
std::string refusal(const fs::path& path) {
  try {
    (void)read_study_document(path);
  } catch (const InvalidInputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InvalidInputError: " << e.what();
    return {};
  }
  ADD_FAILURE() << path << " was accepted";
  return {};
}

void expect_mentions(const std::string& message, std::initializer_list<std::string> needles) {
  for (const auto& n : needles)
    EXPECT_NE(message.find(n), std::string::npos) << "'" << n << "' not in: " << message;
}

json segment_json(int id, bool flattened) {
  json s = {
      {"id", id},
      {"length_mm", 600.5},
      {"volume_mm3", 8.0e5},
      {"flattened", flattened},
      {"genus_before", 1},
      {"genus_after", 0},
      {"handles",
       {{{"loop_length_mm", 12.5}, {"center_lps", {1.0, -2.0, -100.0}}, {"fill_area_mm2", 20.0}}}},
      {"vertices", 1000},
      {"faces", 1996},
      {"annulus", flattened ? "annulus-" + std::to_string(id) + ".ply" : ""},
      {"flat", flattened ? "flat-" + std::to_string(id) + ".ply" : ""}};
  if (!flattened) return s;
  s["rectangle"] = {{"width", 110.25}, {"height", 600.5}};
  s["distortion"] = {{"qc_mean", 1.03},     {"qc_p95", 1.08},         {"qc_max", 56.4},
                     {"flipped_faces", 0},  {"degenerate_faces", 12}, {"area_log_mean", -0.36},
                     {"area_log_p5", -1.9}, {"area_log_p95", 0.88},   {"modulus", 0.18},
                     {"coverage", 1.0}};
  s["conformal"] = {{"negative_weights", 3457},
                    {"chords_split", 0},
                    {"chords_flipped", 0},
                    {"caps_flipped", 0},
                    {"sliver_faces_trimmed", 0},
                    {"boundary_edges_split", 4},
                    {"intrinsic_flips", 10562},
                    {"refined_faces", 1},
                    {"factor_nonzeros", 14946170.0},
                    {"factor_flops", 3110340000.0},
                    {"ordering", "AMD"},
                    {"conformal_energy", 0.00085},
                    {"flat_vertices", 1010},
                    {"flat_faces", 1996}};
  s["conformal_timings_s"] = {{"check", 0.3}, {"factorize", 1.8}};
  return s;
}

// A schema-1 study.json as colonflat wrote it before "schema_version" existed: the format tag
// only. Two flattened segments and one reported.
json old_study_json() {
  return {{"format", "colonflat-study/1"},
          {"frame", "DICOM patient coordinates (LPS), mm"},
          {"input",
           {{"format", "dicom"},
            {"volume",
             {{"dims", {256, 256, 230}},
              {"spacing_mm", {0.75, 0.75, 1.25}},
              {"origin_lps", {-178.5, -178.5, -379.0}},
              {"direction_columns", {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}}}}},
            {"modality", "CT"},
            {"study_description", "CT colonography"},
            {"series_description", "supine"},
            {"study_instance_uid", "1.2.3.4"},
            {"series_instance_uid", "1.2.3.4.5"},
            {"frame_of_reference_uid", "1.2.3.4.6"}}},
          {"colon_length_mm", 1201.0},
          {"segments", {segment_json(1, true), segment_json(2, true), segment_json(3, false)}},
          {"timings_s", {{"read", 0.15}, {"write", 0.59}}},
          {"warnings", {"segment 3 is 40 mm long, below the flattening threshold; reported only"}}};
}

TEST(StudyDocument, PrecomputedStudyReadsAndWritesBackEveryField) {
  const fs::path study = testing::small_study_dir() / "study.json";
  const StudyDocument doc = read_study_document(study);
  EXPECT_EQ(doc.schema_version, kStudySchemaVersion);
  ASSERT_NE(doc.ct_input(), nullptr);
  EXPECT_EQ(doc.ct_input()->format, VolumeFormat::kNifti);
  ASSERT_NE(doc.first_flattened(), nullptr);
  const StudySegmentRecord& first = *doc.first_flattened();
  EXPECT_EQ(first.flat_file, "flat-" + std::to_string(first.id) + ".ply");
  EXPECT_GT(first.map->width_mm, 10.0);
  EXPECT_NEAR(first.map->height_mm, first.length_mm, 1e-6);
  EXPECT_EQ(doc.genus_before(), 4);
  EXPECT_EQ(doc.handles().size(), 4u);
  EXPECT_TRUE(doc.timings_s.count("write"));

  // Everything precompute wrote comes back from the document (schema_version is the only key
  // it adds to files written before it existed).
  json on_disk = read_json(study), again = to_json(doc);
  on_disk.erase("schema_version");
  again.erase("schema_version");
  EXPECT_EQ(again, on_disk);

  testing::TempDir tmp;
  write_study_document(tmp / "study.json", doc);
  const json written = read_json(tmp / "study.json");
  EXPECT_EQ(written["format"], "colonflat-study/1");
  EXPECT_EQ(written["schema_version"], 1);
  EXPECT_EQ(to_json(read_study_document(tmp / "study.json")), to_json(doc));
}

TEST(StudyDocument, TwoSegmentStudyKeepsItsOrderAndSummaries) {
  const fs::path study = testing::small_study_dir(1, 4, true) / "study.json";
  const StudyDocument doc = read_study_document(study);
  int flattened = 0;
  for (const auto& s : doc.segments) flattened += s.flattened();
  EXPECT_EQ(flattened, 2);
  json on_disk = read_json(study), again = to_json(doc);
  on_disk.erase("schema_version");
  again.erase("schema_version");
  EXPECT_EQ(again, on_disk);
  EXPECT_EQ(again["rectangle_segment_id"], doc.segments.front().id);
}

TEST(StudyDocument, HandMadeDocumentRoundTrips) {
  StudyDocument doc;
  doc.input = StudyMeshInput{"colon.vtk", 5000, 9996};
  StudySegmentRecord s;
  s.id = 1;
  s.length_mm = 812.125;
  s.volume_mm3 = 0;
  s.genus_before = 3;
  s.genus_after = 0;
  s.handles = {{11.5, {1, 2, 3}, 18.75}};
  s.vertices = 5000;
  s.faces = 9996;
  s.annulus_file = "annulus-1.ply";
  s.flat_file = "flat-1.ply";
  s.map.emplace();
  s.map->width_mm = 95.5;
  s.map->height_mm = 812.125;
  s.map->distortion.qc_max = std::numeric_limits<double>::quiet_NaN();  // written as null
  s.map->distortion.flipped_faces = 2;
  s.map->conformal.intrinsic_flips = 4'000'000'000L;
  s.map->conformal.ordering = "nested dissection";
  s.map->flat_vertices = 5050;
  s.map->timings_s = {{"solve_phi", 0.25}};
  s.map->flythrough = coverage::FlythroughCoverage{120, 4000, 0.75, 0.96875};
  StudySegmentRecord reported;
  reported.id = 2;
  reported.length_mm = 40;
  doc.segments = {s, reported};
  doc.timings_s = {{"read", 0.5}, {"flatten", 3.25}};
  doc.warnings = {"a warning", "ünïcode"};

  testing::TempDir tmp;
  write_study_document(tmp / "study.json", doc);
  const StudyDocument back = read_study_document(tmp / "study.json");
  const auto* mesh = std::get_if<StudyMeshInput>(&back.input);
  ASSERT_NE(mesh, nullptr);
  EXPECT_EQ(mesh->file, "colon.vtk");
  EXPECT_EQ(mesh->faces, 9996u);
  EXPECT_EQ(back.study_instance_uid(), "");
  ASSERT_EQ(back.segments.size(), 2u);
  const StudySegmentRecord& b = back.segments[0];
  ASSERT_TRUE(b.flattened());
  EXPECT_EQ(b.map->width_mm, 95.5);
  EXPECT_TRUE(std::isnan(b.map->distortion.qc_max));
  EXPECT_EQ(b.map->distortion.flipped_faces, 2u);
  EXPECT_EQ(b.map->conformal.intrinsic_flips, 4'000'000'000L);
  EXPECT_EQ(b.map->conformal.ordering, "nested dissection");
  EXPECT_EQ(b.map->flat_vertices, 5050u);
  EXPECT_EQ(b.map->timings_s, s.map->timings_s);
  ASSERT_TRUE(b.map->flythrough);
  EXPECT_EQ(b.map->flythrough->wall_area_mm2, 4000);
  EXPECT_EQ(b.map->flythrough->two_way, 0.96875);
  EXPECT_EQ(to_json(back)["flythrough"]["antegrade"], 0.75);  // the one segment's, by area
  EXPECT_EQ(b.handles[0].center_lps, Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(back.segments[1].flattened());
  EXPECT_EQ(back.segments[1].flat_file, "");
  EXPECT_EQ(back.timings_s, doc.timings_s);
  EXPECT_EQ(back.warnings, doc.warnings);
  EXPECT_EQ(back.colon_length_mm(), 812.125);  // the reported segment is not in the length
  EXPECT_EQ(to_json(back).dump(), to_json(doc).dump());  // dumps: NaN is not equal to itself
}

TEST(StudyDocument, OldFileWithOnlyTheFormatTagReads) {
  testing::TempDir tmp;
  const StudyDocument doc = read_study_document(write_text(tmp, old_study_json().dump(2)));
  EXPECT_EQ(doc.schema_version, 1);
  ASSERT_NE(doc.ct_input(), nullptr);
  EXPECT_EQ(doc.ct_input()->format, VolumeFormat::kDicomSeries);
  EXPECT_EQ(doc.ct_input()->volume.dims, (std::array<int64_t, 3>{256, 256, 230}));
  EXPECT_EQ(doc.ct_input()->volume.spacing.z(), 1.25);
  EXPECT_EQ(doc.study_instance_uid(), "1.2.3.4");
  ASSERT_EQ(doc.segments.size(), 3u);
  EXPECT_EQ(doc.segments[1].map->width_mm, 110.25);
  EXPECT_EQ(doc.segments[1].map->conformal.negative_weights, 3457);
  EXPECT_FALSE(doc.segments[2].flattened());
  EXPECT_EQ(doc.segment(2).flat_file, "flat-2.ply");
  EXPECT_THROW((void)doc.segment(7), InvalidInputError);
  EXPECT_EQ(doc.colon_length_mm(), 1201.0);
  EXPECT_EQ(to_json(doc)["schema_version"], 1);
  EXPECT_EQ(to_json(doc)["rectangle_segment_id"], 1);
  EXPECT_FALSE(doc.segments[1].map->flythrough);  // made before the fly-through's coverage
  EXPECT_TRUE(to_json(doc)["flythrough"].is_null());
}

TEST(StudyDocument, AFlythroughFractionOutsideZeroToOneIsRefusedWithItsPlace) {
  json j = old_study_json();
  j["segments"][1]["flythrough"] = {
      {"field_of_view_deg", 120}, {"wall_area_mm2", 100}, {"antegrade", 1.5}, {"two_way", 1}};
  testing::TempDir tmp;
  expect_mentions(refusal(write_text(tmp, j.dump())),
                  {"segments[1].flythrough.antegrade", "[0, 1]"});
}

// PatientPosition came later to schema 1: a file without it reads as unknown (""), a known one
// is written and read back, and the posture each DICOM code names is what the API shows.
TEST(StudyDocument, PatientPositionIsOptionalAndNamed) {
  testing::TempDir tmp;
  StudyDocument doc = read_study_document(write_text(tmp, old_study_json().dump()));
  EXPECT_EQ(doc.ct_input()->patient_position, "");
  EXPECT_FALSE(to_json(doc)["input"].contains("patient_position"));
  std::get<StudyCtInput>(doc.input).patient_position = "HFP";
  write_study_document(tmp / "study.json", doc);
  EXPECT_EQ(read_study_document(tmp / "study.json").ct_input()->patient_position, "HFP");
  json mistyped = old_study_json();
  mistyped["input"]["patient_position"] = 3;
  expect_mentions(refusal(write_text(tmp, mistyped.dump())), {"input.patient_position", "string"});
  using Names = std::initializer_list<std::pair<const char*, const char*>>;
  for (const auto& [code, name] : Names{{"HFS", "supine"},
                                        {"FFS", "supine"},
                                        {"HFP", "prone"},
                                        {"FFP", "prone"},
                                        {"HFDL", "decubitus left"},
                                        {"FFDL", "decubitus left"},
                                        {"HFDR", "decubitus right"},
                                        {"FFDR", "decubitus right"},
                                        {"", ""},
                                        {"AFDR", ""}})
    EXPECT_EQ(patient_position_name(code), name) << code;
}

TEST(StudyDocument, UnknownKeysAreIgnored) {
  testing::TempDir tmp;
  json j = old_study_json();
  j["schema_version"] = 1;
  j["added_later"] = {{"anything", true}};
  j["segments"][0]["also_new"] = 3;
  EXPECT_EQ(read_study_document(write_text(tmp, j.dump())).segments.size(), 3u);
}

TEST(StudyDocument, MissingFileIsNotAStudy) {
  testing::TempDir tmp;
  const fs::path p = tmp / "study.json";
  expect_mentions(refusal(p), {p.string(), "no such file", "not a colonflat study"});
}

TEST(StudyDocument, NonJsonFileIsRefusedWithThePosition) {
  testing::TempDir tmp;
  const fs::path p = write_text(tmp, "{\"format\": \"colonflat-study/1\",\n  oops}");
  expect_mentions(refusal(p), {p.string(), "not JSON", "line 2, column"});
  expect_mentions(refusal(write_text(tmp, "")), {"not JSON"});
}

TEST(StudyDocument, ForeignJsonFileSaysWhatItFoundAndWhatIsExpected) {
  testing::TempDir tmp;
  const fs::path p = write_text(tmp, R"({"format": "colonflat-phantom-truth/1", "polyps": []})");
  expect_mentions(refusal(p),
                  {p.string(), "not a colonflat study record", "\"colonflat-phantom-truth/1\"",
                   "expected", "\"colonflat-study/1\""});
  expect_mentions(refusal(write_text(tmp, R"({"segments": []})")),
                  {"no \"format\" tag", "\"colonflat-study/1\""});
  expect_mentions(refusal(write_text(tmp, R"({"format": 1})")),
                  {"\"format\" is number 1", "\"colonflat-study/1\""});
  expect_mentions(refusal(write_text(tmp, R"([1, 2])")), {"the top level is array"});
  expect_mentions(refusal(write_text(tmp, R"({"format": "colonflat-study/one"})")),
                  {"\"colonflat-study/one\"", "expected"});
}

TEST(StudyDocument, NewerSchemaNamesBothVersions) {
  testing::TempDir tmp;
  json j = old_study_json();
  j["format"] = "colonflat-study/2";
  j["schema_version"] = 2;
  j.erase("segments");  // a newer schema's layout is not checked against this one
  const fs::path p = write_text(tmp, j.dump());
  expect_mentions(refusal(p), {p.string(), "written by a newer colonflat: schema 2",
                               "this build reads up to 1"});
  j = old_study_json();
  j["schema_version"] = 3;  // the tag still says 1: the field is the newer one
  expect_mentions(refusal(write_text(tmp, j.dump())), {"schema 3", "reads up to 1"});
  j["schema_version"] = 0;
  expect_mentions(refusal(write_text(tmp, j.dump())), {"schema_version", "from 1"});
}

TEST(StudyDocument, MissingOrMistypedFieldNamesItsPath) {
  testing::TempDir tmp;
  json j = old_study_json();
  j["segments"][1]["rectangle"].erase("width");
  const fs::path p = write_text(tmp, j.dump());
  expect_mentions(refusal(p), {p.string(), "segments[1].rectangle.width", "missing", "a number"});

  j = old_study_json();
  j["segments"][1]["rectangle"]["width"] = "110";
  expect_mentions(refusal(write_text(tmp, j.dump())),
                  {"segments[1].rectangle.width", "expected a number, found string \"110\""});

  j = old_study_json();
  j["segments"][0]["rectangle"]["height"] = -1.0;
  expect_mentions(refusal(write_text(tmp, j.dump())),
                  {"segments[0].rectangle.height", "finite and positive"});

  j = old_study_json();
  j["segments"][0]["distortion"]["flipped_faces"] = -2;
  expect_mentions(refusal(write_text(tmp, j.dump())),
                  {"segments[0].distortion.flipped_faces", "a count"});

  j = old_study_json();
  j["segments"][2]["handles"][0]["center_lps"] = {1.0, 2.0};
  expect_mentions(refusal(write_text(tmp, j.dump())),
                  {"segments[2].handles[0].center_lps", "a point [x, y, z]"});

  j = old_study_json();
  j["input"]["volume"]["direction_columns"][2][1] = "y";
  expect_mentions(refusal(write_text(tmp, j.dump())),
                  {"input.volume.direction_columns[2][1]", "expected a number"});

  j = old_study_json();
  j["input"]["format"] = "png";
  expect_mentions(refusal(write_text(tmp, j.dump())),
                  {"input.format", "\"png\"", "nifti, metaimage, dicom, mesh"});

  j = old_study_json();
  j.erase("input");
  expect_mentions(refusal(write_text(tmp, j.dump())), {"input: missing; expected an object"});

  j = old_study_json();
  j["segments"][0]["flat"] = "../../etc/flat-1.ply";
  expect_mentions(refusal(write_text(tmp, j.dump())),
                  {"segments[0].flat", "not a file name in the study directory"});

  j = old_study_json();
  j["segments"][1]["id"] = 1;
  expect_mentions(refusal(write_text(tmp, j.dump())), {"segments[1].id", "appears twice"});

  j = old_study_json();
  j["frame"] = "RAS";
  expect_mentions(refusal(write_text(tmp, j.dump())), {"frame", "\"RAS\"", "LPS"});
}

}  // namespace
}  // namespace colonflat
