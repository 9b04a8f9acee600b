#pragma once
// Lumen segmentation with electronic cleansing: CT → colon lumen segments + cleansed volume.
#include <optional>
#include <string>
#include <vector>

#include "core/common/progress.hpp"
#include "core/io/label_volume.hpp"
#include "core/io/volume.hpp"

namespace colonflat {

struct SegmentationOptions {
  double air_threshold_hu = -800.0;      ///< insufflated air is below this
  double tagging_threshold_hu = 200.0;   ///< tagged fluid is above this (and touches the air lumen)
  std::optional<Eigen::Vector3d> seed_lps;  ///< if set, the colon is the gas component containing it
  double min_segment_length_mm = 100.0;  ///< shorter colon segments are reported but not flattened
};

struct LumenSegment {
  int id = 0;                    ///< label in ColonSegmentation::lumen (1..N)
  size_t voxels = 0;
  double volume_mm3 = 0;
  double length_mm = 0;          ///< geodesic extent of the segment (a lower bound of its centerline)
  Eigen::Vector3d centroid_lps = Eigen::Vector3d::Zero();
  bool flatten = false;          ///< long enough to be flattened (length ≥ min_segment_length_mm)
};

struct ColonSegmentation {
  LabelVolume lumen;   ///< 0 outside the colon, 1..N the colon segments (air + tagged fluid)
  Volume cleansed;     ///< the CT with tagged fluid and the air–fluid interface layer set to air
  std::vector<LumenSegment> segments;
  std::vector<std::string> warnings;
};

/// Segments the colon lumen of `ct`. Throws InvalidInputError when the volume is empty or all
/// air, holds no colon-like gas, or the colon touches the volume's edge.
ColonSegmentation segment_colon(const Volume& ct, const SegmentationOptions& options = {},
                                const ProgressFn& progress = {});

}  // namespace colonflat
