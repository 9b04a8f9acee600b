#include <cstring>
#include <functional>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/volume_io.hpp"
#include "server/dicomweb/pacs_source.hpp"
#include "server/http/routes/request_io.hpp"
#include "server/http/routes/routes.hpp"
#include "server/store/zip_import.hpp"

namespace colonflat::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Fills a new study's input directory; throws to refuse the request.
using InputFill = std::function<void(const fs::path& input_dir)>;

std::string safe_upload_name(const std::string& name) {
  const std::string base = fs::path(name).filename().string();
  if (base.empty() || base == "." || base == ".." || base.find_first_of("/\\") != std::string::npos)
    throw InvalidInputError("the upload's file name '" + name + "' is not usable");
  for (const char* ext : {".nii", ".nii.gz", ".mha", ".zip"})
    if (base.size() > std::strlen(ext) &&
        base.compare(base.size() - std::strlen(ext), std::string::npos, ext) == 0)
      return base;
  throw InvalidInputError("the upload '" + base +
                          "' is not a .nii, .nii.gz or .mha volume or a .zip of a DICOM series");
}

// `requested` under the configured import root; Forbidden outside it or when imports are off.
fs::path import_path(const ServiceConfig& config, const std::string& requested) {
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

// A new study whose input directory `fill` prepares (its error removes the study again),
// queued and answered 202 with its record.
void queue_study(ServiceContext& c, const std::string& input_name, const InputFill& fill,
                 httplib::Response& res) {
  const StudyRecord r = c.queue_study(input_name, fill);
  res.set_header("Location", "/api/v1/studies/" + r.id);
  send_json(res, c.record(r), 202);
}

// A multipart upload: a volume file, or a zip of a DICOM series unpacked into dicom/.
std::pair<std::string, InputFill> upload_input(const httplib::Request& req) {
  if (!req.has_file("file")) throw InvalidInputError("the upload has no 'file' part");
  const auto file = req.get_file_value("file");
  const std::string name = safe_upload_name(file.filename);
  if (name.size() <= 4 || name.compare(name.size() - 4, 4, ".zip") != 0)
    return {name,
            [file, name](const fs::path& dir) { write_file_atomically(dir / name, file.content); }};
  return {"dicom", [file](const fs::path& dir) {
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
          }};
}

// POST /api/v1/studies: an upload, {"path": …} under the import root, or {"source": PACS}.
void create_study(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  std::pair<std::string, InputFill> input;
  if (req.is_multipart_form_data()) {
    input = upload_input(req);
  } else {
    json body;
    try {
      body = json::parse(req.body);
    } catch (const json::exception&) {
      throw InvalidInputError("the body is neither a multipart upload nor JSON {\"path\": …}");
    }
    if (body.is_object() && body.contains("source")) {
      // Validated and recorded here, retrieved by the job (never on an HTTP thread), which also
      // checks that the series is a complete CT.
      const json& source = body["source"];
      if (!source.is_object() || !source.contains("dicomweb"))
        throw InvalidInputError(
            "source must be {\"dicomweb\": {\"server\", \"study\", \"series\"}}");
      const DicomWebSource s = parse_dicomweb_source(source["dicomweb"], c.pacs);
      return queue_study(
          c, kDicomWebInputName, [&](const fs::path& dir) { write_dicomweb_source(dir, s); }, res);
    }
    if (!body.is_object() || !body.contains("path") || !body["path"].is_string())
      throw InvalidInputError("JSON body needs a string 'path'");
    const fs::path source = import_path(c.config, body["path"].get<std::string>());
    input = {source.filename().string(), [source](const fs::path& dir) {
               std::error_code ec;
               fs::copy(source, dir / source.filename(), fs::copy_options::recursive, ec);
               if (ec)
                 throw IoError(source.filename().string() + ": cannot import: " + ec.message());
             }};
  }
  const auto& [input_name, fill] = input;
  queue_study(
      c, input_name,
      [&](const fs::path& dir) {
        fill(dir);
        // Validated before queueing: a file that is no readable CT never becomes a job.
        (void)read_volume(dir / input_name);
      },
      res);
}

// One of a ready study's files, as it is.
void send_study_file(ServiceContext& c, const httplib::Request& req, httplib::Response& res,
                     const std::string& name, const char* type) {
  const std::string id = req.matches[1];
  const auto r = c.store.get(id);
  if (!r) throw NotFound("no study '" + id + "'");
  if (r->status != StudyStatus::kReady)
    throw Conflict("study '" + id + "' is " + to_string(r->status) + ", not ready");
  res.set_content(read_file_bytes(c.store.study_dir(id) / name), type);
}

bool finished(const json& record) {
  const std::string status = record["status"];
  return status == "ready" || status == "failed" || status == "cancelled";
}

void mount_study_files(httplib::Server& http, ServiceContext& c, const std::string& study) {
  http.Get(study + "/study", [&c](const httplib::Request& req, httplib::Response& res) {
    send_study_file(c, req, res, "study.json", "application/json");
  });
  http.Get(study + "/centerline", [&c](const httplib::Request& req, httplib::Response& res) {
    send_study_file(c, req, res, "centerline.json", "application/json");
  });
  http.Get(study + "/mesh", [&c](const httplib::Request& req, httplib::Response& res) {
    const std::string kind = text_param_or(req, "kind", "flat");
    if (kind != "flat" && kind != "surface")
      throw InvalidInputError("kind must be flat or surface, not '" + kind + "'");
    const auto s = c.studies.get(req.matches[1]);
    const int segment = s->segment_named(text_param_or(req, "segment", "")).view->id;
    send_study_file(c, req, res,
                    kind == "surface" ? "surface.ply" : "flat-" + std::to_string(segment) + ".ply",
                    "application/octet-stream");
  });
}

}  // namespace

