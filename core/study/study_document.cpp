#include "core/study/study_document.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <set>
#include <type_traits>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/geometry_json.hpp"

namespace colonflat {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kCurrentFormat = kStudyFormatPrefix + std::to_string(kStudySchemaVersion);
constexpr VolumeFormat kVolumeFormats[] = {VolumeFormat::kNifti, VolumeFormat::kMetaImage,
                                           VolumeFormat::kDicomSeries};

// A value as a message shows it: its JSON type, and the value itself when it is short.
std::string describe(const json& j) {
  std::string text = j.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  if (j.is_null()) return "null";
  return std::string(j.type_name()) + " " + text;
}

// A node of study.json with its JSON path (segments[1].rectangle.width), so that every error
// names the file and the field.
class Node {
 public:
  Node(const json& value, std::string path, const fs::path& file)
      : value_(value), path_(std::move(path)), file_(file) {}

  [[nodiscard]] const json& value() const { return value_; }

  [[noreturn]] void fail(const std::string& why) const {
    throw InvalidInputError(file_.string() + ": " + path_ + ": " + why);
  }
  void expect(bool ok, const std::string& expected) const {
    if (!ok) fail("expected " + expected + ", found " + describe(value_));
  }

  // The member `key` of this object, which must be present.
  [[nodiscard]] Node at(const char* key, const std::string& expected) const {
    const auto it = value_.find(key);
    if (it == value_.end()) Node(value_, child(key), file_).fail("missing; expected " + expected);
    return {*it, child(key), file_};
  }
  [[nodiscard]] Node element(size_t i) const {
    return {value_[i], path_ + "[" + std::to_string(i) + "]", file_};
  }
  [[nodiscard]] const json* find(const char* key) const {
    const auto it = value_.find(key);
    return it == value_.end() ? nullptr : &*it;
  }

  [[nodiscard]] Node object(const char* key) const {
    Node n = at(key, "an object");
    n.expect(n.value_.is_object(), "an object");
    return n;
  }
  [[nodiscard]] Node array(const char* key) const {
    Node n = at(key, "an array");
    n.expect(n.value_.is_array(), "an array");
    return n;
  }
  [[nodiscard]] double number(const char* key) const { return at(key, "a number").as_number(); }
  template <typename T>
  [[nodiscard]] T integer(const char* key) const {
    return at(key, "an integer").as_integer<T>();
  }
  [[nodiscard]] bool boolean(const char* key) const {
    Node n = at(key, "true or false");
    n.expect(n.value_.is_boolean(), "true or false");
    return n.value_.get<bool>();
  }
  [[nodiscard]] std::string string(const char* key) const {
    Node n = at(key, "a string");
    n.expect(n.value_.is_string(), "a string");
    return n.value_.get<std::string>();
  }
  [[nodiscard]] Eigen::Vector3d point(const char* key) const {
    return at(key, "a point [x, y, z]").as_point();
  }

  // null is how nlohmann::json writes NaN and infinities: it reads back as NaN.
  [[nodiscard]] double as_number() const {
    if (value_.is_null()) return std::numeric_limits<double>::quiet_NaN();
    expect(value_.is_number(), "a number");
    return value_.get<double>();
  }
  template <typename T>
  [[nodiscard]] T as_integer() const {
    expect(value_.is_number_integer(), "an integer");
    if (value_.is_number_unsigned()) {
      const auto v = value_.get<uint64_t>();
      if (v > uint64_t(std::numeric_limits<T>::max())) fail(describe(value_) + " is out of range");
      return T(v);
    }
    const auto v = value_.get<int64_t>();
    if constexpr (std::is_unsigned_v<T>) {
      if (v < 0) fail("expected a count (0 or more), found " + describe(value_));
    } else {
      if (v < int64_t(std::numeric_limits<T>::min()) || v > int64_t(std::numeric_limits<T>::max()))
        fail(describe(value_) + " is out of range");
    }
    return T(v);
  }
  [[nodiscard]] Eigen::Vector3d as_point() const {
    expect(value_.is_array() && value_.size() == 3, "a point [x, y, z]");
    Eigen::Vector3d p;
    for (size_t i = 0; i < 3; ++i) p[Eigen::Index(i)] = element(i).as_number();
    return p;
  }
  // An object of numbers: the timings.
  [[nodiscard]] std::map<std::string, double> as_number_map() const {
    expect(value_.is_object(), "an object of numbers");
    std::map<std::string, double> out;
    for (const auto& [key, value] : value_.items())
      out[key] = Node(value, child(key.c_str()), file_).as_number();
    return out;
  }

