#pragma once
// The whole colon as the reader must see it: its segments in order from the anal end, each
// placed along the colon, and the gaps between them — the collapsed stretches no flattening
// shows, stated with their length so that no wall is silently dropped.
#include <vector>

#include <Eigen/Core>

#include "core/centerline/centerline.hpp"

namespace colonflat {

/// One segment's centerline interval along the whole colon, the anal end at 0.
struct ColonSpan {
  int id = 0;
  bool flattened = false;  ///< shown as a flattened image (else: only its length is known)
  double start_mm = 0, end_mm = 0;
};

/// The stretch between two consecutive segments that no segment covers.
struct ColonGap {
  int after_id = 0, before_id = 0;  ///< the segments on its anal and its cecal side
  double start_mm = 0, end_mm = 0;
  Eigen::Vector3d from_lps, to_lps;  ///< the two segments' facing centerline ends
  [[nodiscard]] double length_mm() const { return end_mm - start_mm; }
};

struct ColonLayout {
  std::vector<ColonSpan> segments;  ///< anal end first
  std::vector<ColonGap> gaps;       ///< between consecutive segments, in order
  double length_mm = 0;             ///< segments and gaps
  double flattened_mm = 0;          ///< the flattened segments' centerline length
  /// The span of segment `id`; InvalidInputError if the layout has none.
  [[nodiscard]] const ColonSpan& span(int id) const;
  /// flattened_mm / length_mm: the share of the colon the flattened images show.
  [[nodiscard]] double coverage() const { return length_mm > 0 ? flattened_mm / length_mm : 0; }
};

/// Lays out `centerlines` (one per segment, each oriented and the list ordered from the anal end,
/// as extract_centerlines gives them) with their ids and whether each was flattened. A gap's
/// length is the straight distance between the facing centerline ends: the collapsed lumen has
/// no centerline to measure along, and the straight line is its shortest possible length.
/// Preconditions: the three lists have one entry per segment (InvalidInputError otherwise).
ColonLayout colon_layout(const std::vector<Centerline>& centerlines, const std::vector<int>& ids,
                         const std::vector<bool>& flattened);

}  // namespace colonflat
