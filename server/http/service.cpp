#include "server/http/service.hpp"

#include <iostream>

#include <sys/socket.h>

#include "core/common/errors.hpp"
#include "server/http/problem.hpp"
#include "server/http/routes/routes.hpp"
#include "server/http/service_context.hpp"

namespace colonflat::server {
namespace fs = std::filesystem;

// Plain HTTP, or HTTPS with the configured certificate (cpp-httplib's OpenSSL server).
std::unique_ptr<httplib::Server> make_server(const ServiceConfig& c) {
  if (c.tls_cert.empty() != c.tls_key.empty())
    throw InvalidInputError("TLS needs both a certificate and its private key");
  if (c.tls_cert.empty()) return std::make_unique<httplib::Server>();
  auto tls = std::make_unique<httplib::SSLServer>(c.tls_cert.c_str(), c.tls_key.c_str());
  if (!tls->is_valid())
    throw IoError("TLS: cannot load the certificate " + c.tls_cert.string() + " or its key " +
                  c.tls_key.string());
  return tls;
}

struct Service::Impl {
  int listen_socket = -1;
  std::unique_ptr<httplib::Server> server;
  httplib::Server& http;
  ServiceContext ctx;  // after the server: its workers stop before the routes go

  explicit Impl(ServiceConfig c) : server(make_server(c)), http(*server), ctx(std::move(c)) {
    ctx.recover();
    guard();
    http.set_exception_handler([](const httplib::Request&, httplib::Response& res,
                                  std::exception_ptr ep) { send_problem_for(res, ep); });
    mount_operation_routes(http, ctx);
    mount_study_routes(http, ctx);
    mount_iiif_routes(http, ctx);
    mount_view_routes(http, ctx);
    mount_annotation_routes(http, ctx);
    mount_report_routes(http, ctx);
    mount_dicomweb_routes(http, ctx);
    mount_exam_routes(http, ctx);
    mount_viewer();
  }

  // Before any route: CORS preflight, then the access policy; after every response: the
  // metrics and the access log (ids and paths only, never patient data).
  void guard() {
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      ctx.metrics.request_started();
      if (req.method == "OPTIONS") {
        res.set_header("Access-Control-Allow-Methods", "GET, POST, PUT, DELETE, OPTIONS");
        res.set_header("Access-Control-Allow-Headers",
                       "Authorization, Content-Type, If-None-Match");
        res.status = 204;
        return httplib::Server::HandlerResponse::Handled;
      }
      if (req.path == "/healthz" || req.path == "/readyz" || is_viewer_file(req.path))
        return httplib::Server::HandlerResponse::Unhandled;
      const int status =
          ctx.access.check(req.method, req.get_header_value("Authorization"), req.remote_addr);
      if (status == 0) return httplib::Server::HandlerResponse::Unhandled;
      if (status == 401) res.set_header("WWW-Authenticate", "Bearer");
      send_problem(res, status,
                   status == 401 ? "a bearer token is required (Authorization: Bearer …)"
                   : ctx.access.open_to_loopback_only()
                       ? "no tokens are configured: only loopback clients are served"
                       : "this token may only read");
      return httplib::Server::HandlerResponse::Handled;
    });
    // cpp-httplib's own refusals (413 over the payload limit, 404 no route, 400 malformed
    // requests) come without a body: give them a problem too.
    http.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
      if (!res.body.empty()) return;
      const std::string detail = res.status == 413   ? "the request body is over the upload limit"
                                 : res.status == 404 ? "no route for " + req.method + " " + req.path
                                                     : "the request was refused";
      send_problem(res, res.status, detail);
    });
    http.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
      const double ms = ctx.metrics.request_finished(route_kind(req.path), res.status);
      if (ctx.config.access_log)
        std::cerr << req.method << " " << req.path << " " << res.status << " " << int(ms)
                  << " ms\n";
    });
  }

  static std::string route_kind(const std::string& path) {
    if (path.rfind("/iiif/", 0) == 0)
      return path.size() > 10 && path.compare(path.size() - 10, 10, "/info.json") == 0
                 ? "iiif_info"
                 : "iiif_tile";
    for (const char* view : {"/view3d", "/mpr", "/overview"})
      if (path.find(view) != std::string::npos) return "view";
    if (path.rfind("/api/", 0) == 0) return "api";
    return "other";
  }

  // The viewer's own files hold no study data: public, so that a reader can load it and then
  // type a token. Everything under /api, /iiif and /metrics stays guarded.
  static bool is_viewer_file(const std::string& path) {
    for (const char* guarded : {"/api/", "/iiif/", "/metrics"})
      if (path.rfind(guarded, 0) == 0) return false;
    return true;
  }

  void mount_viewer() {
    const fs::path dir = ctx.config.web_dir;
    if (dir.empty() || !fs::is_regular_file(dir / "index.html")) {
      std::cerr << "colonflat serve: no viewer at '" << dir.string()
                << "' (index.html missing): serving the API only\n";
      return;
    }
    http.set_mount_point("/", dir.string());
    http.set_file_extension_and_mimetype_mapping("mjs", "text/javascript");
    http.set_file_extension_and_mimetype_mapping("map", "application/json");
    // The viewer changes with the server: revalidate rather than run a stale copy.
    http.set_file_request_handler([](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-cache");
    });
  }
};