 private:
  [[nodiscard]] std::string child(const char* key) const {
    return path_.empty() ? std::string(key) : path_ + "." + key;
  }

  const json& value_;
  std::string path_;
  const fs::path& file_;
};

// --- reading -------------------------------------------------------------------------------

VolumeGeometry read_geometry(const Node& n) {
  VolumeGeometry g;
  const Node dims = n.array("dims");
  dims.expect(dims.value().size() == 3, "three sizes [i, j, k]");
  for (size_t a = 0; a < 3; ++a) {
    g.dims[a] = dims.element(a).as_integer<int64_t>();
    if (g.dims[a] <= 0) dims.element(a).fail("a volume size must be positive");
  }
  g.spacing = n.point("spacing_mm");
  g.origin = n.point("origin_lps");
  const Node direction = n.array("direction_columns");
  direction.expect(direction.value().size() == 3, "three columns [[x, y, z], …]");
  for (size_t c = 0; c < 3; ++c) g.direction.col(Eigen::Index(c)) = direction.element(c).as_point();
  return g;
}

StudyInput read_input(const Node& n) {
  const std::string format = n.string("format");
  if (format == "mesh") {
    StudyMeshInput mesh;
    mesh.file = n.string("file");
    mesh.vertices = n.integer<size_t>("vertices");
    mesh.faces = n.integer<size_t>("faces");
    return mesh;
  }
  StudyCtInput ct;
  bool known = false;
  std::string names;
  for (VolumeFormat f : kVolumeFormats) {
    if (to_string(f) == format) {
      ct.format = f;
      known = true;
    }
    names += to_string(f) + ", ";
  }
  if (!known)
    n.at("format", "")
        .fail("\"" + format + "\" is not an input format; expected one of " + names + "mesh");
  ct.volume = read_geometry(n.object("volume"));
  ct.modality = n.string("modality");
  ct.study_description = n.string("study_description");
  ct.series_description = n.string("series_description");
  ct.study_instance_uid = n.string("study_instance_uid");
  ct.series_instance_uid = n.string("series_instance_uid");
  ct.frame_of_reference_uid = n.string("frame_of_reference_uid");
  // Added to schema 1 later: absent in older files, where the position is unknown.
  if (n.find("patient_position")) ct.patient_position = n.string("patient_position");
  return ct;
}

RemovedHandle read_handle(const Node& n) {
  n.expect(n.value().is_object(), "an object");
  RemovedHandle h;
  h.loop_length_mm = n.number("loop_length_mm");
  h.center_lps = n.point("center_lps");
  h.fill_area_mm2 = n.number("fill_area_mm2");
  return h;
}

DistortionReport read_distortion(const Node& n) {
  DistortionReport d;
  d.qc_mean = n.number("qc_mean");
  d.qc_p95 = n.number("qc_p95");
  d.qc_max = n.number("qc_max");
  d.flipped_faces = n.integer<size_t>("flipped_faces");
  d.degenerate_faces = n.integer<size_t>("degenerate_faces");
  d.area_log_mean = n.number("area_log_mean");
  d.area_log_p5 = n.number("area_log_p5");
  d.area_log_p95 = n.number("area_log_p95");
  d.modulus = n.number("modulus");
  d.coverage = n.number("coverage");
  return d;
}

coverage::FlythroughCoverage read_flythrough(const Node& n) {
  coverage::FlythroughCoverage c;
  const auto fraction = [&](const char* key) {
    const double f = n.number(key);
    if (!(f >= 0 && f <= 1)) n.at(key, "").fail("a fraction of the wall must lie in [0, 1]");
    return f;
  };
  c.field_of_view_deg = n.number("field_of_view_deg");
  if (!(c.field_of_view_deg > 0 && c.field_of_view_deg < 180))
    n.at("field_of_view_deg", "").fail("a field of view must lie in (0°, 180°)");
  c.wall_area_mm2 = n.number("wall_area_mm2");
  if (!(c.wall_area_mm2 >= 0)) n.at("wall_area_mm2", "").fail("an area must not be negative");
  c.antegrade = fraction("antegrade");
  c.two_way = fraction("two_way");
  return c;
}

StudySegmentMap read_map(const Node& segment) {
  StudySegmentMap m;
  const Node rectangle = segment.object("rectangle");
  const auto side = [&](const char* key) {
    const double mm = rectangle.number(key);
    if (!(std::isfinite(mm) && mm > 0))
      rectangle.at(key, "").fail("a side of the rectangle must be finite and positive, found " +
                                 describe(rectangle.value()[key]));
    return mm;
  };
  m.width_mm = side("width");
  m.height_mm = side("height");
  m.distortion = read_distortion(segment.object("distortion"));
  const Node c = segment.object("conformal");
  m.conformal.negative_weights = c.integer<int>("negative_weights");
  m.conformal.chords_split = c.integer<int>("chords_split");
  m.conformal.chords_flipped = c.integer<int>("chords_flipped");
  m.conformal.caps_flipped = c.integer<int>("caps_flipped");
  m.conformal.sliver_faces_trimmed = c.integer<int>("sliver_faces_trimmed");
  m.conformal.boundary_edges_split = c.integer<int>("boundary_edges_split");
  m.conformal.intrinsic_flips = c.integer<long>("intrinsic_flips");
  m.conformal.refined_faces = c.integer<int>("refined_faces");
  m.conformal.factor_nonzeros = c.number("factor_nonzeros");
  m.conformal.factor_flops = c.number("factor_flops");
  m.conformal.ordering = c.string("ordering");
  m.conformal.conformal_energy = c.number("conformal_energy");
  m.flat_vertices = c.integer<size_t>("flat_vertices");
  m.flat_faces = c.integer<size_t>("flat_faces");
  m.timings_s = segment.at("conformal_timings_s", "an object of numbers").as_number_map();
  if (segment.value().contains("flythrough"))
    m.flythrough = read_flythrough(segment.object("flythrough"));
  return m;
}

// A file of the study directory: a plain name, never a path out of it.
std::string read_file_name(const Node& segment, const char* key) {
  const std::string name = segment.string(key);
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos ||
      name.find('\\') != std::string::npos)
    segment.at(key, "").fail("\"" + name + "\" is not a file name in the study directory");
  return name;
}

