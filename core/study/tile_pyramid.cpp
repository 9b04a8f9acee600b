#include "core/study/tile_pyramid.hpp"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/render/image_encoding.hpp"
#include "core/study/study_scene.hpp"

namespace colonflat {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kManifest = ".colonflat-pyramid.json";
constexpr const char* kPresentationManifest = "manifest.json";

// The directory's own name, also for "dir/" and "." spellings.
std::string directory_name(const fs::path& dir) {
  const fs::path p = fs::absolute(dir).lexically_normal();
  return p.has_filename() ? p.filename().string() : p.parent_path().filename().string();
}

std::string format_name(PyramidFormat f) { return f == PyramidFormat::kIiif ? "iiif" : "dzi"; }

// Deep Zoom's finest level: the one at which the image is a single pixel is 0.
int dzi_finest_level(render::FlatImageSize full) {
  int level = 0;
  while ((int64_t(1) << level) < std::max(full.width, full.height)) ++level;
  return level;
}

void check_options(const PyramidOptions& o) {
  if (o.tile_format != "jpg" && o.tile_format != "png")
    throw InvalidInputError("tile format must be jpg or png, not '" + o.tile_format + "'");
  if (o.threads < 1)
    throw InvalidInputError("threads must be at least 1, not " + std::to_string(o.threads));
  (void)render::parse_render_mode(o.mode);  // names the mode if unknown
  if (o.format == PyramidFormat::kDzi &&
      (o.name.empty() || o.name.find_first_of("/\\") != std::string::npos || o.name[0] == '.'))
    throw InvalidInputError("the DZI name '" + o.name + "' is not a plain file name");
}

std::string iiif_region(const render::FlatTile& t, render::FlatImageSize full) {
  const render::FlatPixelRegion& r = t.region;
  if (r == render::FlatPixelRegion{0, 0, full.width, full.height}) return "full";
  return std::to_string(r.x) + "," + std::to_string(r.y) + "," + std::to_string(r.w) + "," +
         std::to_string(r.h);
}

std::string iiif_size(const render::FlatTile& t, render::FlatImageSize full) {
  if (t.width == full.width && t.height == full.height) return "max";
  return std::to_string(t.width) + "," + std::to_string(t.height);
}

json iiif_info(const PyramidOptions& o, const PyramidPlan& plan, const fs::path& out) {
  json factors = json::array();
  for (auto l = plan.levels.rbegin(); l != plan.levels.rend(); ++l)
    factors.push_back(int64_t(1) << l->scale_log2);
  // Level 0 serves only the sizes it lists: the whole image in one tile is a tile already.
  const auto whole = render::flat_tile(plan.full, plan.levels.front().scale_log2, 0, 0);
  json info = {{"@context", "http://iiif.io/api/image/3/context.json"},
               {"id", o.base_url.empty() ? directory_name(out) : o.base_url},
               {"type", "ImageService3"},
               {"protocol", "http://iiif.io/api/image"},
               {"profile", "level0"},
               {"width", plan.full.width},
               {"height", plan.full.height},
               {"tiles", json::array({{{"width", render::kFlatTileSize},
                                       {"height", render::kFlatTileSize},
                                       {"scaleFactors", factors}}})},
               {"sizes", json::array({{{"width", whole->width}, {"height", whole->height}}})}};
  if (o.tile_format != "jpg") {  // level 0 promises jpg; a png pyramid says what it has instead
    info["extraFormats"] = json::array({o.tile_format});
    info["preferredFormats"] = json::array({o.tile_format});
  }
  return info;
}

std::string dzi_xml(const PyramidOptions& o, const PyramidPlan& plan) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<Image xmlns=\"http://schemas.microsoft.com/deepzoom/2008\" Format=\"" +
         o.tile_format + "\" Overlap=\"0\" TileSize=\"" + std::to_string(render::kFlatTileSize) +
         "\">\n  <Size Width=\"" + std::to_string(plan.full.width) + "\" Height=\"" +
         std::to_string(plan.full.height) + "\"/>\n</Image>\n";
}

// What the tiles depend on: a resumed run must match it, or its tiles would mix with others'
// (the rectangle in mm tells one study's map from another's).
json manifest(const PyramidOptions& o, const PyramidPlan& plan, const render::FlatMesh& mesh) {
  return {
      {"format", "colonflat-pyramid/1"},  {"rectangle_mm", {mesh.width_mm, mesh.height_mm}},
      {"pyramid", format_name(o.format)}, {"mode", o.mode},
      {"tile_format", o.tile_format},     {"name", o.format == PyramidFormat::kDzi ? o.name : ""},
      {"width", plan.full.width},         {"height", plan.full.height}};
}

