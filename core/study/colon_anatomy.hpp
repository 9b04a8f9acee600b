#pragma once
// Where along the colon each anatomical segment lies — rectum, sigmoid, descending, splenic
// flexure, transverse, hepatic flexure, ascending, cecum — from the centerline's geometry alone:
// its height and side in the body, its extreme points and its anal end.
//
// Frame: DICOM patient LPS mm (+x patient left, +y posterior, +z superior), fixed: the rules read
// "left" and "up" off x and z, so a path in another frame is refused (see the checks), never
// relabelled. Coordinate: whole-colon arclength ("colon mm"), the ColonLayout's: the anal end of
// the first centerline at 0, the collapsed gaps counted with their straight length. The first
// centerline begins at the lowest rectal air, so colon mm is the distance from there — the
// nearest the CT shows to the anal verge.
//
// The rules, on the whole colon's path P(s), s ∈ [0, L] (its x extent W, its z extent H):
//  - splenic flexure apex: the highest point (largest z) left of the colon's midline
//    (x > the middle of its x extent); hepatic flexure apex: the highest point right of it.
//  - each flexure: the contiguous stretch around its apex within 0.1·H below the apex height —
//    the bend where the path turns from vertical to horizontal.
//  - rectum: from 0 up to where the path stops rising along the sacrum: the first s in
//    [0.05·L, 0.15·L] where the chord over ±0.01·L is closer to horizontal than to vertical
//    (elevation < 45°); 0.15·L if it keeps rising (the rectum is at most ~15 cm of ~1.5 m).
//  - descending: the path on the left wall before the splenic flexure: back from the flexure,
//    the last unbroken run within 0.1·W of the largest x before the flexure, up to the flexure.
//  - cecum: the last 0.05·L (the blind end; the ileocecal valve is not seen on a centerline).
//  - sigmoid: between rectum and descending; transverse: between the flexures; ascending:
//    between the hepatic flexure and the cecum.
// The thresholds are fractions of the colon's own size, so the rules hold in any length unit
// (a path in isotropic voxel units labels as in mm).
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/centerline/centerline.hpp"
#include "core/common/errors.hpp"
#include "core/study/colon_layout.hpp"

namespace colonflat {

/// The anatomical segments of the large intestine, in order from the anal end.
enum class ColonRegion {
  kRectum,
  kSigmoid,
  kDescending,
  kSplenicFlexure,
  kTransverse,
  kHepaticFlexure,
  kAscending,
  kCecum
};

/// "rectum", "sigmoid", "descending", "splenic_flexure", "transverse", "hepatic_flexure",
/// "ascending", "cecum".
std::string_view to_string(ColonRegion region);
/// The region with that name; InvalidInputError for any other text.
ColonRegion parse_colon_region(std::string_view name);

/// One region's interval along the whole colon (colon mm, anal end 0).
struct AnatomicalInterval {
  ColonRegion region = ColonRegion::kRectum;
  double start_mm = 0, end_mm = 0;
};

struct ColonAnatomy {
  /// The eight regions in order from the anal end, each starting where the previous one ends,
  /// together covering [0, the colon's length]; empty when the geometry allowed no labelling.
  std::vector<AnatomicalInterval> regions;
  /// Why `regions` is empty (the message of the AnatomyUndecidedError); empty when labelled.
  std::string undecided;
  /// The region at `colon_mm` (a boundary belongs to the region it begins); nullopt when the
  /// anatomy is undecided or colon_mm lies outside [0, length].
  [[nodiscard]] std::optional<ColonRegion> region_at(double colon_mm) const;
  /// The regions meeting [start_mm, end_mm], clipped to it, in order.
  [[nodiscard]] std::vector<AnatomicalInterval> within(double start_mm, double end_mm) const;
};

/// [{"name", "start_mm", "end_mm"}, ...]: the regions as the API and the export show them.
nlohmann::json to_json(const std::vector<AnatomicalInterval>& regions);
/// The name of the region at `colon_mm` as JSON: a string, or null where the anatomy has none.
nlohmann::json region_name_json(const ColonAnatomy& anatomy, double colon_mm);
/// Why the anatomy is undecided as JSON: the reason, or null where the colon is labelled.
nlohmann::json undecided_json(const ColonAnatomy& anatomy);

/// The path's geometry does not allow the rules: not a whole colon (a partial one, one tube) or
/// not in LPS (mirrored, upside down, rotated). The message names the check that failed.
class AnatomyUndecidedError : public InvalidInputError {
 public:
  using InvalidInputError::InvalidInputError;
};

/// Labels a whole colon's path: `points_lps` (≥ 3, finite) at whole-colon arclength `colon_mm`
/// (same size, starting at 0, non-decreasing, ending above 0), anal end first.
/// Throws InvalidInputError if the inputs are malformed, AnatomyUndecidedError if the geometry
/// does not allow the rules — a partial colon or a non-LPS frame: the anal end is not in the
/// lowest quarter of the colon's height or is more than a quarter of its width off its midline
/// (the rectum is central); a flexure apex is missing, not in the upper half of the height or
/// within a tenth of the width of the midline; the splenic flexure (left) does not come before
/// the hepatic flexure (right) — a mirrored colon; the cecal end is not right of the midline and
/// in the lower half of the height; or the regions do not follow each other with positive
/// lengths. There are no partial labels: a piece of colon is not guessed at.
ColonAnatomy colon_path_anatomy(const std::vector<Eigen::Vector3d>& points_lps,
                                const std::vector<double>& colon_mm);

/// Labels a study's colon: `centerlines` one per segment of `layout`, in its order (anal end
/// first, each oriented rectum → cecum). Each collapsed gap is bridged by the straight line
/// between its ends (layout.gaps' from_lps → to_lps, sampled every ~1 mm), so the regions stay
/// on the layout's coordinate. Throws as colon_path_anatomy, and InvalidInputError if the
/// centerlines do not match the layout (count, lengths).
ColonAnatomy colon_anatomy(const std::vector<Centerline>& centerlines, const ColonLayout& layout);

}  // namespace colonflat
