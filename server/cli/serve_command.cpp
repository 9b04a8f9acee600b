// colonflat serve: the rendering service over HTTP until SIGTERM or SIGINT.
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "server/cli/commands.hpp"
#include "server/http/access.hpp"
#include "server/http/service.hpp"

namespace colonflat::cli {

namespace {

server::Service* running = nullptr;

void on_signal(int) {
  if (running) running->stop();  // httplib's stop only closes the listening socket: signal-safe
}

}  // namespace

Command add_serve_command(CLI::App& app) {
  auto config = std::make_shared<server::ServiceConfig>();
  auto import_root = std::make_shared<std::string>();
  auto upload_mb = std::make_shared<int64_t>(2048);
  CLI::App* cmd =
      app.add_subcommand("serve", "Serve studies: precompute jobs, IIIF tiles, linked views");
  cmd->add_option("--data", config->data_dir,
                  "Data directory: the study store and every study's files")
      ->required();
  cmd->add_option("--host", config->host, "Address to bind (default 127.0.0.1: loopback only)");
  cmd->add_option("--port", config->port, "Port (default 8080; 0: any free port, printed)");
  cmd->add_option("--import-root", *import_root, "Directory JSON {\"path\"} imports may read from");
  cmd->add_option("--workers", config->job_workers, "Concurrent precompute jobs (default 1)");
  cmd->add_option("--backend", config->render_backend, "Renderer: auto (default), gpu or cpu");
  cmd->add_option("--read-token", config->read_tokens,
                  "Bearer token allowed to view (repeatable; also $COLONFLAT_READ_TOKENS)");
  cmd->add_option(
      "--write-token", config->write_tokens,
      "Bearer token allowed to view and change (repeatable; also $COLONFLAT_WRITE_TOKENS)");
  cmd->add_option("--max-upload-mb", *upload_mb,
                  "Largest accepted request body, MiB (default 2048)");
  cmd->add_option("--tls-cert", config->tls_cert, "PEM certificate: serve HTTPS (with --tls-key)");
  cmd->add_option("--tls-key", config->tls_key, "PEM private key of --tls-cert");
  cmd->add_flag("!--no-access-log", config->access_log, "No per-request log lines on stderr");
  return [cmd, config, import_root, upload_mb]() -> int {
    if (!*cmd) return -1;
    config->import_root = *import_root;
    config->max_upload_bytes = *upload_mb << 20;
    for (auto [variable, tokens] : {std::pair{"COLONFLAT_READ_TOKENS", &config->read_tokens},
                                    std::pair{"COLONFLAT_WRITE_TOKENS", &config->write_tokens}})
      if (const char* value = std::getenv(variable))
        for (auto& t : server::split_tokens(value)) tokens->push_back(t);
    server::Service service(*config);
    if (!service.bind()) {
      std::cerr << "colonflat serve: cannot bind " << config->host << ":" << config->port << "\n";
      return 3;
    }
    running = &service;
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    std::cout << "colonflat serve: listening on " << (config->tls_cert.empty() ? "http" : "https")
              << "://" << config->host << ":" << service.port() << "/ (data "
              << config->data_dir.string() << ")" << std::endl;
    if (config->read_tokens.empty() && config->write_tokens.empty())
      std::cout << "colonflat serve: no tokens configured: only loopback clients are served"
                << std::endl;
    service.serve();
    running = nullptr;
    std::cout << "colonflat serve: stopped" << std::endl;
    return 0;
  };
}

}  // namespace colonflat::cli
