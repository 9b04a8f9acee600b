// Docker cannot run on the development machines, so check what can be checked without it: the
// Dockerfile copies only files that exist, installs packages only through the project's script
// (both stages), runs as a non-root user with a health check its image can execute, a data
// volume and the service's port; compose builds that Dockerfile and wires an Orthanc PACS.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

namespace {
namespace fs = std::filesystem;

const fs::path kRepo = COLONFLAT_SOURCE_DIR;

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  EXPECT_TRUE(in) << p;
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Instruction {
  std::string keyword, args;
};

// The Dockerfile's instructions, continuation lines joined and comments dropped.
std::vector<Instruction> dockerfile() {
  std::istringstream in(read_text(kRepo / "docker" / "Dockerfile"));
  std::vector<Instruction> out;
  std::string line, joined;
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    joined += line.substr(first);
    if (!joined.empty() && joined.back() == '\\') {
      joined.back() = ' ';
      continue;
    }
    const auto space = joined.find(' ');
    out.push_back(
        {joined.substr(0, space), space == std::string::npos ? "" : joined.substr(space + 1)});
    joined.clear();
  }
  return out;
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  for (std::string word; in >> word;) w.push_back(word);
  return w;
}

// A bash array of scripts/install-deps.sh, e.g. RUNTIME_PACKAGES, comments dropped.
std::vector<std::string> install_list(const std::string& name) {
  const std::string script = read_text(kRepo / "scripts" / "install-deps.sh");
  const auto start = script.find(name + "=(");
  if (start == std::string::npos) return {};
  const auto end = script.find(')', start);
  std::vector<std::string> packages;
  std::istringstream lines(script.substr(start + name.size() + 2, end - start - name.size() - 2));
  for (std::string line; std::getline(lines, line);)
    for (const auto& w : words(line.substr(0, line.find('#')))) packages.push_back(w);
  return packages;
}

// compose.yaml's services: each top-level key under `services:` and the text of its block.
std::map<std::string, std::string> compose_services() {
  std::istringstream in(read_text(kRepo / "docker" / "compose.yaml"));
  std::map<std::string, std::string> services;
  std::string line, current;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.rfind("services:", 0) == 0) {
      inside = true;
      continue;
    }
    if (!line.empty() && line[0] != ' ' && line[0] != '#') inside = false;
    if (!inside) continue;
    if (line.size() > 2 && line.rfind("  ", 0) == 0 && line[2] != ' ' && line[2] != '#') {
      current = line.substr(2, line.find(':') - 2);
      services[current];
    } else if (!current.empty()) {
      services[current] += line + "\n";
    }
  }
  return services;
}

TEST(Dockerfile, CopiesOnlyFilesThatExist) {
  int copies = 0;
  for (const auto& i : dockerfile()) {
    if (i.keyword != "COPY") continue;
    auto args = words(i.args);
    if (!args.empty() && args.front().rfind("--from=", 0) == 0) continue;  // another stage's
    ASSERT_GE(args.size(), 2u) << i.args;
    for (size_t n = 0; n + 1 < args.size(); ++n, ++copies)
      EXPECT_TRUE(fs::exists(kRepo / args[n])) << "Dockerfile copies missing " << args[n];
  }
  EXPECT_GT(copies, 5);
}

TEST(Dockerfile, TheImageServesTheAssembledViewerAndTheShaders) {
  bool viewer_copied = false, viewer_env = false, shader_env = false;
  for (const auto& i : dockerfile()) {
    if (i.keyword == "COPY" && i.args.find("--from=build /src/build/web ") != std::string::npos)
      viewer_copied = true;  // build/web is web/src plus OpenSeadragon (web/CMakeLists.txt)
    if (i.keyword == "ENV") {
      viewer_env |= i.args.find("COLONFLAT_WEB_DIR=") != std::string::npos;
      shader_env |= i.args.find("COLONFLAT_SHADER_DIR=") != std::string::npos;
    }
    if (i.keyword == "RUN" && i.args.find("cmake --build") != std::string::npos)
      EXPECT_NE(i.args.find("colonflat_web"), std::string::npos) << "the viewer is not built";
  }
  EXPECT_TRUE(viewer_copied);
  EXPECT_TRUE(viewer_env);
  EXPECT_TRUE(shader_env);
}

