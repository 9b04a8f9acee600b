#pragma once
// The wall a fly-through would miss, as a list a reader can act on: the connected regions of
// the wall mesh whose vertices none of the chosen flights sees (flythrough_visibility), each
// with its area and its place along the centerline, largest first.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace colonflat::coverage {

struct UnseenPatch {
  double area_mm2 = 0;            ///< a third of each face's area per vertex, summed
  double arclength_mm = 0;        ///< its place along the path: the area-weighted mean
  double from_mm = 0, to_mm = 0;  ///< the span of its vertices' arclengths
  Eigen::Vector3d center_lps;     ///< area-weighted centroid (LPS mm; may lie off the wall)
  size_t vertices = 0;
};

/// The regions, connected through the mesh's edges, of the vertices that no flight in `flights`
/// (kSeenAntegrade, kSeenRetrograde or both) saw: `seen` #V as flythrough_visibility answers
/// for every vertex of the mesh (`positions` #V × 3, `triangles` #F × 3, `arclength_mm` #V).
/// Patches under `min_area_mm2` are left out; the rest come largest first. Throws
/// InvalidInputError if the sizes differ, an index is out of range or `flights` names no flight.
std::vector<UnseenPatch> unseen_patches(const std::vector<Eigen::Vector3f>& positions,
                                        const std::vector<std::array<int32_t, 3>>& triangles,
                                        const std::vector<float>& arclength_mm,
                                        const std::vector<uint8_t>& seen, uint8_t flights,
                                        double min_area_mm2 = 0);

}  // namespace colonflat::coverage
