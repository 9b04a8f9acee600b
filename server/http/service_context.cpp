#include "server/http/service_context.hpp"

#include <cmath>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/study/precompute.hpp"
#include "core/study/study_export.hpp"
#include "server/dicomweb/dicom_json.hpp"
#include "server/dicomweb/pacs_source.hpp"
#include "server/http/problem.hpp"
#include "server/jobs/background_priority.hpp"

namespace colonflat::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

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

OpenStudies::Options open_study_options(const ServiceConfig& c) {
  OpenStudies::Options o;
  o.renderer.backend = render::parse_backend(c.render_backend);  // a wrong value fails the start
  o.renderer.software_cpu_from_mm_per_pixel = c.software_cpu_tiles_from_mm;
  o.renderer.flat_surface_image = c.flat_surface_image;
  o.max_open = c.max_open_studies;
  return o;
}

// A failed export's problem document; a shutdown is the service's unavailability, not an error.
json export_problem(std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const ExportStopped& e) {
    return problem_json(503, e.what());
  } catch (...) {
    return problem_for(std::current_exception()).body;
  }
}

}  // namespace

ServiceContext::ServiceContext(ServiceConfig c)
    : config(std::move(c)),
      store(config.data_dir),
      pacs(pacs_endpoints(config)),
      tiles(config.tile_cache_bytes),
      access{config.read_tokens, config.write_tokens},
      render_gate(config.render_slots, config.render_queue),
      studies(store, open_study_options(config)),
      exams(store, studies),
      jobs(
          store, config.job_workers,
          [this](const StudyRecord& r, const ProgressFn& p) { run_study_job(r, p); }, {},
          [this](const std::string& id) { exams.study_ready(id); }),
      exports(
          1,
          [this](const ExportRecord& job, const ProgressFn& p) { return run_export_job(job, p); },
          export_problem) {}

void ServiceContext::recover() {
  for (const auto& id : store.recover()) jobs.enqueue(id);
  exams.recover();
}

json ServiceContext::record(const StudyRecord& r) {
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
  if (r.status == StudyStatus::kReady) j.update(studies.summary(r.id));
  // The exam the series belongs to (its StudyInstanceUID's), null when it has none.
  const std::string uid = j.contains("input") ? j["input"].value("study_instance_uid", "") : "";
  j["exam"] = uid.empty() ? json(nullptr) : json(exam_id_of(uid));
  return j;
}

StudyRecord ServiceContext::queue_study(
    const std::string& input_name, const std::function<void(const std::filesystem::path&)>& fill) {
  const StudyRecord r = store.create(input_name);
  try {
    std::error_code ec;
    std::filesystem::create_directories(store.input_dir(r.id), ec);
    fill(store.input_dir(r.id));
  } catch (...) {
    store.remove(r.id);
    throw;
  }
  jobs.enqueue(r.id);
  return *store.get(r.id);
}

void ServiceContext::forget(const std::string& id) {
  exams.forget(id);
  studies.forget(id);
  tiles.erase_prefix(id + "/");
}

const DicomWebEndpoint& ServiceContext::endpoint_named(const std::string& name) const {
  const auto it = pacs.find(name);
  if (it == pacs.end())
    throw NotFound("no DICOMweb server '" + name + "' is configured (--dicomweb NAME=URL)");
  return it->second;
}

FindingsReport ServiceContext::findings_report_of(const std::string& study_id,
                                                  const OpenStudy& s) const {
  std::vector<json> annotations;
  for (const AnnotationRecord& a : store.annotations(study_id)) {
    json body = json::parse(a.body);
    body["id"] = a.id;
    annotations.push_back(std::move(body));
  }
  return findings_report(annotations, s.view->layout, s.view->anatomy);
}

void ServiceContext::run_study_job(const StudyRecord& r, const ProgressFn& progress) {
  lower_this_thread_priority();  // a job worker only ever does background work
  if (const auto source = read_dicomweb_source(store.input_dir(r.id))) {
    const auto endpoint = pacs.find(source->server);
    if (endpoint == pacs.end())
      throw InvalidInputError("the study's PACS '" + source->server +
                              "' is no longer configured (--dicomweb)");
    retrieve_dicomweb_source(endpoint->second, *source, store.input_dir(r.id), progress);
  }
  run_precompute(store.input_dir(r.id) / r.input_name, store.study_dir(r.id), {}, progress);
}

// Renders the results (Secondary Captures, key images, the SR) into the source study and stores
// them by STOW-RS;
// each draw passes the render gate on its own as background work, so readers' tiles go first.
json ServiceContext::run_export_job(const ExportRecord& job, const ProgressFn& progress) {
  lower_this_thread_priority();  // an export worker only ever does background work
  progress("prepare", 0);
  const auto s = studies.get(job.study_id);
  const DicomWebEndpoint& endpoint = endpoint_named(job.server);
  const fs::path dicom = store.input_dir(job.study_id) / kDicomWebInputName;
  const std::string study_uid = s->view->document.study_instance_uid();
  const SourceStudyAttributes source = read_source_study_attributes(dicom, study_uid);
  const fs::path out = temporary_sibling(store.study_dir(job.study_id).parent_path() / "export");
  std::error_code ec;
  try {
    const auto draw = [&](int segment, const render::FlatRequest& r) {
      const RenderGate::Pass pass = render_gate.enter(RenderGate::Priority::kBackground);
      return s->segment(segment).renderer->render_flat(r);
    };
    const auto endoluminal = [&](int segment, const render::EndoluminalRequest& r) {
      const RenderGate::Pass pass = render_gate.enter(RenderGate::Priority::kBackground);
      return s->segment(segment).renderer->render_endoluminal(r).image;
    };
    const std::vector<StudyExportFile> files = write_study_export(
        *s->view, draw, endoluminal, findings_report_of(job.study_id, *s), source, out, {},
        [&](std::string_view stage, double f) { progress(stage, 0.8 * f); });
    progress("send", 0.8);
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
      if (reply["series"].empty() || reply["series"].back()["series_uid"] != f.series_instance_uid)
        reply["series"].push_back({{"series_uid", f.series_instance_uid}, {"kind", f.kind}});
    return reply;
  } catch (...) {
    fs::remove_all(out, ec);
    throw;
  }
}

}  // namespace colonflat::server
