#pragma once
// JSON forms of points and volume geometry, shared by every file that stores them (truth.json,
// study.json): a point is [x, y, z] in LPS mm; a geometry is {dims, spacing_mm, origin_lps,
// direction_columns}.
#include <nlohmann/json.hpp>

#include "core/common/errors.hpp"
#include "core/io/volume.hpp"

namespace colonflat {

inline nlohmann::json point_json(const Eigen::Vector3d& p) {
  return nlohmann::json::array({p.x(), p.y(), p.z()});
}

/// Throws InvalidInputError unless `j` is an array of three numbers.
inline Eigen::Vector3d point_from_json(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InvalidInputError("expected a point [x, y, z], got " + j.dump());
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

inline nlohmann::json geometry_json(const VolumeGeometry& g) {
  nlohmann::json direction = nlohmann::json::array();
  for (int c = 0; c < 3; ++c) direction.push_back(point_json(Eigen::Vector3d(g.direction.col(c))));
  return {{"dims", g.dims},
          {"spacing_mm", point_json(g.spacing)},
          {"origin_lps", point_json(g.origin)},
          {"direction_columns", direction}};
}

inline VolumeGeometry geometry_from_json(const nlohmann::json& j) {
  VolumeGeometry g;
  g.dims = j.at("dims").get<std::array<int64_t, 3>>();
  g.spacing = point_from_json(j.at("spacing_mm"));
  g.origin = point_from_json(j.at("origin_lps"));
  for (int c = 0; c < 3; ++c) g.direction.col(c) = point_from_json(j.at("direction_columns").at(c));
  return g;
}

}  // namespace colonflat
