#pragma once
// The colonflat subcommands. Each registers its options on the CLI11 app and returns the
// function that runs it; main() maps colonflat::Error to a message and a non-zero exit.
#include <CLI/CLI.hpp>
#include <functional>

namespace colonflat::cli {

using Command = std::function<int()>;

Command add_phantom_command(CLI::App& app);
Command add_info_command(CLI::App& app);
Command add_flatten_command(CLI::App& app);
Command add_flatten_mesh_command(CLI::App& app);
Command add_render_command(CLI::App& app);

}  // namespace colonflat::cli
