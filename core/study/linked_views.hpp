#pragma once
// The views a reader opens at one wall point of the flattened image: the endoluminal 3D view from
// the centerline a short way back, the three MPR planes through it, and the outside overview
// with the location and the cut marked. Requests only: the render stage draws them.
#include <nlohmann/json.hpp>
#include <vector>

#include "core/render/mpr.hpp"
#include "core/render/overview.hpp"
#include "core/render/render_request.hpp"
#include "core/render/wall_locator.hpp"
#include "core/study/study_scene.hpp"

namespace colonflat {

struct LinkedViewOptions {
  double camera_back_mm = 10;  ///< the endoluminal camera: this far back (towards the rectum)
  double fov_deg = 90;
  int endoluminal_px = 512;
  int mpr_px = 512;
  double mpr_field_mm = 120;
  render::WindowLevel window = render::window_preset("soft-tissue");
};

/// The endoluminal view of `point`: from the camera path at s − camera_back_mm, looking at the
/// point, the target marked. Throws InvalidInputError for bad options (as the renderer would).
render::EndoluminalRequest endoluminal_at(const render::RenderScene& scene,
                                          const render::WallPoint& point,
                                          const LinkedViewOptions& options = {});

/// The MPR plane `plane` through the point.
render::MprRequest mpr_at(const render::WallPoint& point, render::MprPlane plane,
                          const LinkedViewOptions& options = {});

/// The overview with the point as location, the segment's cut and centerline.
render::OverviewRequest overview_at(const StudySegmentView& segment,
                                    const render::WallPoint& point);

/// The cut in 3D: the flat mesh's vertices on u = 0, ordered by v (rectum → cecum).
std::vector<Eigen::Vector3d> cut_line(const render::FlatMesh& mesh);

/// {uv, position_lps, normal_lps, camera_s_mm, camera_lps, distance_mm}: the link as the API
/// and the CLI report it.
nlohmann::json wall_point_json(const render::WallPoint& point);

}  // namespace colonflat
