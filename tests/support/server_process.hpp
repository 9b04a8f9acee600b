#pragma once
// A real `colonflat serve` process on a free loopback port, for the HTTP integration tests:
// started in the constructor (waits until /healthz answers), stopped with SIGTERM (then SIGKILL)
// in the destructor or by kill().
#include <httplib.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace colonflat::testing {

/// A port that was free a moment ago (bound to 0 and released).
inline int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(fd);
  return ntohs(addr.sin_port);
}

class ServerProcess {
 public:
  /// `tls`: the server was given a certificate; the clients speak HTTPS without verifying it.
  explicit ServerProcess(std::vector<std::string> args, bool tls = false)
      : port_(free_port()), tls_(tls) {
    args.insert(args.begin(), {COLONFLAT_CLI, "serve", "--port", std::to_string(port_)});
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (::posix_spawn(&pid_, COLONFLAT_CLI, nullptr, nullptr, argv.data(), environ) != 0)
      throw std::runtime_error("cannot start colonflat serve");
    httplib::Client client = this->client();
    client.set_connection_timeout(1, 0);
    for (int i = 0; i < 300; ++i) {
      if (auto r = client.Get("/healthz"); r && r->status == 200) return;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("colonflat serve exited at start");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill(SIGKILL);
    throw std::runtime_error("colonflat serve did not answer /healthz within 15 s");
  }
  ~ServerProcess() { stop(); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] httplib::Client client() const {
    httplib::Client c((tls_ ? "https://127.0.0.1:" : "http://127.0.0.1:") + std::to_string(port_));
    c.set_read_timeout(120, 0);
    if (tls_) c.enable_server_certificate_verification(false);
    return c;
  }

  /// SIGTERM, up to 20 s for a graceful stop, then SIGKILL. Returns the exit status.
  int stop() {
    if (pid_ < 0) return 0;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 400; ++i) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return status;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return kill(SIGKILL);
  }
  /// Kills without warning (a crash); returns the wait status.
  int kill(int signal = SIGKILL) {
    if (pid_ < 0) return 0;
    ::kill(pid_, signal);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

 private:
  int port_;
  bool tls_ = false;
  pid_t pid_ = -1;
};

}  // namespace colonflat::testing
