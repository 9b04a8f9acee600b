#pragma once
// One colon segment from its annulus to the flat mesh the study keeps: the conformal map scaled
// to the centerline's length, every vertex registered to a camera, the local distortion.
#include <optional>

#include "core/camera/camera_registration.hpp"
#include "core/centerline/centerline.hpp"
#include "core/conformal/conformal_map.hpp"
#include "core/study/flat_mesh_file.hpp"
#include "core/study/study_document.hpp"

namespace colonflat {

struct FlattenedSegment {
  FlatMap map;            ///< v ∈ [0, H], H = the centerline's length (mm)
  Centerline centerline;  ///< the camera path: the CT's, or derived from the map
  CameraRegistration cameras;
};

/// Flattens the annulus (boundary `rectum` at v = 0, `cecum` at v = H). With a centerline, H is
/// its length; without (a mesh from another tool, no CT), the centerline is derived from the
/// map's level sets first (centerline_from_flat_map) and the map scaled to its length, which
/// keeps it conformal. `options.height_mm` is ignored. Throws as ConformalSolver, and
/// InvalidInputError for an empty centerline.
FlattenedSegment flatten_segment(const SurfaceMesh& annulus, SurfaceMesh::HalfedgeHandle rectum,
                                 SurfaceMesh::HalfedgeHandle cecum,
                                 const std::optional<Centerline>& centerline,
                                 const ConformalOptions& options = {},
                                 const ProgressFn& progress = {});

/// The flat-<id>.ply arrays of a flattened segment.
FlatMeshFile flat_mesh_file(const FlattenedSegment& segment);

/// study.json's record of the map: the rectangle (mm), the distortion, what the conformal stage
/// repaired and its factorization, the flat mesh's size and the map's step timings (s).
StudySegmentMap study_segment_map(const FlattenedSegment& segment);

}  // namespace colonflat