void mount_study_routes(httplib::Server& http, ServiceContext& c) {
  const std::string study = kStudyRoute;
  http.Get("/api/v1/studies", [&c](const httplib::Request&, httplib::Response& res) {
    json list = json::array();
    for (const auto& r : c.store.list()) list.push_back(c.record(r));
    send_json(res, {{"studies", list}});
  });
  http.Post("/api/v1/studies", [&c](const httplib::Request& req, httplib::Response& res) {
    create_study(c, req, res);
  });
  http.Get(study, [&c](const httplib::Request& req, httplib::Response& res) {
    const auto r = c.store.get(req.matches[1]);
    if (!r) throw NotFound("no study '" + std::string(req.matches[1]) + "'");
    send_json(res, c.record(*r));
  });
  http.Delete(study, [&c](const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1];
    // The tombstone first: from here no job's late write can make the study ready again.
    if (!c.store.mark_deleted(id)) throw NotFound("no study '" + id + "'");
    c.forget(id);
    c.jobs.remove_deleted(id);
    res.status = 204;
  });
  // Flattens a finished study again (after an upgrade, say): a new content version, so new
  // tile URLs and ETags; the old version's tiles are gone.
  http.Post(study + "/reflatten", [&c](const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1];
    if (!c.store.queue_again(id)) {
      const auto r = c.store.get(id);
      if (!r) throw NotFound("no study '" + id + "'");
      throw Conflict("study '" + id + "' is " + to_string(r->status) +
                     ": only a ready, failed or cancelled study is flattened again");
    }
    c.forget(id);
    c.jobs.enqueue(id);
    send_json(res, c.record(*c.store.get(id)), 202);
  });
  http.Post(study + "/cancel", [&c](const httplib::Request& req, httplib::Response& res) {
    if (!c.jobs.cancel(req.matches[1]))
      throw Conflict("study '" + std::string(req.matches[1]) + "' has no job to cancel");
    send_json(res, c.record(*c.store.get(req.matches[1])), 202);
  });
  http.Get(study + "/events", [&c](const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1];
    if (!c.store.get(id)) throw NotFound("no study '" + id + "'");
    send_event_stream(
        res,
        [&c, id] {
          const auto r = c.store.get(id);
          return r ? c.record(*r) : json();
        },
        finished, [&c] { return c.jobs.version(); },
        [&c](uint64_t since) { c.jobs.wait_for_change(since, std::chrono::milliseconds(1000)); });
  });
  mount_study_files(http, c, study);
}

}  // namespace colonflat::server
