// colonflat prerender: a study's flattened colon as a static IIIF level-0 or Deep Zoom pyramid.
#include <iomanip>
#include <iostream>

#include "core/study/tile_pyramid.hpp"
#include "server/cli/commands.hpp"
#include "server/cli/progress_bar.hpp"

namespace colonflat::cli {

namespace {

struct PrerenderArgs {
  std::string study, out, format, backend = "auto";
  PyramidOptions options;
};

void print_summary(const StudyPyramids& pyramids, const PyramidOptions& o, const std::string& out) {
  std::cout << std::fixed << std::setprecision(1) << "pyramids written to " << out << ": "
            << pyramids.segments.size()
            << (pyramids.segments.size() == 1 ? " segment" : " segments") << "\n";
  for (const PyramidResult& r : pyramids.segments) {
    const double rate = r.seconds > 0 ? double(r.rendered) / r.seconds : 0.0;
    std::cout << "  segment " << r.segment << ": " << r.plan.full.width << " x "
              << r.plan.full.height << " px, levels 0-" << r.plan.levels.back().level << " of 0-"
              << r.plan.finest_level << ", " << r.plan.tiles << " tiles (" << r.rendered
              << " rendered, " << r.skipped << " already there) in " << r.seconds << " s, " << rate
              << " tiles/s on " << r.device << ": "
              << (std::filesystem::path(out) / segment_directory(r.segment) /
                  pyramid_descriptor_path(o))
                     .string()
              << "\n";
  }
  if (!pyramids.manifest.empty())
    std::cout << "  open " << pyramids.manifest.string()
              << " (IIIF Presentation 3: every segment in order)\n";
}

}  // namespace

Command add_prerender_command(CLI::App& app) {
  auto args = std::make_shared<PrerenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "prerender",
      "Write a study's flattened colon as static tile pyramids, one per segment (IIIF level 0 "
      "with a Presentation 3 manifest, or Deep Zoom)");
  cmd->add_option("study", args->study, "Study directory written by `colonflat flatten`")
      ->required();
  cmd->add_option("--out", args->out, "Pyramid directory (created; resumed if it holds one)")
      ->required();
  cmd->add_option("--format", args->format, "iiif (IIIF Image API 3.0 level 0) or dzi (Deep Zoom)")
      ->required();
  cmd->add_option("--max-level", args->options.max_level,
                  "Finest level to write, in the format's numbering (default: full resolution)");
  cmd->add_option("--mode", args->options.mode,
                  "endoluminal (default), translucent, curvature, distortion");
  cmd->add_option("--threads", args->options.threads,
                  "Threads encoding and writing tiles (default 1; rendering is serial)");
  cmd->add_option("--tile-format", args->options.tile_format, "jpg (default) or png");
  cmd->add_option("--base-url", args->options.base_url,
                  "IIIF: the URL the pyramid is served at, info.json's id (default: the --out "
                  "directory's name, relative to a viewer page beside it)");
  cmd->add_option("--name", args->options.name, "DZI: NAME.dzi and NAME_files/ (default colon)");
  cmd->add_option("--backend", args->backend, "auto (default), gpu or cpu");
  return [cmd, args]() -> int {
    if (!*cmd) return -1;
    args->options.format = parse_pyramid_format(args->format);
    args->options.backend = render::parse_backend(args->backend);
    ProgressBar bar;
    const StudyPyramids result = prerender_pyramid(
        args->study, args->out, args->options, [&bar](int64_t done, int64_t total) {
          bar.update_count("prerender: tiles", done, total, "tiles");
        });
    bar.finish();
    print_summary(result, args->options, args->out);
    return 0;
  };
}

}  // namespace colonflat::cli
