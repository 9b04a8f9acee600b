// Docker cannot run on the development machines, so check what can be checked: every file the
// Dockerfile copies from the build context exists, and it installs through the project's script.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace {
namespace fs = std::filesystem;

const fs::path kRepo = COLONFLAT_SOURCE_DIR;

TEST(Dockerfile, CopiesOnlyFilesThatExistAndUsesTheInstallScript) {
  std::ifstream in(kRepo / "docker" / "Dockerfile");
  ASSERT_TRUE(in) << kRepo;
  std::string line;
  int copies = 0;
  bool uses_script = false;
  while (std::getline(in, line)) {
    uses_script = uses_script || line.find("install-deps.sh") != std::string::npos;
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word != "COPY") continue;
    std::vector<std::string> args;
    while (words >> word) args.push_back(word);
    if (!args.empty() && args.front().rfind("--from=", 0) == 0) continue;  // from another stage
    ASSERT_GE(args.size(), 2u) << line;
    for (size_t n = 0; n + 1 < args.size(); ++n) {
      EXPECT_TRUE(fs::exists(kRepo / args[n])) << "Dockerfile copies missing " << args[n];
      ++copies;
    }
  }
  EXPECT_GT(copies, 5);
  EXPECT_TRUE(uses_script);
}

}  // namespace
