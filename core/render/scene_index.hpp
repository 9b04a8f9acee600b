#pragma once
// Internal to the render stage: what both ray casters derive once per scene — the LPS → texture
// transform, a uniform grid of triangle lists over (u, v) (so a tile touches only its own
// triangles) and the CT's block maxima for empty-space skipping in the endoluminal view.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/render/flat_surface_image.hpp"
#include "core/render/gradient_volume.hpp"
#include "core/render/render_scene.hpp"

namespace colonflat::render::detail {

/// Texture coordinates follow GL: voxel (i, j, k) has its centre at tc = ((i, j, k) + ½) / dims.
struct VolumeFrame {
  Eigen::Matrix4f lps_to_index;  ///< LPS mm → continuous voxel index
  Eigen::Matrix4f lps_to_tex;    ///< LPS mm → normalised texture coordinates
  Eigen::Vector3f dims;          ///< voxels along i, j, k
  float min_spacing_mm = 1;
};
VolumeFrame make_volume_frame(const VolumeGeometry& geometry);

/// Triangle lists per cell of a uniform grid over [0, W] × [0, H]: a face is listed in every
/// cell its uv bounding box overlaps. About two faces per cell.
class UvGrid {
 public:
  UvGrid() = default;
  explicit UvGrid(const FlatMesh& mesh);

  /// Appends (to `out`, cleared first) each face whose uv bounding box overlaps the region once.
  void faces_in_region(double u0, double u1, double v0, double v1,
                       std::vector<uint32_t>& out) const;
  /// The faces whose bounding box overlaps the cell holding (u, v): candidates for a point.
  [[nodiscard]] std::span<const uint32_t> faces_near(double u, double v) const;

  /// The face of `mesh` (the one the grid was built from) under (u, v) and its barycentric
  /// weights (w0, w1, w2, summing to 1), as a rasteriser finds it: the first face listed whose
  /// weights are all ≥ −1e-9 (a point on a shared edge takes either face), skipping faces of
  /// zero area in uv. False when no face covers (u, v).
  bool locate(const FlatMesh& mesh, double u, double v, uint32_t& face,
              Eigen::Vector3d& weights) const;

 private:
  [[nodiscard]] int cell_u(double u) const;
  [[nodiscard]] int cell_v(double v) const;

  int nu_ = 0, nv_ = 0;
  double cell_w_ = 1, cell_h_ = 1;
  std::vector<uint32_t> start_;  // CSR: nu · nv + 1 offsets into faces_
  std::vector<uint32_t> faces_;
  std::vector<std::array<float, 4>> bounds_;  // per face: u_min, v_min, u_max, v_max
};

/// Per block of block³ voxels, the maximum HU of every voxel a trilinear sample inside the
/// block (faces included) can touch: the block, one voxel below and two above along each axis.
/// Independent of the threshold.
constexpr int kSkipBlock = 4;
struct BlockMax {
  int block = kSkipBlock;         ///< voxels per block side
  Eigen::Vector3i dims{0, 0, 0};  ///< blocks along i, j, k
  std::vector<int16_t> max;
};
BlockMax compute_block_max(const Volume& ct, int block = kSkipBlock);

/// Per block, the Chebyshev distance (in blocks, capped at 255) to the nearest block whose
/// maximum reaches `threshold_hu`: 0 on those, d > 0 means every block within d − 1 is air.
std::vector<uint8_t> skip_distances(const BlockMax& blocks, float threshold_hu);

/// A validated scene with its indices; owned by a Renderer, used under its lock.
struct PreparedScene {
  /// with_surface_image: build surface_image (else it stays empty and every flat request
  /// rasterises the mesh).
  explicit PreparedScene(std::shared_ptr<const RenderScene> scene, bool with_surface_image = true);

  /// The skip distances for `threshold_hu`, computed on first use (with the block maxima, which
  /// only the endoluminal view needs) and kept for the last threshold asked for.
  const std::vector<uint8_t>& skip_for(float threshold_hu);
  /// The smooth reconstruction's gradient texture (gradient_volume.hpp), computed on first use;
  /// release_gradient() frees it once the GPU holds a copy (the next use computes it again).
  const GradientVolume& gradient();
  void release_gradient();
  /// [min, max] of a per-vertex scalar over the mesh. Throws InvalidInputError if unknown.
  [[nodiscard]] std::pair<float, float> scalar_range(const std::string& name) const;

  std::shared_ptr<const RenderScene> scene;
  VolumeFrame frame;
  UvGrid grid;
  BlockMax blocks;  ///< empty until skip_for is first called
  std::map<std::string, std::pair<float, float>> scalar_ranges;
  float skip_threshold = 0;
  std::vector<uint8_t> skip;  ///< for skip_threshold; empty until first asked for
  std::unique_ptr<GradientVolume> gradient_volume;  ///< null until gradient() is first called
  FlatSurfaceImage surface_image;  ///< p and s on a grid over the rectangle, for coarse requests
};

}  // namespace colonflat::render::detail
