#pragma once
// Ground truth of a generated phantom, in DICOM patient coordinates (LPS, mm).
// Serialised as truth.json; tests of every later stage read it.
#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/io/volume.hpp"
#include "core/phantom/colon_path.hpp"

namespace colonflat::phantom {

enum class PolypKind { kSessile, kPedunculated, kFlat };
std::string to_string(PolypKind kind);

struct PolypTruth {
  int id = 0;
  PolypKind kind = PolypKind::kSessile;
  double radius_mm = 0;        ///< half the diameter
  Eigen::Vector3d center_lps;  ///< centre of the polyp head (always inside the polyp)
  Eigen::Vector3d base_lps;    ///< where it sits on the wall
  Eigen::Vector3d normal_lps;  ///< unit, from the wall into the lumen
  double arclength_mm = 0;     ///< along the centerline, from the rectum end
  double angle_deg = 0;        ///< around the centerline, in the path's rotation-minimising frame
  bool behind_fold = false;    ///< on the proximal (cecum) side of a fold
  bool submerged = false;      ///< under tagged fluid
};

struct StrandTruth {
  int id = 0;
  Eigen::Vector3d center_lps;
  Eigen::Vector3d direction_lps;  ///< unit axis
  double radius_mm = 0;
  double length_mm = 0;         ///< wall to wall
  double circumference_mm = 0;  ///< 2πr: the length of the loop that removes the handle
  double arclength_mm = 0;
};

struct FoldTruth {
  int id = 0;  ///< the same fold has the same id in the supine and the prone scan
  double arclength_mm = 0;
  double supine_arclength_mm = 0;  ///< where the fold's wall lies on the supine scan's path
  double angle_deg = 0;            ///< centre of the fold's sector
  double depth_fraction = 0;       ///< protrusion as a fraction of the local radius
};

struct FluidPoolTruth {
  double start_mm = 0, end_mm = 0;  ///< arc-length range
  double level_y_lps = 0;  ///< fluid fills the lumen beyond the level on the dependent side
  double hu = 0;
  std::string dependent_side = "posterior";  ///< "posterior" (y > level, supine), "anterior"
                                             ///< (y < level, prone)
};

struct SegmentTruth {
  double start_mm = 0, end_mm = 0;  ///< arc-length range of one air-continuous piece
  [[nodiscard]] double length_mm() const { return end_mm - start_mm; }
};

struct CenterlineSampleTruth {
  Eigen::Vector3d point_lps;
  double radius_mm = 0;
  double arclength_mm = 0;
  /// The supine scan's arclength of the wall around this point: the correspondence between the
  /// two scans of one patient along the colon (equal to arclength_mm on a supine scan).
  double supine_arclength_mm = 0;
};

struct GasPocketTruth {
  std::string organ;  ///< "stomach", "small_bowel"
  Eigen::Vector3d center_lps;
  double radius_mm = 0;
};

struct PhantomTruth {
  std::string size;
  std::string position = "supine";  ///< "supine" or "prone": the scan of the same patient
  uint32_t seed = 0;
  VolumeGeometry geometry;
  double colon_length_mm = 0;
  double wall_thickness_mm = 0;
  double lumen_volume_mm3 = 0;  ///< air + tagged fluid, counted on the voxel grid
  double fluid_volume_mm3 = 0;
  std::vector<CenterlineSampleTruth> centerline;  ///< rectum → cecum, every 1 mm
  std::vector<std::pair<std::string, double>> landmarks_mm;
  std::vector<SegmentTruth> segments;
  std::vector<PathRegion> anatomy;  ///< anatomical_regions of the path, anal end first
  std::vector<PolypTruth> polyps;
  std::vector<StrandTruth> strands;
  std::vector<FoldTruth> folds;
  std::vector<FluidPoolTruth> fluid_pools;
  std::vector<GasPocketTruth> gas_pockets;
};

nlohmann::json to_json(const PhantomTruth& truth);
/// truth.json's colon.anatomy: [{name, start_mm, end_mm, from, to}, ...].
nlohmann::json anatomy_json(const std::vector<PathRegion>& regions);
/// Parses truth.json. Throws InvalidInputError on a malformed document.
PhantomTruth truth_from_json(const nlohmann::json& json);
PhantomTruth read_truth(const std::filesystem::path& path);

}  // namespace colonflat::phantom
