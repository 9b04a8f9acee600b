#pragma once
// The colonflat subcommands. Each registers its options on the CLI11 app and returns the
// function that runs it; main() maps colonflat::Error to a message and a non-zero exit.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <string>

#include "core/render/render_request.hpp"
#include "core/render/renderer.hpp"

namespace colonflat::cli {

using Command = std::function<int()>;

Command add_phantom_command(CLI::App& app);
Command add_info_command(CLI::App& app);
Command add_flatten_command(CLI::App& app);
Command add_flatten_mesh_command(CLI::App& app);
Command add_render_command(CLI::App& app);
Command add_views_command(CLI::App& app);
Command add_serve_command(CLI::App& app);
Command add_prerender_command(CLI::App& app);

/// "auto", "gpu" or "cpu"; InvalidInputError otherwise.
/// Encodes by the file's extension (.png, .jpg, .webp) and writes atomically.
void write_image(const std::filesystem::path& path, const render::RgbaImage& image,
                 int quality = 90);

}  // namespace colonflat::cli