StudySegmentRecord read_segment(const Node& n) {
  n.expect(n.value().is_object(), "an object");
  StudySegmentRecord s;
  s.id = n.integer<int>("id");
  s.length_mm = n.number("length_mm");
  s.volume_mm3 = n.number("volume_mm3");
  const bool flattened = n.boolean("flattened");
  s.genus_before = n.integer<int>("genus_before");
  s.genus_after = n.integer<int>("genus_after");
  const Node handles = n.array("handles");
  for (size_t i = 0; i < handles.value().size(); ++i)
    s.handles.push_back(read_handle(handles.element(i)));
  s.vertices = n.integer<size_t>("vertices");
  s.faces = n.integer<size_t>("faces");
  if (flattened) {
    s.annulus_file = read_file_name(n, "annulus");
    s.flat_file = read_file_name(n, "flat");
    s.map = read_map(n);
  } else {
    s.annulus_file = n.string("annulus");
    s.flat_file = n.string("flat");
  }
  return s;
}

// The schema the file says it is in: its format tag's number, and "schema_version" if present
// (files of schema 1 written before that field existed have only the tag).
int read_schema_version(const json& doc, const fs::path& file) {
  const std::string where = file.string() + ": ";
  const std::string expected = "expected \"format\": \"" + kCurrentFormat + "\"";
  if (!doc.is_object())
    throw InvalidInputError(where + "not a colonflat study record: the top level is " +
                            describe(doc) + ", " + expected + " in an object");
  const auto tag = doc.find("format");
  if (tag == doc.end())
    throw InvalidInputError(where + "not a colonflat study record: no \"format\" tag, " + expected);
  if (!tag->is_string())
    throw InvalidInputError(where + "not a colonflat study record: \"format\" is " +
                            describe(*tag) + ", " + expected);
  const std::string format = tag->get<std::string>();
  const std::string prefix = kStudyFormatPrefix;
  int tag_version = 0;
  const char* digits = format.data() + prefix.size();
  const char* end = format.data() + format.size();
  if (format.compare(0, prefix.size(), prefix) != 0 || digits == end ||
      std::from_chars(digits, end, tag_version).ptr != end || tag_version < 1)
    throw InvalidInputError(where + "not a colonflat study record: \"format\" is \"" + format +
                            "\", " + expected);
  int version = tag_version;
  const auto field = doc.find("schema_version");
  if (field != doc.end()) {
    const Node n(*field, "schema_version", file);
    version = n.as_integer<int>();
    if (version < 1) n.fail("schemas are numbered from 1, found " + std::to_string(version));
  }
  const int newest = std::max(version, tag_version);
  if (newest > kStudySchemaVersion)
    throw InvalidInputError(where + "written by a newer colonflat: schema " +
                            std::to_string(newest) + ", this build reads up to " +
                            std::to_string(kStudySchemaVersion) +
                            "; open it with that colonflat, or flatten the input again");
  if (version != tag_version)
    throw InvalidInputError(where + "\"format\" \"" + format + "\" and \"schema_version\" " +
                            std::to_string(version) + " disagree");
  return version;
}

