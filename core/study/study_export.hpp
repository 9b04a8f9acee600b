#pragma once
// A ready study's results as DICOM Secondary Captures for the PACS: the flattened colon in parts
// of a sensible size, and a page of the findings. The caller sends the files (STOW-RS).
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/common/progress.hpp"
#include "core/io/dicom_source.hpp"
#include "core/render/renderer.hpp"
#include "core/study/study_scene.hpp"

namespace colonflat {

struct StudyExportOptions {
  /// Pixels per mm of the rectangle; 0: 512 pixels around the colon, within [1, 4] px/mm.
  double px_per_mm = 0;
  int part_px = 1024;  ///< pixels along the colon per image (the last part is shorter)
  render::RenderMode mode = render::RenderMode::kEndoluminal;
};

struct StudyExportFile {
  std::filesystem::path file;
  std::string series_instance_uid, sop_instance_uid;
  std::string kind;  ///< "flat" (a part of the flattened colon) or "report" (the findings page)
};

/// Draws one part of a segment's flattened image: render_flat of a renderer whose scene is that
/// segment's (the caller admits and serialises each draw).
using FlatDraw =
    std::function<render::RgbaImage(int segment_id, const render::FlatRequest& request)>;

/// Ray casts every flattened segment of `view` in order with `draw`, each from its rectum end on
/// in parts of options.part_px pixels along the colon, each across the whole image
/// u ∈ [−b, W + b] (the rectangle and its overlap band, render::flat_band_mm; (W + 2b) ·
/// px_per_mm pixels), and writes each into `out_dir` (created) as a Secondary Capture of one new
/// series ("colonflat conformal flattened colon (n parts, m segments)", each instance's
/// ImageComments "part k of n: segment s, a-b mm of it (c-d mm from the rectum end of the
/// colon)"); then `findings` (text lines; the first a title) as a report page in a second new
/// series. Every instance carries `source`'s patient and study attributes. Returns the files
/// written, parts first. `progress` hears ("render", fraction) before each part and the report.
/// Throws InvalidInputError for a study without a flattened segment or bad options, and what
/// `draw`, `progress` and write_secondary_capture throw.
std::vector<StudyExportFile> write_study_export(const StudyView& view, const FlatDraw& draw,
                                                const std::vector<std::string>& findings,
                                                const SourceStudyAttributes& source,
                                                const std::filesystem::path& out_dir,
                                                const StudyExportOptions& options = {},
                                                const ProgressFn& progress = {});

}  // namespace colonflat
