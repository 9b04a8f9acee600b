#include "core/render/shader_library.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"

#ifndef COLONFLAT_SHADER_DIR
#error \
    "COLONFLAT_SHADER_DIR must name the source tree's shaders/ (set in core/render/CMakeLists.txt)"
#endif

namespace colonflat::render::detail {
namespace fs = std::filesystem;
namespace {


// Appends `name` (source string number = its index in files) with its includes expanded.
void append_file(const fs::path& dir, const std::string& name, ShaderSource& out, int depth) {
  if (depth > 8) throw InvalidInputError("shader includes nest too deeply at " + name);
  const int number = int(out.files.size());
  out.files.push_back(name);
  std::istringstream lines(read_file_bytes(dir / name));
  out.text += "#line 1 " + std::to_string(number) + "\n";
  int line_no = 0;
  for (std::string line; std::getline(lines, line);) {
    ++line_no;
    if (line.rfind("#include", 0) != 0) {
      out.text += line + "\n";
      continue;
    }
    const size_t a = line.find('"'), b = line.rfind('"');
    if (a == std::string::npos || b <= a)
      throw InvalidInputError("shader " + name + ":" + std::to_string(line_no) +
                              ": malformed #include");
    const std::string included = line.substr(a + 1, b - a - 1);
    if (std::find(out.files.begin(), out.files.end(), included) == out.files.end())
      append_file(dir, included, out, depth + 1);
    out.text += "#line " + std::to_string(line_no + 1) + " " + std::to_string(number) + "\n";
  }
}

}  // namespace

fs::path resolve_shader_dir(const fs::path& configured) {
  if (!configured.empty()) return configured;
  if (const char* env = std::getenv("COLONFLAT_SHADER_DIR"); env && *env) return env;
  return COLONFLAT_SHADER_DIR;
}

ShaderSource load_shader(const fs::path& dir, const std::string& name,
                         const std::vector<std::string>& defines) {
  ShaderSource out;
  out.text = "#version 450 core\n";
  for (const std::string& d : defines) out.text += "#define " + d + "\n";
  append_file(dir, name, out, 0);
  return out;
}

}  // namespace colonflat::render::detail
