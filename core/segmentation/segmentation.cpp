#include "core/segmentation/segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/errors.hpp"
#include "core/segmentation/cleansing.hpp"
#include "core/segmentation/colon_selection.hpp"
#include "core/segmentation/components.hpp"
#include "core/segmentation/text.hpp"
#include "core/segmentation/voxel_classes.hpp"

namespace colonflat {
namespace {
using namespace segmentation;
using Eigen::Vector3d;

constexpr double kAllAirFraction = 0.95;  // more air than this: nobody in the field of view

void validate_options(const SegmentationOptions& o) {
  if (!std::isfinite(o.air_threshold_hu) || !std::isfinite(o.tagging_threshold_hu) ||
      o.air_threshold_hu >= o.tagging_threshold_hu)
    throw InvalidInputError("segmentation: the air threshold (" + format_mm(o.air_threshold_hu) +
                            " HU) must be finite and below the tagging threshold (" +
                            format_mm(o.tagging_threshold_hu) + " HU)");
  if (!std::isfinite(o.min_segment_length_mm) || o.min_segment_length_mm < 0)
    throw InvalidInputError("segmentation: min_segment_length_mm must be a length >= 0");
  if (o.seed_lps && !o.seed_lps->allFinite())
    throw InvalidInputError("segmentation: seed_lps is not a finite point");
}

void check_size(const Volume& ct) {
  const size_t n = ct.voxels().size();
  if (n == 0) throw InvalidInputError("segmentation: the CT volume is empty (no voxels)");
  if (n >= std::numeric_limits<uint32_t>::max())  // voxel indices are kept as uint32
    throw InvalidInputError("segmentation: the CT volume has " + std::to_string(n) +
                            " voxels, more than the 2^32 - 1 it can index");
}

void check_content(const Volume& ct, const ClassifiedVolume& c, const SegmentationOptions& o) {
  const size_t n = ct.voxels().size();
  if (c.min_hu == c.max_hu)
    throw InvalidInputError("segmentation: the CT volume is constant (every voxel is " +
                            std::to_string(c.min_hu) + " HU): there is no lumen to segment");
  if (double(c.air_voxels) > kAllAirFraction * double(n))
    throw InvalidInputError("segmentation: " + format_mm(100.0 * double(c.air_voxels) / double(n)) +
                            "% of the CT volume is below " + format_mm(o.air_threshold_hu) +
                            " HU: it is all air, with no patient in the field of view");
}

// Label 1..N of each component in `segments` order, 0 for the others.
std::vector<uint8_t> component_labels(const RunComponents& rc,
                                      const std::vector<Candidate>& segments) {
  std::vector<uint8_t> label(rc.count, 0);
  for (size_t s = 0; s < segments.size(); ++s) label[segments[s].component] = uint8_t(s + 1);
  return label;
}

// The fluid voxels that lie in a labelled component.
std::vector<uint32_t> colon_fluid(const RunComponents& rc, const std::vector<uint8_t>& label,
                                  const std::vector<uint32_t>& fluid) {
  std::vector<uint32_t> out;
  const auto ni = size_t(rc.dims[0]);
  for (const uint32_t n : fluid)
    if (const auto run = rc.find_run(int64_t(n % ni), n / ni); run && label[rc.component[*run]])
      out.push_back(n);
  return out;
}

// Overwrites `labels` (any content, one byte per voxel) with each labelled component's label.
void paint(const RunComponents& rc, const std::vector<uint8_t>& label,
           std::vector<uint8_t>& labels) {
  std::fill(labels.begin(), labels.end(), uint8_t{0});
  const auto rows = int64_t(rc.rows());
#pragma omp parallel for schedule(dynamic, 64)
  for (int64_t r = 0; r < rows; ++r)
    for (size_t n = rc.row_begin[r]; n < rc.row_begin[r + 1]; ++n)
      if (const uint8_t l = label[rc.component[n]]) {
        const auto row = labels.begin() + r * rc.dims[0];
        std::fill(row + rc.runs[n].i0, row + rc.runs[n].i1 + 1, l);
      }
}

// Voxel count and centroid of each label, in parallel over slices.
std::vector<LumenSegment> describe(const LabelVolume& lumen, const std::vector<Candidate>& segs,
                                   const VoxelBox& box, const SegmentationOptions& options) {
  const size_t n = segs.size();
  std::vector<size_t> count(n + 1, 0);
  std::vector<Vector3d> sum(n + 1, Vector3d::Zero());
#pragma omp parallel
  {
    std::vector<size_t> c(n + 1, 0);
    std::vector<Vector3d> s(n + 1, Vector3d::Zero());
#pragma omp for schedule(dynamic, 2)
    for (int64_t k = box.lo[2]; k <= box.hi[2]; ++k)
      for (int64_t j = box.lo[1]; j <= box.hi[1]; ++j)
        for (int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
          const uint8_t l = lumen.at(i, j, k);
          ++c[l];
          if (l) s[l] += Vector3d(double(i), double(j), double(k));
        }
#pragma omp critical
    for (size_t l = 1; l <= n; ++l) count[l] += c[l], sum[l] += s[l];
  }
  std::vector<LumenSegment> out;
  for (size_t l = 1; l <= n; ++l) {
    LumenSegment seg;
    seg.id = int(l);
    seg.voxels = count[l];
    seg.volume_mm3 = double(count[l]) * lumen.geometry.spacing.prod();
    seg.length_mm = segs[l - 1].shape.extent_mm;
    if (count[l]) seg.centroid_lps = lumen.geometry.index_to_lps(sum[l] / double(count[l]));
    seg.flatten = seg.length_mm >= options.min_segment_length_mm;
    out.push_back(seg);
  }
  return out;
}

void warn_short(const std::vector<LumenSegment>& segments, const SegmentationOptions& options,
                std::vector<std::string>& warnings) {
  for (const LumenSegment& s : segments)
    if (!s.flatten)
      warnings.push_back("colon segment " + std::to_string(s.id) + " is " + format_mm(s.length_mm) +
                         " mm long, shorter than " + format_mm(options.min_segment_length_mm) +
                         " mm: it is reported but not flattened");
}

}  // namespace

ColonSegmentation segment_colon(const Volume& ct, const SegmentationOptions& options,
                                const ProgressFn& progress) {
  validate_options(options);
  const auto& g = ct.geometry();
  check_size(ct);
  report_progress(progress, "segmentation", 0.0);
  ClassifiedVolume cv = classify_voxels(ct, options.air_threshold_hu, options.tagging_threshold_hu);
  check_content(ct, cv, options);
  // Bridge the partial volume between fluid and air in every direction, so that each fluid
  // pool joins the gas above it; which direction is up is known only once the colon is.
  const std::vector<GridDirection> all_directions{{0, -1}, {0, 1},  {1, -1},
                                                  {1, 1},  {2, -1}, {2, 1}};
  mark_gaps(g, all_directions, cv.fluid, cv.classes);
  report_progress(progress, "segmentation", 0.2);

  std::array<bool, 256> any_class{};
  for (int v = 0; v < 256; ++v) any_class[v] = voxel_class(uint8_t(v)) != kTissue;
  const RunComponents rc = label_components(g.dims, cv.classes.data(), any_class);
  const std::vector<ComponentStats> stats = component_stats(ct, cv.classes, rc);
  report_progress(progress, "segmentation", 0.4);

  ColonSegmentation out;
  const std::vector<Candidate> segments =
      select_colon(ct, rc, stats, options.seed_lps, out.warnings);
  const std::vector<uint8_t> label = component_labels(rc, segments);
  const std::vector<uint32_t> fluid = colon_fluid(rc, label, cv.fluid);
  report_progress(progress, "segmentation", 0.55);

  // The real air–fluid levels: only across the direction gravity pulls the fluid.
  const auto up = find_up_direction(g, fluid, cv.classes);
  clear_interface(cv.classes);
  if (up) mark_gaps(g, {*up}, fluid, cv.classes);
  out.cleansed = ct;
  const CleansingReport cleansing = cleanse_fluid(ct, up, fluid, cv.classes, out.cleansed);
  report_progress(progress, "segmentation", 0.8);

  // The classes are spent: their buffer becomes the lumen labels.
  out.lumen.geometry = g;
  out.lumen.labels = std::move(cv.classes);
  paint(rc, label, out.lumen.labels);
  for (const size_t n : cleansing.dense_voxels) out.lumen.labels[n] = 0;
  const VoxelBox box = finish_lumen(out.cleansed, segments_box(segments, stats), out.lumen.labels);
  out.segments = describe(out.lumen, segments, box, options);
  warn_short(out.segments, options, out.warnings);
  report_progress(progress, "segmentation", 1.0);
  return out;
}

}  // namespace colonflat
