#pragma once
// A study's flattened colon prerendered as static tile pyramids, one per segment, that any web
// server can serve and any IIIF or Deep Zoom viewer opens without colonflat: the same full image,
// tiles and render requests as the service's (render/flat_tiles.hpp), so every tile has the bytes
// the service would send for the same request.
//
// Formats (out is the pyramid's directory):
//   iiif  IIIF Image API 3.0 level 0: out/info.json (profile level0; tiles 256 with the scale
//         factors written; sizes: the whole image in one tile) and a file at every path a
//         level-0 client asks for, "{region}/{size}/0/default.{jpg|png}" with region x,y,w,h
//         ("full" for the whole image) and size w,h ("max" at full size): IIIF 3.0's canonical
//         w,h, which OpenSeadragon (4 and later) requests for a version 3 service.
//   dzi   Deep Zoom: out/NAME.dzi (TileSize 256, Overlap 0) and out/NAME_files/L/C_R.{fmt}, level
//         L (0: one pixel … finest: full resolution) of ceil(full / 2^(finest − L)) pixels.
// The mode is the pyramid's one rendering: it is its "default" quality.
//
// Resumable and crash-safe: existing tiles are kept, each tile is written atomically (temp +
// rename), and the descriptor (info.json, NAME.dzi) is removed at the start and written last,
// so only a complete pyramid is ever advertised. out/.colonflat-pyramid.json records the
// options; resuming with different ones is refused rather than mixing tiles.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "core/render/flat_tiles.hpp"
#include "core/render/renderer.hpp"
#include "core/study/study_scene.hpp"

namespace colonflat {

enum class PyramidFormat { kIiif, kDzi };

/// "iiif" or "dzi"; InvalidInputError otherwise.
[[nodiscard]] PyramidFormat parse_pyramid_format(std::string_view name);

struct PyramidOptions {
  PyramidFormat format = PyramidFormat::kIiif;
  std::string mode = "endoluminal";  ///< a render::RenderMode name
  std::string tile_format = "jpg";   ///< jpg or png
  /// The finest level written, in the format's numbering (iiif: 0 is the whole image in one
  /// tile, as OpenSeadragon and the service's XYZ tiles count; dzi: Deep Zoom levels, 0 is one
  /// pixel); -1: full resolution. A partial pyramid advertises the full image size but only
  /// the scale factors written (iiif); Deep Zoom viewers show the finest level there is.
  int max_level = -1;
  int threads = 1;  ///< encoding and writing threads (rendering is serial on one renderer)
  /// IIIF info.json "id", the URL the tiles are requested under. Empty: the output directory's
  /// name, a relative reference that resolves for a viewer page in out's parent directory.
  std::string base_url;
  std::string name = "colon";  ///< DZI: NAME.dzi and NAME_files/
  render::Backend backend = render::Backend::kAuto;
};

/// One level of the pyramid: its number in the format, its scale (2^scale_log2 full pixels per
/// output pixel) and its columns and rows of tiles.
struct PyramidLevel {
  int level = 0;
  int scale_log2 = 0;
  render::FlatImageSize grid;
};

struct PyramidPlan {
  render::FlatImageSize full;
  int finest_level = 0;              ///< the format's full-resolution level
  std::vector<PyramidLevel> levels;  ///< those written, coarsest first
  int64_t tiles = 0;                 ///< over all written levels
};

/// The levels options asks for of a full image. Throws InvalidInputError for a max_level
/// outside [-1, finest_level], an unknown tile format, or threads < 1.
[[nodiscard]] PyramidPlan plan_pyramid(render::FlatImageSize full, const PyramidOptions& options);

/// The file of tile (col, row) of `level`, relative to the pyramid's directory.
[[nodiscard]] std::filesystem::path pyramid_tile_path(const PyramidOptions& options,
                                                      const PyramidPlan& plan,
                                                      const PyramidLevel& level, int64_t col,
                                                      int64_t row);

/// The descriptor (info.json or NAME.dzi) and its contents.
[[nodiscard]] std::filesystem::path pyramid_descriptor_path(const PyramidOptions& options);
[[nodiscard]] std::string pyramid_descriptor(const PyramidOptions& options, const PyramidPlan& plan,
                                             const std::filesystem::path& out);

struct PyramidResult {
  int segment = 0;  ///< the flattened segment's id
  PyramidPlan plan;
  int64_t rendered = 0;  ///< tiles rendered and written by this run
  int64_t skipped = 0;   ///< tiles that already existed
  double seconds = 0;    ///< wall time of the tiles (not of opening the study)
  std::string device;    ///< the renderer's
};

/// A whole study prerendered: a pyramid per flattened segment, in order, and for IIIF the
/// Presentation 3 manifest that lists them (empty path for DZI).
struct StudyPyramids {
  std::vector<PyramidResult> segments;
  std::filesystem::path manifest;
};

/// Tiles written so far of those this run renders of one segment (skipped ones not counted).
using TileProgressFn = std::function<void(int64_t done, int64_t total)>;

/// "segment-{id}": a segment's pyramid directory under the study's out.
[[nodiscard]] std::string segment_directory(int segment_id);

/// Prerenders every flattened segment of the study at study_dir, rectum first, each into
/// out/segment-{id}/ (a pyramid as described above, its IIIF id `base/segment-{id}` with base
/// options.base_url or out's name), then for IIIF out/manifest.json: a IIIF Presentation 3
/// Manifest with one Canvas per segment in order (label: its stretch of the colon), each painted
/// by its level-0 image service, and a summary stating every collapsed gap and unflattened
/// segment ("not visible, review in 2D"). The manifest is removed at the start and written last.
/// Everything is validated before anything is written: InvalidInputError for bad options (see
/// plan_pyramid; an unknown mode or format), a directory that is not a ray-castable study
/// (open_study), or an out that holds something else or pyramids made with other options;
/// IoError if a file cannot be written, Error from the renderer.
StudyPyramids prerender_pyramid(const std::filesystem::path& study_dir,
                                const std::filesystem::path& out, const PyramidOptions& options,
                                const TileProgressFn& progress = {});

/// The IIIF Presentation 3 manifest of `pyramids` (prerender_pyramid's), served under `base`.
[[nodiscard]] nlohmann::json presentation_manifest(const std::string& base, const StudyView& study,
                                                   const std::vector<PyramidResult>& pyramids,
                                                   const PyramidOptions& options);

}  // namespace colonflat
