#include <algorithm>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/io/volume_io.hpp"
#include "server/cli/commands.hpp"

namespace colonflat::cli {

namespace {

struct InfoArgs {
  std::string input;
  bool json = false;
};

nlohmann::json summary(const Volume& v, VolumeFormat format) {
  const auto& g = v.geometry();
  const auto voxels = v.voxels();
  const auto [lo, hi] = std::minmax_element(voxels.begin(), voxels.end());
  double sum = 0;
  size_t air = 0;
  for (int16_t x : voxels) {
    sum += x;
    air += x < -800;
  }
  auto vec = [](const Eigen::Vector3d& p) { return nlohmann::json::array({p.x(), p.y(), p.z()}); };
  const Eigen::Vector3d far_corner = g.index_to_lps(
      Eigen::Vector3d(double(g.dims[0] - 1), double(g.dims[1] - 1), double(g.dims[2] - 1)));
  // Patient name and ID are deliberately left out: this output ends up in logs.
  return {{"format", to_string(format)},
          {"dims", g.dims},
          {"spacing_mm", vec(g.spacing)},
          {"origin_lps", vec(g.origin)},
          {"far_corner_lps", vec(far_corner)},
          {"direction_columns",
           {vec(g.direction.col(0)), vec(g.direction.col(1)), vec(g.direction.col(2))}},
          {"hu", {{"min", *lo}, {"max", *hi}, {"mean", sum / double(voxels.size())}}},
          {"air_fraction", double(air) / double(voxels.size())},
          {"modality", v.metadata().modality},
          {"series_description", v.metadata().series_description},
          {"warnings", v.warnings}};
}

std::string format_vector(const nlohmann::json& v) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "(" << v[0].get<double>() << ", "
      << v[1].get<double>() << ", " << v[2].get<double>() << ")";
  return out.str();
}

}  // namespace

Command add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "info", "Load a CT volume (NIfTI, MetaImage or DICOM directory) and summarise it");
  cmd->add_option("input", args->input,
                  "A .nii, .nii.gz, .mhd, .mha file or a DICOM series directory")
      ->required();
  cmd->add_flag("--json", args->json, "Print the summary as JSON");
  return [cmd, args]() -> int {
    if (!*cmd) return -1;
    const VolumeFormat format = detect_volume_format(args->input);
    const Volume volume = read_volume(args->input);
    const nlohmann::json s = summary(volume, format);
    if (args->json) {
      std::cout << s.dump(2) << "\n";
      return 0;
    }
    std::cout << std::fixed << std::setprecision(2) << args->input << " ("
              << s["format"].get<std::string>() << ")\n"
              << "  grid      " << s["dims"][0] << " x " << s["dims"][1] << " x " << s["dims"][2]
              << " voxels\n"
              << "  spacing   " << format_vector(s["spacing_mm"]) << " mm\n"
              << "  origin    " << format_vector(s["origin_lps"]) << " (LPS mm)\n"
              << "  far corner " << format_vector(s["far_corner_lps"]) << " (LPS mm)\n"
              << "  HU        min " << s["hu"]["min"] << ", max " << s["hu"]["max"] << ", mean "
              << s["hu"]["mean"].get<double>() << "\n"
              << "  air (< -800 HU) " << 100.0 * s["air_fraction"].get<double>()
              << " % of voxels\n";
    for (const auto& w : volume.warnings) std::cout << "  warning: " << w << "\n";
    return 0;
  };
}

}  // namespace colonflat::cli
