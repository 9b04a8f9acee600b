#pragma once
// flat-<id>.ply: the cut, flattened colon wall of one segment, the study's link between the
// rectangle and the body. Binary little-endian PLY that any PLY tool opens; colonflat writes and
// reads exactly this layout:
//   comment colonflat-flat/1
//   comment rectangle <W> <H>                       (mm)
//   element vertex N: float x y z                   (LPS mm, on the wall)
//                     float u v                     (mm: u ∈ [0, W] around, v ∈ [0, H] along)
//                     float arclength               (mm: the vertex's camera on the centerline)
//                     float qc log_area             (local distortion: K, log area factor)
//   element face M:   list uchar int vertex_indices (triangles, the wall's orientation)
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace colonflat {

struct FlatMeshFile {
  double width_mm = 0, height_mm = 0;         ///< W, H of the rectangle
  std::vector<Eigen::Vector3f> position_lps;  ///< #V
  std::vector<Eigen::Vector2f> uv;            ///< #V
  std::vector<float> arclength_mm;            ///< #V
  std::vector<float> qc;                      ///< #V: K = σmax/σmin of the faces around
  std::vector<float> log_area;                ///< #V: log area factor of the faces around
  std::vector<std::array<int32_t, 3>> triangles;
};

/// Throws InvalidInputError if the arrays' sizes differ, an index is out of range or a value is
/// not finite; IoError if the file cannot be written. Atomic: the file appears whole or not at all.
void write_flat_mesh(const FlatMeshFile& mesh, const std::filesystem::path& path);

/// Reads write_flat_mesh's layout. Throws IoError if unreadable, InvalidInputError naming the
/// file and what is wrong if the header differs, the file is truncated, an index is out of range
/// or a value is not finite. Checks sizes against the file length before allocating.
FlatMeshFile read_flat_mesh(const std::filesystem::path& path);

}  // namespace colonflat
