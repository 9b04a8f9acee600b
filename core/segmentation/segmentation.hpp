#pragma once
// Lumen segmentation with electronic cleansing: CT → colon lumen segments + cleansed volume.
//
// Lumen. Gas is HU < air_threshold_hu, tagged fluid HU > tagging_threshold_hu. The blurred
// air–fluid level in between reads like tissue; it belongs to the lumen: up to 3 mm of such
// voxels between fluid and the air above it are the interface. Gas, fluid and interface form
// 6-connected components; "up" is the grid direction along which the colon's fluid meets its
// air (so supine, prone and decubitus scans all work). The final lumen is the chosen
// components' voxels that are darker than -500 HU in the cleansed volume, grown by at most two
// voxels into the partial volume that is darker too: the level the surface stage extracts.
//
// Cleansing. Fluid and interface become air. The voxels of each fluid body and two voxels
// around it are unmixed as tissue (40 HU) blended with the lumen at their height (the fluid,
// or near the level the measured air–fluid blend), the lumen replaced by air: the wall under
// the fluid keeps the air → tissue profile it has above it, submerged polyps stay tissue, and
// no sheet is left at the level. Only the colon's fluid is touched; bone and the rest of the
// CT are unchanged.
//
// Colon selection, in this order, for each gas component (of ≥ 20 mm³ of air):
//   1. outside the body: at least half of its voxels lie in blobs of their own slice that
//      reach the grid's side (i or j) edges; air around the body does in every slice, a colon
//      that the field of view cuts only where it is cut;
//   2. lung-like: its air averages above -900 HU (lung parenchyma reads about -850 HU);
//   3. colon-like: tube-shaped and long, i.e. a geodesic extent (the longest shortest path
//      inside it, a double Dijkstra sweep on ~2.5 mm cells) of at least 100 mm and a volume of
//      at most 1.25 π r² · extent, r its largest inscribed radius (the stomach's flat gas cap
//      and other blobs are wider than any tube of their length); small-bowel gas pockets and
//      the stomach are too short or not tube-shaped.
// Without a seed every colon-like component is a colon segment. A colon-like component that
// touches any face of the grid is an error. With seed_lps, the colon is the one component
// (gas or fluid under gas) at the seed, colon-like or not (a warning says when not); a seed
// outside the grid, in tissue, in dense tissue without gas or in air outside the body is an
// error, and so is a seeded component touching the grid's edge.
//
// Segment ids run rectum first: segment 1 has the most inferior end, each next one starts
// nearest to where the previous one ended. The centerline stage orders them precisely.
#include <optional>
#include <string>
#include <vector>

#include "core/common/progress.hpp"
#include "core/io/label_volume.hpp"
#include "core/io/volume.hpp"

namespace colonflat {

struct SegmentationOptions {
  double air_threshold_hu = -800.0;     ///< insufflated air is below this
  double tagging_threshold_hu = 200.0;  ///< tagged fluid is above this (and touches the air lumen)
  /// If set, the colon is the gas component containing this point (see the rules above).
  std::optional<Eigen::Vector3d> seed_lps;
  double min_segment_length_mm = 100.0;  ///< shorter colon segments are reported but not flattened
};

struct LumenSegment {
  int id = 0;  ///< label in ColonSegmentation::lumen (1..N)
  size_t voxels = 0;
  double volume_mm3 = 0;
  /// Geodesic extent of the segment: about its centerline length, a little less where the
  /// shortest path cuts the inside of bends.
  double length_mm = 0;
  Eigen::Vector3d centroid_lps = Eigen::Vector3d::Zero();
  bool flatten = false;  ///< long enough to be flattened (length ≥ min_segment_length_mm)
};

struct ColonSegmentation {
  LabelVolume lumen;  ///< 0 outside the colon, 1..N the colon segments (air + tagged fluid)
  Volume cleansed;    ///< the CT with tagged fluid and the air–fluid interface layer set to air
  std::vector<LumenSegment> segments;
  std::vector<std::string> warnings;
};

/// Segments the colon lumen of `ct` (rules above). Throws InvalidInputError when the options
/// are inconsistent, the volume is empty, constant or all air (over 95% below the air
/// threshold), holds no colon-like gas, the colon touches the volume's edge, or the seed is
/// not in gas inside the body.
ColonSegmentation segment_colon(const Volume& ct, const SegmentationOptions& options = {},
                                const ProgressFn& progress = {});

}  // namespace colonflat
