// Exams: the series of one CT colonography (the ready studies sharing a StudyInstanceUID), the
// registration of each pair of them, and the point of one series that corresponds to a point of
// another.
#include <map>

#include "core/common/errors.hpp"
#include "core/exam/series_registration.hpp"
#include "core/io/dicom.hpp"
#include "core/study/linked_views.hpp"
#include "core/study/study_document.hpp"
#include "server/dicomweb/dicom_json.hpp"
#include "server/dicomweb/pacs_source.hpp"
#include "server/http/routes/request_io.hpp"
#include "server/http/routes/routes.hpp"

namespace colonflat::server {
using nlohmann::json;

namespace {

constexpr const char* kExamRoute = R"(/api/v1/exams/([0-9a-f]{16}))";

json registration_json(const SeriesPair& pair, const std::optional<RegistrationRecord>& r) {
  // No record yet: the series has just become ready and its pairs are being queued.
  const bool done = r && r->status == RegistrationStatus::kDone;
  return {{"a", pair.a},
          {"b", pair.b},
          {"status", r ? to_string(r->status) : "queued"},
          {"stage", r ? r->stage : ""},
          {"progress", r ? r->progress : 0.0},
          {"steps", done ? r->steps : json::array()},
          {"error", r ? r->error : json(nullptr)},
          {"updated_ms", r ? r->updated_ms : 0}};
}

// registering while any pair is queued or running, else failed if any failed, else ready.
std::string exam_status(const json& registrations) {
  bool failed = false;
  for (const json& r : registrations) {
    if (r["status"] == "queued" || r["status"] == "running") return "registering";
    failed = failed || r["status"] == "failed";
  }
  return failed ? "failed" : "ready";
}

json exam_json(ServiceContext& c, const Exam& e) {
  json series = json::array(), registrations = json::array();
  for (const ExamSeries& s : e.series)
    series.push_back({{"id", s.id},
                      {"position", s.position},
                      {"position_name", patient_position_name(s.position)},
                      {"series_description", s.series_description},
                      {"status", "ready"},  // a series joins its exam once it is ready
                      {"url", "/api/v1/studies/" + s.id}});
  for (const SeriesPair& pair : e.pairs())
    registrations.push_back(registration_json(pair, c.exams.state(pair)));
  return {{"id", e.id},
          {"study_instance_uid", e.study_instance_uid},
          {"url", std::string("/api/v1/exams/") + e.id},
          {"status", exam_status(registrations)},
          {"series", series},
          {"registrations", registrations}};
}

// The series a correspond request maps to: `to`, or the only other series of the exam.
std::string target_series(const Exam& e, const std::string& from, const httplib::Request& req) {
  if (req.has_param("to")) {
    const std::string to = e.series_named(text_param(req, "to")).id;
    if (to == from) throw InvalidInputError("'to' and 'from' name the same series '" + to + "'");
    return to;
  }
  if (e.series.size() < 2)  // the other is not flattened (yet, or again)
    throw Conflict("exam '" + e.id + "' has one series ready ('" + from +
                   "'): its points correspond once another series is ready");
  if (e.series.size() > 2)
    throw InvalidInputError("exam '" + e.id + "' has " + std::to_string(e.series.size()) +
                            " series: name the one to map to with 'to'");
  return e.series[0].id == from ? e.series[1].id : e.series[0].id;
}

// GET …/correspond?from=&segment=&u=&v=[&to=]: where the point (segment, u, v) of series `from`
// lies on the other series, with the radius it lies within and its wall position there.
json correspond_json(ServiceContext& c, const Exam& e, const httplib::Request& req) {
  const std::string from = e.series_named(text_param(req, "from")).id;
  const std::string to = target_series(e, from, req);
  const exam::SeriesPoint point{integer_param(req, "segment", 0, 9999), number_param(req, "u"),
                                number_param(req, "v")};
  const SeriesPair pair = e.pair_of(from, to);
  const auto registration = c.exams.registration(pair);
  exam::CorrespondingPoint q;
  try {
    q = pair.a == from ? registration->a_to_b(point) : registration->b_to_a(point);
  } catch (const InvalidInputError& e) {  // the point: core names what, the series is where
    throw InvalidInputError("series '" + from + "': " + e.what());
  }
  json j = {{"exam", e.id},
            {"from", from},
            {"series", to},
            {"colon_mm", q.colon_mm},
            {"uncertainty_mm", q.uncertainty_mm},
            {"visible", q.point.has_value()},  // false: the wall lies in the other's gap
            {"segment", nullptr},
            {"u", nullptr},
            {"v", nullptr},
            {"position_lps", nullptr}};
  if (!q.point) return j;
  j["segment"] = q.point->segment;
  j["u"] = q.point->u_mm;
  j["v"] = q.point->v_mm;
  const auto other = c.studies.get(to);
  if (const auto wall =
          other->segment(q.point->segment).view->locator->at_uv(q.point->u_mm, q.point->v_mm))
    j["position_lps"] = wall_point_json(*wall)["position_lps"];
  return j;
}

// The CT series of `study` on its PACS (QIDO-RS), by series number: an exam's supine, prone
// and decubitus scans. NotFound if it has none.
std::vector<std::string> ct_series_of(const DicomWebEndpoint& endpoint,
                                      const DicomWebStudy& study) {
  std::vector<std::pair<double, std::string>> found;
  for (const json& dataset : DicomWebClient(endpoint).search_series(
           {{"StudyInstanceUID", study.study}, {"Modality", "CT"}, {"includefield", "00200011"}})) {
    const json summary = series_summary(dataset);
    // A PACS may ignore the Modality filter: the summary says what each series is.
    if (summary["modality"] != "CT" || !summary["series_uid"].is_string()) continue;
    const std::string uid = summary["series_uid"];
    if (!valid_dicom_uid(uid)) continue;
    const json& number = summary["series_number"];
    found.emplace_back(number.is_number() ? number.get<double>() : 1e9, uid);
  }
  if (found.empty())
    throw NotFound("PACS '" + study.server + "' has no CT series of study '" +
                   study.study.substr(0, 80) + "'");
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& [number, uid] : found) out.push_back(std::move(uid));
  return out;
}

// The studies already made from series of `study` (same PACS, same study), by series UID,
// unless they failed or were cancelled: an exam imported twice flattens nothing twice. Each
// study's source is read once per request.
std::map<std::string, StudyRecord> studies_from(ServiceContext& c, const DicomWebStudy& study) {
  std::map<std::string, StudyRecord> out;
  for (const StudyRecord& r : c.store.list()) {
    if (r.status == StudyStatus::kFailed || r.status == StudyStatus::kCancelled ||
        r.status == StudyStatus::kDeleted)
      continue;
    const auto s = read_dicomweb_source(c.store.input_dir(r.id));
    if (s && s->server == study.server && s->study == study.study) out.emplace(s->series, r);
  }
  return out;
}

// POST /api/v1/exams {"source": {"dicomweb": {"server", "study"}}}: every CT series of the study
// becomes a study (retrieved and flattened by its job, as one series is); they form the exam,
// which lists them as they become ready and registers each pair.
void import_exam(ServiceContext& c, const httplib::Request& req, httplib::Response& res) {
  const json body = request_json(req);
  if (!body.is_object() || !body.contains("source") || !body["source"].is_object() ||
      !body["source"].contains("dicomweb"))
    throw InvalidInputError("the body is {\"source\": {\"dicomweb\": {\"server\", \"study\"}}}");
  const DicomWebStudy study = parse_dicomweb_study(body["source"]["dicomweb"], c.pacs);
  json studies = json::array();
  const std::vector<std::string> series_uids = ct_series_of(c.endpoint_named(study.server), study);
  const std::map<std::string, StudyRecord> imported = studies_from(c, study);
  for (const std::string& series : series_uids) {
    const DicomWebSource source{study.server, study.study, series};
    const auto before = imported.find(series);
    const StudyRecord r =
        before != imported.end()
            ? before->second
            : c.queue_study(kDicomWebInputName, [&](const std::filesystem::path& dir) {
                write_dicomweb_source(dir, source);
              });
    json record = c.record(r);
    record["series_instance_uid"] = series;
    studies.push_back(std::move(record));
  }
  const std::string id = exam_id_of(study.study);
  res.set_header("Location", std::string("/api/v1/exams/") + id);
  send_json(res,
            {{"id", id},
             {"url", std::string("/api/v1/exams/") + id},
             {"study_instance_uid", study.study},
             {"studies", studies}},
            202);
}

}  // namespace

