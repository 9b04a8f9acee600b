#include <iomanip>
#include <iostream>

#include "core/common/errors.hpp"
#include "core/study/flatten_mesh.hpp"
#include "core/study/precompute.hpp"
#include "server/cli/commands.hpp"
#include "server/cli/progress_bar.hpp"

namespace colonflat::cli {

namespace {

struct FlattenArgs {
  std::string input, out;
  std::vector<double> seed, rectum, cut;
  PrecomputeOptions options;
};

struct FlattenMeshArgs {
  std::string mesh, out;
  std::vector<double> rectum, cut;
  FlattenMeshOptions options;
};

std::optional<Eigen::Vector3d> point_option(const std::vector<double>& xyz, const char* name) {
  if (xyz.empty()) return std::nullopt;
  if (xyz.size() != 3)
    throw InvalidInputError(std::string(name) + " needs three numbers x,y,z (LPS mm)");
  return Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
}

void print_summary(const PrecomputeResult& r, const std::string& out) {
  std::cout << std::fixed << std::setprecision(1) << "study written to " << out << "\n";
  for (const auto& s : r.segments) {
    std::cout << "  segment " << s.id << ": " << s.length_mm << " mm";
    if (!s.flattened) {
      std::cout << " (too short, not flattened)\n";
      continue;
    }
    std::cout << ", genus " << s.genus_before << " -> " << s.genus_after << ", " << s.faces
              << " faces\n";
    const DistortionReport& d = s.distortion;
    std::cout << "    rectangle " << s.width_mm << " x " << s.height_mm << " mm; distortion K mean "
              << std::setprecision(3) << d.qc_mean << ", p95 " << d.qc_p95 << ", max " << d.qc_max
              << "; " << d.flipped_faces << " flipped faces; coverage " << d.coverage << "\n"
              << std::setprecision(1);
    for (const auto& h : s.handles)
      std::cout << "    handle removed: loop " << h.loop_length_mm << " mm at (" << h.center_lps.x()
                << ", " << h.center_lps.y() << ", " << h.center_lps.z() << "), fill "
                << h.fill_area_mm2 << " mm2\n";
  }
  std::cout << "  timings:";
  for (const auto& [stage, seconds] : r.timings_s)
    std::cout << " " << stage << " " << std::setprecision(2) << seconds << " s;";
  std::cout << "\n";
  for (const auto& w : r.warnings) std::cout << "  warning: " << w << "\n";
}

// Runs a job that writes a study, with a progress bar, then prints what it made.
template <class Job>
int run_with_progress(const std::string& out, Job&& job) {
  ProgressBar bar;
  const PrecomputeResult result = job(bar.callback());
  bar.finish();
  print_summary(result, out);
  return 0;
}

void add_cut_option(CLI::App& cmd, std::vector<double>& cut) {
  cmd.add_option("--cut", cut,
                 "Side of the colon the cut runs along, an LPS direction x,y,z (default 0,-1,0: "
                 "anterior)")
      ->delimiter(',')
      ->expected(3);
}

}  // namespace

Command add_flatten_command(CLI::App& app) {
  auto args = std::make_shared<FlattenArgs>();
  CLI::App* cmd = app.add_subcommand(
      "flatten", "Precompute a study: segment, centerline, surface, remove handles, flatten");
  cmd->add_option("input", args->input, "CT volume: .nii, .nii.gz, .mhd, .mha or a DICOM directory")
      ->required();
  cmd->add_option("--out", args->out, "Study directory to write")->required();
  cmd->add_option("--air-threshold", args->options.segmentation.air_threshold_hu,
                  "Air below this HU");
  cmd->add_option("--tag-threshold", args->options.segmentation.tagging_threshold_hu,
                  "Tagged fluid above this HU");
  cmd->add_option("--seed", args->seed,
                  "A point in the colon lumen, x,y,z LPS mm (overrides automatic choice)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--rectum", args->rectum,
                  "A point near the rectum end, x,y,z LPS mm (overrides orientation)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--edge", args->options.surface.target_edge_mm,
                  "Target mean edge length of the surface, mm");
  add_cut_option(*cmd, args->cut);
  return [cmd, args]() -> int {
    if (!*cmd) return -1;
    args->options.segmentation.seed_lps = point_option(args->seed, "--seed");
    args->options.centerline.rectum_hint_lps = point_option(args->rectum, "--rectum");
    if (auto cut = point_option(args->cut, "--cut"))
      args->options.conformal.cut_direction_lps = *cut;
    return run_with_progress(args->out, [&](const ProgressFn& progress) {
      return run_precompute(args->input, args->out, args->options, progress);
    });
  };
}

Command add_flatten_mesh_command(CLI::App& app) {
  auto args = std::make_shared<FlattenMeshArgs>();
  CLI::App* cmd = app.add_subcommand(
      "flatten-mesh",
      "Flatten a lumen surface from another tool (no CT): remove handles, open the ends, map");
  cmd->add_option("mesh", args->mesh, "Lumen surface: .vtk (legacy), .ply, .obj, .stl or .off")
      ->required();
  cmd->add_option("--out", args->out, "Study directory to write")->required();
  cmd->add_option("--rectum", args->rectum,
                  "A point near the rectum end, x,y,z (overrides orientation)")
      ->delimiter(',')
      ->expected(3);
  add_cut_option(*cmd, args->cut);
  return [cmd, args]() -> int {
    if (!*cmd) return -1;
    args->options.annulus.rectum_hint_lps = point_option(args->rectum, "--rectum");
    if (auto cut = point_option(args->cut, "--cut"))
      args->options.conformal.cut_direction_lps = *cut;
    return run_with_progress(args->out, [&](const ProgressFn& progress) {
      return run_flatten_mesh(args->mesh, args->out, args->options, progress);
    });
  };
}

}  // namespace colonflat::cli
