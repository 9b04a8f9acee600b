#pragma once
// Internal to the render stage: finding and reading the GLSL in shaders/ at run time.
#include <filesystem>
#include <string>
#include <vector>

namespace colonflat::render::detail {

/// `configured` if not empty, else $COLONFLAT_SHADER_DIR if set, else the source tree's
/// shaders/ (the COLONFLAT_SHADER_DIR compile definition).
std::filesystem::path resolve_shader_dir(const std::filesystem::path& configured);

/// A shader's text ready for glShaderSource: `#version 450 core`, then `defines` (one
/// "#define" line each), then the file with every `#include "other.glsl"` line replaced by that
/// file's text (each file once). `#line` directives keep compiler messages pointing at the
/// right file: source string k is files[k] (files[0] = name).
struct ShaderSource {
  std::string text;
  std::vector<std::string> files;
};
/// Throws IoError if a file is missing or unreadable, InvalidInputError for a malformed include.
ShaderSource load_shader(const std::filesystem::path& dir, const std::string& name,
                         const std::vector<std::string>& defines = {});

}  // namespace colonflat::render::detail
