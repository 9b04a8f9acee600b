#include "server/http/service.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>
#include <future>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>

#include <sys/socket.h>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/dicom_source.hpp"
#include "core/io/volume_io.hpp"
#include "core/render/flat_tiles.hpp"
#include "core/render/image_encoding.hpp"
#include "core/render/renderer.hpp"
#include "core/study/flat_ruler.hpp"
#include "core/study/linked_views.hpp"
#include "core/study/precompute.hpp"
#include "core/study/study_export.hpp"
#include "core/study/study_scene.hpp"
#include "server/dicomweb/dicomweb_client.hpp"
#include "server/dicomweb/pacs_source.hpp"
#include "server/http/access.hpp"
#include "server/http/iiif.hpp"
#include "server/http/metrics.hpp"
#include "server/http/problem.hpp"
#include "server/http/render_gate.hpp"
#include "server/http/tile_cache.hpp"
#include "server/jobs/job_runner.hpp"
#include "server/store/content_version.hpp"
#include "server/store/study_store.hpp"
#include "server/store/zip_import.hpp"

// After every Eigen header: httplib.h brings <resolv.h>, whose _res macro breaks Eigen.
#include <httplib.h>

namespace colonflat::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A study opened for viewing: its scenes and one renderer (its context and upload are kept).
struct OpenStudy {
  std::shared_ptr<const StudyView> view;
  std::unique_ptr<render::Renderer> renderer;
  render::FlatImageSize full;  ///< the IIIF image: render::flat_image_size of the rectangle
  std::string version;         ///< study_content_version: the flattening and the renderer
  uint64_t last_used = 0;      ///< Impl::open_clock at the latest request; guarded by open_mutex
};

// The record as the API shows it; `metrics` (from study.json) only when the study is ready.
json record_json(const StudyRecord& r, const json& metrics) {
  json j = {{"id", r.id},
            {"status", to_string(r.status)},
            {"stage", r.stage},
            {"progress", r.progress},
            {"error", r.error},
            {"input_name", r.input_name},
            {"created_ms", r.created_ms},
            {"updated_ms", r.updated_ms},
            {"url", "/api/v1/studies/" + r.id},
            {"iiif", "/iiif/3/" + r.id + "/info.json"}};
  if (metrics.is_object()) j.update(metrics);
  return j;
}

double number_param(const httplib::Request& req, const char* name) {
  if (!req.has_param(name))
    throw InvalidInputError(std::string("missing query parameter '") + name + "'");
  const std::string text = req.get_param_value(name);
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v))
    throw InvalidInputError(std::string("query parameter '") + name + "' is not a number: '" +
                            text + "'");
  return v;
}

double number_param_or(const httplib::Request& req, const char* name, double fallback) {
  return req.has_param(name) ? number_param(req, name) : fallback;
}

void send_image(httplib::Response& res, const render::RgbaImage& image,
                render::ImageFormat format) {
  const std::vector<uint8_t> bytes = render::encode_image(image, format);
  res.set_content(std::string(bytes.begin(), bytes.end()), render::mime_type(format));
}

void send_json(httplib::Response& res, const json& body, int status = 200) {
  res.status = status;
  res.set_content(body.dump(), "application/json");
}

// The configured PACS endpoints by name. Throws InvalidInputError for a malformed or repeated one.
std::map<std::string, DicomWebEndpoint> pacs_endpoints(const ServiceConfig& c) {
  std::vector<DicomWebEndpoint> list;
  for (const auto& spec : c.dicomweb) list.push_back(parse_dicomweb_endpoint(spec));
  for (const auto& spec : c.dicomweb_auth) apply_dicomweb_auth(list, spec);
  std::map<std::string, DicomWebEndpoint> by_name;
  for (auto& e : list)
    if (!by_name.emplace(e.name, e).second)
      throw InvalidInputError("--dicomweb: the name '" + e.name + "' is given twice");
  return by_name;
}

// One line per finding for the report page: label, where along the colon, size, author.
std::vector<std::string> findings_lines(const std::vector<AnnotationRecord>& annotations) {
  std::vector<std::string> lines = {"colonflat findings: " + std::to_string(annotations.size())};
  const auto mm = [](const json& v) { return std::to_string(std::lround(v.get<double>())); };
  for (size_t n = 0; n < annotations.size(); ++n) {
    const json a = json::parse(annotations[n].body, nullptr, false);
    if (!a.is_object()) continue;
    std::string line = std::to_string(n + 1) + ". " + a.value("label", std::string("(no label)"));
    if (a.contains("arclength_mm")) line += ", " + mm(a["arclength_mm"]) + " mm from the rectum";
    if (a.contains("u") && a.contains("v"))
      line += " (flat u " + mm(a["u"]) + ", v " + mm(a["v"]) + " mm)";
    if (a.contains("size")) line += ", size " + mm(a["size"]["mm"]) + " mm";
    if (!a.value("author", std::string()).empty()) line += ", by " + a["author"].get<std::string>();
    lines.push_back(line);
  }
  if (annotations.empty()) lines.push_back("No findings were marked.");
  return lines;
}

// The PACS's STOW-RS reply as our API shows it: what was stored and what failed.
json stow_summary(const json& reply) {
  const auto sequence = [&](const char* tag) {
    json out = json::array();
    if (!reply.contains(tag) || !reply[tag].contains("Value")) return out;
    for (const json& item : reply[tag]["Value"]) {
      const auto value = [&](const char* t) {
        return item.contains(t) && item[t].contains("Value") ? item[t]["Value"][0] : json();
      };
      out.push_back({{"sop_class_uid", value("00081150")},
                     {"sop_instance_uid", value("00081155")},
                     {"retrieve_url", value("00081190")},
                     {"failure_reason", value("00081197")}});
    }
    return out;
  };
  return {{"stored", sequence("00081199")}, {"failed", sequence("00081198")}};
}

