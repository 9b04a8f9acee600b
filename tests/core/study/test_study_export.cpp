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

TEST(StudyExport, PartsSpanTheRectangleAndItsOverlapBand) {
  const StudyView view = open_study(testing::small_study_dir());
  const render::FlatMesh& mesh = view.segments.front().scene->mesh;
  render::RendererOptions cpu;
  cpu.backend = render::Backend::kCpu;
  render::Renderer renderer(cpu);
  renderer.set_scene(view.segments.front().scene);
  StudyExportOptions options;
  options.px_per_mm = 0.5;  // small, so the CPU reference renders it in a moment
  options.part_px = 256;
  SourceStudyAttributes source;
  source.study_instance_uid = new_dicom_uid();
  const testing::TempDir dir;
  const auto files = write_study_export(
      view, [&](int, const render::FlatRequest& r) { return renderer.render_flat(r); },
      {"colonflat findings: 0"}, source, dir.path(), options);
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
  render::RendererOptions cpu;
  cpu.backend = render::Backend::kCpu;
  for (const StudySegmentView& s : view.segments) {
    renderers[s.id] = std::make_unique<render::Renderer>(cpu);
    renderers[s.id]->set_scene(s.scene);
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
      {"colonflat findings: 0"}, source, dir.path(), options);
  ASSERT_EQ(files.size(), drawn.size() + 1);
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

}  // namespace
}  // namespace colonflat
