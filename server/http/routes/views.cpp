#include <algorithm>

#include "core/common/errors.hpp"
#include "core/render/flat_tiles.hpp"
#include "core/study/colon_anatomy.hpp"
#include "core/study/flat_ruler.hpp"
#include "core/study/linked_views.hpp"
#include "server/http/routes/request_io.hpp"
#include "server/http/routes/routes.hpp"

namespace colonflat::server {
using nlohmann::json;

namespace {

// The segment a request names (?segment=, default the first, the rectum end).
const OpenSegment& segment_of(const OpenStudy& s, const httplib::Request& req) {
  return s.segment_named(text_param_or(req, "segment", ""));
}

// The wall point shown at the request's (u, v) of its segment; NotFound where the image shows
// no wall.
render::WallPoint point_at_uv(const OpenSegment& segment, const httplib::Request& req) {
  const double u = number_param(req, "u"), v = number_param(req, "v");
  const auto p = segment.view->locator->at_uv(u, v);
  if (!p)
    throw NotFound("no wall is shown at (u, v) = (" + std::to_string(u) + ", " + std::to_string(v) +
                   ") mm of segment " + std::to_string(segment.view->id));
  return *p;
}

// The v of the rectangle where the centerline arclength reaches `s`: the bands' arclength does
// not decrease along v, so the first band reaching it, interpolated from the one before.
double v_at_arclength(const std::vector<RulerBand>& bands, double s) {
  const auto centre = [](const RulerBand& b) { return 0.5 * (b.v0_mm + b.v1_mm); };
  const auto after = std::find_if(bands.begin(), bands.end(),
                                  [s](const RulerBand& b) { return b.arclength_mm >= s; });
  if (after == bands.begin()) return centre(bands.front());
  if (after == bands.end()) return centre(bands.back());
  const RulerBand& before = *(after - 1);
  const double f = (s - before.arclength_mm) / (after->arclength_mm - before.arclength_mm);
  return centre(before) + f * (centre(*after) - centre(before));
}

// The anatomical regions a segment shows: in its own arclength, along the whole colon and as
// the rectangle's v where each begins and ends.
json ruler_regions_json(const OpenStudy& s, const OpenSegment& segment,
                        const std::vector<RulerBand>& bands) {
  const ColonSpan& span = s.view->layout.span(segment.view->id);
  json out = json::array();
  for (const AnatomicalInterval& r : s.view->anatomy.within(span.start_mm, span.end_mm)) {
    const double start = r.start_mm - span.start_mm, end = r.end_mm - span.start_mm;
    out.push_back({{"name", to_string(r.region)},
                   {"start_mm", start},
                   {"end_mm", end},
                   {"colon_start_mm", r.start_mm},
                   {"colon_end_mm", r.end_mm},
                   {"v_start_mm", v_at_arclength(bands, start)},
                   {"v_end_mm", v_at_arclength(bands, end)}});
  }
  return out;
}

// The ruler of one segment: per band of v, the centerline arclength (within the segment and
// along the whole colon) and the wall's scale; the anatomical regions along it.
json ruler_json(const OpenStudy& s, const OpenSegment& segment, int bands) {
  const auto& mesh = segment.view->scene->mesh;
  const double start = s.view->layout.span(segment.view->id).start_mm;
  json v = json::array(), arclength = json::array(), colon = json::array(), scale = json::array();
  const std::vector<RulerBand> ruler = flat_ruler(mesh, bands);
  for (const RulerBand& b : ruler) {
    v.push_back(0.5 * (b.v0_mm + b.v1_mm));
    arclength.push_back(b.arclength_mm);
    colon.push_back(start + b.arclength_mm);
    scale.push_back(b.wall_mm_per_flat_mm);
  }
  // The image spans u ∈ [−band, W + band]: the viewer maps its columns to u with these.
  const double band = render::flat_band_mm(mesh.width_mm);
  return {{"segment", segment.view->id},
          {"width_mm", mesh.width_mm},
          {"height_mm", mesh.height_mm},
          {"band_mm", band},
          {"image_u_mm", {-band, mesh.width_mm + band}},
          {"image_width", segment.full.width},
          {"image_height", segment.full.height},
          {"v_mm", v},
          {"arclength_mm", arclength},
          {"colon_mm", colon},
          {"wall_mm_per_flat_mm", scale},
          {"anatomy", ruler_regions_json(s, segment, ruler)},
          {"anatomy_undecided", undecided_json(s.view->anatomy)}};
}

json map_json(const OpenStudy& s, const OpenSegment& segment, const httplib::Request& req) {
  const render::WallPoint p = point_at_uv(segment, req);
  json j = wall_point_json(p);
  j["segment"] = segment.view->id;
  j["point_lps"] = j["position_lps"];
  j["arclength_mm"] = p.camera_s_mm;
  j["colon_mm"] = s.view->layout.span(segment.view->id).start_mm + p.camera_s_mm;
  j["anatomy"] = region_name_json(s.view->anatomy, j["colon_mm"].get<double>());
  return j;
}

// The wall point nearest to an LPS point over every flattened segment, and where its segment's
// image shows it.
json locate_json(const OpenStudy& s, const Eigen::Vector3d& lps) {
  const OpenSegment* best = nullptr;
  render::WallPoint p;
  for (const OpenSegment& segment : s.segments) {
    const render::WallPoint q = segment.view->locator->nearest(lps);
    if (!best || q.distance_mm < p.distance_mm) {
      best = &segment;
      p = q;
    }
  }
  json j = wall_point_json(p);
  j["segment"] = best->view->id;
  j["u"] = p.uv.x();  // canonical, in [0, W]
  j["v"] = p.uv.y();
  j["colon_mm"] = s.view->layout.span(best->view->id).start_mm + p.camera_s_mm;
  j["anatomy"] = region_name_json(s.view->anatomy, j["colon_mm"].get<double>());
  // Near the cut the image shows the point twice: its copy in the overlap band.
  const double w = best->view->scene->mesh.width_mm;
  const auto twin = render::flat_twin_u(std::clamp(p.uv.x(), 0.0, w), w);
  j["u_twin"] = twin ? json(*twin) : json(nullptr);
  return j;
}

void view3d(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const auto s = c.studies.get(req.matches[1]);
  const OpenSegment& segment = segment_of(*s, req);
  LinkedViewOptions o;
  o.fov_deg = number_param_or(req, "fov", 90);
  render::EndoluminalRequest r = endoluminal_at(*segment.view->scene, point_at_uv(segment, req), o);
  r.width = int(number_param_or(req, "width", 512));
  r.height = int(number_param_or(req, "height", 512));
  if (req.has_param("mode")) r.mode = render::parse_render_mode(req.get_param_value("mode"));
  render::RgbaImage image;
  {
    const RenderGate::Pass pass = c.render_gate.enter();
    image = segment.renderer->render_endoluminal(r).image;
  }
  send_image(res, image, render::ImageFormat::kPng);
}

void mpr(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const auto s = c.studies.get(req.matches[1]);
  LinkedViewOptions o;
  std::string window = text_param_or(req, "window", "soft-tissue");
  if (window == "soft") window = "soft-tissue";
  o.window = render::window_preset(window);
  o.mpr_px = int(number_param_or(req, "size", 512));
  const render::MprRequest r =
      mpr_at(point_at_uv(segment_of(*s, req), req),
             render::parse_mpr_plane(text_param_or(req, "plane", "axial")), o);
  send_image(res, render::render_mpr(*s->view->ct, r), render::ImageFormat::kPng);
}

// The whole colon (every flattened segment) from outside, the point and its segment's cut and
// centerline marked.
void overview(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const auto s = c.studies.get(req.matches[1]);
  const OpenSegment& segment = segment_of(*s, req);
  render::OverviewRequest r = overview_at(*segment.view, point_at_uv(segment, req));
  r.width = int(number_param_or(req, "width", r.width));
  r.height = int(number_param_or(req, "height", r.height));
  send_image(res, render::render_overview(s->colon_positions, s->colon_faces, r),
             render::ImageFormat::kPng);
}

}  // namespace

void mount_view_routes(httplib::Server& http, ServiceContext& c) {
  const std::string study = kStudyRoute;
  http.Get(study + "/ruler", [&c](const httplib::Request& req, httplib::Response& res) {
    const auto s = c.studies.get(req.matches[1]);
    send_json(res, ruler_json(*s, segment_of(*s, req), int(number_param_or(req, "bands", 1024))));
  });
  http.Get(study + "/map", [&c](const httplib::Request& req, httplib::Response& res) {
    const auto s = c.studies.get(req.matches[1]);
    send_json(res, map_json(*s, segment_of(*s, req), req));
  });
  http.Get(study + "/locate", [&c](const httplib::Request& req, httplib::Response& res) {
    send_json(
        res, locate_json(*c.studies.get(req.matches[1]),
                         {number_param(req, "x"), number_param(req, "y"), number_param(req, "z")}));
  });
  http.Get(study + "/view3d",
           [&c](const httplib::Request& req, httplib::Response& res) { view3d(c, req, res); });
  http.Get(study + "/mpr",
           [&c](const httplib::Request& req, httplib::Response& res) { mpr(c, req, res); });
  http.Get(study + "/overview",
           [&c](const httplib::Request& req, httplib::Response& res) { overview(c, req, res); });
}

}  // namespace colonflat::server
