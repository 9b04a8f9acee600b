#pragma once
// The per-study precompute: CT → segmentation → centerlines → surfaces → handle removal →
// opened tubes, written as a study directory. One free function for the whole job; the stages
// it calls are usable on their own.
#include <filesystem>
#include <string>
#include <vector>

#include "core/centerline/centerline.hpp"
#include "core/common/progress.hpp"
#include "core/conformal/conformal_map.hpp"
#include "core/segmentation/segmentation.hpp"
#include "core/study/study_document.hpp"
#include "core/surface/lumen_surface.hpp"
#include "core/topology/handles.hpp"

namespace colonflat {

struct PrecomputeOptions {
  SegmentationOptions segmentation;
  CenterlineOptions centerline;
  SurfaceOptions surface;
  HandleRemovalOptions handles;
  ConformalOptions conformal;  ///< height_mm is each segment's centerline length
  /// Radius of the disk removed at each end to open the tube, as a fraction of the local lumen
  /// radius at the centerline end.
  double end_opening_fraction = 0.5;
  /// The fly-through whose coverage of each flattened segment's wall study.json records.
  coverage::FlythroughOptions flythrough;
};

/// One flattened (or reported) colon segment, rectum → cecum order.
struct SegmentResult {
  int id = 0;            ///< label in lumen.nii.gz
  double length_mm = 0;  ///< centerline length
  double volume_mm3 = 0;
  bool flattened = false;
  int genus_before = 0, genus_after = 0;
  std::vector<RemovedHandle> handles;
  size_t vertices = 0, faces = 0;  ///< of the denoised closed surface
  Centerline centerline;
  double width_mm = 0, height_mm = 0;  ///< the flattened rectangle
  DistortionReport distortion;
  StudySegmentMap map;  ///< study.json's record of the map (study_segment_map)
};

struct PrecomputeResult {
  std::vector<SegmentResult> segments;
  std::vector<std::string> warnings;
  std::vector<std::pair<std::string, double>> timings_s;
};

/// Runs the precompute on the CT volume at `input` (.nii, .nii.gz, .mhd, .mha or a DICOM
/// directory) and writes `study_dir`:
///   study.json, centerline.json, surface.ply (all closed denoised segment surfaces),
///   annulus-<id>.ply (each flattened segment opened at both ends, boundary 0 at the rectum),
///   flat-<id>.ply (its conformal map onto the rectangle, flat_mesh_file.hpp),
///   cleansed.nii (int16 HU, uncompressed for fast loading), lumen.nii.gz (segment labels).
/// The directory appears complete or not at all. Throws InvalidInputError, IoError,
/// TopologyError or SolverError with the stage named.
PrecomputeResult run_precompute(const std::filesystem::path& input,
                                const std::filesystem::path& study_dir,
                                const PrecomputeOptions& options = {},
                                const ProgressFn& progress = {});

}  // namespace colonflat