// Refuses an out that holds something else; a crash's leftover temporaries are removed.
void prepare_out(const fs::path& out, const json& wanted) {
  std::error_code ec;
  if (fs::exists(out / kManifest)) {
    const json found = json::parse(read_file_bytes(out / kManifest), nullptr, false);
    if (found != wanted)
      throw InvalidInputError(out.string() + " holds a pyramid made with other options (" +
                              (found.is_discarded() ? std::string("unreadable") : found.dump()) +
                              "): use another --out or remove it");
    for (auto it = fs::recursive_directory_iterator(out, ec); !ec && it != fs::end(it);
         it.increment(ec))
      if (it->path().filename().string().find(".tmp-") != std::string::npos)
        fs::remove(it->path(), ec);
    return;
  }
  if (fs::exists(out) && !fs::is_directory(out))
    throw InvalidInputError(out.string() + " exists and is not a directory");
  if (fs::exists(out) && !fs::is_empty(out))
    throw InvalidInputError(out.string() + " is not empty and holds no colonflat pyramid");
}

// Encodes and writes tiles on its own threads while the caller renders the next ones. The
// queue is bounded so that rendering far ahead cannot hold every image in memory.
class TileWriters {
 public:
  TileWriters(int threads, render::ImageFormat format, int64_t total,
              const TileProgressFn& progress)
      : format_(format), total_(total), progress_(progress) {
    for (int i = 0; i < threads; ++i) workers_.emplace_back([this] { work(); });
    capacity_ = size_t(2 * threads);
  }
  ~TileWriters() { close(); }

  // Queues a tile; rethrows the first writer error.
  void push(fs::path path, render::RgbaImage image) {
    std::unique_lock lock(mutex_);
    space_.wait(lock, [&] { return queue_.size() < capacity_ || error_; });
    if (error_) std::rethrow_exception(error_);
    queue_.push_back({std::move(path), std::move(image)});
    ready_.notify_one();
  }

  // Waits for every queued tile; rethrows the first writer error.
  void finish() {
    close();
    if (error_) std::rethrow_exception(error_);
  }

 private:
  struct Job {
    fs::path path;
    render::RgbaImage image;
  };

  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
    for (auto& w : workers_)
      if (w.joinable()) w.join();
  }

  void work() {
    for (;;) {
      Job job;
      {
        std::unique_lock lock(mutex_);
        ready_.wait(lock, [&] { return !queue_.empty() || closed_ || error_; });
        if (error_ || queue_.empty()) return;
        job = std::move(queue_.front());
        queue_.pop_front();
      }
      space_.notify_one();
      try {
        write(job);
      } catch (...) {
        std::lock_guard lock(mutex_);
        if (!error_) error_ = std::current_exception();
        space_.notify_all();
        ready_.notify_all();
        return;
      }
    }
  }

  void write(const Job& job) {
    const std::vector<uint8_t> bytes = render::encode_image(job.image, format_);
    std::error_code ec;
    fs::create_directories(job.path.parent_path(), ec);
    if (ec) throw IoError("cannot create " + job.path.parent_path().string() + ": " + ec.message());
    write_file_atomically(
        job.path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    std::lock_guard lock(mutex_);  // one report at a time, in order
    ++done_;
    if (progress_) progress_(done_, total_);
  }

  render::ImageFormat format_;
  int64_t total_, done_ = 0;
  const TileProgressFn& progress_;
  size_t capacity_ = 2;
  std::mutex mutex_;
  std::condition_variable ready_, space_;
  std::deque<Job> queue_;
  bool closed_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> workers_;
};

struct PendingTile {
  fs::path path;
  render::FlatTile tile;
};

// The tiles of the plan that are not on disk yet, coarsest level first.
std::vector<PendingTile> missing_tiles(const PyramidOptions& o, const PyramidPlan& plan,
                                       const fs::path& out) {
  std::vector<PendingTile> pending;
  for (const PyramidLevel& level : plan.levels)
    for (int64_t row = 0; row < level.grid.height; ++row)
      for (int64_t col = 0; col < level.grid.width; ++col) {
        fs::path path = out / pyramid_tile_path(o, plan, level, col, row);
        if (!fs::exists(path))
          pending.push_back(
              {std::move(path), *render::flat_tile(plan.full, level.scale_log2, col, row)});
      }
  return pending;
}

}  // namespace

PyramidFormat parse_pyramid_format(std::string_view name) {
  if (name == "iiif") return PyramidFormat::kIiif;
  if (name == "dzi") return PyramidFormat::kDzi;
  throw InvalidInputError("pyramid format must be iiif or dzi, not '" + std::string(name) + "'");
}

