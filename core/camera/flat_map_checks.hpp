#pragma once
// Private to core/camera: the checks every camera-stage entry point makes of its FlatMap.
#include <cmath>
#include <string>

#include "core/common/errors.hpp"
#include "core/conformal/conformal_map.hpp"

namespace colonflat::camera_detail {

/// Throws InvalidInputError("<what>: …") if the map has no faces, uv.size() differs from the
/// vertex count, a uv is not finite or the height is not finite and positive.
inline void validate_flat_map(const FlatMap& map, const std::string& what) {
  const auto fail = [&](const std::string& why) { throw InvalidInputError(what + ": " + why); };
  if (map.mesh.n_faces() == 0) fail("the map has no faces");
  if (map.uv.size() != map.mesh.n_vertices())
    fail(std::to_string(map.uv.size()) + " uv for " + std::to_string(map.mesh.n_vertices()) +
         " vertices");
  if (!(std::isfinite(map.height) && map.height > 0)) fail("the map's height is not positive");
  for (const Eigen::Vector2d& uv : map.uv)
    if (!uv.allFinite()) fail("a uv is not finite");
}

}  // namespace colonflat::camera_detail