// A QIDO-RS series as our API lists it: identifiers and counts only, no patient attributes.
json series_summary(const json& dataset) {
  const auto value = [&](const char* tag) {
    return dataset.contains(tag) && dataset[tag].contains("Value") && !dataset[tag]["Value"].empty()
               ? dataset[tag]["Value"][0]
               : json();
  };
  return {{"study_uid", value("0020000D")},     {"series_uid", value("0020000E")},
          {"modality", value("00080060")},      {"description", value("0008103E")},
          {"series_number", value("00200011")}, {"instances", value("00201209")},
          {"study_date", value("00080020")},    {"study_description", value("00081030")}};
}

}  // namespace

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
  ServiceConfig config;
  int listen_socket = -1;
  std::unique_ptr<httplib::Server> server;
  httplib::Server& http;
  StudyStore store;
  std::map<std::string, DicomWebEndpoint> pacs;  // before jobs: their first stage reads it
  JobRunner jobs;
  TileCache tiles;
  Metrics metrics;
  AccessPolicy access;
  RenderGate render_gate;  // every draw passes it; encoding and I/O stay outside
  std::mutex open_mutex;
  std::map<std::string, std::shared_ptr<OpenStudy>> open;  // at most config.max_open_studies
  // Studies being opened, by one loader each; other requests for them wait on its future.
  // A forget_open (re-flatten, delete) during the load drops the entry: its loader then does not
  // cache what it read, which may be the old flattening.
  struct Loading {
    std::shared_future<std::shared_ptr<OpenStudy>> study;
    uint64_t ticket = 0;  // which load: the entry may be a later one's
  };
  std::map<std::string, Loading> loading;
  uint64_t load_tickets = 0;  // guarded by open_mutex
  uint64_t open_clock = 0;    // guarded by open_mutex
  std::atomic<uint64_t> studies_closed{0}, studies_opened{0};
  std::map<std::string, json> ready_metrics;  // study.json's summary, read once per ready study

  explicit Impl(ServiceConfig c)
      : config(std::move(c)),
        server(make_server(config)),
        http(*server),
        store(config.data_dir),
        pacs(pacs_endpoints(config)),
        jobs(store, config.job_workers,
             [this](const StudyRecord& r, const ProgressFn& p) { run_job(r, p); }),
        tiles(config.tile_cache_bytes),
        access{config.read_tokens, config.write_tokens},
        render_gate(config.render_slots, config.render_queue) {
    (void)render::parse_backend(
        config.render_backend);  // a wrong value fails the start, not a tile
    for (const auto& id : store.recover()) jobs.enqueue(id);
    guard();
    routes();
    mount_viewer();
  }

  // Before any route: CORS preflight, then the access policy; after every response: the
  // metrics and the access log (ids and paths only, never patient data).
  void guard() {
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      metrics.request_started();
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
          access.check(req.method, req.get_header_value("Authorization"), req.remote_addr);
      if (status == 0) return httplib::Server::HandlerResponse::Unhandled;
      if (status == 401) res.set_header("WWW-Authenticate", "Bearer");
      send_problem(res, status,
                   status == 401 ? "a bearer token is required (Authorization: Bearer …)"
                   : access.open_to_loopback_only()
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
      const double ms = metrics.request_finished(route_kind(req.path), res.status);
      if (config.access_log)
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

  json record(const StudyRecord& r) {
    if (r.status != StudyStatus::kReady) return record_json(r, json());
    std::lock_guard lock(open_mutex);
    auto it = ready_metrics.find(r.id);
    if (it == ready_metrics.end()) {
      json metrics = json::object();
      try {
        const json study = json::parse(read_file_bytes(store.study_dir(r.id) / "study.json"));
        for (const char* key : {"input", "colon_length_mm", "rectangle", "distortion", "segments",
                                "genus_before", "genus_after", "timings_s", "warnings"})
          if (study.contains(key)) metrics[key] = study[key];
      } catch (const std::exception&) {
        return record_json(r, {{"error", "study.json unreadable"}});  // not cached: may heal
      }
      it = ready_metrics.emplace(r.id, std::move(metrics)).first;
    }
    return record_json(r, it->second);
  }

  // Drops what the service keeps of a study that changes or goes: its open state, its metrics
  // and its cached tiles.
  void forget_open(const std::string& id) {
    std::shared_ptr<OpenStudy> closing;  // freed after the lock
    {
      std::lock_guard lock(open_mutex);
      if (auto it = open.find(id); it != open.end()) {
        closing = std::move(it->second);
        open.erase(it);
      }
      ready_metrics.erase(id);
      loading.erase(id);
    }
    tiles.erase_prefix(id + "/");
  }

  size_t open_count() {
    std::lock_guard lock(open_mutex);
    return open.size();
  }

  // The viewer's own files hold no study data: public, so that a reader can load it and then
  // type a token. Everything under /api, /iiif and /metrics stays guarded.
  static bool is_viewer_file(const std::string& path) {
    for (const char* guarded : {"/api/", "/iiif/", "/metrics"})
      if (path.rfind(guarded, 0) == 0) return false;
    return true;
  }

  void mount_viewer() {
    const fs::path dir = config.web_dir;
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

  // The study's viewing state, opened on first use; Error if it is not ready. A cold study loads
  // (CT read, context, upload: seconds) outside open_mutex, so that other studies' tiles go on;
  // concurrent requests for the same study wait for that one load and share its result or error.
  std::shared_ptr<OpenStudy> opened(const std::string& id) {
    std::promise<std::shared_ptr<OpenStudy>> promise;
    std::shared_future<std::shared_ptr<OpenStudy>> pending;  // another request's load
    uint64_t ticket = 0;                                     // this request's load
    {  // the hot path of every tile: no database query once the study is open
      std::lock_guard lock(open_mutex);
      if (auto it = open.find(id); it != open.end()) {
        it->second->last_used = ++open_clock;
        return it->second;
      }
      if (auto it = loading.find(id); it != loading.end())
        pending = it->second.study;
      else
        loading.emplace(id, Loading{promise.get_future().share(), ticket = ++load_tickets});
    }
    if (pending.valid()) return pending.get();  // its study, or its error
    try {
      std::shared_ptr<OpenStudy> s = load_study(id);
      std::shared_ptr<OpenStudy> evicted;  // freed after the lock: freeing a study takes time
      {
        std::lock_guard lock(open_mutex);
        if (still_loading(id, ticket)) {
          evicted = make_room();
          s->last_used = ++open_clock;
          open[id] = s;
          loading.erase(id);
        }
      }
      promise.set_value(s);
      return s;
    } catch (...) {
      {
        std::lock_guard lock(open_mutex);
        if (still_loading(id, ticket)) loading.erase(id);
      }
      promise.set_exception(std::current_exception());
      throw;
    }
  }

  // Whether `ticket`'s load of `id` is still the one registered (not forgotten meanwhile).
  // Needs open_mutex.
  bool still_loading(const std::string& id, uint64_t ticket) const {
    const auto it = loading.find(id);
    return it != loading.end() && it->second.ticket == ticket;
  }

  // The least recently used open study, taken out when the open studies are at their limit.
  // Needs open_mutex.
  std::shared_ptr<OpenStudy> make_room() {
    if (open.size() < size_t(std::max(1, config.max_open_studies))) return nullptr;
    auto oldest = std::min_element(open.begin(), open.end(), [](const auto& a, const auto& b) {
      return a.second->last_used < b.second->last_used;
    });
    std::shared_ptr<OpenStudy> evicted = std::move(oldest->second);
    open.erase(oldest);
    ++studies_closed;
    return evicted;
  }

  // Reads a ready study and prepares its renderer; no lock held.
  std::shared_ptr<OpenStudy> load_study(const std::string& id) {
    const auto record = store.get(id);
    if (!record) throw NotFound("no study '" + id + "'");
    if (record->status != StudyStatus::kReady)
      throw Conflict("study '" + id + "' is " + to_string(record->status) + ", not ready");
    ++studies_opened;
    auto s = std::make_shared<OpenStudy>();
    s->view = std::make_shared<const StudyView>(open_study(store.study_dir(id)));
    render::RendererOptions options;
    options.backend = render::parse_backend(config.render_backend);  // checked at start
    options.software_cpu_from_mm_per_pixel = config.software_cpu_tiles_from_mm;
    options.flat_surface_image = config.flat_surface_image;
    s->renderer = std::make_unique<render::Renderer>(options);
    const auto& mesh = s->view->segments.front().scene->mesh;
    s->renderer->set_scene(s->view->segments.front().scene);
    s->full = render::flat_image_size(mesh.width_mm, mesh.height_mm);
    s->version = study_content_version(
        store.study_dir(id), std::string(render::kRendererVersion) + "\n" + s->renderer->device());
    return s;
  }

  const StudySegmentView& segment(const OpenStudy& s) { return s.view->segments.front(); }

  render::WallPoint point_at_uv(const OpenStudy& s, const httplib::Request& req) {
    const double u = number_param(req, "u"), v = number_param(req, "v");
    const auto p = segment(s).locator->at_uv(u, v);
    if (!p)
      throw NotFound("no wall is shown at (u, v) = (" + std::to_string(u) + ", " +
                     std::to_string(v) + ") mm");
    return *p;
  }

  static constexpr const char* kStudyRoute = R"(/api/v1/studies/([0-9a-f]{16}))";

  void routes() {
    http.set_exception_handler([](const httplib::Request&, httplib::Response& res,
                                  std::exception_ptr ep) { send_problem_for(res, ep); });
    const std::string study = kStudyRoute;
    operations_routes();
    study_routes(study);
    data_routes(study);
    linked_view_routes(study);
    annotation_routes(study);
    tile_routes(study);
    pacs_routes(study);
  }

  // /healthz, /readyz, /metrics: for load balancers and Prometheus, without a token.
  void operations_routes() {
    http.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
      res.set_content("ok\n", "text/plain");
    });
    http.Get("/readyz", [](const httplib::Request&, httplib::Response& res) {
      res.set_content("ready\n", "text/plain");
    });
    http.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
      const TileCache::Stats t = tiles.stats();
      const RenderGate::Stats g = render_gate.stats();
      res.set_content(
          metrics.prometheus({{"colonflat_tile_cache_hits_total", double(t.hits)},
                              {"colonflat_tile_cache_misses_total", double(t.misses)},
                              {"colonflat_tile_cache_coalesced_total", double(t.coalesced)},
                              {"colonflat_tile_cache_bytes", double(t.bytes)},
                              {"colonflat_renders_in_progress", double(g.rendering)},
                              {"colonflat_renders_waiting", double(g.waiting)},
                              {"colonflat_renders_refused_total", double(g.refused)},
                              {"colonflat_job_queue_depth", double(jobs.queue_depth())},
                              {"colonflat_open_studies", double(open_count())},
                              {"colonflat_studies_opened_total", double(studies_opened)},
                              {"colonflat_studies_closed_total", double(studies_closed)}}),
          "text/plain; version=0.0.4");
    });
  }

  // Studies: list, create (upload, import, PACS), state, events, cancel, delete.
  void study_routes(const std::string& study) {
    http.Get("/api/v1/studies", [this](const httplib::Request&, httplib::Response& res) {
      json list = json::array();
      for (const auto& r : store.list()) list.push_back(record(r));
      send_json(res, {{"studies", list}});
    });
    http.Post("/api/v1/studies", [this](const httplib::Request& req, httplib::Response& res) {
      create_study(req, res);
    });
    http.Get(study, [this](const httplib::Request& req, httplib::Response& res) {
      const auto r = store.get(req.matches[1]);
      if (!r) throw NotFound("no study '" + std::string(req.matches[1]) + "'");
      send_json(res, record(*r));
    });
    http.Delete(study, [this](const httplib::Request& req, httplib::Response& res) {
      const std::string id = req.matches[1];
      // The tombstone first: from here no job's late write can make the study ready again.
      if (!store.mark_deleted(id)) throw NotFound("no study '" + id + "'");
      forget_open(id);
      jobs.remove_deleted(id);
      res.status = 204;
    });
    // Flattens a finished study again (after an upgrade, say): a new content version, so new
    // tile URLs and ETags; the old version's tiles are gone.
    http.Post(study + "/reflatten", [this](const httplib::Request& req, httplib::Response& res) {
      const std::string id = req.matches[1];
      if (!store.queue_again(id)) {
        const auto r = store.get(id);
        if (!r) throw NotFound("no study '" + id + "'");
        throw Conflict("study '" + id + "' is " + to_string(r->status) +
                       ": only a ready, failed or cancelled study is flattened again");
      }
      forget_open(id);
      jobs.enqueue(id);
      send_json(res, record(*store.get(id)), 202);
    });
    http.Post(study + "/cancel", [this](const httplib::Request& req, httplib::Response& res) {
      if (!jobs.cancel(req.matches[1]))
        throw Conflict("study '" + std::string(req.matches[1]) + "' has no job to cancel");
      send_json(res, record(*store.get(req.matches[1])), 202);
    });
    http.Get(study + "/events",
             [this](const httplib::Request& req, httplib::Response& res) { events(req, res); });
  }

  // The study's own files and derived data.
  void data_routes(const std::string& study) {
    http.Get(study + "/study", [this](const httplib::Request& req, httplib::Response& res) {
      send_file(req, res, "study.json", "application/json");
    });
    http.Get(study + "/centerline", [this](const httplib::Request& req, httplib::Response& res) {
      send_file(req, res, "centerline.json", "application/json");
    });
    http.Get(study + "/mesh", [this](const httplib::Request& req, httplib::Response& res) {
      const std::string kind = req.has_param("kind") ? req.get_param_value("kind") : "flat";
      if (kind != "flat" && kind != "surface")
        throw InvalidInputError("kind must be flat or surface, not '" + kind + "'");
      const auto s = opened(req.matches[1]);
      send_file(
          req, res,
          kind == "surface" ? "surface.ply" : "flat-" + std::to_string(segment(*s).id) + ".ply",
          "application/octet-stream");
    });
    http.Get(study + "/ruler", [this](const httplib::Request& req, httplib::Response& res) {
      const auto s = opened(req.matches[1]);
      const auto& mesh = segment(*s).scene->mesh;
      const auto bands = flat_ruler(mesh, int(number_param_or(req, "bands", 1024)));
      json v = json::array(), arclength = json::array(), scale = json::array();
      for (const RulerBand& b : bands) {
        v.push_back(0.5 * (b.v0_mm + b.v1_mm));
        arclength.push_back(b.arclength_mm);
        scale.push_back(b.wall_mm_per_flat_mm);
      }
      // The image spans u ∈ [−band, W + band]: the viewer maps its columns to u with these.
      const double band = render::flat_band_mm(mesh.width_mm);
      send_json(res, {{"width_mm", mesh.width_mm},
                      {"height_mm", mesh.height_mm},
                      {"band_mm", band},
                      {"image_u_mm", {-band, mesh.width_mm + band}},
                      {"image_width", s->full.width},
                      {"image_height", s->full.height},
                      {"v_mm", v},
                      {"arclength_mm", arclength},
                      {"wall_mm_per_flat_mm", scale}});
    });
  }

  // The views linked to a point (u, v) of the flattened image, and the way back from 3D.
  void linked_view_routes(const std::string& study) {
    http.Get(study + "/map", [this](const httplib::Request& req, httplib::Response& res) {
      const auto s = opened(req.matches[1]);
      const render::WallPoint p = point_at_uv(*s, req);
      json j = wall_point_json(p);
      j["point_lps"] = j["position_lps"];
      j["arclength_mm"] = p.camera_s_mm;
      send_json(res, j);
    });
    http.Get(study + "/locate", [this](const httplib::Request& req, httplib::Response& res) {
      const auto s = opened(req.matches[1]);
      const render::WallPoint p = segment(*s).locator->nearest(
          {number_param(req, "x"), number_param(req, "y"), number_param(req, "z")});
      json j = wall_point_json(p);
      j["u"] = p.uv.x();  // canonical, in [0, W]
      j["v"] = p.uv.y();
      // Near the cut the image shows the point twice: its copy in the overlap band.
      const double w = segment(*s).scene->mesh.width_mm;
      const auto twin = render::flat_twin_u(std::clamp(p.uv.x(), 0.0, w), w);
      j["u_twin"] = twin ? json(*twin) : json(nullptr);
      send_json(res, j);
    });
    http.Get(study + "/view3d", [this](const httplib::Request& req, httplib::Response& res) {
      const auto s = opened(req.matches[1]);
      LinkedViewOptions o;
      o.fov_deg = number_param_or(req, "fov", 90);
      render::EndoluminalRequest r = endoluminal_at(*segment(*s).scene, point_at_uv(*s, req), o);
      r.width = int(number_param_or(req, "width", 512));
      r.height = int(number_param_or(req, "height", 512));
      if (req.has_param("mode")) r.mode = render::parse_render_mode(req.get_param_value("mode"));
      render::RgbaImage image;
      {
        const RenderGate::Pass pass = render_gate.enter();
        image = s->renderer->render_endoluminal(r).image;
      }
      send_image(res, image, render::ImageFormat::kPng);
    });
    http.Get(study + "/mpr", [this](const httplib::Request& req, httplib::Response& res) {
      const auto s = opened(req.matches[1]);
      const std::string plane = req.has_param("plane") ? req.get_param_value("plane") : "axial";
      LinkedViewOptions o;
      std::string window = req.has_param("window") ? req.get_param_value("window") : "soft-tissue";
      if (window == "soft") window = "soft-tissue";
      o.window = render::window_preset(window);
      o.mpr_px = int(number_param_or(req, "size", 512));
      const render::MprRequest r = mpr_at(point_at_uv(*s, req), render::parse_mpr_plane(plane), o);
      send_image(res, render::render_mpr(*s->view->ct, r), render::ImageFormat::kPng);
    });
    http.Get(study + "/overview", [this](const httplib::Request& req, httplib::Response& res) {
      const auto s = opened(req.matches[1]);
      const auto& seg = segment(*s);
      render::OverviewRequest r = overview_at(seg, point_at_uv(*s, req));
      r.width = int(number_param_or(req, "width", r.width));
      r.height = int(number_param_or(req, "height", r.height));
      send_image(res, render::render_overview(seg.scene->mesh.positions, seg.scene->mesh.faces, r),
                 render::ImageFormat::kPng);
    });
  }

  // IIIF Image API 3.0 and the XYZ pyramid: the same tiles, the same cache.
  void tile_routes(const std::string& study) {
    // The identifier is the study, optionally with its content version: {id}~{version}, the
    // form info.json gives, whose tiles never change (immutable); a tile of another version is
    // gone (404) once the study was flattened again.
    const std::string iiif = R"(/iiif/3/([0-9a-f]{16})(?:~([0-9a-f]{16}))?)";
    http.Get(study + R"(/tiles/(\d+)/(\d+)/(\d+)\.(png|jpg|webp))",
             [this](const httplib::Request& req, httplib::Response& res) { xyz_tile(req, res); });
    http.Get(iiif, [](const httplib::Request& req, httplib::Response& res) {
      res.set_redirect(req.path + "/info.json", 303);  // IIIF level 1: the base URI leads to info
    });
    http.Get(iiif + "/info.json", [this](const httplib::Request& req, httplib::Response& res) {
      const auto s = opened_at(req.matches[1], req.matches[2]);
      const std::string base =
          public_origin(req) + "/iiif/3/" + std::string(req.matches[1]) + "~" + s->version;
      res.set_header("Cache-Control", "no-cache");  // it names the current version
      res.set_content(info_json(base, s->full.width, s->full.height, IiifLimits{},
                                render::flat_tile_qualities())
                          .dump(),
                      info_content_type());
    });
    http.Get(iiif + R"(/([^/]+)/([^/]+)/([^/]+)/([^/]+))",
             [this](const httplib::Request& req, httplib::Response& res) { iiif_image(req, res); });
  }

  void pacs_routes(const std::string& study) {
    http.Post(study + "/export", [this](const httplib::Request& req, httplib::Response& res) {
      export_study(req, res);
    });
    http.Get(
        R"(/api/v1/dicomweb/([A-Za-z0-9_.-]{1,64})/series)",
        [this](const httplib::Request& req, httplib::Response& res) { search_pacs(req, res); });
  }

  // The scheme and host a client reached us by (a TLS proxy says so in X-Forwarded-Proto).
  std::string public_origin(const httplib::Request& req) const {
    std::string scheme = req.get_header_value("X-Forwarded-Proto");
    if (scheme != "https" && scheme != "http") scheme = config.tls_cert.empty() ? "http" : "https";
    return scheme + "://" + req.get_header_value("Host");
  }

  // A finding at (u, v): its wall point is looked up (the body's own point is never trusted), and
  // a size is measured between two wall points in 3D (straight, mm) — never in the flat image,
  // whose scale varies.
  json annotation_body(const OpenStudy& s, const json& in) {
    if (!in.is_object()) throw InvalidInputError("an annotation is a JSON object");
    auto wall = [&](const json& at, const char* what) {
      if (!at.is_object() || !at.contains("u") || !at.contains("v") || !at["u"].is_number() ||
          !at["v"].is_number())
        throw InvalidInputError(std::string(what) + " needs numbers u and v (mm)");
      const auto p = segment(s).locator->at_uv(at["u"].get<double>(), at["v"].get<double>());
      if (!p) throw InvalidInputError(std::string(what) + ": no wall is shown there");
      return *p;
    };
    const render::WallPoint p = wall(in, "the annotation");
    json out = {{"u", p.uv.x()},
                {"v", p.uv.y()},
                {"point_lps", {p.position_lps.x(), p.position_lps.y(), p.position_lps.z()}},
                {"arclength_mm", p.camera_s_mm},
                {"label", in.value("label", "")},
                {"author", in.value("author", "")}};
    if (!out["label"].is_string() || !out["author"].is_string())
      throw InvalidInputError("label and author are strings");
    if (in.contains("size")) {
      const json& size = in["size"];
      if (!size.is_object() || !size.contains("from") || !size.contains("to"))
        throw InvalidInputError("size needs two wall points: {\"from\": {u, v}, \"to\": {u, v}}");
      const render::WallPoint a = wall(size["from"], "size.from"), b = wall(size["to"], "size.to");
      out["size"] = {{"from", {{"u", a.uv.x()}, {"v", a.uv.y()}}},
                     {"to", {{"u", b.uv.x()}, {"v", b.uv.y()}}},
                     {"mm", (a.position_lps - b.position_lps).norm()},
                     {"kind", "straight_3d"}};
    }
    return out;
  }

  static json annotation_json(const AnnotationRecord& a) {
    json j = json::parse(a.body);
    j["id"] = a.id;
    j["created_ms"] = a.created_ms;
    j["updated_ms"] = a.updated_ms;
    return j;
  }

  static json request_json(const httplib::Request& req) {
    json in = json::parse(req.body, nullptr, false);
    if (in.is_discarded()) throw InvalidInputError("the body is not JSON");
    return in;
  }

  void annotation_routes(const std::string& study) {
    const std::string list = study + "/annotations", one = list + "/([0-9a-f]{16})";
    http.Get(list, [this](const httplib::Request& req, httplib::Response& res) {
      opened(req.matches[1]);
      json out = json::array();
      for (const auto& a : store.annotations(req.matches[1])) out.push_back(annotation_json(a));
      send_json(res, {{"annotations", out}});
    });
    http.Post(list, [this](const httplib::Request& req, httplib::Response& res) {
      const auto s = opened(req.matches[1]);
      const AnnotationRecord a =
          store.add_annotation(req.matches[1], annotation_body(*s, request_json(req)).dump());
      res.set_header("Location", req.path + "/" + a.id);
      send_json(res, annotation_json(a), 201);
    });
    http.Get(one, [this](const httplib::Request& req, httplib::Response& res) {
      const auto a = store.annotation(req.matches[1], req.matches[2]);
      if (!a) throw NotFound("no annotation '" + std::string(req.matches[2]) + "'");
      send_json(res, annotation_json(*a));
    });
    http.Put(one, [this](const httplib::Request& req, httplib::Response& res) {
      const auto s = opened(req.matches[1]);
      if (!store.update_annotation(req.matches[1], req.matches[2],
                                   annotation_body(*s, request_json(req)).dump()))
        throw NotFound("no annotation '" + std::string(req.matches[2]) + "'");
      send_json(res, annotation_json(*store.annotation(req.matches[1], req.matches[2])));
    });
    http.Delete(one, [this](const httplib::Request& req, httplib::Response& res) {
      if (!store.remove_annotation(req.matches[1], req.matches[2]))
        throw NotFound("no annotation '" + std::string(req.matches[2]) + "'");
      res.status = 204;
    });
  }

  void iiif_image(const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1];
    const auto s = opened_at(id, req.matches[2]);
    serve_tile(req, res, id, *s,
               parse_image_request(req.matches[3].str(), req.matches[4].str(), req.matches[5].str(),
                                   req.matches[6].str(), s->full.width, s->full.height,
                                   IiifLimits{}, render::flat_tile_qualities()),
               req.matches[2].length() > 0);
  }

  // The open study, checked against the content version a URL carries (empty: none).
  std::shared_ptr<OpenStudy> opened_at(const std::string& id, const std::string& version) {
    auto s = opened(id);
    if (!version.empty() && version != s->version)
      throw NotFound("version " + version + " of study '" + id + "' is gone (now " + s->version +
                     "): it was flattened again or the renderer changed; fetch info.json again");
    return s;
  }

  // The XYZ pyramid: 256-pixel tiles, level z_max at full resolution, each level below half the
  // one above; edge tiles are as big as what is left of the image. The same tiles as IIIF's.
  void xyz_tile(const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1];
    const std::string version = req.has_param("v") ? req.get_param_value("v") : "";
    const auto s = opened_at(id, version);
    const auto number = [](const std::string& text) {
      if (text.empty() || text.size() > 9)
        throw InvalidInputError("bad tile coordinate '" + text + "'");
      return std::stoll(text);
    };
    const int64_t z = number(req.matches[2]), x = number(req.matches[3]),
                  y = number(req.matches[4]);
    const int z_max = render::flat_tile_levels(s->full);
    if (z > z_max)
      throw NotFound("level " + std::to_string(z) + " is beyond the finest, " +
                     std::to_string(z_max));
    const auto tile = render::flat_tile(s->full, int(z_max - z), x, y);
    if (!tile)
      throw NotFound("tile " + std::to_string(x) + "/" + std::to_string(y) + " is outside level " +
                     std::to_string(z));
    const render::FlatPixelRegion& r = tile->region;
    const std::string region = std::to_string(r.x) + "," + std::to_string(r.y) + "," +
                               std::to_string(r.w) + "," + std::to_string(r.h);
    const std::string quality = req.has_param("mode") ? req.get_param_value("mode") : "default";
    serve_tile(req, res, id, *s,
               parse_image_request(region,
                                   std::to_string(tile->width) + "," + std::to_string(tile->height),
                                   "0", quality + "." + std::string(req.matches[5]), s->full.width,
                                   s->full.height, IiifLimits{}, render::flat_tile_qualities()),
               !version.empty());
  }

  // A tile: `versioned` when its URL names the content version (then it never changes).
  void serve_tile(const httplib::Request& req, httplib::Response& res, const std::string& id,
                  const OpenStudy& study, const IiifImageRequest& r, bool versioned) {
    const OpenStudy* s = &study;  // the handlers' shared_ptr keeps it alive
    // One tag for every spelling of the same tile (IIIF's canonical form) of this flattening
    // drawn by this renderer: a new flattening or renderer changes it.
    const std::string canonical =
        canonical_request_path(r, s->full.width, s->full.height, IiifLimits{});
    const std::string etag = "\"" + sha256_hex(s->version + "\n" + canonical).substr(0, 32) + "\"";
    res.set_header("Cache-Control",
                   versioned ? "public, max-age=31536000, immutable" : "public, no-cache");
    res.set_header("ETag", etag);
    if (req.get_header_value("If-None-Match") == etag) {
      res.status = 304;
      return;
    }
    const auto& mesh = segment(*s).scene->mesh;
    const render::FlatRequest f = render::flat_tile_request(
        mesh.width_mm, mesh.height_mm, s->full, {r.region.x, r.region.y, r.region.w, r.region.h},
        r.width, r.height, r.quality);
    const auto bytes = tiles.get(id + "/" + s->version + "/" + canonical, [&] {
      const auto start = std::chrono::steady_clock::now();
      render::RgbaImage image;
      {
        const RenderGate::Pass pass = render_gate.enter();
        image = s->renderer->render_flat(f);
      }
      metrics.rendered(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      const std::vector<uint8_t> encoded =
          render::encode_image(image, render::parse_image_format(r.format));
      return std::string(encoded.begin(), encoded.end());
    });
    res.set_content(*bytes, format_media_type(r.format));
  }

  void send_file(const httplib::Request& req, httplib::Response& res, const std::string& name,
                 const char* type) {
    const std::string id = req.matches[1];
    const auto r = store.get(id);
    if (!r) throw NotFound("no study '" + id + "'");
    if (r->status != StudyStatus::kReady)
      throw Conflict("study '" + id + "' is " + to_string(r->status) + ", not ready");
    res.set_content(read_file_bytes(store.study_dir(id) / name), type);
  }

  void events(const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1];
    if (!store.get(id)) throw NotFound("no study '" + id + "'");
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, id, seen = std::string()](size_t, httplib::DataSink& sink) mutable {
          const uint64_t version = jobs.version();
          const auto r = store.get(id);
          if (!r) return false;
          const std::string data = record(*r).dump();
          if (data != seen) {
            const std::string event = "event: " + to_string(r->status) + "\ndata: " + data + "\n\n";
            if (!sink.write(event.data(), event.size())) return false;
            seen = data;
          }
          if (r->status == StudyStatus::kReady || r->status == StudyStatus::kFailed ||
              r->status == StudyStatus::kCancelled) {
            sink.done();
            return true;
          }
          jobs.wait_for_change(version, std::chrono::milliseconds(1000));
          return true;
        });
  }

  void create_study(const httplib::Request& req, httplib::Response& res) {
    std::string input_name;
    std::function<void(const fs::path&)> fill;
    if (req.is_multipart_form_data()) {
      if (!req.has_file("file")) throw InvalidInputError("the upload has no 'file' part");
      const auto file = req.get_file_value("file");
      const std::string name = safe_upload_name(file.filename);
      if (name.size() > 4 && name.compare(name.size() - 4, 4, ".zip") == 0) {
        input_name = "dicom";
        fill = [file](const fs::path& dir) {
          const fs::path archive = dir / "upload.zip";
          write_file_atomically(archive, file.content);
          try {
            unpack_zip(archive, dir / "dicom");
          } catch (...) {
            std::error_code ec;
            fs::remove(archive, ec);
            throw;
          }
          fs::remove(archive);
        };
      } else {
        input_name = name;
        fill = [file, name](const fs::path& dir) {
          write_file_atomically(dir / name, file.content);
        };
      }
    } else {
      json body;
      try {
        body = json::parse(req.body);
      } catch (const json::exception&) {
        throw InvalidInputError("the body is neither a multipart upload nor JSON {\"path\": …}");
      }
      if (body.is_object() && body.contains("source"))
        return create_pacs_study(body["source"], res);
      if (!body.contains("path") || !body["path"].is_string())
        throw InvalidInputError("JSON body needs a string 'path'");
      const fs::path source = import_path(body["path"].get<std::string>());
      input_name = source.filename().string();
      fill = [source](const fs::path& dir) {
        std::error_code ec;
        fs::copy(source, dir / source.filename(), fs::copy_options::recursive, ec);
        if (ec) throw IoError(source.filename().string() + ": cannot import: " + ec.message());
      };
    }
    queue_study(
        input_name,
        [&](const fs::path& dir) {
          fill(dir);
          // Validated before queueing: a file that is no readable CT never becomes a job.
          (void)read_volume(dir / input_name);
        },
        res);
  }

  // A new study whose input directory `fill` prepares (its error removes the study again),
  // queued and answered 202 with its record.
  void queue_study(const std::string& input_name, const std::function<void(const fs::path&)>& fill,
                   httplib::Response& res) {
    const StudyRecord r = store.create(input_name);
    try {
      std::error_code ec;
      fs::create_directories(store.input_dir(r.id), ec);
      fill(store.input_dir(r.id));
    } catch (...) {
      store.remove(r.id);
      throw;
    }
    jobs.enqueue(r.id);
    res.set_header("Location", "/api/v1/studies/" + r.id);
    send_json(res, record(*store.get(r.id)), 202);
  }

  // A study from a PACS series: validated and recorded here, retrieved by the job (never on an
  // HTTP thread), which also checks that the series is a complete CT.
  void create_pacs_study(const json& source, httplib::Response& res) {
    if (!source.is_object() || !source.contains("dicomweb"))
      throw InvalidInputError("source must be {\"dicomweb\": {\"server\", \"study\", \"series\"}}");
    const DicomWebSource s = parse_dicomweb_source(source["dicomweb"], pacs);
    queue_study(
        kDicomWebInputName, [&](const fs::path& dir) { write_dicomweb_source(dir, s); }, res);
  }

  // A study's job: its input (retrieved from the PACS first for a PACS study), precomputed.
  void run_job(const StudyRecord& r, const ProgressFn& progress) {
    prepare_input(r.id, progress);
    run_precompute(store.input_dir(r.id) / r.input_name, store.study_dir(r.id), {}, progress);
  }

  // The job's first stage for a PACS study; other studies' input is in place already.
  void prepare_input(const std::string& id, const ProgressFn& progress) {
    const auto source = read_dicomweb_source(store.input_dir(id));
    if (!source) return;
    const auto endpoint = pacs.find(source->server);
    if (endpoint == pacs.end())
      throw InvalidInputError("the study's PACS '" + source->server +
                              "' is no longer configured (--dicomweb)");
    retrieve_dicomweb_source(endpoint->second, *source, store.input_dir(id), progress);
  }

  const DicomWebEndpoint& endpoint_named(const std::string& name) const {
    const auto it = pacs.find(name);
    if (it == pacs.end())
      throw NotFound("no DICOMweb server '" + name + "' is configured (--dicomweb NAME=URL)");
    return it->second;
  }

  // The PACS to export to: the request's {"server"}, else the one the study came from.
  std::string export_target(const httplib::Request& req, const std::string& id) const {
    if (!req.body.empty()) {
      const json in = request_json(req);
      if (in.contains("server")) {
        if (!in["server"].is_string()) throw InvalidInputError("server must be a string");
        return in["server"].get<std::string>();
      }
    }
    if (const auto source = read_dicomweb_source(store.input_dir(id))) return source->server;
    throw InvalidInputError("the study did not come from a PACS: name one, {\"server\": NAME}");
  }

  // Renders the results as Secondary Captures into the source study and stores them by STOW-RS.
  void export_study(const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1];
    const auto s = opened(id);
    const DicomWebEndpoint& endpoint = endpoint_named(export_target(req, id));
    const fs::path dicom = store.input_dir(id) / kDicomWebInputName;
    std::error_code ec;
    if (!fs::is_directory(dicom, ec))
      throw Conflict("study '" + id +
                     "' was not made from a DICOM series: nothing to file it under");
    const std::string study_uid = s->view->record["input"].value("study_instance_uid", "");
    const SourceStudyAttributes source = read_source_study_attributes(dicom, study_uid);
    const fs::path out = temporary_sibling(store.study_dir(id).parent_path() / "export");
    std::vector<StudyExportFile> files;
    try {
      const std::vector<std::string> findings = findings_lines(store.annotations(id));
      {
        const RenderGate::Pass pass = render_gate.enter();
        files = write_study_export(*s->view, *s->renderer, findings, source, out);
      }
      std::vector<fs::path> paths;
      for (const auto& f : files) paths.push_back(f.file);
      json reply = stow_summary(DicomWebClient(endpoint).store(paths));
      fs::remove_all(out, ec);
      if (reply["stored"].size() != files.size())
        throw DicomWebError(0, "PACS '" + endpoint.name + "' stored " +
                                   std::to_string(reply["stored"].size()) + " of " +
                                   std::to_string(files.size()) + " instances (" +
                                   std::to_string(reply["failed"].size()) + " failed)");
      reply["server"] = endpoint.name;
      reply["study_uid"] = source.study_instance_uid;
      reply["series"] = json::array();
      for (const auto& f : files)
        if (reply["series"].empty() ||
            reply["series"].back()["series_uid"] != f.series_instance_uid)
          reply["series"].push_back({{"series_uid", f.series_instance_uid}, {"kind", f.kind}});
      send_json(res, reply);
    } catch (...) {
      fs::remove_all(out, ec);
      throw;
    }
  }

  // QIDO-RS series search on a configured PACS; patient-free fields only (see series_summary).
  void search_pacs(const httplib::Request& req, httplib::Response& res) {
    const DicomWebEndpoint& endpoint = endpoint_named(req.matches[1]);
    std::vector<std::pair<std::string, std::string>> query = {
        {"includefield", "0008103E,00201209,00200011,00080020,00081030"}};
    for (const auto& [ours, theirs] :
         {std::pair{"modality", "Modality"}, std::pair{"study", "StudyInstanceUID"},
          std::pair{"limit", "limit"}, std::pair{"offset", "offset"}})
      if (req.has_param(ours)) query.emplace_back(theirs, req.get_param_value(ours));
    json list = json::array();
    for (const json& dataset : DicomWebClient(endpoint).search_series(query))
      list.push_back(series_summary(dataset));
    send_json(res, {{"server", endpoint.name}, {"series", list}});
  }

  static std::string safe_upload_name(const std::string& name) {
    const std::string base = fs::path(name).filename().string();
    if (base.empty() || base == "." || base == ".." ||
        base.find_first_of("/\\") != std::string::npos)
      throw InvalidInputError("the upload's file name '" + name + "' is not usable");
    for (const char* ext : {".nii", ".nii.gz", ".mha", ".zip"})
      if (base.size() > std::strlen(ext) &&
          base.compare(base.size() - std::strlen(ext), std::string::npos, ext) == 0)
        return base;
    throw InvalidInputError("the upload '" + base +
                            "' is not a .nii, .nii.gz or .mha volume or a .zip of a DICOM series");
  }

  fs::path import_path(const std::string& requested) const {
    if (config.import_root.empty())
      throw Forbidden("path imports are disabled (no import root configured)");
    std::error_code ec;
    const fs::path root = fs::weakly_canonical(config.import_root, ec);
    const fs::path p = fs::weakly_canonical(root / requested, ec);
    const auto [end, _] = std::mismatch(root.begin(), root.end(), p.begin(), p.end());
    if (ec || end != root.end()) throw Forbidden("'" + requested + "' is outside the import root");
    if (!fs::exists(p)) throw NotFound("'" + requested + "' does not exist under the import root");
    return p;
  }
};

std::filesystem::path default_web_dir() {
  if (const char* env = std::getenv("COLONFLAT_WEB_DIR"); env && *env) return env;
  return COLONFLAT_WEB_DIR;
}

Service::Service(ServiceConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {
  auto& http = impl_->http;
  const int threads = std::max(8, impl_->config.http_threads);
  http.new_task_queue = [threads] { return new httplib::ThreadPool(size_t(threads)); };
  http.set_keep_alive_timeout(impl_->config.keep_alive_timeout_s);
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
  http.set_payload_max_length(size_t(impl_->config.max_upload_bytes));
  http.set_read_timeout(30, 0);
  http.set_write_timeout(30, 0);
}

Service::~Service() { stop(); }

bool Service::bind() {
  auto& c = impl_->config;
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

int Service::port() const { return impl_->config.port; }

}  // namespace colonflat::server
