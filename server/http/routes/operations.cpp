#include "server/http/routes/routes.hpp"

namespace colonflat::server {

void mount_operation_routes(httplib::Server& http, ServiceContext& c) {
  http.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    res.set_content("ok\n", "text/plain");
  });
  http.Get("/readyz", [](const httplib::Request&, httplib::Response& res) {
    res.set_content("ready\n", "text/plain");
  });
  http.Get("/metrics", [&c](const httplib::Request&, httplib::Response& res) {
    const TileCache::Stats t = c.tiles.stats();
    const RenderGate::Stats g = c.render_gate.stats();
    res.set_content(c.metrics.prometheus(
                        {{"colonflat_tile_cache_hits_total", double(t.hits)},
                         {"colonflat_tile_cache_misses_total", double(t.misses)},
                         {"colonflat_tile_cache_coalesced_total", double(t.coalesced)},
                         {"colonflat_tile_cache_bytes", double(t.bytes)},
                         {"colonflat_renders_in_progress", double(g.rendering)},
                         {"colonflat_renders_waiting", double(g.waiting)},
                         {"colonflat_renders_refused_total", double(g.refused)},
                         {"colonflat_job_queue_depth", double(c.jobs.queue_depth())},
                         {"colonflat_open_studies", double(c.studies.count())},
                         {"colonflat_studies_opened_total", double(c.studies.opened_total())},
                         {"colonflat_studies_closed_total", double(c.studies.closed_total())}}),
                    "text/plain; version=0.0.4");
  });
}

}  // namespace colonflat::server
