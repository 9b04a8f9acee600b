#pragma once
// A real Orthanc PACS (Debian's /usr/sbin/Orthanc with the DICOMweb plugin) on a free loopback
// port, with its storage in a temporary directory: started in the constructor (waits until its
// REST API answers), killed in the destructor. Tests skip when Orthanc is not installed.
#include <httplib.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <fcntl.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/server_process.hpp"

namespace colonflat::testing {

inline constexpr const char* kOrthancExecutable = "/usr/sbin/Orthanc";

inline bool orthanc_installed() { return std::filesystem::exists(kOrthancExecutable); }

class OrthancProcess {
 public:
  /// `dir`: an empty directory for the configuration, the index and the storage.
  explicit OrthancProcess(const std::filesystem::path& dir) : port_(free_port()) {
    const nlohmann::json config = {{"Name", "colonflat-test"},
                                   {"StorageDirectory", (dir / "storage").string()},
                                   {"IndexDirectory", (dir / "index").string()},
                                   {"HttpPort", port_},
                                   {"DicomServerEnabled", false},
                                   {"RemoteAccessAllowed", false},
                                   {"AuthenticationEnabled", false},
                                   {"Plugins", {plugin_path()}},
                                   {"DicomWeb", {{"Enable", true}, {"Root", "/dicom-web/"}}}};
    const std::filesystem::path file = dir / "orthanc.json";
    std::ofstream(file) << config.dump(2);
    std::string exe = kOrthancExecutable, arg = file.string();
    std::vector<char*> argv = {exe.data(), arg.data(), nullptr};
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    // Orthanc logs every request on stderr: keep it with the test's files, not in ctest's output.
    posix_spawn_file_actions_addopen(&actions, 2, (dir / "orthanc.log").c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int rc = ::posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) throw std::runtime_error("cannot start Orthanc");
    wait_until_answering(dir);
  }
  ~OrthancProcess() {
    if (pid_ < 0) return;
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  OrthancProcess(const OrthancProcess&) = delete;
  OrthancProcess& operator=(const OrthancProcess&) = delete;

  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] std::string dicomweb_url() const {
    return "http://127.0.0.1:" + std::to_string(port_) + "/dicom-web";
  }
  [[nodiscard]] httplib::Client client() const {
    httplib::Client c("http://127.0.0.1:" + std::to_string(port_));
    c.set_read_timeout(120, 0);
    return c;
  }

  /// Uploads every file of `dir` through REST `POST /instances`; returns the count stored.
  int upload_directory(const std::filesystem::path& dir) const {
    httplib::Client c = client();
    int stored = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      std::ifstream in(entry.path(), std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), {});
      auto r = c.Post("/instances", bytes, "application/dicom");
      if (r && r->status == 200) ++stored;
    }
    return stored;
  }

  /// GET of a REST path as JSON (null if it fails).
  [[nodiscard]] nlohmann::json get_json(const std::string& path) const {
    auto r = client().Get(path);
    if (!r || r->status != 200) return nullptr;
    return nlohmann::json::parse(r->body, nullptr, false);
  }

 private:
  static std::string plugin_path() {
    for (const char* p : {"/usr/share/orthanc/plugins/libOrthancDicomWeb.so",
                          "/usr/lib/orthanc/libOrthancDicomWeb.so.1.7"})
      if (std::filesystem::exists(p)) return p;
    return "/usr/share/orthanc/plugins";
  }

  void wait_until_answering(const std::filesystem::path& dir) {
    httplib::Client c = client();
    c.set_connection_timeout(1, 0);
    for (int i = 0; i < 300; ++i) {
      if (auto r = c.Get("/system"); r && r->status == 200) return;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("Orthanc exited at start; see " + (dir / "orthanc.log").string());
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    throw std::runtime_error("Orthanc did not answer within 30 s");
  }

  int port_;
  pid_t pid_ = -1;
};

}  // namespace colonflat::testing