PyramidPlan plan_pyramid(render::FlatImageSize full, const PyramidOptions& o) {
  check_options(o);
  PyramidPlan plan;
  plan.full = full;
  // IIIF's levels end where the image fits one tile (coarser ones are not offered); Deep Zoom's
  // go down to one pixel. Either way the finest level is full resolution.
  const int coarsest_scale =
      o.format == PyramidFormat::kIiif ? render::flat_tile_levels(full) : dzi_finest_level(full);
  plan.finest_level = coarsest_scale;
  if (o.max_level < -1 || o.max_level > plan.finest_level)
    throw InvalidInputError("max level " + std::to_string(o.max_level) + " is outside 0.." +
                            std::to_string(plan.finest_level) + " (" + format_name(o.format) +
                            " levels of this study)");
  const int last = o.max_level < 0 ? plan.finest_level : o.max_level;
  for (int level = 0; level <= last; ++level) {
    const int scale_log2 = coarsest_scale - level;
    plan.levels.push_back({level, scale_log2, render::flat_tile_grid(full, scale_log2)});
    plan.tiles += plan.levels.back().grid.width * plan.levels.back().grid.height;
  }
  return plan;
}

fs::path pyramid_tile_path(const PyramidOptions& o, const PyramidPlan& plan,
                           const PyramidLevel& level, int64_t col, int64_t row) {
  const auto tile = render::flat_tile(plan.full, level.scale_log2, col, row);
  if (!tile)
    throw InvalidInputError("tile " + std::to_string(col) + "," + std::to_string(row) +
                            " is outside level " + std::to_string(level.level));
  if (o.format == PyramidFormat::kDzi)
    return fs::path(o.name + "_files") / std::to_string(level.level) /
           (std::to_string(col) + "_" + std::to_string(row) + "." + o.tile_format);
  return fs::path(iiif_region(*tile, plan.full)) / iiif_size(*tile, plan.full) / "0" /
         ("default." + o.tile_format);
}

fs::path pyramid_descriptor_path(const PyramidOptions& o) {
  return o.format == PyramidFormat::kIiif ? fs::path("info.json") : fs::path(o.name + ".dzi");
}

std::string pyramid_descriptor(const PyramidOptions& o, const PyramidPlan& plan,
                               const fs::path& out) {
  return o.format == PyramidFormat::kIiif ? iiif_info(o, plan, out).dump(2) + "\n"
                                          : dzi_xml(o, plan);
}

namespace {

// One segment's pyramid in `out` (validated by the caller's prepare_out).
PyramidResult prerender_segment(const StudySegmentView& segment, const fs::path& out,
                                const PyramidOptions& options, const TileProgressFn& progress) {
  const auto scene = segment.scene;
  PyramidResult result;
  result.segment = segment.id;
  result.plan =
      plan_pyramid(render::flat_image_size(scene->mesh.width_mm, scene->mesh.height_mm), options);
  const json wanted = manifest(options, result.plan, scene->mesh);
  render::RendererOptions renderer_options;
  renderer_options.backend = options.backend;
  render::Renderer renderer(renderer_options);
  renderer.set_scene(scene);
  result.device = renderer.device();

  fs::create_directories(out);
  write_file_atomically(out / kManifest, wanted.dump() + "\n");
  const fs::path descriptor = out / pyramid_descriptor_path(options);
  fs::remove(descriptor);  // advertised again only once every tile is there
  const auto start = std::chrono::steady_clock::now();
  const std::vector<PendingTile> pending = missing_tiles(options, result.plan, out);
  result.skipped = result.plan.tiles - int64_t(pending.size());
  TileWriters writers(options.threads, render::parse_image_format(options.tile_format),
                      int64_t(pending.size()), progress);
  if (progress) progress(0, int64_t(pending.size()));  // starts the clock of the rate and ETA
  for (const PendingTile& p : pending) {
    const render::FlatTile& t = p.tile;
    writers.push(p.path, renderer.render_flat(render::flat_tile_request(
                             scene->mesh.width_mm, scene->mesh.height_mm, result.plan.full,
                             t.region, t.width, t.height, options.mode)));
  }
  writers.finish();
  result.rendered = int64_t(pending.size());
  write_file_atomically(descriptor, pyramid_descriptor(options, result.plan, out));
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

// An out that holds only what a previous run wrote (segment pyramids and the manifest), or
// nothing; InvalidInputError otherwise.
void check_study_out(const fs::path& out) {
  if (fs::exists(out) && !fs::is_directory(out))
    throw InvalidInputError(out.string() + " exists and is not a directory");
  if (!fs::exists(out)) return;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    const bool ours = name == kPresentationManifest || name.find(".tmp-") != std::string::npos ||
                      (e.is_directory() && name.rfind("segment-", 0) == 0);
    if (!ours)
      throw InvalidInputError(out.string() + " is not empty and holds no colonflat pyramid ('" +
                              name + "' is not ours)");
  }
}

std::string segment_label(const ColonSpan& span) {
  return "Segment " + std::to_string(span.id) + ": " +
         std::to_string(std::lround(span.start_mm / 10)) + "-" +
         std::to_string(std::lround(span.end_mm / 10)) + " cm from the rectum end";
}

}  // namespace

