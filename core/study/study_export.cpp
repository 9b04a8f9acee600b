#include "core/study/study_export.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"
#include "core/io/secondary_capture.hpp"
#include "core/io/structured_report.hpp"
#include "core/render/flat_band.hpp"
#include "core/render/text_page.hpp"
#include "core/study/capture_image.hpp"
#include "core/study/findings_sr.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {

constexpr int kFlatSeriesNumber = 901, kReportSeriesNumber = 902, kSrSeriesNumber = 904;

double scale_of(const render::FlatMesh& mesh, const StudyExportOptions& o) {
  if (o.px_per_mm > 0) return o.px_per_mm;
  return std::clamp(512.0 / mesh.width_mm, 1.0, 4.0);
}

StudyExportFile write(const render::RgbaImage& image, const SourceStudyAttributes& source,
                      const SecondaryCaptureInstance& instance, const fs::path& file,
                      const char* kind) {
  const std::string sop = write_secondary_capture(capture_image(image), source, instance, file);
  return {file, instance.series_instance_uid, sop, kind};
}

// One Secondary Capture of the flattened colon: a stretch [v0, v1] of one segment's image.
struct ExportPart {
  const StudySegmentView* segment = nullptr;
  render::FlatRequest request;
};

// Every flattened segment in order, each cut into parts of part_px pixels along it; each part
// spans the whole image across, u ∈ [−b, W + b] (the rectangle and its overlap band, so a
// finding on the cut is whole in the export too).
std::vector<ExportPart> plan_parts(const StudyView& view, const StudyExportOptions& options) {
  std::vector<ExportPart> parts;
  for (const StudySegmentView& segment : view.segments) {
    const render::FlatMesh& mesh = segment.scene->mesh;
    const double scale = scale_of(mesh, options);
    const double band = render::flat_band_mm(mesh.width_mm);
    const int width = std::max(1, int(std::lround((mesh.width_mm + 2 * band) * scale)));
    const int64_t total = std::max<int64_t>(1, std::llround(mesh.height_mm * scale));
    for (int64_t at = 0; at < total; at += options.part_px) {
      ExportPart part{&segment, {}};
      render::FlatRequest& r = part.request;
      r.u0 = -band;
      r.u1 = mesh.width_mm + band;
      r.v0 = double(at) / scale;
      r.v1 = std::min(mesh.height_mm, double(at + options.part_px) / scale);
      r.width = width;
      r.height = int(std::min<int64_t>(options.part_px, total - at));
      r.mode = options.mode;
      parts.push_back(part);
    }
  }
  return parts;
}

// Each finding's key images, then the SR that references them; `key_images_done` hears the
// number of findings whose key images are written.
void append_key_images_and_sr(const StudyView& view, const FindingsReport& report,
                              const FlatDraw& draw, const EndoluminalDraw& endoluminal,
                              const SourceStudyAttributes& source, const fs::path& out_dir,
                              const StudyExportOptions& options,
                              std::vector<StudyExportFile>& files,
                              const std::function<void(int)>& key_images_done) {
  int written = 0;
  const std::vector<FindingKeyImages> keys = write_key_images(
      view, report, draw, endoluminal, source, out_dir, options.key_images,
      [&](const fs::path& file, const std::string& series, const std::string& sop) {
        files.push_back({file, series, sop, "key_image"});
        if (++written % 2 == 0) key_images_done(written / 2);
      });
  StructuredReportInstance sr;
  sr.series_instance_uid = new_dicom_uid();
  sr.series_number = kSrSeriesNumber;
  sr.series_description = "colonflat findings report (SR)";
  sr.private_schemes = findings_sr_schemes();
  const fs::path file = out_dir / "sr.dcm";
  const std::string sop = write_structured_report(findings_sr_tree(report, keys), source, sr, file);
  files.push_back({file, sr.series_instance_uid, sop, "sr"});
}

}  // namespace

std::vector<StudyExportFile> write_study_export(
    const StudyView& view, const FlatDraw& draw, const EndoluminalDraw& endoluminal,
    const FindingsReport& report, const SourceStudyAttributes& source, const fs::path& out_dir,
    const StudyExportOptions& options, const ProgressFn& progress) {
  if (view.segments.empty())
    throw InvalidInputError(view.dir.string() + ": the study has no flattened segment to export");
  if (options.part_px < 16 || options.part_px > 8192)
    throw InvalidInputError("write_study_export: part_px must be within [16, 8192]");
  const std::vector<ExportPart> parts = plan_parts(view, options);
  const int n = int(parts.size());
  const int steps = n + 1 + int(report.findings.size());
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw IoError("cannot create " + out_dir.string() + ": " + ec.message());
  std::vector<StudyExportFile> files;
  SecondaryCaptureInstance flat;
  flat.series_instance_uid = new_dicom_uid();
  flat.series_number = kFlatSeriesNumber;
  // A series-level attribute must be the same in every instance: the part goes in ImageComments.
  flat.series_description = "colonflat conformal flattened colon (" + std::to_string(n) +
                            (n == 1 ? " part" : " parts") + ", " +
                            std::to_string(view.segments.size()) +
                            (view.segments.size() == 1 ? " segment)" : " segments)");
  flat.derivation_description =
      "conformal flattening of the colon wall, ray cast from the CT (colonflat)";
  for (int k = 0; k < n; ++k) {
    if (progress) progress("render", double(k) / steps);
    const ExportPart& part = parts[size_t(k)];
    const render::FlatRequest& r = part.request;
    const int id = part.segment->id;
    const double start = view.layout.span(id).start_mm;
    flat.instance_number = k + 1;
    flat.image_comments =
        "part " + std::to_string(k + 1) + " of " + std::to_string(n) + ": segment " +
        std::to_string(id) + ", " + std::to_string(std::lround(r.v0)) + "-" +
        std::to_string(std::lround(r.v1)) + " mm of it (" +
        std::to_string(std::lround(start + r.v0)) + "-" +
        std::to_string(std::lround(start + r.v1)) + " mm from the rectum end of the colon)";
    files.push_back(write(draw(id, r), source, flat,
                          out_dir / ("flat-" + std::to_string(k + 1) + ".dcm"), "flat"));
  }
  if (progress) progress("render", double(n) / steps);
  SecondaryCaptureInstance page;
  page.series_instance_uid = new_dicom_uid();
  page.series_number = kReportSeriesNumber;
  page.series_description = "colonflat findings report";
  page.derivation_description = "findings marked on the flattened colon (colonflat)";
  files.push_back(write(render::render_text_page(findings_report_lines(report)), source, page,
                        out_dir / "report.dcm", "report"));
  append_key_images_and_sr(view, report, draw, endoluminal, source, out_dir, options, files,
                           [&](int done) {
                             if (progress) progress("render", double(n + 1 + done) / steps);
                           });
  return files;
}

}  // namespace colonflat
