// colonflat serve: the rendering service over HTTP until SIGTERM or SIGINT.
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "server/cli/commands.hpp"
#include "server/http/access.hpp"
#include "server/http/service.hpp"

namespace colonflat::cli {

namespace {

server::Service* running = nullptr;

void on_signal(int) {
  if (running) running->stop();  // httplib's stop only closes the listening socket: signal-safe
}

// A --config file is a JSON object whose keys are the long option names ("port", "write-token":
// [...], "access-log": false). Each value goes through the option's own parser; an option also
// given on the command line keeps the command line's value. Throws InvalidInputError naming the
// file and the key.
void apply_config_file(CLI::App& cmd, const std::string& path, bool& access_log) {
  using nlohmann::json;
  json file;
  try {
    file = json::parse(read_file_bytes(path));
  } catch (const json::exception& e) {
    throw InvalidInputError(path + ": not JSON (" + e.what() + ")");
  }
  if (!file.is_object()) throw InvalidInputError(path + ": the config must be a JSON object");
  for (const auto& [key, value] : file.items()) {
    const std::string where = path + ": \"" + key + "\"";
    if (key == "access-log") {
      if (!value.is_boolean()) throw InvalidInputError(where + " must be true or false");
      if (cmd.get_option("--no-access-log")->count() == 0) access_log = value.get<bool>();
      continue;
    }
    CLI::Option* option = nullptr;
    try {
      if (key != "config" && key != "no-access-log") option = cmd.get_option("--" + key);
    } catch (const CLI::OptionNotFound&) {
    }
    if (!option) throw InvalidInputError(where + " is not an option of colonflat serve");
    if (option->count() > 0) continue;
    if (value.is_array() && option->get_expected_max() <= 1)
      throw InvalidInputError(where + " takes one value, not a list");
    for (const json& item : value.is_array() ? value : json::array({value})) {
      if (item.is_object() || item.is_array() || item.is_null())
        throw InvalidInputError(where + " must be a string, a number or a list of them");
      option->add_result(item.is_string() ? item.get<std::string>() : item.dump());
    }
    try {
      option->run_callback();
    } catch (const CLI::Error& e) {
      throw InvalidInputError(where + ": " + e.what());
    }
  }
}

}  // namespace

Command add_serve_command(CLI::App& app) {
  auto config = std::make_shared<server::ServiceConfig>();
  auto import_root = std::make_shared<std::string>();
  auto upload_mb = std::make_shared<int64_t>(2048);
  auto cache_mb = std::make_shared<int64_t>(256);
  CLI::App* cmd =
      app.add_subcommand("serve", "Serve studies: precompute jobs, IIIF tiles, linked views");
  cmd->add_option("--data", config->data_dir,
                  "Data directory: the study store and every study's files (required)");
  cmd->add_option("--host", config->host, "Address to bind (default 127.0.0.1: loopback only)");
  cmd->add_option("--port", config->port, "Port (default 8080; 0: any free port, printed)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--import-root", *import_root, "Directory JSON {\"path\"} imports may read from");
  cmd->add_option("--workers", config->job_workers, "Concurrent precompute jobs (default 1)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--backend", config->render_backend, "Renderer: auto (default), gpu or cpu")
      ->check(CLI::IsMember({"auto", "gpu", "cpu"}));
  cmd->add_option("--software-cpu-tiles-from", config->software_cpu_tiles_from_mm,
                  "On a software GPU (llvmpipe), tiles of at least this many mm a pixel render on "
                  "the CPU ray caster beside it (default 0: never)")
      ->check(CLI::Range(0.0, 1000.0));
  cmd->add_option("--flat-surface-image", config->flat_surface_image,
                  "Tiles of 0.25 mm a pixel or coarser read wall points from a grid resampled "
                  "from the flat mesh instead of rasterising it (default true)");
  cmd->add_option("--render-slots", config->render_slots,
                  "Renders at once over all studies (default 2: a renderer's GPU and CPU lanes)")
      ->check(CLI::Range(1, 256));
  cmd->add_option("--render-queue", config->render_queue,
                  "Requests that may wait for a render; more get 503 + Retry-After (default 256)")
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--read-token", config->read_tokens,
                  "Bearer token allowed to view (repeatable; also $COLONFLAT_READ_TOKENS)");
  cmd->add_option(
      "--write-token", config->write_tokens,
      "Bearer token allowed to view and change (repeatable; also $COLONFLAT_WRITE_TOKENS)");
  cmd->add_option("--max-upload-mb", *upload_mb,
                  "Largest accepted request body, MiB (default 2048)")
      ->check(CLI::Range(int64_t(1), int64_t(1) << 20));
  cmd->add_option("--tls-cert", config->tls_cert, "PEM certificate: serve HTTPS (with --tls-key)");
  cmd->add_option("--tls-key", config->tls_key, "PEM private key of --tls-cert");
  cmd->add_flag("!--no-access-log", config->access_log, "No per-request log lines on stderr");
  cmd->add_option("--web", config->web_dir,
                  "The viewer's files, served at / (default: $COLONFLAT_WEB_DIR or build/web)");
  cmd->add_option("--http-threads", config->http_threads,
                  "HTTP workers, one per keep-alive connection (default 64, at least 8)")
      ->check(CLI::Range(8, 4096));
  cmd->add_option("--tile-cache-mb", *cache_mb, "Rendered tiles kept in memory, MiB (default 256)")
      ->check(CLI::Range(int64_t(1), int64_t(1) << 20));
  cmd->add_option("--max-open-studies", config->max_open_studies,
                  "Studies kept open for viewing; the least recently used closes (default 4)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--dicomweb", config->dicomweb,
                  "PACS DICOMweb root NAME=URL, e.g. pacs=http://127.0.0.1:8042/dicom-web "
                  "(repeatable; requests name the PACS)");
  // Credentials never come in requests and are never logged; a config file keeps them off `ps`.
  cmd->add_option(
      "--dicomweb-auth", config->dicomweb_auth,
      "HTTP basic credentials of a --dicomweb endpoint, NAME=USER:PASSWORD (repeatable; "
      "better in --config)");
  auto config_file = std::make_shared<std::string>();
  // Tokens belong in a file rather than on a command line that `ps` shows.
  cmd->add_option("--config", *config_file,
                  "JSON object of these options by long name, e.g. {\"port\": 8080, "
                  "\"write-token\": [\"…\"]}; the command line wins")
      ->check(CLI::ExistingFile);
  return [cmd, config, import_root, upload_mb, cache_mb, config_file]() -> int {
    if (!*cmd) return -1;
    if (!config_file->empty()) apply_config_file(*cmd, *config_file, config->access_log);
    if (config->data_dir.empty())
      throw InvalidInputError("colonflat serve needs --data DIR (or \"data\" in --config)");
    config->import_root = *import_root;
    config->max_upload_bytes = *upload_mb << 20;
    config->tile_cache_bytes = size_t(*cache_mb) << 20;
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
