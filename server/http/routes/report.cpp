// The findings report of a study: GET /api/v1/studies/{id}/report, the typed report
// (core/study/findings_report.hpp) as JSON — what the viewer's printable page shows, and the
// same value the export writes as the SC findings page and the DICOM SR.
#include <algorithm>
#include <cmath>

#include "core/render/flat_tiles.hpp"
#include "core/study/key_images.hpp"
#include "server/http/routes/request_io.hpp"
#include "server/http/routes/routes.hpp"

namespace colonflat::server {
using nlohmann::json;

namespace {

json optional_number(const std::optional<double>& value) {
  return value ? json(*value) : json(nullptr);
}

json c_rads_json(CRadsCategory category) {
  return {{"category", to_string(category)}, {"meaning", c_rads_meaning(category)}};
}

// The key images as the viewer fetches them: the flattened crop as a IIIF region of the
// segment's image (key_image_flat_request's rectangle in that image's pixels, cut to the image)
// and the endoluminal view from the view3d resource. Both are what the SR's key images show.
json key_image_json(const std::string& id, const OpenSegment& segment, const ReportFinding& f) {
  const render::FlatMesh& mesh = segment.view->scene->mesh;
  const render::FlatRequest crop = key_image_flat_request(*segment.view, f);
  const render::FlatPixelRegion r = render::flat_pixel_region(
      mesh.width_mm, mesh.height_mm, segment.full, crop.u0, crop.v0, crop.u1, crop.v1);
  const std::string region = std::to_string(r.x) + "," + std::to_string(r.y) + "," +
                             std::to_string(r.w) + "," + std::to_string(r.h);
  // IIIF scales down only unless asked ("^"): never wider than the region.
  const std::string size = std::to_string(std::min<int64_t>(crop.width, r.w)) + ",";
  const std::string seg = std::to_string(f.segment_id);
  // Where the finding lies in that image, as fractions of its width and height: the page marks it.
  const Eigen::Vector2d at =
      render::flat_pixel_point(mesh.width_mm, mesh.height_mm, segment.full, f.u_mm, f.v_mm);
  const json mark = {{"x", (at.x() - double(r.x)) / double(r.w)},
                     {"y", (at.y() - double(r.y)) / double(r.h)}};
  return {{"flat", "/iiif/3/" + id + "-" + seg + "/" + region + "/" + size + "/0/default.png"},
          {"flat_mark", mark},
          {"endoluminal", "/api/v1/studies/" + id + "/view3d?segment=" + seg +
                              "&u=" + std::to_string(f.u_mm) + "&v=" + std::to_string(f.v_mm) +
                              "&width=384&height=384"}};
}

// The reader's verdict on the finding in the exam's other series; null when not compared.
json other_position_json(const ReportFinding& f) {
  if (!f.other_position) return nullptr;
  return {{"series", f.other_position->series},
          {"position", f.other_position->position},
          {"seen", f.other_position->seen}};
}

json finding_json(const std::string& id, const OpenStudy& s, const ReportFinding& f) {
  const ColonRegionTerm* region = colon_region_term(f.anatomy);
  json j = {{"number", f.number},
            {"id", f.id},
            {"label", f.label},
            {"comment", f.comment},
            {"author", f.author},
            {"segment", f.segment_id},
            {"anatomy", f.anatomy.empty() ? json(nullptr) : json(f.anatomy)},
            {"anatomy_name", region ? json(region->name) : json(nullptr)},
            {"from_anal_verge_mm", f.from_anal_verge_mm},
            {"location", finding_location_text(f)},
            {"size_mm", optional_number(f.size_mm)},
            {"mass", f.mass},
            {"point_lps", {f.point_lps.x(), f.point_lps.y(), f.point_lps.z()}},
            {"u", f.u_mm},
            {"v", f.v_mm},
            {"c_rads", f.category ? c_rads_json(*f.category) : json(nullptr)},
            {"position", f.position},
            {"other_position", other_position_json(f)},
            {"positions", f.other_position ? json(finding_positions_text(f)) : json(nullptr)},
            {"key_images", nullptr}};
  for (const OpenSegment& segment : s.segments)
    if (segment.view->id == f.segment_id) j["key_images"] = key_image_json(id, segment, f);
  return j;
}

json report_json(const std::string& id, const OpenStudy& s, const FindingsReport& r) {
  json findings = json::array(), gaps = json::array(), unflattened = json::array();
  for (const ReportFinding& f : r.findings) findings.push_back(finding_json(id, s, f));
  for (const ColonGap& g : r.gaps)
    gaps.push_back({{"after_segment", g.after_id},
                    {"before_segment", g.before_id},
                    {"start_mm", g.start_mm},
                    {"end_mm", g.end_mm},
                    {"length_mm", g.length_mm()}});
  for (const ColonSpan& span : r.unflattened)
    unflattened.push_back({{"segment", span.id},
                           {"start_mm", span.start_mm},
                           {"end_mm", span.end_mm},
                           {"length_mm", span.end_mm - span.start_mm}});
  json exam = c_rads_json(r.exam.category);
  exam["findings_category"] = to_string(r.exam.findings_category);
  exam["inadequate"] = r.exam.inadequate;
  exam["adequate_coverage"] = kAdequateCoverage;
  exam["intermediate_findings"] = r.exam.intermediate;
  exam["unmeasured_findings"] = r.exam.unmeasured;
  return {{"study", id},
          {"findings", findings},
          {"exam", exam},
          {"coverage", r.coverage},
          {"colon_length_mm", r.colon_length_mm},
          {"gaps", gaps},
          {"unflattened", unflattened},
          {"text", findings_report_lines(r)}};
}

}  // namespace

void mount_report_routes(httplib::Server& http, ServiceContext& c) {
  http.Get(std::string(kStudyRoute) + "/report",
           [&c](const httplib::Request& req, httplib::Response& res) {
             const std::string id = req.matches[1];
             const auto s = c.studies.get(id);
             send_json(res, report_json(id, *s, c.findings_report_of(id, *s)));
           });
}

}  // namespace colonflat::server
