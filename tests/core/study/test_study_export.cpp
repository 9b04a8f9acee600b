// The DICOM export of a precomputed phantom study (core/study/study_export.hpp): its parts show
// what the flattened image shows, the overlap band across the cut included.
#include "core/study/study_export.hpp"

#include <gtest/gtest.h>

// DCMTK wants its configuration header before any of its other headers.
#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dctk.h>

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
      view, [&](const render::FlatRequest& r) { return renderer.render_flat(r); },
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

}  // namespace
}  // namespace colonflat
