#include <algorithm>

#include "core/common/errors.hpp"
#include "core/study/colon_anatomy.hpp"
#include "core/study/study_document.hpp"
#include "server/http/routes/request_io.hpp"
#include "server/http/routes/routes.hpp"

namespace colonflat::server {
using nlohmann::json;

namespace {

// The segment an annotation names ("segment": an id; absent: the first, the rectum end).
const OpenSegment& annotated_segment(const OpenStudy& s, const json& in) {
  if (!in.contains("segment")) return s.segments.front();
  if (!in["segment"].is_number_integer())
    throw InvalidInputError("segment must be a segment id (an integer)");
  return s.segment(in["segment"].get<int>());
}

bool is_study_id(const std::string& text) {
  return text.size() == 16 && std::all_of(text.begin(), text.end(), [](char ch) {
           return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f');
         });
}

// The posture a study was scanned in ("supine", …; "" when its input has no PatientPosition).
std::string position_name_of(const OpenStudy& s) {
  const StudyCtInput* ct = s.view->document.ct_input();
  return ct ? patient_position_name(ct->patient_position) : std::string();
}

// The reader's verdict on the finding in another series of the same exam:
// {"series": "<study id>", "seen": bool}, stored with that series' posture so the report needs no
// lookup (and keeps saying what the reader saw after that series is gone).
json other_position_body(ServiceContext& c, const std::string& id, const OpenStudy& s,
                         const json& in) {
  if (!in.is_object() || !in.contains("series") || !in.contains("seen"))
    throw InvalidInputError(
        "other_position must be an object {\"series\": \"<study id>\", \"seen\": true|false}");
  const json& series = in["series"];
  if (!series.is_string() || !is_study_id(series.get<std::string>()))
    throw InvalidInputError("other_position.series must be a study id (16 hex digits)");
  if (!in["seen"].is_boolean())
    throw InvalidInputError("other_position.seen must be true or false");
  const std::string other = series.get<std::string>();
  if (other == id)
    throw InvalidInputError("other_position.series is this series: name the exam's other one");
  const std::string uid = s.view->document.study_instance_uid();
  if (uid.empty())
    throw InvalidInputError("other_position: series '" + id + "' belongs to no exam (no " +
                            "StudyInstanceUID), so it has no other position");
  try {
    const Exam exam = c.exams.get(exam_id_of(uid));
    return {{"series", other},
            {"position", patient_position_name(exam.series_named(other).position)},
            {"seen", in["seen"]}};
  } catch (const NotFound&) {  // not a ready series of this exam: the body is wrong, not the URL
    throw InvalidInputError("other_position.series '" + other +
                            "' is not a ready series of the exam of series '" + id + "'");
  }
}

// A finding at (u, v) of one segment: its wall point is looked up (the body's own point is never
// trusted), and a size is measured between two wall points in 3D (straight, mm) — never in the
// flat image, whose scale varies.
json annotation_body(ServiceContext& c, const std::string& id, const OpenStudy& s, const json& in) {
  if (!in.is_object()) throw InvalidInputError("an annotation is a JSON object");
  const OpenSegment& segment = annotated_segment(s, in);
  const auto wall = [&](const json& at, const char* what) {
    if (!at.is_object() || !at.contains("u") || !at.contains("v") || !at["u"].is_number() ||
        !at["v"].is_number())
      throw InvalidInputError(std::string(what) + " needs numbers u and v (mm)");
    const auto p = segment.view->locator->at_uv(at["u"].get<double>(), at["v"].get<double>());
    if (!p) throw InvalidInputError(std::string(what) + ": no wall is shown there");
    return *p;
  };
  const render::WallPoint p = wall(in, "the annotation");
  const double colon_mm = s.view->layout.span(segment.view->id).start_mm + p.camera_s_mm;
  json out = {{"segment", segment.view->id},
              {"u", p.uv.x()},
              {"v", p.uv.y()},
              {"point_lps", {p.position_lps.x(), p.position_lps.y(), p.position_lps.z()}},
              {"arclength_mm", p.camera_s_mm},
              {"colon_mm", colon_mm},
              // The centerline begins at the lowest rectal air: the nearest the CT shows to the
              // anal verge, so the distance along it from there is the distance from the verge.
              {"from_anal_verge_mm", colon_mm},
              {"anatomy", region_name_json(s.view->anatomy, colon_mm)},
              {"label", in.value("label", json(""))},
              {"author", in.value("author", json(""))},
              {"comment", in.value("comment", json(""))},
              {"mass", in.value("mass", json(false))},
              {"position", position_name_of(s)}};
  if (!out["label"].is_string() || !out["author"].is_string() || !out["comment"].is_string())
    throw InvalidInputError("label, author and comment are strings");
  // The reader's call that this is a colonic mass (C-RADS C4 whatever its size).
  if (!out["mass"].is_boolean()) throw InvalidInputError("mass is true or false");
  if (in.contains("other_position") && !in["other_position"].is_null())
    out["other_position"] = other_position_body(c, id, s, in["other_position"]);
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

json annotation_json(const AnnotationRecord& a) {
  json j = json::parse(a.body);
  j["id"] = a.id;
  j["created_ms"] = a.created_ms;
  j["updated_ms"] = a.updated_ms;
  return j;
}

}  // namespace

void mount_annotation_routes(httplib::Server& http, ServiceContext& c) {
  const std::string list = std::string(kStudyRoute) + "/annotations",
                    one = list + "/([0-9a-f]{16})";
  http.Get(list, [&c](const httplib::Request& req, httplib::Response& res) {
    c.studies.get(req.matches[1]);  // NotFound / Conflict as for every view of the study
    json out = json::array();
    for (const auto& a : c.store.annotations(req.matches[1])) out.push_back(annotation_json(a));
    send_json(res, {{"annotations", out}});
  });
  http.Post(list, [&c](const httplib::Request& req, httplib::Response& res) {
    const auto s = c.studies.get(req.matches[1]);
    const AnnotationRecord a = c.store.add_annotation(
        req.matches[1], annotation_body(c, req.matches[1], *s, request_json(req)).dump());
    res.set_header("Location", req.path + "/" + a.id);
    send_json(res, annotation_json(a), 201);
  });
  http.Get(one, [&c](const httplib::Request& req, httplib::Response& res) {
    const auto a = c.store.annotation(req.matches[1], req.matches[2]);
    if (!a) throw NotFound("no annotation '" + std::string(req.matches[2]) + "'");
    send_json(res, annotation_json(*a));
  });
  http.Put(one, [&c](const httplib::Request& req, httplib::Response& res) {
    const auto s = c.studies.get(req.matches[1]);
    if (!c.store.update_annotation(
            req.matches[1], req.matches[2],
            annotation_body(c, req.matches[1], *s, request_json(req)).dump()))
      throw NotFound("no annotation '" + std::string(req.matches[2]) + "'");
    send_json(res, annotation_json(*c.store.annotation(req.matches[1], req.matches[2])));
  });
  http.Delete(one, [&c](const httplib::Request& req, httplib::Response& res) {
    if (!c.store.remove_annotation(req.matches[1], req.matches[2]))
      throw NotFound("no annotation '" + std::string(req.matches[2]) + "'");
    res.status = 204;
  });
}

}  // namespace colonflat::server