TEST(Dockerfile, BothStagesInstallThroughTheScriptAndNothingElse) {
  int stages = 0, build_installs = 0, runtime_installs = 0;
  for (const auto& i : dockerfile()) {
    if (i.keyword == "FROM") {
      ++stages;
      EXPECT_EQ(i.args.rfind("debian:12", 0), 0u) << i.args;
    }
    if (i.keyword != "RUN") continue;
    for (const char* installer : {"apt-get install", "apt install", "npm install"})
      EXPECT_TRUE(i.args.find(installer) == std::string::npos)
          << "packages must come from scripts/install-deps.sh: RUN " << i.args;
    if (i.args.find("install-deps.sh --runtime") != std::string::npos)
      ++runtime_installs;
    else if (i.args.find("install-deps.sh") != std::string::npos)
      ++build_installs;
  }
  EXPECT_EQ(stages, 2);
  EXPECT_EQ(build_installs, 1);
  EXPECT_EQ(runtime_installs, 1);
}

TEST(Dockerfile, RunsTheServiceAsANonRootUserWithAHealthCheckAndADataVolume) {
  std::map<std::string, std::string> last;  // of the final stage
  for (const auto& i : dockerfile()) {
    if (i.keyword == "FROM") last.clear();
    last[i.keyword] = i.args;
  }
  ASSERT_TRUE(last.count("USER"));
  EXPECT_NE(last["USER"], "root");
  EXPECT_NE(last["USER"], "0");
  ASSERT_TRUE(last.count("VOLUME"));
  EXPECT_NE(last["VOLUME"].find("/var/lib/colonflat/data"), std::string::npos);
  ASSERT_TRUE(last.count("EXPOSE"));
  EXPECT_EQ(last["EXPOSE"], "8080");
  ASSERT_TRUE(last.count("CMD"));
  for (const char* arg : {"\"serve\"", "\"/var/lib/colonflat/data\"", "\"0.0.0.0\"", "\"8080\""})
    EXPECT_NE(last["CMD"].find(arg), std::string::npos) << arg << " in " << last["CMD"];
  ASSERT_TRUE(last.count("HEALTHCHECK"));
  const std::string& health = last["HEALTHCHECK"];
  EXPECT_NE(health.find("/healthz"), std::string::npos) << health;
  // The health check's tool must be installed in the runtime image, by the script.
  std::smatch tool;
  ASSERT_TRUE(std::regex_search(health, tool, std::regex(R"(CMD \[\s*"([^"]+)\")"))) << health;
  const auto runtime = install_list("RUNTIME_PACKAGES");
  ASSERT_FALSE(runtime.empty());
  EXPECT_TRUE(std::find(runtime.begin(), runtime.end(), tool[1].str()) != runtime.end())
      << "the health check runs " << tool[1] << ", which is not in RUNTIME_PACKAGES";
}

TEST(Dockerfile, TheBuildContextLeavesOutBuildsModulesAndGit) {
  const std::string ignore = read_text(kRepo / ".dockerignore");
  for (const char* entry : {".git", "build", "node_modules"})
    EXPECT_NE(ignore.find(entry), std::string::npos) << entry;
}

TEST(Compose, BuildsTheDockerfileAndWiresAnOrthancWithDicomWeb) {
  const auto services = compose_services();
  ASSERT_TRUE(services.count("colonflat")) << "services: " << services.size();
  ASSERT_TRUE(services.count("orthanc"));
  const std::string& app = services.at("colonflat");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(app, m, std::regex(R"(context:\s*(\S+))")));
  const fs::path context = kRepo / "docker" / m[1].str();
  ASSERT_TRUE(std::regex_search(app, m, std::regex(R"(dockerfile:\s*(\S+))")));
  EXPECT_TRUE(fs::exists(context / m[1].str())) << context / m[1].str();
  EXPECT_TRUE(fs::equivalent(context / m[1].str(), kRepo / "docker" / "Dockerfile"));
  EXPECT_NE(app.find("pacs=http://orthanc:8042/dicom-web/"), std::string::npos) << app;
  EXPECT_NE(app.find("COLONFLAT_READ_TOKENS"), std::string::npos);
  EXPECT_NE(app.find("/var/lib/colonflat/data"), std::string::npos);
  const std::string& pacs = services.at("orthanc");
  EXPECT_TRUE(std::regex_search(
      pacs, std::regex(R"(image:\s*(orthancteam/orthanc|jodogne/orthanc-plugins))")))
      << pacs;
  EXPECT_NE(pacs.find("DICOM_WEB_PLUGIN_ENABLED: \"true\""), std::string::npos) << pacs;
  // Every published port is on the host's loopback.
  for (const auto& [name, block] : services) {
    std::istringstream lines(block);
    bool in_ports = false;
    for (std::string line; std::getline(lines, line);) {
      if (line.find("ports:") != std::string::npos) {
        in_ports = true;
        continue;
      }
      if (in_ports && line.find("- ") == std::string::npos) in_ports = false;
      if (in_ports) EXPECT_NE(line.find("\"127.0.0.1:"), std::string::npos) << name << ": " << line;
    }
  }
}

}  // namespace