json presentation_manifest(const std::string& base, const StudyView& study,
                           const std::vector<PyramidResult>& pyramids,
                           const PyramidOptions& options) {
  json canvases = json::array(), summary = json::array();
  for (const PyramidResult& p : pyramids) {
    const std::string canvas = base + "/canvas/" + std::to_string(p.segment);
    const std::string service = base + "/" + segment_directory(p.segment);
    const std::string label = segment_label(study.layout.span(p.segment));
    const std::string media = options.tile_format == "png" ? "image/png" : "image/jpeg";
    const json image = {
        {"id", service + "/full/max/0/default." + options.tile_format},
        {"type", "Image"},
        {"format", media},
        {"width", p.plan.full.width},
        {"height", p.plan.full.height},
        {"service",
         json::array({{{"id", service}, {"type", "ImageService3"}, {"profile", "level0"}}})}};
    const json painting = {{"id", canvas + "/page/image"},
                           {"type", "Annotation"},
                           {"motivation", "painting"},
                           {"body", image},
                           {"target", canvas}};
    canvases.push_back({{"id", canvas},
                        {"type", "Canvas"},
                        {"label", {{"en", {label}}}},
                        {"width", p.plan.full.width},
                        {"height", p.plan.full.height},
                        {"items", json::array({{{"id", canvas + "/page"},
                                                {"type", "AnnotationPage"},
                                                {"items", json::array({painting})}}})}});
  }
  for (const ColonGap& g : study.layout.gaps)
    summary.push_back("collapsed between segments " + std::to_string(g.after_id) + " and " +
                      std::to_string(g.before_id) + ": " +
                      std::to_string(std::lround(g.length_mm())) + " mm not visible, review in 2D");
  for (const ColonSpan& s : study.layout.segments)
    if (!s.flattened)
      summary.push_back("segment " + std::to_string(s.id) + " could not be flattened: " +
                        std::to_string(std::lround(s.end_mm - s.start_mm)) +
                        " mm not visible, review in 2D");
  if (summary.empty()) summary.push_back("the whole colon is flattened");
  return {{"@context", "http://iiif.io/api/presentation/3/context.json"},
          {"id", base + "/" + kPresentationManifest},
          {"type", "Manifest"},
          {"label",
           {{"en",
             {"colonflat flattened colon, " + std::to_string(pyramids.size()) +
              (pyramids.size() == 1 ? " segment" : " segments") + ", rectum first"}}}},
          {"summary", {{"en", summary}}},
          {"behavior", {"individuals"}},
          {"items", canvases}};
}

std::string segment_directory(int segment_id) { return "segment-" + std::to_string(segment_id); }

StudyPyramids prerender_pyramid(const fs::path& study_dir, const fs::path& out,
                                const PyramidOptions& options, const TileProgressFn& progress) {
  check_options(options);  // before opening the study, which reads the whole CT
  if (!fs::is_directory(study_dir))
    throw InvalidInputError("the study directory " + study_dir.string() + " does not exist");
  const StudyView study = open_study(study_dir);
  check_study_out(out);
  // Each segment's pyramid is checked before any is written: a refused run writes nothing.
  const std::string base = options.base_url.empty() ? directory_name(out) : options.base_url;
  std::vector<PyramidOptions> segment_options;
  for (const StudySegmentView& segment : study.segments) {
    PyramidOptions o = options;
    o.base_url = base + "/" + segment_directory(segment.id);
    const auto& mesh = segment.scene->mesh;
    prepare_out(
        out / segment_directory(segment.id),
        manifest(o, plan_pyramid(render::flat_image_size(mesh.width_mm, mesh.height_mm), o), mesh));
    segment_options.push_back(o);
  }
  StudyPyramids result;
  std::error_code ec;
  fs::remove(out / kPresentationManifest, ec);  // written again once every pyramid is whole
  for (size_t k = 0; k < study.segments.size(); ++k)
    result.segments.push_back(prerender_segment(study.segments[k],
                                                out / segment_directory(study.segments[k].id),
                                                segment_options[k], progress));
  if (options.format == PyramidFormat::kIiif) {
    result.manifest = out / kPresentationManifest;
    write_file_atomically(
        result.manifest,
        presentation_manifest(base, study, result.segments, options).dump(2) + "\n");
  }
  return result;
}

}  // namespace colonflat
