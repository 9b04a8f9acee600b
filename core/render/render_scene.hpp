#pragma once
// What the render stage draws: the cleansed CT and the conformally flattened colon wall, given as
// plain arrays (libigl style) so that this stage depends on no other stage's mesh types.
//
// Units and frames: every 3D point is LPS mm (the Volume's frame); (u, v) are mm in the flat
// rectangle [0, W] × [0, H], u around the colon, v along it (rectum v = 0 → cecum v = H);
// s is arc length along the camera path in mm.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "core/io/volume.hpp"

namespace colonflat::render {

/// Row-major so that each row (a vertex, a face) is contiguous and uploads to the GPU as is.
using Points3f = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Points2f = Eigen::Matrix<float, Eigen::Dynamic, 2, Eigen::RowMajor>;
using Faces = Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// The flattened wall: a triangle mesh with disk topology (seam vertices duplicated at u = 0 and
/// u = W) whose every vertex has a 3D position, rectangle coordinates and a camera parameter.
struct FlatMesh {
  Points3f positions;        ///< #V × 3, LPS mm: the vertex on the colon wall
  Points2f uv;               ///< #V × 2, mm: u ∈ [0, W] around, v ∈ [0, H] along
  Eigen::VectorXf camera_s;  ///< #V, mm: arc length on the camera path of the vertex's camera
  Faces faces;               ///< #F × 3 vertex indices (either orientation)
  double width_mm = 0;       ///< W
  double height_mm = 0;      ///< H
  /// Per-vertex scalars for the distortion overlay, by name (e.g. "log_area", "K"), each #V
  /// values; a per-face quantity is averaged onto the vertices by the producer.
  std::map<std::string, Eigen::VectorXf> scalars;
};

/// Everything one study's views need. The volume is shared, not copied (clinical CTs are
/// hundreds of MB).
struct RenderScene {
  std::shared_ptr<const Volume> ct;  ///< cleansed CT, int16 HU, LPS geometry
  FlatMesh mesh;
  /// #C × 3, LPS mm: the camera path sampled every 1 mm of arc length; row i is the camera at
  /// s = i mm, and c(s) interpolates linearly between rows (clamped to [0, #C − 1]).
  Points3f camera_path;
};

/// Throws InvalidInputError naming the offending array if the scene is inconsistent: no volume
/// or a volume with bad geometry, array sizes that differ, a face index out of range, a
/// non-finite value, W or H not positive, or an empty camera path.
void validate_scene(const RenderScene& scene);

}  // namespace colonflat::render
