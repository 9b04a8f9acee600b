#pragma once
// The key images of a finding: the flattened image around it and the endoluminal 3D view at it,
// drawn with the same requests the viewer's flat tiles and 3D view use (no rendering of their
// own), stored as Secondary Captures of one "key images" series that the SR references.
#include <filesystem>
#include <functional>
#include <vector>

#include "core/io/dicom_source.hpp"
#include "core/render/render_request.hpp"
#include "core/study/findings_report.hpp"
#include "core/study/findings_sr.hpp"
#include "core/study/study_scene.hpp"

namespace colonflat {

/// Draws a flat request of one segment (render_flat of that segment's renderer).
using FlatDraw =
    std::function<render::RgbaImage(int segment_id, const render::FlatRequest& request)>;
/// Draws an endoluminal request of one segment (render_endoluminal(...).image).
using EndoluminalDraw =
    std::function<render::RgbaImage(int segment_id, const render::EndoluminalRequest& request)>;

struct KeyImageOptions {
  double crop_mm = 40;  ///< the flattened crop's side, centred on the finding (shorter at an end)
  double crop_px_per_mm = 8;
  int endoluminal_px = 384;
  render::RenderMode mode = render::RenderMode::kEndoluminal;
};

/// The flattened crop of `finding` on its segment: [u ± crop/2] × [v ± crop/2], shifted and cut
/// to the image's limits (v within [0, H], u within [−W, 2W]), crop_px_per_mm pixels per mm.
render::FlatRequest key_image_flat_request(const StudySegmentView& segment,
                                           const ReportFinding& finding,
                                           const KeyImageOptions& options = {});
/// Where `finding` lies in the image of `crop` (its key_image_flat_request), in pixels (x along
/// u, y along v): the centre of the mark drawn on the flattened key image, and of the viewer's.
Eigen::Vector2d key_image_flat_mark(const render::FlatRequest& crop, const ReportFinding& finding);

/// The endoluminal view of `finding`: the viewer's 3D view (endoluminal_at) at the wall point
/// its segment's image shows at (u, v) (or, if none is shown there, the wall point nearest to its
/// point_lps), the target marked.
render::EndoluminalRequest key_image_endoluminal_request(const StudySegmentView& segment,
                                                         const ReportFinding& finding,
                                                         const KeyImageOptions& options = {});

/// Draws both key images of every finding (in order; for each, the flat crop then the
/// endoluminal view) and writes them into `out_dir` as `key-<n>-flat.dcm` and
/// `key-<n>-3d.dcm`, Secondary Captures of one new series (number 903, "colonflat key images"),
/// each saying in ImageComments which finding it shows. Returns one entry per finding (none
/// for a report without findings, and no series is written). `written` hears each file.
/// Throws InvalidInputError for a finding on a segment the view does not show (an unflattened
/// one), and what the draws and write_secondary_capture throw.
std::vector<FindingKeyImages> write_key_images(
    const StudyView& view, const FindingsReport& report, const FlatDraw& flat,
    const EndoluminalDraw& endoluminal, const SourceStudyAttributes& source,
    const std::filesystem::path& out_dir, const KeyImageOptions& options = {},
    const std::function<void(const std::filesystem::path& file, const std::string& series_uid,
                             const std::string& sop_uid)>& written = {});

}  // namespace colonflat
