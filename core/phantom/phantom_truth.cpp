#include "core/phantom/phantom_truth.hpp"

#include <fstream>

#include "core/common/errors.hpp"
#include "core/io/geometry_json.hpp"

namespace colonflat::phantom {
using nlohmann::json;

namespace {

PolypKind polyp_kind(const std::string& s) {
  if (s == "sessile") return PolypKind::kSessile;
  if (s == "pedunculated") return PolypKind::kPedunculated;
  if (s == "flat") return PolypKind::kFlat;
  throw InvalidInputError("truth.json: unknown polyp kind " + s);
}

}  // namespace

std::string to_string(PolypKind kind) {
  switch (kind) {
    case PolypKind::kSessile:
      return "sessile";
    case PolypKind::kPedunculated:
      return "pedunculated";
    case PolypKind::kFlat:
      return "flat";
  }
  return "unknown";
}

json anatomy_json(const std::vector<PathRegion>& regions) {
  json out = json::array();
  for (const PathRegion& r : regions)
    out.push_back({{"name", r.name},
                   {"start_mm", r.start_mm},
                   {"end_mm", r.end_mm},
                   {"from", r.from},
                   {"to", r.to}});
  return out;
}

json to_json(const PhantomTruth& t) {
  json centerline_points = json::array(), radii = json::array(), arclengths = json::array(),
       supine_arclengths = json::array();
  for (const auto& c : t.centerline) {
    centerline_points.push_back(point_json(c.point_lps));
    radii.push_back(c.radius_mm);
    arclengths.push_back(c.arclength_mm);
    supine_arclengths.push_back(c.supine_arclength_mm);
  }
  json landmarks = json::object();
  for (const auto& [name, s] : t.landmarks_mm) landmarks[name] = s;
  json segments = json::array();
  for (const auto& s : t.segments)
    segments.push_back(
        {{"start_mm", s.start_mm}, {"end_mm", s.end_mm}, {"length_mm", s.length_mm()}});
  json polyps = json::array();
  for (const auto& p : t.polyps)
    polyps.push_back({{"id", p.id},
                      {"kind", to_string(p.kind)},
                      {"diameter_mm", 2 * p.radius_mm},
                      {"radius_mm", p.radius_mm},
                      {"center_lps", point_json(p.center_lps)},
                      {"base_lps", point_json(p.base_lps)},
                      {"normal_lps", point_json(p.normal_lps)},
                      {"arclength_mm", p.arclength_mm},
                      {"angle_deg", p.angle_deg},
                      {"behind_fold", p.behind_fold},
                      {"submerged", p.submerged}});
  json strands = json::array();
  for (const auto& s : t.strands)
    strands.push_back({{"id", s.id},
                       {"center_lps", point_json(s.center_lps)},
                       {"direction_lps", point_json(s.direction_lps)},
                       {"radius_mm", s.radius_mm},
                       {"length_mm", s.length_mm},
                       {"circumference_mm", s.circumference_mm},
                       {"arclength_mm", s.arclength_mm}});
  json folds = json::array();
  for (const auto& f : t.folds)
    folds.push_back({{"id", f.id},
                     {"arclength_mm", f.arclength_mm},
                     {"supine_arclength_mm", f.supine_arclength_mm},
                     {"angle_deg", f.angle_deg},
                     {"depth_fraction", f.depth_fraction}});
  json pools = json::array();
  for (const auto& p : t.fluid_pools)
    pools.push_back({{"start_mm", p.start_mm},
                     {"end_mm", p.end_mm},
                     {"level_y_lps", p.level_y_lps},
                     {"dependent_side", p.dependent_side},
                     {"hu", p.hu}});
  json pockets = json::array();
  for (const auto& g : t.gas_pockets)
    pockets.push_back(
        {{"organ", g.organ}, {"center_lps", point_json(g.center_lps)}, {"radius_mm", g.radius_mm}});
  return {
      {"format", "colonflat-phantom-truth/1"},
      {"frame", "DICOM patient coordinates (LPS), mm; patient " + t.position +
                    ", gravity towards " +
                    (t.position == "prone" ? "-y (anterior)" : "+y (posterior)")},
      {"position", t.position},
      {"size", t.size},
      {"seed", t.seed},
      {"volume", geometry_json(t.geometry)},
      {"colon",
       {{"length_mm", t.colon_length_mm},
        {"wall_thickness_mm", t.wall_thickness_mm},
        {"lumen_volume_mm3", t.lumen_volume_mm3},
        {"fluid_volume_mm3", t.fluid_volume_mm3},
        {"rectum_end_lps", point_json(t.centerline.front().point_lps)},
        {"cecum_end_lps", point_json(t.centerline.back().point_lps)},
        {"landmarks_mm", landmarks},
        {"segments", segments},
        {"anatomy", anatomy_json(t.anatomy)},
        {"centerline",
         {{"spacing_mm", 1.0},
          {"points_lps", centerline_points},
          {"radius_mm", radii},
          {"arclength_mm", arclengths},
          {"supine_arclength_mm", supine_arclengths}}}}},
      {"polyps", polyps},
      {"strands", strands},
      {"folds", folds},
      {"fluid_pools", pools},
      {"gas_pockets", pockets},
  };
}

PhantomTruth truth_from_json(const json& j) {
  try {
    PhantomTruth t;
    t.size = j.at("size").get<std::string>();
    t.position = j.value("position", std::string("supine"));
    t.seed = j.at("seed").get<uint32_t>();
    t.geometry = geometry_from_json(j.at("volume"));
    const json& colon = j.at("colon");
    t.colon_length_mm = colon.at("length_mm").get<double>();
    t.wall_thickness_mm = colon.at("wall_thickness_mm").get<double>();
    t.lumen_volume_mm3 = colon.at("lumen_volume_mm3").get<double>();
    t.fluid_volume_mm3 = colon.at("fluid_volume_mm3").get<double>();
    for (const auto& [name, s] : colon.at("landmarks_mm").items())
      t.landmarks_mm.emplace_back(name, s.get<double>());
    for (const auto& s : colon.at("segments"))
      t.segments.push_back({s.at("start_mm"), s.at("end_mm")});
    for (const auto& r : colon.at("anatomy"))
      t.anatomy.push_back(
          {r.at("name"), r.at("start_mm"), r.at("end_mm"), r.at("from"), r.at("to")});
    const json& cl = colon.at("centerline");
    const json& supine =
        cl.contains("supine_arclength_mm") ? cl["supine_arclength_mm"] : cl.at("arclength_mm");
    for (size_t i = 0; i < cl.at("points_lps").size(); ++i)
      t.centerline.push_back(
          {point_from_json(cl["points_lps"][i]), cl.at("radius_mm").at(i).get<double>(),
           cl.at("arclength_mm").at(i).get<double>(), supine.at(i).get<double>()});
    for (const auto& p : j.at("polyps"))
      t.polyps.push_back({p.at("id"), polyp_kind(p.at("kind")), p.at("radius_mm"),
                          point_from_json(p.at("center_lps")), point_from_json(p.at("base_lps")),
                          point_from_json(p.at("normal_lps")), p.at("arclength_mm"),
                          p.at("angle_deg"), p.at("behind_fold"), p.at("submerged")});
    for (const auto& s : j.at("strands"))
      t.strands.push_back({s.at("id"), point_from_json(s.at("center_lps")),
                           point_from_json(s.at("direction_lps")), s.at("radius_mm"),
                           s.at("length_mm"), s.at("circumference_mm"), s.at("arclength_mm")});
    for (const auto& f : j.at("folds"))
      t.folds.push_back({f.value("id", int(t.folds.size()) + 1), f.at("arclength_mm"),
                         f.value("supine_arclength_mm", f.at("arclength_mm").get<double>()),
                         f.at("angle_deg"), f.at("depth_fraction")});
    for (const auto& p : j.at("fluid_pools"))
      t.fluid_pools.push_back({p.at("start_mm"), p.at("end_mm"), p.at("level_y_lps"), p.at("hu"),
                               p.value("dependent_side", std::string("posterior"))});
    for (const auto& g : j.at("gas_pockets"))
      t.gas_pockets.push_back(
          {g.at("organ"), point_from_json(g.at("center_lps")), g.at("radius_mm")});
    return t;
  } catch (const json::exception& e) {
    throw InvalidInputError(std::string("truth.json: ") + e.what());
  }
}

PhantomTruth read_truth(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path.string() + ": cannot open");
  try {
    return truth_from_json(json::parse(in));
  } catch (const json::parse_error& e) {
    throw InvalidInputError(path.string() + ": " + e.what());
  }
}

}  // namespace colonflat::phantom
