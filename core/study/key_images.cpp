#include "core/study/key_images.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"
#include "core/render/image_marks.hpp"
#include "core/study/capture_image.hpp"
#include "core/study/linked_views.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {

constexpr int kKeyImageSeriesNumber = 903;

// [centre ± half] moved inside [lo, hi] without changing its length where it fits, else cut.
std::pair<double, double> window_within(double centre, double half, double lo, double hi) {
  double a = centre - half, b = centre + half;
  if (a < lo) b += lo - a, a = lo;
  if (b > hi) a -= b - hi, b = hi;
  return {std::max(a, lo), b};
}

const StudySegmentView& shown_segment(const StudyView& view, const ReportFinding& f) {
  for (const StudySegmentView& s : view.segments)
    if (s.id == f.segment_id) return s;
  throw InvalidInputError("key images: finding " + std::to_string(f.number) + " is on segment " +
                          std::to_string(f.segment_id) + ", which no flattened image shows");
}

}  // namespace

render::FlatRequest key_image_flat_request(const StudySegmentView& segment, const ReportFinding& f,
                                           const KeyImageOptions& o) {
  if (!(o.crop_mm > 0) || !(o.crop_px_per_mm > 0))
    throw InvalidInputError("key images: the crop's size and scale must be > 0");
  const render::FlatMesh& mesh = segment.scene->mesh;
  const double half = 0.5 * o.crop_mm;
  render::FlatRequest r;
  std::tie(r.u0, r.u1) = window_within(f.u_mm, half, -mesh.width_mm, 2 * mesh.width_mm);
  std::tie(r.v0, r.v1) = window_within(f.v_mm, half, 0, mesh.height_mm);
  r.width = std::max(1, int(std::lround((r.u1 - r.u0) * o.crop_px_per_mm)));
  r.height = std::max(1, int(std::lround((r.v1 - r.v0) * o.crop_px_per_mm)));
  r.mode = o.mode;
  return r;
}

Eigen::Vector2d key_image_flat_mark(const render::FlatRequest& crop, const ReportFinding& f) {
  return {(f.u_mm - crop.u0) / (crop.u1 - crop.u0) * crop.width,
          (f.v_mm - crop.v0) / (crop.v1 - crop.v0) * crop.height};
}

render::EndoluminalRequest key_image_endoluminal_request(const StudySegmentView& segment,
                                                         const ReportFinding& f,
                                                         const KeyImageOptions& o) {
  const std::optional<render::WallPoint> shown = segment.locator->at_uv(f.u_mm, f.v_mm);
  const render::WallPoint point = shown ? *shown : segment.locator->nearest(f.point_lps);
  LinkedViewOptions views;
  views.endoluminal_px = o.endoluminal_px;
  render::EndoluminalRequest r = endoluminal_at(*segment.scene, point, views);
  r.mode = o.mode;
  return r;
}

std::vector<FindingKeyImages> write_key_images(
    const StudyView& view, const FindingsReport& report, const FlatDraw& flat,
    const EndoluminalDraw& endoluminal, const SourceStudyAttributes& source,
    const fs::path& out_dir, const KeyImageOptions& options,
    const std::function<void(const fs::path&, const std::string&, const std::string&)>& written) {
  std::vector<FindingKeyImages> images;
  if (report.findings.empty()) return images;
  SecondaryCaptureInstance instance;
  instance.series_instance_uid = new_dicom_uid();
  instance.series_number = kKeyImageSeriesNumber;
  instance.series_description = "colonflat key images (" + std::to_string(report.findings.size()) +
                                (report.findings.size() == 1 ? " finding)" : " findings)");
  const auto write = [&](const render::RgbaImage& image, const std::string& name) {
    const fs::path file = out_dir / name;
    const std::string sop = write_secondary_capture(capture_image(image), source, instance, file);
    if (written) written(file, instance.series_instance_uid, sop);
    ++instance.instance_number;
    return sop;
  };
  for (const ReportFinding& f : report.findings) {
    const StudySegmentView& segment = shown_segment(view, f);
    const std::string n = std::to_string(f.number), at = finding_location_text(f);
    FindingKeyImages key{instance.series_instance_uid, {}, {}};
    instance.image_comments = "finding " + n + " (flattened, marked): " + at;
    instance.derivation_description = "conformally flattened colon wall around the finding";
    const render::FlatRequest crop = key_image_flat_request(segment, f, options);
    render::RgbaImage wall = flat(segment.id, crop);
    render::draw_target_mark(wall, key_image_flat_mark(crop, f));
    key.flat_sop_instance_uid = write(wall, "key-" + n + "-flat.dcm");
    instance.image_comments = "finding " + n + " (endoluminal view, marked): " + at;
    instance.derivation_description = "endoluminal view of the finding, ray cast from the CT";
    key.endoluminal_sop_instance_uid =
        write(endoluminal(segment.id, key_image_endoluminal_request(segment, f, options)),
              "key-" + n + "-3d.dcm");
    images.push_back(key);
  }
  return images;
}

}  // namespace colonflat
