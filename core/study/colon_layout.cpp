#include "core/study/colon_layout.hpp"

#include "core/common/errors.hpp"

namespace colonflat {

const ColonSpan& ColonLayout::span(int id) const {
  for (const ColonSpan& s : segments)
    if (s.id == id) return s;
  throw InvalidInputError("the colon layout has no segment " + std::to_string(id));
}

ColonLayout colon_layout(const std::vector<Centerline>& centerlines, const std::vector<int>& ids,
                         const std::vector<bool>& flattened) {
  if (centerlines.size() != ids.size() || ids.size() != flattened.size())
    throw InvalidInputError("colon_layout: " + std::to_string(centerlines.size()) +
                            " centerlines, " + std::to_string(ids.size()) + " ids and " +
                            std::to_string(flattened.size()) + " flags: one each per segment");
  ColonLayout layout;
  double at = 0;
  for (size_t k = 0; k < centerlines.size(); ++k) {
    const Centerline& c = centerlines[k];
    if (c.size() == 0)
      throw InvalidInputError("colon_layout: segment " + std::to_string(ids[k]) +
                              " has an empty centerline");
    if (k > 0) {
      const Centerline& previous = centerlines[k - 1];
      ColonGap gap;
      gap.after_id = ids[k - 1];
      gap.before_id = ids[k];
      gap.from_lps = previous.points().back();
      gap.to_lps = c.points().front();
      gap.start_mm = at;
      at += (gap.to_lps - gap.from_lps).norm();
      gap.end_mm = at;
      layout.gaps.push_back(gap);
    }
    layout.segments.push_back({ids[k], bool(flattened[k]), at, at + c.length_mm()});
    at += c.length_mm();
    if (flattened[k]) layout.flattened_mm += c.length_mm();
  }
  layout.length_mm = at;
  return layout;
}

}  // namespace colonflat
