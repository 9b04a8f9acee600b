#include "core/study/findings_report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "core/common/errors.hpp"

namespace colonflat {
using nlohmann::json;

namespace {

// Reads one annotation's fields, naming the annotation and the field in every error.
class AnnotationReader {
 public:
  AnnotationReader(const json& a, size_t index) : a_(a) {
    where_ = "annotation " + std::to_string(index + 1);
    if (!a.is_object()) throw InvalidInputError(where_ + " is not a JSON object");
    if (a.contains("id") && a["id"].is_string()) where_ += " (" + a["id"].get<std::string>() + ")";
  }
  [[nodiscard]] double number(const json& value, const std::string& field) const {
    if (!value.is_number()) throw error(field, "a number");
    return value.get<double>();
  }
  [[nodiscard]] double number(const std::string& field) const {
    if (!a_.contains(field)) throw error(field, "a number");
    return number(a_[field], field);
  }
  [[nodiscard]] std::string text(const std::string& field) const {
    if (!a_.contains(field) || a_[field].is_null()) return {};
    if (!a_[field].is_string()) throw error(field, "a string");
    return a_[field].get<std::string>();
  }
  [[nodiscard]] bool flag(const std::string& field) const {
    if (!a_.contains(field) || a_[field].is_null()) return false;
    if (!a_[field].is_boolean()) throw error(field, "true or false");
    return a_[field].get<bool>();
  }
  [[nodiscard]] int integer(const std::string& field) const {
    if (!a_.contains(field) || !a_[field].is_number_integer()) throw error(field, "an integer");
    return a_[field].get<int>();
  }
  [[nodiscard]] Eigen::Vector3d point(const std::string& field) const {
    const json& p = a_.contains(field) ? a_[field] : json();
    if (!p.is_array() || p.size() != 3) throw error(field, "three numbers (LPS mm)");
    return {number(p[0], field), number(p[1], field), number(p[2], field)};
  }
  [[nodiscard]] std::optional<double> size_mm() const {
    if (!a_.contains("size") || a_["size"].is_null()) return std::nullopt;
    const json& size = a_["size"];
    if (!size.is_object() || !size.contains("mm")) throw error("size.mm", "a number (mm)");
    return number(size["mm"], "size.mm");
  }
  [[nodiscard]] std::optional<OtherPositionVerdict> other_position() const {
    if (!a_.contains("other_position") || a_["other_position"].is_null()) return std::nullopt;
    const json& o = a_["other_position"];
    if (!o.is_object()) throw error("other_position", "an object {series, position, seen}");
    if (!o.contains("series") || !o["series"].is_string())
      throw error("other_position.series", "a string");
    if (o.contains("position") && !o["position"].is_string())
      throw error("other_position.position", "a string");
    if (!o.contains("seen") || !o["seen"].is_boolean())
      throw error("other_position.seen", "true or false");
    return OtherPositionVerdict{o["series"], o.value("position", ""), o["seen"]};
  }
  [[nodiscard]] const json& json_value() const { return a_; }

