// The DICOM export of a precomputed phantom study (core/study/study_export.hpp): its parts show
// what the flattened image shows, the overlap band across the cut included.
#include "core/study/study_export.hpp"

#include <gtest/gtest.h>

// DCMTK wants its configuration header before any of its other headers.
#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dctk.h>

#include <algorithm>
#include <map>
#include <memory>

#include "core/io/dicom.hpp"
#include "core/render/flat_band.hpp"
#include "tests/support/dciodvfy.hpp"
#include "tests/support/sr_reader.hpp"
#include "tests/support/study_cache.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {

std::pair<int, int> columns_rows(const std::filesystem::path& file) {
  DcmFileFormat f;
  EXPECT_TRUE(f.loadFile(file.c_str()).good()) << file;
  Uint16 columns = 0, rows = 0;
  EXPECT_TRUE(f.getDataset()->findAndGetUint16(DCM_Columns, columns).good());
  EXPECT_TRUE(f.getDataset()->findAndGetUint16(DCM_Rows, rows).good());
  return {columns, rows};
}

// A Secondary Capture's pixels: RGB, interleaved, row by row.
std::vector<uint8_t> rgb_pixels(const std::filesystem::path& file) {
  DcmFileFormat f;
  EXPECT_TRUE(f.loadFile(file.c_str()).good()) << file;
  const Uint8* data = nullptr;
  unsigned long count = 0;
  EXPECT_TRUE(f.getDataset()->findAndGetUint8Array(DCM_PixelData, data, &count).good());
  return data ? std::vector<uint8_t>(data, data + count) : std::vector<uint8_t>{};
}

// A renderer of one segment on the CPU reference ray caster: the same image on every machine.
std::unique_ptr<render::Renderer> cpu_renderer(const StudySegmentView& segment) {
  render::RendererOptions cpu;
  cpu.backend = render::Backend::kCpu;
  auto renderer = std::make_unique<render::Renderer>(cpu);
  renderer->set_scene(segment.scene);
  return renderer;
}

TEST(StudyExport, PartsSpanTheRectangleAndItsOverlapBand) {
  const StudyView view = open_study(testing::small_study_dir());
  const render::FlatMesh& mesh = view.segments.front().scene->mesh;
  const auto renderer = cpu_renderer(view.segments.front());
  StudyExportOptions options;
  options.px_per_mm = 0.5;  // small, so the CPU reference renders it in a moment
  options.part_px = 256;
  SourceStudyAttributes source;
  source.study_instance_uid = new_dicom_uid();
  const testing::TempDir dir;
  const auto files = write_study_export(
      view, [&](int, const render::FlatRequest& r) { return renderer->render_flat(r); },
      [&](int, const render::EndoluminalRequest& r) {
        return renderer->render_endoluminal(r).image;
      },
      findings_report({}, view.layout, view.anatomy), source, dir.path(), options);
  ASSERT_GE(files.size(), 2u);
  const double band = render::flat_band_mm(mesh.width_mm);
  const int expected = int(std::lround((mesh.width_mm + 2 * band) * options.px_per_mm));
  for (const auto& f : files) {
    if (f.kind != "flat") continue;
    EXPECT_EQ(columns_rows(f.file).first, expected) << f.file;
  }
  EXPECT_EQ(columns_rows(files.front().file).second, 256);
}

// A collapsed colon exports every segment in order, each part saying which segment it shows and
// where along the colon; each segment is drawn with its own scene.
TEST(StudyExport, EverySegmentIsExportedInOrder) {
  const StudyView view = open_study(testing::small_study_dir(1, 4, true));
  ASSERT_EQ(view.segments.size(), 2u);
  std::map<int, std::unique_ptr<render::Renderer>> renderers;
  for (const StudySegmentView& s : view.segments) {
    renderers[s.id] = cpu_renderer(s);
  }
  StudyExportOptions options;
  options.px_per_mm = 0.25;
  options.part_px = 128;
  SourceStudyAttributes source;
  source.study_instance_uid = new_dicom_uid();
  const testing::TempDir dir;
  std::vector<int> drawn;
  const auto files = write_study_export(
      view,
      [&](int id, const render::FlatRequest& r) {
        drawn.push_back(id);
        return renderers.at(id)->render_flat(r);
      },
      [&](int id, const render::EndoluminalRequest& r) {
        return renderers.at(id)->render_endoluminal(r).image;
      },
      findings_report({}, view.layout, view.anatomy), source, dir.path(), options);
  ASSERT_EQ(files.size(), drawn.size() + 2);  // the parts, the findings page, the SR
  EXPECT_TRUE(std::is_sorted(drawn.begin(), drawn.end())) << "segment 1's parts, then 2's";
  EXPECT_EQ(drawn.front(), 1);
  EXPECT_EQ(drawn.back(), 2);
  // The rows of each segment's parts add up to its rectangle's height at the export's scale.
  for (const StudySegmentView& s : view.segments) {
    int rows = 0;
    for (size_t k = 0; k < drawn.size(); ++k)
      if (drawn[k] == s.id) rows += columns_rows(files[k].file).second;
    EXPECT_EQ(rows, int(std::llround(s.scene->mesh.height_mm * options.px_per_mm))) << s.id;
  }
  DcmFileFormat last;
  ASSERT_TRUE(last.loadFile(files[drawn.size() - 1].file.c_str()).good());
  OFString comments;
  ASSERT_TRUE(last.getDataset()->findAndGetOFString(DCM_ImageComments, comments).good());
  EXPECT_NE(std::string(comments.c_str()).find("segment 2"), std::string::npos) << comments;
}

