#include "core/common/errors.hpp"
#include "server/dicomweb/dicom_json.hpp"
#include "server/dicomweb/pacs_source.hpp"
#include "server/http/routes/request_io.hpp"
#include "server/http/routes/routes.hpp"

namespace colonflat::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json export_json(const ExportRecord& e) {
  json j = {{"id", e.id},
            {"study_id", e.study_id},
            {"server", e.server},
            {"status", to_string(e.status)},
            {"stage", e.stage},
            {"progress", e.progress},
            {"created_ms", e.created_ms},
            {"updated_ms", e.updated_ms},
            {"url", "/api/v1/studies/" + e.study_id + "/exports/" + e.id}};
  if (e.status == ExportStatus::kDone) j["result"] = e.result;
  if (e.status == ExportStatus::kFailed) j["error"] = e.error;
  return j;
}

// The PACS to export to: the request's {"server"}, else the one the study came from.
std::string export_target(const ServiceContext& c, const httplib::Request& req,
                          const std::string& id) {
  if (!req.body.empty()) {
    const json in = request_json(req);
    if (!in.is_object()) throw InvalidInputError("the body is {\"server\": NAME} or empty");
    if (in.contains("server")) {
      if (!in["server"].is_string()) throw InvalidInputError("server must be a string");
      return in["server"].get<std::string>();
    }
  }
  if (const auto source = read_dicomweb_source(c.store.input_dir(id))) return source->server;
  throw InvalidInputError("the study did not come from a PACS: name one, {\"server\": NAME}");
}

// POST …/exports: checked here (a ready study from a DICOM series, a configured PACS), then
// queued; the export job renders, writes and sends it.
void submit_export(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const std::string id = req.matches[1];
  (void)c.studies.get(id);  // NotFound, or Conflict when not ready
  const DicomWebEndpoint& endpoint = c.endpoint_named(export_target(c, req, id));
  std::error_code ec;
  if (!fs::is_directory(c.store.input_dir(id) / kDicomWebInputName, ec))
    throw Conflict("study '" + id + "' was not made from a DICOM series: nothing to file it under");
  const ExportRecord e = c.exports.submit(id, endpoint.name);
  const json body = export_json(e);
  res.set_header("Location", body["url"].get<std::string>());
  send_json(res, body, 202);
}

ExportRecord export_named(const ServiceContext& c, const httplib::Request& req) {
  const auto e = c.exports.get(req.matches[1], req.matches[2]);
  if (!e) throw NotFound("no export '" + std::string(req.matches[2]) + "' of this study");
  return *e;
}

// QIDO-RS series search on a configured PACS; patient-free fields only (see series_summary).
void search_series(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const DicomWebEndpoint& endpoint = c.endpoint_named(req.matches[1]);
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

}  // namespace

void mount_dicomweb_routes(httplib::Server& http, ServiceContext& c) {
  const std::string exports = std::string(kStudyRoute) + "/exports",
                    one = exports + "/([0-9a-f]{16})";
  http.Post(exports, [&c](const httplib::Request& req, httplib::Response& res) {
    submit_export(c, req, res);
  });
  http.Get(exports, [&c](const httplib::Request& req, httplib::Response& res) {
    json list = json::array();
    for (const auto& e : c.exports.list(req.matches[1])) list.push_back(export_json(e));
    send_json(res, {{"exports", list}});
  });
  http.Get(one, [&c](const httplib::Request& req, httplib::Response& res) {
    send_json(res, export_json(export_named(c, req)));
  });
  http.Get(one + "/events", [&c](const httplib::Request& req, httplib::Response& res) {
    const std::string study = req.matches[1], id = req.matches[2];
    (void)export_named(c, req);
    send_event_stream(
        res,
        [&c, study, id] {
          const auto e = c.exports.get(study, id);
          return e ? export_json(*e) : json();
        },
        [](const json& e) { return e["status"] == "done" || e["status"] == "failed"; },
        [&c] { return c.exports.version(); },
        [&c](uint64_t since) {
          c.exports.wait_for_change(since, std::chrono::milliseconds(1000));
        });
  });
  http.Get(
      R"(/api/v1/dicomweb/([A-Za-z0-9_.-]{1,64})/series)",
      [&c](const httplib::Request& req, httplib::Response& res) { search_series(c, req, res); });
}

}  // namespace colonflat::server
