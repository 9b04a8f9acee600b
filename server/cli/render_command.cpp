// colonflat render: the flattened colon (or a region of it) as image files, one per segment.
#include <cmath>
#include <fstream>
#include <iostream>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/render/image_encoding.hpp"
#include "core/render/renderer.hpp"
#include "core/study/study_scene.hpp"
#include "server/cli/commands.hpp"

namespace colonflat::cli {

namespace {

struct RenderArgs {
  std::string study, out, mode = "endoluminal", backend = "auto";
  std::vector<double> region;
  int width = 512, height = 0, segment = 0, quality = 90;
};

// The request for the region at `width` pixels around; rows keep the columns' mm per pixel
// unless --height is given.
render::FlatRequest flat_request(const RenderArgs& a, const render::RenderScene& scene) {
  render::FlatRequest r;
  if (a.region.empty()) {
    r.u1 = scene.mesh.width_mm;
    r.v1 = scene.mesh.height_mm;
  } else if (a.region.size() == 4) {
    r.u0 = a.region[0], r.v0 = a.region[1], r.u1 = a.region[2], r.v1 = a.region[3];
  } else {
    throw InvalidInputError("--region needs four numbers u0,v0,u1,v1 (mm)");
  }
  if (!(r.u1 > r.u0) || !(r.v1 > r.v0))
    throw InvalidInputError("--region must have u0 < u1 and v0 < v1");
  r.width = a.width;
  r.height = a.height > 0 ? a.height : int(std::lround(a.width * (r.v1 - r.v0) / (r.u1 - r.u0)));
  r.mode = render::parse_render_mode(a.mode);
  if (r.mode == render::RenderMode::kDistortion) r.shading.overlay = "log_area";
  return r;
}

// --segment N: that one; else every flattened segment, rectum end first (a region is a part of
// one segment's rectangle, so it needs --segment when there are several).
std::vector<const StudySegmentView*> segments_to_render(const RenderArgs& a,
                                                        const StudyView& study) {
  if (a.segment > 0) return {&study.segment(a.segment)};
  if (!a.region.empty() && study.segments.size() > 1)
    throw InvalidInputError(
        "--region is a part of one segment's rectangle: give --segment (this "
        "study has " +
        std::to_string(study.segments.size()) + " segments)");
  std::vector<const StudySegmentView*> all;
  for (const StudySegmentView& s : study.segments) all.push_back(&s);
  return all;
}

// --out itself for one segment; with every segment of several, --out's name with
// "-segment-{id}" before its extension.
std::filesystem::path segment_file(const RenderArgs& a, const StudyView& study, int id) {
  const std::filesystem::path out = a.out;
  if (a.segment > 0 || study.segments.size() == 1) return out;
  return out.parent_path() /
         (out.stem().string() + "-segment-" + std::to_string(id) + out.extension().string());
}

}  // namespace

void write_image(const std::filesystem::path& path, const render::RgbaImage& image, int quality) {
  std::string ext = path.extension().string();
  if (!ext.empty()) ext.erase(0, 1);
  render::EncodeOptions encode;
  encode.quality = quality;
  const std::vector<uint8_t> bytes =
      render::encode_image(image, render::parse_image_format(ext), encode);
  write_file_atomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

Command add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render the flattened colon of a study (ray cast per pixel) to an image file");
  cmd->add_option("study", args->study, "Study directory written by `colonflat flatten`")
      ->required();
  cmd->add_option("--out", args->out, "Image file: .png, .jpg or .webp")->required();
  cmd->add_option("--width", args->width, "Pixels around the colon (default 512)");
  cmd->add_option("--height", args->height,
                  "Pixels along the colon (default: the width's mm per pixel)");
  cmd->add_option("--mode", args->mode,
                  "endoluminal (default), translucent, curvature, distortion");
  cmd->add_option("--region", args->region, "Part of the rectangle, u0,v0,u1,v1 in mm")
      ->delimiter(',')
      ->expected(4);
  cmd->add_option("--segment", args->segment,
                  "Segment id (default: every flattened segment, each to OUT-segment-{id}.EXT "
                  "when there are several)");
  cmd->add_option("--quality", args->quality, "JPEG / WebP quality 1-100 (default 90)");
  cmd->add_option("--backend", args->backend, "auto (default), gpu or cpu");
  return [cmd, args]() -> int {
    if (!*cmd) return -1;
    std::string ext = std::filesystem::path(args->out).extension().string();
    (void)render::parse_image_format(ext.empty() ? ext : ext.substr(1));  // before the work
    const StudyView study = open_study(args->study);
    render::RendererOptions options;
    options.backend = render::parse_backend(args->backend);
    render::Renderer renderer(options);
    for (const StudySegmentView* seg : segments_to_render(*args, study)) {
      const render::FlatRequest request = flat_request(*args, *seg->scene);
      const std::filesystem::path out = segment_file(*args, study, seg->id);
      renderer.set_scene(seg->scene);
      write_image(out, renderer.render_flat(request), args->quality);
      std::cout << "rendered segment " << seg->id << ", " << request.width << " x "
                << request.height << " px of u " << request.u0 << "-" << request.u1 << ", v "
                << request.v0 << "-" << request.v1 << " mm (" << render::to_string(request.mode)
                << ") on " << renderer.device() << " to " << out.string() << "\n";
    }
    return 0;
  };
}

}  // namespace colonflat::cli
