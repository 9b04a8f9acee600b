#pragma once
// Runs the colonflat executable as a user would, capturing exit status and output.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace colonflat::testing {

struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};

/// Runs `COLONFLAT_CLI args` through the shell; `args` must already be quoted.
inline CommandResult run_colonflat(const std::string& args) {
  const std::string command = std::string("'") + COLONFLAT_CLI + "' " + args + " 2>&1 < /dev/null";
  CommandResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer{};
  size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

}  // namespace colonflat::testing