std::filesystem::path default_web_dir() {
  if (const char* env = std::getenv("COLONFLAT_WEB_DIR"); env && *env) return env;
  return COLONFLAT_WEB_DIR;
}

Service::Service(ServiceConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {
  auto& http = impl_->http;
  const int threads = std::max(8, impl_->ctx.config.http_threads);
  http.new_task_queue = [threads] { return new httplib::ThreadPool(size_t(threads)); };
  http.set_keep_alive_timeout(impl_->ctx.config.keep_alive_timeout_s);
  // The default closes a connection after 5 requests: a viewer fetching hundreds of tiles would
  // reconnect all the time.
  http.set_keep_alive_max_count(100000);
  // cpp-httplib writes the headers and the body separately: with Nagle on, the body waits for the
  // peer's delayed ACK (40 ms), which was the whole p95/p99 tail of cached tiles.
  http.set_tcp_nodelay(true);
  // The library's default sets SO_REUSEPORT, which lets a second server bind the same port and
  // silently take half of the connections; SO_REUSEADDR alone still allows a quick restart.
  http.set_socket_options([impl = impl_.get()](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (impl->listen_socket < 0) impl->listen_socket = sock;
  });
  http.set_default_headers({{"Access-Control-Allow-Origin", "*"}});  // IIIF level 1 needs CORS
  http.set_payload_max_length(size_t(impl_->ctx.config.max_upload_bytes));
  http.set_read_timeout(30, 0);
  http.set_write_timeout(30, 0);
}

Service::~Service() { stop(); }

bool Service::bind() {
  auto& c = impl_->ctx.config;
  bool bound = false;
  if (c.port == 0) {
    c.port = impl_->http.bind_to_any_port(c.host);
    bound = c.port > 0;
  } else {
    bound = impl_->http.bind_to_port(c.host, c.port);
  }
  // cpp-httplib listens with a backlog of 5: when 64 clients connect at once the kernel drops
  // handshakes past it, and their first requests wait for a retransmit (0.2-1 s, the cached
  // tiles' p99). Listening again on a listening socket only resizes its queue.
  if (bound && impl_->listen_socket >= 0) ::listen(impl_->listen_socket, 1024);
  return bound;
}

void Service::serve() { impl_->http.listen_after_bind(); }

bool Service::run() {
  if (!bind()) return false;
  serve();
  return true;
}

void Service::stop() { impl_->http.stop(); }

int Service::port() const { return impl_->ctx.config.port; }

}  // namespace colonflat::server