// An annotation as the API stores it, at (u, v) of the study's first segment.
nlohmann::json annotation_at(const StudyView& view, double u, double v, const std::string& id) {
  const StudySegmentView& segment = view.segments.front();
  const auto p = segment.locator->at_uv(u, v);
  EXPECT_TRUE(p) << u << ", " << v;
  return {{"id", id},
          {"segment", segment.id},
          {"u", p->uv.x()},
          {"v", p->uv.y()},
          {"point_lps", {p->position_lps.x(), p->position_lps.y(), p->position_lps.z()}},
          {"colon_mm", view.layout.span(segment.id).start_mm + p->camera_s_mm},
          {"label", "polyp " + id},
          {"author", "test"}};
}

// Findings export their key images (the flattened crop and the endoluminal view, drawn with the
// study's own renderer) and an SR that references exactly those instances; all pass dciodvfy.
TEST(StudyExport, FindingsGetKeyImagesAndAnSrThatReferencesThem) {
  const StudyView view = open_study(testing::small_study_dir());
  const render::FlatMesh& mesh = view.segments.front().scene->mesh;
  const auto renderer = cpu_renderer(view.segments.front());
  nlohmann::json sized = annotation_at(view, mesh.width_mm / 2, mesh.height_mm / 3, "a1");
  sized["size"] = {{"mm", 11.0}};
  const nlohmann::json plain = annotation_at(view, mesh.width_mm / 4, 2 * mesh.height_mm / 3, "a2");
  const FindingsReport report = findings_report({sized, plain}, view.layout, view.anatomy);
  StudyExportOptions options;
  options.px_per_mm = 0.25;
  options.part_px = 256;
  options.key_images.crop_px_per_mm = 2;
  options.key_images.endoluminal_px = 64;
  SourceStudyAttributes source;
  source.study_instance_uid = new_dicom_uid();
  const testing::TempDir dir;
  std::vector<render::FlatRequest> crops;
  const auto files = write_study_export(
      view,
      [&](int, const render::FlatRequest& r) {
        crops.push_back(r);
        return renderer->render_flat(r);
      },
      [&](int, const render::EndoluminalRequest& r) {
        return renderer->render_endoluminal(r).image;
      },
      report, source, dir.path(), options);
  std::vector<StudyExportFile> keys;
  for (const auto& f : files)
    if (f.kind == "key_image") keys.push_back(f);
  ASSERT_EQ(keys.size(), 4u);  // two per finding
  EXPECT_EQ(keys[0].series_instance_uid, keys[3].series_instance_uid);
  // The flat crop is centred on the finding (the last two flat draws are the two crops).
  const render::FlatRequest& crop = crops[crops.size() - 2];
  EXPECT_NEAR(0.5 * (crop.u0 + crop.u1), report.findings[0].u_mm, 1e-9);
  EXPECT_EQ(columns_rows(keys[1].file), std::make_pair(64, 64));
  // The flattened key image marks the finding, like the endoluminal one: yellow around its place.
  const Eigen::Vector2d mark = key_image_flat_mark(crop, report.findings[0]);
  const auto [cols, rows] = columns_rows(keys[0].file);
  const std::vector<uint8_t> rgb = rgb_pixels(keys[0].file);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int yellow = 0;
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) {
      const uint8_t* p = rgb.data() + 3 * (size_t(y) * cols + x);
      if (p[0] == 255 && p[1] == 220 && p[2] == 0)
        sum += Eigen::Vector2d(x + 0.5, y + 0.5), ++yellow;
    }
  ASSERT_GT(yellow, 30);
  EXPECT_LT((sum / yellow - mark).norm(), 1.5) << "the mark is centred on the finding";
  ASSERT_EQ(files.back().kind, "sr");
  const testing::ReadSrItem sr = testing::read_structured_report(files.back().file);
  const auto findings = sr.all("121071", "DCM");
  ASSERT_EQ(findings.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const auto images = findings[k]->all("121080", "DCM");
    ASSERT_EQ(images.size(), 2u);
    EXPECT_EQ(images[0]->image_sop_instance_uid, keys[2 * k].sop_instance_uid);
    EXPECT_EQ(images[1]->image_sop_instance_uid, keys[2 * k + 1].sop_instance_uid);
  }
  EXPECT_EQ(sr.one("112222", "DCM")->code, "112243");  // an 11 mm polyp: C3
  if (testing::dciodvfy_installed())
    for (const auto& f : files) {
      if (f.kind == "flat") continue;
      std::string output;
      EXPECT_EQ(testing::dciodvfy_errors(f.file, &output), "") << f.file << "\n" << output;
    }
}

}  // namespace
}  // namespace colonflat
