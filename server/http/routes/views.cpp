#include "core/common/errors.hpp"
#include "core/render/flat_tiles.hpp"
#include "core/study/flat_ruler.hpp"
#include "core/study/linked_views.hpp"
#include "server/http/routes/request_io.hpp"
#include "server/http/routes/routes.hpp"

namespace colonflat::server {
using nlohmann::json;

namespace {

const StudySegmentView& segment(const OpenStudy& s) { return s.view->segments.front(); }

// The wall point shown at the request's (u, v); NotFound where the image shows no wall.
render::WallPoint point_at_uv(const OpenStudy& s, const httplib::Request& req) {
  const double u = number_param(req, "u"), v = number_param(req, "v");
  const auto p = segment(s).locator->at_uv(u, v);
  if (!p)
    throw NotFound("no wall is shown at (u, v) = (" + std::to_string(u) + ", " + std::to_string(v) +
                   ") mm");
  return *p;
}

// The ruler along the colon: per band of v, the centerline arclength and the wall's scale.
json ruler_json(const OpenStudy& s, int bands) {
  const auto& mesh = segment(s).scene->mesh;
  json v = json::array(), arclength = json::array(), scale = json::array();
  for (const RulerBand& b : flat_ruler(mesh, bands)) {
    v.push_back(0.5 * (b.v0_mm + b.v1_mm));
    arclength.push_back(b.arclength_mm);
    scale.push_back(b.wall_mm_per_flat_mm);
  }
  // The image spans u ∈ [−band, W + band]: the viewer maps its columns to u with these.
  const double band = render::flat_band_mm(mesh.width_mm);
  return {{"width_mm", mesh.width_mm},
          {"height_mm", mesh.height_mm},
          {"band_mm", band},
          {"image_u_mm", {-band, mesh.width_mm + band}},
          {"image_width", s.full.width},
          {"image_height", s.full.height},
          {"v_mm", v},
          {"arclength_mm", arclength},
          {"wall_mm_per_flat_mm", scale}};
}

json locate_json(const OpenStudy& s, const Eigen::Vector3d& lps) {
  const render::WallPoint p = segment(s).locator->nearest(lps);
  json j = wall_point_json(p);
  j["u"] = p.uv.x();  // canonical, in [0, W]
  j["v"] = p.uv.y();
  // Near the cut the image shows the point twice: its copy in the overlap band.
  const double w = segment(s).scene->mesh.width_mm;
  const auto twin = render::flat_twin_u(std::clamp(p.uv.x(), 0.0, w), w);
  j["u_twin"] = twin ? json(*twin) : json(nullptr);
  return j;
}

void view3d(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const auto s = c.studies.get(req.matches[1]);
  LinkedViewOptions o;
  o.fov_deg = number_param_or(req, "fov", 90);
  render::EndoluminalRequest r = endoluminal_at(*segment(*s).scene, point_at_uv(*s, req), o);
  r.width = int(number_param_or(req, "width", 512));
  r.height = int(number_param_or(req, "height", 512));
  if (req.has_param("mode")) r.mode = render::parse_render_mode(req.get_param_value("mode"));
  render::RgbaImage image;
  {
    const RenderGate::Pass pass = c.render_gate.enter();
    image = s->renderer->render_endoluminal(r).image;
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
  const render::MprRequest r = mpr_at(
      point_at_uv(*s, req), render::parse_mpr_plane(text_param_or(req, "plane", "axial")), o);
  send_image(res, render::render_mpr(*s->view->ct, r), render::ImageFormat::kPng);
}

void overview(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const auto s = c.studies.get(req.matches[1]);
  const auto& seg = segment(*s);
  render::OverviewRequest r = overview_at(seg, point_at_uv(*s, req));
  r.width = int(number_param_or(req, "width", r.width));
  r.height = int(number_param_or(req, "height", r.height));
  send_image(res, render::render_overview(seg.scene->mesh.positions, seg.scene->mesh.faces, r),
             render::ImageFormat::kPng);
}

}  // namespace

void mount_view_routes(httplib::Server& http, ServiceContext& c) {
  const std::string study = kStudyRoute;
  http.Get(study + "/ruler", [&c](const httplib::Request& req, httplib::Response& res) {
    send_json(res,
              ruler_json(*c.studies.get(req.matches[1]), int(number_param_or(req, "bands", 1024))));
  });
  http.Get(study + "/map", [&c](const httplib::Request& req, httplib::Response& res) {
    const render::WallPoint p = point_at_uv(*c.studies.get(req.matches[1]), req);
    json j = wall_point_json(p);
    j["point_lps"] = j["position_lps"];
    j["arclength_mm"] = p.camera_s_mm;
    send_json(res, j);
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
