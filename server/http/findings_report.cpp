#include "server/http/findings_report.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace colonflat::server {
using nlohmann::json;

namespace {

std::string whole(double v) { return std::to_string(std::lround(v)); }

// "splenic flexure" for splenic_flexure: the report is read, not parsed.
std::string spoken(ColonRegion region) {
  std::string name(to_string(region));
  std::replace(name.begin(), name.end(), '_', ' ');
  return name;
}

// Where along the colon: the region and the distance from the anal verge (the centerline's
// start, the lowest rectal air), then the segment and the place on its flat image.
std::string place(const json& a, const ColonAnatomy& anatomy) {
  std::string text;
  if (a.contains("colon_mm")) {
    const double colon_mm = a["colon_mm"].get<double>();
    if (const auto region = anatomy.region_at(colon_mm)) text += ", " + spoken(*region);
    text += ", " + whole(colon_mm / 10) + " cm from the anal verge";
  }
  std::string where;
  if (a.contains("segment")) where = "segment " + a["segment"].dump();
  if (a.contains("u") && a.contains("v"))
    where += (where.empty() ? "" : ", ") + std::string("flat u ") + whole(a["u"].get<double>()) +
             ", v " + whole(a["v"].get<double>()) + " mm";
  return where.empty() ? text : text + " (" + where + ")";
}

std::string finding_line(size_t number, const json& a, const ColonAnatomy& anatomy) {
  std::string line = std::to_string(number) + ". " + a.value("label", std::string("(no label)"));
  if (a.contains("size")) line += ", " + whole(a["size"]["mm"].get<double>()) + " mm";
  line += place(a, anatomy);
  if (!a.value("author", std::string()).empty()) line += ", by " + a["author"].get<std::string>();
  return line;
}

}  // namespace

std::vector<std::string> findings_lines(const std::vector<AnnotationRecord>& annotations,
                                        const ColonLayout& layout, const ColonAnatomy& anatomy) {
  std::vector<std::string> lines = {"colonflat findings: " + std::to_string(annotations.size())};
  for (size_t n = 0; n < annotations.size(); ++n) {
    const json a = json::parse(annotations[n].body, nullptr, false);
    if (a.is_object()) lines.push_back(finding_line(n + 1, a, anatomy));
  }
  if (annotations.empty()) lines.push_back("No findings were marked.");
  if (!anatomy.undecided.empty())
    lines.push_back("The colon's segments (rectum ... cecum) could not be named: " +
                    anatomy.undecided);
  for (const ColonGap& g : layout.gaps)
    lines.push_back("Collapsed between segments " + std::to_string(g.after_id) + " and " +
                    std::to_string(g.before_id) + ": " + whole(g.length_mm()) +
                    " mm not visible, review in 2D");
  for (const ColonSpan& s : layout.segments)
    if (!s.flattened)
      lines.push_back("Segment " + std::to_string(s.id) + " (" + whole(s.end_mm - s.start_mm) +
                      " mm) could not be flattened: review in 2D");
  return lines;
}

}  // namespace colonflat::server
