#pragma once
// dicom3tools' IOD validator on a written file: its "Error" lines (warnings are not failures).
#include <array>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

namespace colonflat::testing {

inline bool dciodvfy_installed() { return std::filesystem::exists("/usr/bin/dciodvfy"); }

/// The lines of `dciodvfy FILE` that report an error; its whole output goes to `output`.
inline std::string dciodvfy_errors(const std::filesystem::path& file,
                                   std::string* output = nullptr) {
  const std::string command = "/usr/bin/dciodvfy '" + file.string() + "' 2>&1";
  std::string text;
  if (FILE* pipe = ::popen(command.c_str(), "r")) {
    std::array<char, 4096> buffer{};
    size_t n = 0;
    while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
      text.append(buffer.data(), n);
    ::pclose(pipe);
  }
  if (output) *output = text;
  std::istringstream lines(text);
  std::string line, errors;
  while (std::getline(lines, line))
    if (line.rfind("Error", 0) == 0) errors += line + "\n";
  return errors;
}

}  // namespace colonflat::testing
