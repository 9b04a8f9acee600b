#include "core/render/render_scene.hpp"

#include <cmath>

#include "core/common/errors.hpp"

namespace colonflat::render {
namespace {

[[noreturn]] void reject(const std::string& what) {
  throw InvalidInputError("render scene: " + what);
}

template <typename Matrix>
void require_finite(const Matrix& m, const std::string& name) {
  if (!m.allFinite()) reject(name + " holds a non-finite value");
}

void validate_mesh(const FlatMesh& mesh) {
  const Eigen::Index nv = mesh.positions.rows();
  if (nv < 3 || mesh.faces.rows() < 1)
    reject("the flat mesh needs at least 3 vertices and 1 face (has " + std::to_string(nv) +
           " and " + std::to_string(mesh.faces.rows()) + ")");
  auto same_count = [&](Eigen::Index n, const std::string& name) {
    if (n != nv)
      reject(name + " has " + std::to_string(n) + " rows, positions has " + std::to_string(nv));
  };
  same_count(mesh.uv.rows(), "uv");
  same_count(mesh.camera_s.size(), "camera_s");
  require_finite(mesh.positions, "positions");
  require_finite(mesh.uv, "uv");
  require_finite(mesh.camera_s, "camera_s");
  if (!(mesh.width_mm > 0 && std::isfinite(mesh.width_mm) && mesh.height_mm > 0 &&
        std::isfinite(mesh.height_mm)))
    reject("the rectangle must have a positive, finite width and height (W = " +
           std::to_string(mesh.width_mm) + ", H = " + std::to_string(mesh.height_mm) + " mm)");
  if (mesh.faces.minCoeff() < 0 || mesh.faces.maxCoeff() >= nv)
    reject("a face index is outside [0, " + std::to_string(nv) + ")");
  for (const auto& [name, values] : mesh.scalars) {
    same_count(values.size(), "scalar \"" + name + "\"");
    require_finite(values, "scalar \"" + name + "\"");
  }
}

}  // namespace

void validate_scene(const RenderScene& scene) {
  if (!scene.ct) reject("no CT volume");
  validate_geometry(scene.ct->geometry(), "render scene CT", VolumeLimits::unbounded());
  if (scene.ct->voxels().size() != scene.ct->geometry().voxel_count())
    reject("the CT's voxel buffer does not match its dimensions");
  validate_mesh(scene.mesh);
  if (scene.camera_path.rows() < 1) reject("the camera path is empty");
  require_finite(scene.camera_path, "camera_path");
}

}  // namespace colonflat::render
