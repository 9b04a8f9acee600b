#pragma once
// A study directory opened for viewing: per flattened segment, the render scene (cleansed CT,
// flat mesh, camera path) and the locator that links the rectangle to the body. What the
// server keeps per study and `colonflat render` uses once.
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/centerline/centerline.hpp"
#include "core/render/render_scene.hpp"
#include "core/render/wall_locator.hpp"
#include "core/study/colon_anatomy.hpp"
#include "core/study/colon_layout.hpp"
#include "core/study/flat_mesh_file.hpp"
#include "core/study/study_document.hpp"

namespace colonflat {

struct StudySegmentView {
  int id = 0;
  Centerline centerline;
  std::shared_ptr<const render::RenderScene> scene;
  std::shared_ptr<const render::WallLocator> locator;
};

struct StudyView {
  std::filesystem::path dir;
  StudyDocument document;                  ///< study.json, read and validated once
  std::shared_ptr<const Volume> ct;        ///< cleansed.nii, shared by the segments' scenes
  std::vector<StudySegmentView> segments;  ///< the flattened ones, rectum → cecum
  ColonLayout layout;  ///< every segment (flattened or not) and the gaps between them
  /// The anatomical regions along the layout (colon_anatomy); undecided (no regions, the
  /// reason said) where the centerlines are not a whole colon in LPS.
  ColonAnatomy anatomy;
  [[nodiscard]] const StudySegmentView& segment(int id) const;  ///< InvalidInputError if absent
};

/// Opens `dir` as written by run_precompute: study.json (read_study_document), centerline.json,
/// cleansed.nii and each flattened segment's flat-<id>.ply. The camera path is the segment's
/// centerline resampled at exactly 1 mm. Throws IoError if a file cannot be read,
/// InvalidInputError if the directory is not a colonflat study (read_study_document's cases),
/// has no flattened segment or no CT (a flatten-mesh study cannot be ray cast), or its files
/// disagree (sizes, the rectangle of study.json and flat-<id>.ply, a centerline for each
/// flattened segment). The layout places every segment of centerline.json along the colon; the
/// anatomy labels it (a study whose colon is not whole opens with the anatomy undecided).
StudyView open_study(const std::filesystem::path& dir);

/// The whole colon along its length: where its segments lie and its anatomical regions.
struct StudyColon {
  ColonLayout layout;
  ColonAnatomy anatomy;  ///< as StudyView::anatomy
};

/// The layout of the study in `dir` whose study.json is `document` (its segments with
/// centerline.json's centerlines) and the anatomy of the same centerlines, without reading the
/// CT or meshes; centerline.json is read once. Throws as open_study does for centerline.json.
StudyColon read_study_colon(const std::filesystem::path& dir, const StudyDocument& document);

/// A study's wall without its CT: what registering two series of one exam reads.
struct StudyWall {
  StudyDocument document;
  StudyColon colon;
  /// The flattened segments, rectum → cecum: id, centerline and flat mesh (flat-<id>.ply).
  struct Segment {
    int id = 0;
    Centerline centerline;
    FlatMeshFile flat;
  };
  std::vector<Segment> segments;
};

/// Reads study.json, centerline.json and every flattened segment's flat mesh of the study in
/// `dir` (not its CT, so it also reads a study made from a mesh). Throws as open_study does,
/// except that a study without a CT is read.
StudyWall read_study_wall(const std::filesystem::path& dir);

/// The segment's flat mesh as the renderer takes it (per-vertex "K" and "log_area" overlays).
render::FlatMesh render_mesh(const FlatMeshFile& file);

}  // namespace colonflat