 private:
  [[nodiscard]] InvalidInputError error(const std::string& field, const char* expected) const {
    return InvalidInputError("findings report: " + where_ + ": '" + field + "' must be " +
                             expected);
  }
  const json& a_;
  std::string where_;
};

ReportFinding read_finding(const json& a, size_t index, const ColonLayout& layout,
                           const ColonAnatomy& anatomy) {
  const AnnotationReader in(a, index);
  ReportFinding f;
  f.number = int(index) + 1;
  f.id = in.text("id");
  f.label = in.text("label");
  f.comment = in.text("comment");
  f.author = in.text("author");
  f.segment_id = in.integer("segment");
  (void)layout.span(f.segment_id);  // a segment the study does not have: InvalidInputError
  f.anatomy = in.text("anatomy");
  if (f.anatomy.empty() && a.contains("colon_mm"))
    if (const auto region = anatomy.region_at(in.number("colon_mm")))
      f.anatomy = std::string(to_string(*region));
  f.from_anal_verge_mm =
      a.contains("from_anal_verge_mm") ? in.number("from_anal_verge_mm") : in.number("colon_mm");
  f.size_mm = in.size_mm();
  f.mass = in.flag("mass");
  f.point_lps = in.point("point_lps");
  f.u_mm = in.number("u");
  f.v_mm = in.number("v");
  f.category = c_rads_category({f.size_mm, f.mass});
  f.position = in.text("position");
  f.other_position = in.other_position();
  return f;
}

std::string fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

std::string finding_line(const ReportFinding& f) {
  std::string line = std::to_string(f.number) + ". " + (f.label.empty() ? "(no label)" : f.label) +
                     ": " + finding_location_text(f);
  line += f.size_mm ? ", size " + fixed(*f.size_mm, 1) + " mm" : ", not measured";
  if (f.mass) line += ", mass";
  line += ", C-RADS " + (f.category ? to_string(*f.category) : std::string("none (unmeasured)"));
  if (const std::string positions = finding_positions_text(f); !positions.empty())
    line += ", " + positions;
  if (!f.author.empty()) line += ", by " + f.author;
  if (!f.comment.empty()) line += ". Comment: " + f.comment;
  return line;
}

std::string exam_line(const FindingsReport& r) {
  std::string line =
      "Exam: C-RADS " + to_string(r.exam.category) + " (" + c_rads_meaning(r.exam.category) + ")";
  if (r.exam.inadequate)
    line += ": the images show " + fixed(100 * r.coverage, 0) + "% of the colon, under the " +
            fixed(100 * kAdequateCoverage, 0) +
            "% an adequate exam needs (findings alone: " + to_string(r.exam.findings_category) +
            ")";
  if (r.exam.unmeasured > 0)
    line += "; " + std::to_string(r.exam.unmeasured) +
            (r.exam.unmeasured == 1 ? " finding is" : " findings are") +
            " not measured and not categorised: measure before relying on the category";
  return line;
}

// The regions in anal-to-cecal order; SNOMED CT body structures (as in DICOM CID 4030 / 4031).
constexpr std::array<ColonRegionTerm, 8> kColonRegionTerms = {{
    {"rectum", "rectum", "34402009"},
    {"sigmoid", "sigmoid colon", "60184004"},
    {"descending", "descending colon", "32622004"},
    {"splenic_flexure", "splenic flexure of colon", "72592005"},
    {"transverse", "transverse colon", "485005"},
    {"hepatic_flexure", "hepatic flexure of colon", "48338005"},
    {"ascending", "ascending colon", "9040008"},
    {"cecum", "cecum", "32713005"},
}};

}  // namespace

const ColonRegionTerm* colon_region_term(const std::string& key) {
  for (const ColonRegionTerm& r : kColonRegionTerms)
    if (key == r.key) return &r;
  return nullptr;
}

FindingsReport findings_report(const std::vector<json>& annotations, const ColonLayout& layout,
                               const ColonAnatomy& anatomy) {
  FindingsReport report;
  report.anatomy_undecided = anatomy.undecided;
  std::vector<CRadsFinding> sizes;
  for (size_t n = 0; n < annotations.size(); ++n) {
    report.findings.push_back(read_finding(annotations[n], n, layout, anatomy));
    sizes.push_back({report.findings.back().size_mm, report.findings.back().mass});
  }
  report.gaps = layout.gaps;
  for (const ColonSpan& s : layout.segments)
    if (!s.flattened) report.unflattened.push_back(s);
  report.colon_length_mm = layout.length_mm;
  report.coverage = std::clamp(layout.coverage(), 0.0, 1.0);
  report.exam = c_rads_exam(sizes, report.coverage);
  return report;
}

std::string finding_positions_text(const ReportFinding& f) {
  if (!f.other_position) return {};
  // A series without PatientPosition still has a verdict worth stating, in neutral words.
  const std::string here = f.position.empty() ? "this series" : f.position;
  const std::string there =
      f.other_position->position.empty() ? "the other series" : f.other_position->position;
  if (f.other_position->seen) return "seen on " + here + " and " + there;
  return here + " only: not seen " + there;
}

std::string finding_location_text(const ReportFinding& f) {
  std::string text = fixed(f.from_anal_verge_mm / 10, 1) + " cm from the anal verge";
  if (const ColonRegionTerm* region = colon_region_term(f.anatomy))
    text += std::string(", ") + region->name;
  else if (!f.anatomy.empty())
    text += ", " + f.anatomy;
  return text + " (segment " + std::to_string(f.segment_id) + ")";
}

std::vector<std::string> findings_report_lines(const FindingsReport& r) {
  std::vector<std::string> lines = {"colonflat findings: " + std::to_string(r.findings.size())};
  for (const ReportFinding& f : r.findings) lines.push_back(finding_line(f));
  if (r.findings.empty()) lines.push_back("No findings were marked.");
  lines.push_back(exam_line(r));
  if (!r.anatomy_undecided.empty())
    lines.push_back("The colon's regions (rectum ... cecum) could not be named: " +
                    r.anatomy_undecided);
  for (const ColonGap& g : r.gaps)
    lines.push_back("Collapsed between segments " + std::to_string(g.after_id) + " and " +
                    std::to_string(g.before_id) + ": " + fixed(g.length_mm(), 0) +
                    " mm not visible, review in 2D");
  for (const ColonSpan& s : r.unflattened)
    lines.push_back("Segment " + std::to_string(s.id) + " (" + fixed(s.end_mm - s.start_mm, 0) +
                    " mm) could not be flattened: review in 2D");
  return lines;
}

}  // namespace colonflat
