#pragma once
// What a virtual fly-through shows of the colon wall (issue 17): the standard 3D reading moves a
// camera along the centerline from the rectum to the cecum (antegrade) and back (retrograde),
// looking ahead with a wide field of view. A wall point is seen by a flight if some camera
// position of it has the point inside its view cone, within reading distance, with no wall in
// between — so the wall on the far side of a fold, facing away from the camera, stays unseen by
// one flight and is seen by the other. This is what the flattened image adds: it shows all of the
// wall, and this says which parts a fly-through would have missed.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/centerline/centerline.hpp"
#include "core/common/progress.hpp"
#include "core/coverage/triangle_grid.hpp"

namespace colonflat::coverage {

struct FlythroughOptions {
  double field_of_view_deg = 120;  ///< the camera's full cone angle, (0, 180)
  double camera_step_mm = 2;       ///< between a flight's camera positions along the path
  /// Wall further from the camera than this is not counted as seen: at that distance a polyp
  /// is a few pixels of a grazing view.
  double max_distance_mm = 80;
  /// A face this close before the wall point is the point's own wall, not one hiding it.
  double clearance_mm = 0.5;
};

/// Bits of flythrough_visibility's answer.
enum FlightSeen : uint8_t { kSeenAntegrade = 1, kSeenRetrograde = 2 };

/// For each wall point (`points` #P × 3, LPS mm; `arclength_mm` #P, each point's place along
/// `path`, e.g. the camera it is registered to), whether the antegrade flight (from s = 0,
/// looking towards increasing s along the path's tangent) and the retrograde flight (from the
/// end, looking back) see it: kSeenAntegrade | kSeenRetrograde bits. `wall` holds the faces that
/// may hide a point. Reports stage "flythrough" through `progress`. Throws InvalidInputError if
/// the sizes differ, the path has fewer than 2 samples or an option is out of range.
std::vector<uint8_t> flythrough_visibility(const std::vector<Eigen::Vector3f>& points,
                                           const std::vector<float>& arclength_mm,
                                           const TriangleGrid& wall, const Centerline& path,
                                           const FlythroughOptions& options = {},
                                           const ProgressFn& progress = {});

/// What the two flights saw of a wall, by area.
struct FlythroughCoverage {
  double field_of_view_deg = 120;
  double wall_area_mm2 = 0;
  double antegrade = 0;  ///< the fraction of the wall's area the antegrade flight sees, [0, 1]
  double two_way = 0;    ///< … that either flight sees
};

/// The coverage of the wall mesh (`positions` #V × 3 LPS mm, `triangles` #F × 3, `arclength_mm`
/// #V each vertex's place along `path`): flythrough_visibility of every vertex, each weighted by
/// a third of its faces' area. Throws as TriangleGrid and flythrough_visibility do.
FlythroughCoverage flythrough_coverage(const std::vector<Eigen::Vector3f>& positions,
                                       const std::vector<std::array<int32_t, 3>>& triangles,
                                       const std::vector<float>& arclength_mm,
                                       const Centerline& path,
                                       const FlythroughOptions& options = {},
                                       const ProgressFn& progress = {});

/// Each vertex's share of the mesh's area: a third of the area of each face around it (mm²).
/// #V values; InvalidInputError if a face's index is out of range.
std::vector<double> vertex_areas(const std::vector<Eigen::Vector3f>& positions,
                                 const std::vector<std::array<int32_t, 3>>& triangles);

}  // namespace colonflat::coverage