// --- writing -------------------------------------------------------------------------------

json input_json(const StudyInput& input) {
  if (const auto* mesh = std::get_if<StudyMeshInput>(&input))
    return {{"format", "mesh"},
            {"file", mesh->file},
            {"vertices", mesh->vertices},
            {"faces", mesh->faces}};
  const auto& ct = std::get<StudyCtInput>(input);
  json out = {{"format", to_string(ct.format)},
              {"volume", geometry_json(ct.volume)},
              {"modality", ct.modality},
              {"study_description", ct.study_description},
              {"series_description", ct.series_description},
              {"study_instance_uid", ct.study_instance_uid},
              {"series_instance_uid", ct.series_instance_uid},
              {"frame_of_reference_uid", ct.frame_of_reference_uid}};
  // Written only when known: absent reads as unknown, so an input without it (NIfTI) writes
  // the same file as before the field existed.
  if (!ct.patient_position.empty()) out["patient_position"] = ct.patient_position;
  return out;
}

json handles_json(const std::vector<RemovedHandle>& handles) {
  json out = json::array();
  for (const auto& h : handles)
    out.push_back({{"loop_length_mm", h.loop_length_mm},
                   {"center_lps", point_json(h.center_lps)},
                   {"fill_area_mm2", h.fill_area_mm2}});
  return out;
}

json rectangle_json(const StudySegmentMap& m) {
  return {{"width", m.width_mm}, {"height", m.height_mm}};
}

json flythrough_json(const coverage::FlythroughCoverage& c) {
  return {{"field_of_view_deg", c.field_of_view_deg},
          {"wall_area_mm2", c.wall_area_mm2},
          {"antegrade", c.antegrade},
          {"two_way", c.two_way}};
}

// The study's whole wall as the segments' fly-through coverage weighs it by area; null when no
// segment has one.
json study_flythrough_json(const StudyDocument& doc) {
  coverage::FlythroughCoverage all;
  bool any = false;
  for (const auto& s : doc.segments) {
    if (!s.map || !s.map->flythrough) continue;
    const auto& c = *s.map->flythrough;
    all.field_of_view_deg = c.field_of_view_deg;
    all.antegrade += c.antegrade * c.wall_area_mm2;
    all.two_way += c.two_way * c.wall_area_mm2;
    all.wall_area_mm2 += c.wall_area_mm2;
    any = true;
  }
  if (!any) return nullptr;
  if (all.wall_area_mm2 > 0) all.antegrade /= all.wall_area_mm2, all.two_way /= all.wall_area_mm2;
  return flythrough_json(all);
}

