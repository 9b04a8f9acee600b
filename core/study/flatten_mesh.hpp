#pragma once
// The flattening of a lumen surface from another tool, without a CT: mesh → annulus (handles
// removed, ends opened) → conformal map → centerline from the map's level sets → cameras,
// written as a study directory like run_precompute's (without the CT volumes).
#include <filesystem>

#include "core/common/progress.hpp"
#include "core/conformal/conformal_map.hpp"
#include "core/study/precompute.hpp"
#include "core/topology/tube_annulus.hpp"

namespace colonflat {

struct FlattenMeshOptions {
  TubeAnnulusOptions annulus;
  ConformalOptions conformal;  ///< height_mm is the derived centerline's length
  /// The fly-through whose coverage of the wall study.json records (along the derived
  /// centerline).
  coverage::FlythroughOptions flythrough;
};

/// Reads the mesh at `mesh_path` (.vtk legacy, .ply, .obj, .stl, .off; its coordinates are taken
/// as LPS mm), flattens it as one segment (id 1) and writes `study_dir`: study.json,
/// centerline.json, annulus-1.ply, flat-1.ply. The directory appears complete or not at all.
/// Throws InvalidInputError (unreadable mesh), IoError, TopologyError (not a tube) or
/// SolverError.
PrecomputeResult run_flatten_mesh(const std::filesystem::path& mesh_path,
                                  const std::filesystem::path& study_dir,
                                  const FlattenMeshOptions& options = {},
                                  const ProgressFn& progress = {});

}  // namespace colonflat
