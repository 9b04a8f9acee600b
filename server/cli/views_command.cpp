// colonflat views: the linked views at one point of a study, as files — what a viewer shows next
// to the flattened image when a reader clicks it, for headless prerendering and PACS reports.
#include <fstream>
#include <iostream>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/study/linked_views.hpp"
#include "server/cli/commands.hpp"

namespace colonflat::cli {

namespace {

struct ViewsArgs {
  std::string study, out, window = "soft-tissue", backend = "auto";
  std::vector<double> at, lps;
  int segment = 0;
};

render::WallPoint locate(const ViewsArgs& a, const StudySegmentView& seg) {
  if (a.at.size() == 2 && a.lps.empty()) {
    const auto p = seg.locator->at_uv(a.at[0], a.at[1]);
    if (!p)
      throw InvalidInputError("no wall is shown at (u, v) = (" + std::to_string(a.at[0]) + ", " +
                              std::to_string(a.at[1]) + ") mm");
    return *p;
  }
  if (a.lps.size() == 3 && a.at.empty())
    return seg.locator->nearest(Eigen::Vector3d(a.lps[0], a.lps[1], a.lps[2]));
  throw InvalidInputError("give exactly one of --at u,v (mm on the rectangle) or --lps x,y,z");
}

}  // namespace

Command add_views_command(CLI::App& app) {
  auto args = std::make_shared<ViewsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "views",
      "The linked views at a point: endoluminal 3D, MPR (axial, coronal, sagittal), "
      "overview; and the point's link as JSON");
  cmd->add_option("study", args->study, "Study directory written by `colonflat flatten`")
      ->required();
  cmd->add_option("--out", args->out, "Directory for the images and point.json")->required();
  cmd->add_option("--at", args->at, "A point of the rectangle, u,v in mm")
      ->delimiter(',')
      ->expected(2);
  cmd->add_option("--lps", args->lps, "A point in the body, x,y,z LPS mm (its nearest wall point)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--segment", args->segment, "Segment id (default: the first flattened one)");
  cmd->add_option("--window", args->window, "MPR window: lung, soft-tissue (default), bone, colon");
  cmd->add_option("--backend", args->backend, "auto (default), gpu or cpu");
  return [cmd, args]() -> int {
    if (!*cmd) return -1;
    LinkedViewOptions options;
    options.window = render::window_preset(args->window);
    const StudyView study = open_study(args->study);
    const StudySegmentView& seg =
        args->segment > 0 ? study.segment(args->segment) : study.segments.front();
    const render::WallPoint point = locate(*args, seg);
    render::RendererOptions renderer_options;
    renderer_options.backend = render::parse_backend(args->backend);
    render::Renderer renderer(renderer_options);
    renderer.set_scene(seg.scene);
    const auto endoluminal =
        renderer.render_endoluminal(endoluminal_at(*seg.scene, point, options));
    const std::filesystem::path out(args->out);
    std::filesystem::create_directories(out);
    write_image(out / "endoluminal.png", endoluminal.image);
    for (auto plane :
         {render::MprPlane::kAxial, render::MprPlane::kCoronal, render::MprPlane::kSagittal})
      write_image(out / (render::to_string(plane) + ".png"),
                  render::render_mpr(*study.ct, mpr_at(point, plane, options)));
    write_image(out / "overview.png",
                render::render_overview(seg.scene->mesh.positions, seg.scene->mesh.faces,
                                        overview_at(seg, point)));
    nlohmann::json link = wall_point_json(point);
    link["segment_id"] = seg.id;
    write_file_atomically(out / "point.json", link.dump(2) + "\n");
    std::cout << link.dump() << "\n";
    return 0;
  };
}

}  // namespace colonflat::cli