json distortion_json(const DistortionReport& d) {
  return {{"qc_mean", d.qc_mean},
          {"qc_p95", d.qc_p95},
          {"qc_max", d.qc_max},
          {"flipped_faces", d.flipped_faces},
          {"degenerate_faces", d.degenerate_faces},
          {"area_log_mean", d.area_log_mean},
          {"area_log_p5", d.area_log_p5},
          {"area_log_p95", d.area_log_p95},
          {"modulus", d.modulus},
          {"coverage", d.coverage}};
}

json timings_json(const std::map<std::string, double>& timings) {
  json out = json::object();
  for (const auto& [name, seconds] : timings) out[name] = seconds;
  return out;
}

json segment_json(const StudySegmentRecord& s) {
  json out = {{"id", s.id},
              {"length_mm", s.length_mm},
              {"volume_mm3", s.volume_mm3},
              {"flattened", s.flattened()},
              {"genus_before", s.genus_before},
              {"genus_after", s.genus_after},
              {"handles", handles_json(s.handles)},
              {"vertices", s.vertices},
              {"faces", s.faces},
              {"annulus", s.annulus_file},
              {"flat", s.flat_file}};
  if (!s.map) return out;
  const StudySegmentMap& m = *s.map;
  const ConformalStats& c = m.conformal;
  out["rectangle"] = rectangle_json(m);
  out["distortion"] = distortion_json(m.distortion);
  out["conformal"] = {{"negative_weights", c.negative_weights},
                      {"chords_split", c.chords_split},
                      {"chords_flipped", c.chords_flipped},
                      {"caps_flipped", c.caps_flipped},
                      {"sliver_faces_trimmed", c.sliver_faces_trimmed},
                      {"boundary_edges_split", c.boundary_edges_split},
                      {"intrinsic_flips", c.intrinsic_flips},
                      {"refined_faces", c.refined_faces},
                      {"factor_nonzeros", c.factor_nonzeros},
                      {"factor_flops", c.factor_flops},
                      {"ordering", c.ordering},
                      {"conformal_energy", c.conformal_energy},
                      {"flat_vertices", m.flat_vertices},
                      {"flat_faces", m.flat_faces}};
  out["conformal_timings_s"] = timings_json(m.timings_s);
  if (m.flythrough) out["flythrough"] = flythrough_json(*m.flythrough);
  return out;
}

}  // namespace

// --- StudyDocument -------------------------------------------------------------------------

std::string patient_position_name(const std::string& dicom_position) {
  static const std::map<std::string, std::string> names = {{"HFS", "supine"},
                                                           {"FFS", "supine"},
                                                           {"HFP", "prone"},
                                                           {"FFP", "prone"},
                                                           {"HFDL", "decubitus left"},
                                                           {"FFDL", "decubitus left"},
                                                           {"HFDR", "decubitus right"},
                                                           {"FFDR", "decubitus right"}};
  const auto it = names.find(dicom_position);
  return it == names.end() ? std::string() : it->second;
}

const StudyCtInput* StudyDocument::ct_input() const { return std::get_if<StudyCtInput>(&input); }

std::string StudyDocument::study_instance_uid() const {
  const StudyCtInput* ct = ct_input();
  return ct ? ct->study_instance_uid : std::string();
}

const StudySegmentRecord* StudyDocument::first_flattened() const {
  for (const auto& s : segments)
    if (s.flattened()) return &s;
  return nullptr;
}

const StudySegmentRecord& StudyDocument::segment(int id) const {
  for (const auto& s : segments)
    if (s.id == id) return s;
  throw InvalidInputError("study.json: no segment " + std::to_string(id));
}

