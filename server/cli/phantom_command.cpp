#include <chrono>
#include <iostream>

#include "core/phantom/phantom.hpp"
#include "server/cli/commands.hpp"
#include "server/cli/progress_bar.hpp"

namespace colonflat::cli {

namespace {
struct PhantomArgs {
  std::string out;
  std::string size = "small";
  uint32_t seed = 1;
  int strands = 4;
  bool collapsed = false;
  std::string position = "supine";
};
}  // namespace

Command add_phantom_command(CLI::App& app) {
  auto args = std::make_shared<PhantomArgs>();
  CLI::App* cmd = app.add_subcommand(
      "phantom", "Generate the synthetic CT colonography study with ground truth");
  cmd->add_option("--out", args->out,
                  "Output directory (ct.nii.gz, labels.nii.gz, dicom/, truth.json)")
      ->required();
  cmd->add_option("--size", args->size, "small (256x256x230, seconds) or clinical (512x512x460)")
      ->check(CLI::IsMember({"small", "clinical"}));
  cmd->add_option("--seed", args->seed, "Random seed (geometry and noise)");
  cmd->add_option("--strands", args->strands, "Tissue strands across the lumen (handles), 0..16")
      ->check(CLI::Range(0, 16));
  cmd->add_flag("--collapsed", args->collapsed,
                "Collapse a stretch of the sigmoid (two colon segments)");
  cmd->add_option("--position", args->position,
                  "supine (default) or prone: the prone scan of the same patient (the same seed "
                  "moves the same colon; truth.json maps one scan's wall to the other's)");
  return [cmd, args]() -> int {
    if (!*cmd) return -1;
    phantom::PhantomOptions options;
    options.size = phantom::parse_phantom_size(args->size);
    options.seed = args->seed;
    options.strands = args->strands;
    options.collapsed = args->collapsed;
    options.position = phantom::parse_patient_position(args->position);
    const auto start = std::chrono::steady_clock::now();
    ProgressBar bar;
    const phantom::Phantom p = phantom::generate_phantom(options, bar.callback());
    phantom::write_phantom(p, args->out, bar.callback());
    bar.finish();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const auto& t = p.truth;
    std::cout << "phantom " << args->size << " " << t.position << " (seed " << t.seed
              << ") written to " << args->out << " in " << seconds << " s\n"
              << "  grid " << t.geometry.dims[0] << "x" << t.geometry.dims[1] << "x"
              << t.geometry.dims[2] << ", colon " << t.colon_length_mm / 10 << " cm in "
              << t.segments.size() << " segment(s), " << t.polyps.size() << " polyps, "
              << t.strands.size() << " strands, " << t.fluid_pools.size() << " fluid pools, "
              << t.folds.size() << " folds\n";
    return 0;
  };
}

}  // namespace colonflat::cli
