#pragma once
// The rendering service: HTTP (cpp-httplib) in front of the study store, the precompute jobs and
// the render stage. Translates requests to core/ calls; holds no geometry.
#include <atomic>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace colonflat::server {

/// $COLONFLAT_WEB_DIR if set, else the build tree's web/ (the COLONFLAT_WEB_DIR definition).
std::filesystem::path default_web_dir();

struct ServiceConfig {
  std::filesystem::path data_dir;
  std::string host = "127.0.0.1";
  int port = 8080;  ///< 0: any free port (see Service::port())
  /// JSON imports ({"path": …}) must lie under this directory; empty: path imports are refused.
  std::filesystem::path import_root;
  int job_workers = 1;
  int http_threads = 64;  ///< keep-alive connections each hold one
  int keep_alive_timeout_s = 2;
  int64_t max_upload_bytes = int64_t(2) << 30;
  std::string render_backend = "auto";  ///< auto | gpu | cpu
  /// render::RendererOptions::software_cpu_from_mm_per_pixel: on llvmpipe, tiles this coarse
  /// (mm a pixel) or coarser render on the CPU ray caster; 0 (the default): never.
  double software_cpu_tiles_from_mm = 0;
  /// render::RendererOptions::flat_surface_image: coarse tiles read their wall points from a grid
  /// resampled from the flat mesh instead of rasterising it.
  bool flat_surface_image = true;
  /// Bearer tokens (read: viewing; write: also uploads, deletes). None: loopback clients only.
  std::vector<std::string> read_tokens, write_tokens;
  /// Renders at once over all open studies (each renderer draws on its GPU and its CPU ray
  /// caster at the same time), and requests that may wait for one; past that: 503 + Retry-After.
  int render_slots = 2;
  int render_queue = 256;
  size_t tile_cache_bytes = size_t(256) << 20;
  /// Studies kept open for viewing (each holds its CT, scene and renderer: ~0.1-1 GB); the least
  /// recently used one is closed when another is opened, and reopens on its next request.
  int max_open_studies = 4;
  /// The viewer's built files, served at `/` (empty or without index.html: API only).
  std::filesystem::path web_dir = default_web_dir();
  bool access_log = true;  ///< one line per request on stderr: method, path, status, ms
  /// PACS endpoints, "NAME=URL" (the DICOMweb root), and their credentials "NAME=USER:PASSWORD";
  /// requests name an endpoint, never give a URL or credentials.
  std::vector<std::string> dicomweb, dicomweb_auth;
  /// HTTPS when both are given (PEM files); otherwise plain HTTP, e.g. behind a TLS proxy.
  std::filesystem::path tls_cert, tls_key;
};

class Service {
 public:
  /// Opens the store, recovers interrupted jobs and prepares the routes. Throws IoError, and
  /// InvalidInputError for a malformed --dicomweb or --dicomweb-auth, an unknown backend or
  /// impossible render slots.
  explicit Service(ServiceConfig config);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  /// Binds and serves until stop(); returns false if it could not bind.
  bool run();
  /// Binds first (so that port() is known), then serves in the calling thread.
  bool bind();
  void serve();
  /// Stops accepting, finishes in-flight responses and stops the job workers.
  void stop();
  [[nodiscard]] int port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace colonflat::server
