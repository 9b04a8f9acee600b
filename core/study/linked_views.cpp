#include "core/study/linked_views.hpp"

#include <algorithm>

#include "core/common/errors.hpp"
#include "core/io/geometry_json.hpp"

namespace colonflat {

render::EndoluminalRequest endoluminal_at(const render::RenderScene& scene,
                                          const render::WallPoint& point,
                                          const LinkedViewOptions& o) {
  if (!(o.camera_back_mm >= 0)) throw InvalidInputError("camera_back_mm must be >= 0");
  render::EndoluminalRequest r;
  r.camera_lps = render::camera_at(scene, point.camera_s_mm - o.camera_back_mm);
  // A camera on the wall point itself (a path end on the wall) would look nowhere: step back
  // into the lumen along the normal instead.
  if ((r.camera_lps - point.position_lps).norm() < 1.0)
    r.camera_lps = point.position_lps + 5.0 * point.normal_lps;
  r.target_lps = point.position_lps;
  r.fov_deg = o.fov_deg;
  r.width = r.height = o.endoluminal_px;
  return r;
}

render::MprRequest mpr_at(const render::WallPoint& point, render::MprPlane plane,
                          const LinkedViewOptions& o) {
  render::MprRequest r;
  r.plane = plane;
  r.center_lps = point.position_lps;
  r.field_mm = o.mpr_field_mm;
  r.size_px = o.mpr_px;
  r.window = o.window;
  return r;
}

std::vector<Eigen::Vector3d> cut_line(const render::FlatMesh& mesh) {
  std::vector<std::pair<float, Eigen::Vector3d>> seam;
  const float tolerance = 1e-5f * float(mesh.width_mm);
  for (Eigen::Index v = 0; v < mesh.uv.rows(); ++v)
    if (mesh.uv(v, 0) <= tolerance)
      seam.emplace_back(mesh.uv(v, 1), mesh.positions.row(v).cast<double>().transpose());
  std::sort(seam.begin(), seam.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Eigen::Vector3d> line;
  line.reserve(seam.size());
  for (const auto& [v, p] : seam) line.push_back(p);
  return line;
}

render::OverviewRequest overview_at(const StudySegmentView& segment,
                                    const render::WallPoint& point) {
  render::OverviewRequest r;
  r.location_lps = point.position_lps;
  r.cut_lps = cut_line(segment.scene->mesh);
  r.centerline_lps = segment.centerline.points();
  return r;
}

nlohmann::json wall_point_json(const render::WallPoint& p) {
  return {{"uv", {p.uv.x(), p.uv.y()}},
          {"position_lps", point_json(p.position_lps)},
          {"normal_lps", point_json(p.normal_lps)},
          {"camera_s_mm", p.camera_s_mm},
          {"camera_lps", point_json(p.camera_lps)},
          {"distance_mm", p.distance_mm}};
}

}  // namespace colonflat