namespace {
// The sum of one field over every segment.
template <class T>
T total(const std::vector<StudySegmentRecord>& segments, T StudySegmentRecord::*field) {
  T sum{};
  for (const auto& s : segments) sum += s.*field;
  return sum;
}
}  // namespace

double StudyDocument::colon_length_mm() const {
  double length = 0;
  for (const auto& s : segments)
    if (s.flattened()) length += s.length_mm;
  return length;
}

int StudyDocument::genus_before() const {
  return total(segments, &StudySegmentRecord::genus_before);
}

int StudyDocument::genus_after() const { return total(segments, &StudySegmentRecord::genus_after); }

size_t StudyDocument::vertices() const { return total(segments, &StudySegmentRecord::vertices); }

size_t StudyDocument::faces() const { return total(segments, &StudySegmentRecord::faces); }

std::vector<RemovedHandle> StudyDocument::handles() const {
  std::vector<RemovedHandle> out;
  for (const auto& s : segments) out.insert(out.end(), s.handles.begin(), s.handles.end());
  return out;
}

// --- the file ------------------------------------------------------------------------------

StudyDocument read_study_document(const fs::path& file) {
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  if (!fs::exists(status))
    throw InvalidInputError(file.string() + ": no such file: not a colonflat study");
  if (fs::is_directory(status))
    throw InvalidInputError(file.string() + ": a directory, not a study.json file");
  const std::string text = read_file_bytes(file);
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    // what() is "[json.exception.parse_error.101] parse error at line L, column C: …".
    std::string why = e.what();
    if (const size_t bracket = why.find("] "); why.rfind("[json.", 0) == 0 && bracket != why.npos)
      why = why.substr(bracket + 2);
    throw InvalidInputError(file.string() + ": not JSON: " + why);
  }

  StudyDocument out;
  out.schema_version = read_schema_version(doc, file);
  const Node root(doc, "", file);
  if (const json* frame = root.find("frame"); frame && *frame != kStudyFrame)
    root.at("frame", "").fail("found " + describe(*frame) + ", expected \"" + kStudyFrame + "\"");
  out.input = read_input(root.object("input"));
  const Node segments = root.array("segments");
  std::set<int> ids;
  for (size_t i = 0; i < segments.value().size(); ++i) {
    const Node n = segments.element(i);
    out.segments.push_back(read_segment(n));
    if (!ids.insert(out.segments.back().id).second)
      n.at("id", "").fail("segment " + std::to_string(out.segments.back().id) + " appears twice");
  }
  out.timings_s = root.at("timings_s", "an object of numbers").as_number_map();
  const Node warnings = root.array("warnings");
  for (size_t i = 0; i < warnings.value().size(); ++i) {
    const Node w = warnings.element(i);
    w.expect(w.value().is_string(), "a string");
    out.warnings.push_back(w.value().get<std::string>());
  }
  return out;
}

json to_json(const StudyDocument& doc) {
  json segments = json::array();
  for (const auto& s : doc.segments) segments.push_back(segment_json(s));
  const StudySegmentRecord* first = doc.first_flattened();  // for readers of one map
  return {{"format", kCurrentFormat},
          {"schema_version", kStudySchemaVersion},
          {"frame", kStudyFrame},
          {"input", input_json(doc.input)},
          {"colon_length_mm", doc.colon_length_mm()},
          {"segments", std::move(segments)},
          {"genus_before", doc.genus_before()},
          {"genus_after", doc.genus_after()},
          {"handles", handles_json(doc.handles())},
          {"rectangle", first ? rectangle_json(*first->map) : json()},
          {"distortion", first ? distortion_json(first->map->distortion) : json()},
          {"rectangle_segment_id", first ? first->id : 0},
          {"vertices", doc.vertices()},
          {"faces", doc.faces()},
          {"flythrough", study_flythrough_json(doc)},
          {"timings_s", timings_json(doc.timings_s)},
          {"warnings", doc.warnings}};
}

void write_study_document(const fs::path& path, const StudyDocument& doc) {
  write_file_atomically(path, to_json(doc).dump(2) + "\n");
}

}  // namespace colonflat
