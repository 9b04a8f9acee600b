#include "server/http/iiif.hpp"
#include "core/common/errors.hpp"
#include "core/render/flat_tiles.hpp"
#include "server/http/routes/request_io.hpp"
#include "server/http/routes/routes.hpp"
#include "server/store/content_version.hpp"

namespace colonflat::server {

namespace {

// A tile of one segment's image: `versioned` when its URL names the content version (then it
// never changes).
void serve_tile(ServiceContext& c, const httplib::Request& req, httplib::Response& res,
                const std::string& id, const OpenStudy& s, const OpenSegment& segment,
                const IiifImageRequest& r, bool versioned) {
  // One tag for every spelling of the same tile (IIIF's canonical form) of this segment of this
  // flattening drawn by this renderer: a new flattening or renderer changes it.
  const std::string canonical =
      std::to_string(segment.view->id) + "/" +
      canonical_request_path(r, segment.full.width, segment.full.height, IiifLimits{});
  const std::string etag = "\"" + sha256_hex(s.version + "\n" + canonical).substr(0, 32) + "\"";
  res.set_header("Cache-Control",
                 versioned ? "public, max-age=31536000, immutable" : "public, no-cache");
  res.set_header("ETag", etag);
  if (req.get_header_value("If-None-Match") == etag) {
    res.status = 304;
    return;
  }
  const auto& mesh = segment.view->scene->mesh;
  const render::FlatRequest f = render::flat_tile_request(
      mesh.width_mm, mesh.height_mm, segment.full, {r.region.x, r.region.y, r.region.w, r.region.h},
      r.width, r.height, r.quality);
  const auto bytes = c.tiles.get(id + "/" + s.version + "/" + canonical, [&] {
    const auto start = std::chrono::steady_clock::now();
    render::RgbaImage image;
    {
      const RenderGate::Pass pass = c.render_gate.enter();
      image = segment.renderer->render_flat(f);
    }
    c.metrics.rendered(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    const std::vector<uint8_t> encoded =
        render::encode_image(image, render::parse_image_format(r.format));
    return std::string(encoded.begin(), encoded.end());
  });
  res.set_content(*bytes, format_media_type(r.format));
}

// /iiif/3/{id}[-{segment}][~{version}]/{region}/{size}/{rotation}/{quality}.{format}
void iiif_image(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const std::string id = req.matches[1];
  const auto s = c.studies.get_at(id, req.matches[3]);
  const OpenSegment& segment = s->segment_named(req.matches[2]);
  serve_tile(c, req, res, id, *s, segment,
             parse_image_request(req.matches[4].str(), req.matches[5].str(), req.matches[6].str(),
                                 req.matches[7].str(), segment.full.width, segment.full.height,
                                 IiifLimits{}, render::flat_tile_qualities()),
             req.matches[3].length() > 0);
}

// The XYZ pyramid of one segment (?segment=, default the first): 256-pixel tiles, level z_max at
// full resolution, each level below half the one above; edge tiles are as big as what is left
// of the image. The same tiles as IIIF's.
void xyz_tile(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const std::string id = req.matches[1];
  const std::string version = text_param_or(req, "v", "");
  const auto s = c.studies.get_at(id, version);
  const OpenSegment& segment = s->segment_named(text_param_or(req, "segment", ""));
  const auto number = [](const std::string& text) {
    if (text.empty() || text.size() > 9)
      throw InvalidInputError("bad tile coordinate '" + text + "'");
    return std::stoll(text);
  };
  const int64_t z = number(req.matches[2]), x = number(req.matches[3]), y = number(req.matches[4]);
  const int z_max = render::flat_tile_levels(segment.full);
  if (z > z_max)
    throw NotFound("level " + std::to_string(z) + " is beyond the finest, " +
                   std::to_string(z_max));
  const auto tile = render::flat_tile(segment.full, int(z_max - z), x, y);
  if (!tile)
    throw NotFound("tile " + std::to_string(x) + "/" + std::to_string(y) + " is outside level " +
                   std::to_string(z));
  const render::FlatPixelRegion& r = tile->region;
  const std::string region = std::to_string(r.x) + "," + std::to_string(r.y) + "," +
                             std::to_string(r.w) + "," + std::to_string(r.h);
  const std::string size = std::to_string(tile->width) + "," + std::to_string(tile->height);
  const std::string quality = text_param_or(req, "mode", "default");
  serve_tile(c, req, res, id, *s, segment,
             parse_image_request(region, size, "0", quality + "." + std::string(req.matches[5]),
                                 segment.full.width, segment.full.height, IiifLimits{},
                                 render::flat_tile_qualities()),
             !version.empty());
}

// info.json of one segment's image; its id names the segment and the current content version.
void info(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const auto s = c.studies.get_at(req.matches[1], req.matches[3]);
  const OpenSegment& segment = s->segment_named(req.matches[2]);
  const std::string base = public_origin(req, !c.config.tls_cert.empty()) + "/iiif/3/" +
                           std::string(req.matches[1]) + "-" + std::to_string(segment.view->id) +
                           "~" + s->version;
  res.set_header("Cache-Control", "no-cache");  // it names the current version
  res.set_content(info_json(base, segment.full.width, segment.full.height, IiifLimits{},
                            render::flat_tile_qualities())
                      .dump(),
                  info_content_type());
}

}  // namespace

void mount_iiif_routes(httplib::Server& http, ServiceContext& c) {
  // The identifier is the study and one of its flattened segments, optionally with its content
  // version: {id}-{segment}~{version}, the form info.json gives, whose tiles never change
  // (immutable); a tile of another version is gone (404) once the study was flattened again.
  // {id} alone is the first segment (the rectum end).
  const std::string iiif = R"(/iiif/3/([0-9a-f]{16})(?:-(\d{1,4}))?(?:~([0-9a-f]{16}))?)";
  http.Get(std::string(kStudyRoute) + R"(/tiles/(\d+)/(\d+)/(\d+)\.(png|jpg|webp))",
           [&c](const httplib::Request& req, httplib::Response& res) { xyz_tile(c, req, res); });
  http.Get(iiif, [](const httplib::Request& req, httplib::Response& res) {
    res.set_redirect(req.path + "/info.json", 303);  // IIIF level 1: the base URI leads to info
  });
  http.Get(iiif + "/info.json",
           [&c](const httplib::Request& req, httplib::Response& res) { info(c, req, res); });
  http.Get(iiif + R"(/([^/]+)/([^/]+)/([^/]+)/([^/]+))",
           [&c](const httplib::Request& req, httplib::Response& res) { iiif_image(c, req, res); });
}

}  // namespace colonflat::server
