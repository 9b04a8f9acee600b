#pragma once
// A ready study's results as DICOM for the PACS: the flattened colon in parts of a sensible size
// and a page of the findings (Secondary Captures), each finding's key images (key_images.hpp) and
// the findings report as a Comprehensive SR (findings_sr.hpp) referencing them. The caller sends
// the files (STOW-RS).
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/common/progress.hpp"
#include "core/io/dicom_source.hpp"
#include "core/render/renderer.hpp"
#include "core/study/findings_report.hpp"
#include "core/study/key_images.hpp"
#include "core/study/study_scene.hpp"

namespace colonflat {

struct StudyExportOptions {
  /// Pixels per mm of the rectangle; 0: 512 pixels around the colon, within [1, 4] px/mm.
  double px_per_mm = 0;
  int part_px = 1024;  ///< pixels along the colon per image (the last part is shorter)
  render::RenderMode mode = render::RenderMode::kEndoluminal;
  KeyImageOptions key_images;
};

struct StudyExportFile {
  std::filesystem::path file;
  std::string series_instance_uid, sop_instance_uid;
  /// "flat" (a part of the flattened colon), "report" (the findings page), "key_image" (a
  /// finding's flattened crop or endoluminal view) or "sr" (the structured report)
  std::string kind;
};

/// Ray casts every flattened segment of `view` in order with `draw`, each from its rectum end on
/// in parts of options.part_px pixels along the colon, each across the whole image
/// u ∈ [−b, W + b] (the rectangle and its overlap band, render::flat_band_mm; (W + 2b) ·
/// px_per_mm pixels), and writes each into `out_dir` (created) as a Secondary Capture of one new
/// series ("colonflat conformal flattened colon (n parts, m segments)", each instance's
/// ImageComments "part k of n: segment s, a-b mm of it (c-d mm from the rectum end of the
/// colon)"); then `report` as a text page (findings_report_lines) in a second new series (902);
/// the key images of every finding in a third (903, write_key_images); and the report as a
/// Comprehensive SR in a fourth (904, "colonflat findings report (SR)", `sr.dcm`) whose IMAGE
/// items reference those key images. Every instance carries `source`'s patient and study
/// attributes. Returns the files written in that order (parts, page, key images, SR).
/// `progress` hears ("render", fraction) before each part, the page and each finding's key
/// images. Throws InvalidInputError for a study without a flattened segment, bad options or a
/// finding on a segment no flattened image shows, and what the draws, `progress`,
/// write_secondary_capture and write_structured_report throw. (The drawings are the caller's:
/// `draw` and `endoluminal` each admit and serialise their draws.)
std::vector<StudyExportFile> write_study_export(const StudyView& view, const FlatDraw& draw,
                                                const EndoluminalDraw& endoluminal,
                                                const FindingsReport& report,
                                                const SourceStudyAttributes& source,
                                                const std::filesystem::path& out_dir,
                                                const StudyExportOptions& options = {},
                                                const ProgressFn& progress = {});

}  // namespace colonflat