void mount_exam_routes(httplib::Server& http, ServiceContext& c) {
  const std::string exam = kExamRoute;
  http.Get("/api/v1/exams", [&c](const httplib::Request&, httplib::Response& res) {
    json list = json::array();
    for (const Exam& e : c.exams.list()) list.push_back(exam_json(c, e));
    send_json(res, {{"exams", list}});
  });
  http.Post("/api/v1/exams", [&c](const httplib::Request& req, httplib::Response& res) {
    import_exam(c, req, res);
  });
  http.Get(exam, [&c](const httplib::Request& req, httplib::Response& res) {
    send_json(res, exam_json(c, c.exams.get(req.matches[1])));
  });
  http.Get(exam + "/correspond", [&c](const httplib::Request& req, httplib::Response& res) {
    send_json(res, correspond_json(c, c.exams.get(req.matches[1]), req));
  });
  // One event (named by the exam's status) per change, until no registration is pending.
  http.Get(exam + "/events", [&c](const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1];
    (void)c.exams.get(id);  // NotFound before the stream starts
    send_event_stream(
        res,
        [&c, id] {
          try {
            return exam_json(c, c.exams.get(id));
          } catch (const NotFound&) {
            return json();  // its series went: the stream ends
          }
        },
        [](const json& e) { return e["status"] != "registering"; },
        [&c] { return c.exams.version(); },
        [&c](uint64_t since) { c.exams.wait_for_change(since); });
  });
}

}  // namespace colonflat::server
