// Times the render stage on a study of clinical scale and prints a table (stage, time, pixels/s):
// 256×256 flattened tiles (median over tiles at different regions and zooms, with readback and
// PNG / JPEG encoding), the full flattened image at 16384 px along v, and 512×512 endoluminal
// views — on the GPU path (EGL; llvmpipe without a GPU) and, for reference, the CPU path. The
// tiles and views are timed with the smooth (cubic B-spline) reconstruction, the default, and
// with the trilinear one beside it in the same run (the renderer before issue 13), as a ratio.
//
// The scene: the phantom's CT (512×512×460 for "clinical") with a flat mesh built around its
// true centerline — a tube at the local lumen radius, u = W·θ/2π around (θ in a rotation-
// minimising frame), v = arc length — and the centerline as the camera path.
//   build/bench/bench_render [clinical|small] [tiles]
// or, on a real study (its own conformal flat mesh and centerline; adds the view that
// bench/compare_vtk_raycast.py --from-centerline STUDY_DIR --at 300 renders with VTK):
//   build/bench/bench_render STUDY_DIR [tiles]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/phantom/phantom.hpp"
#include "core/render/image_encoding.hpp"
#include "core/render/renderer.hpp"
#include "core/study/study_scene.hpp"
#include "tests/core/render/grid_faces.hpp"

namespace {
using namespace colonflat;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// CPU seconds of the whole process (llvmpipe's threads included): on a machine shared with
// other work, wall time alone says little; CPU time / cores bounds the wall time when idle.
double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string one;
  in >> one;
  return one;
}

struct Time {
  double wall = 0, cpu = 0;
  Time operator+(const Time& o) const { return {wall + o.wall, cpu + o.cpu}; }
};

Time timed(const std::function<void()>& work) {
  const auto start = Clock::now();
  const double cpu0 = process_cpu_seconds();
  work();
  return {seconds_since(start), process_cpu_seconds() - cpu0};
}

// The sample with the median wall time (its CPU time with it).
Time median(std::vector<Time> v) {
  std::sort(v.begin(), v.end(), [](const Time& a, const Time& b) { return a.wall < b.wall; });
  return v.empty() ? Time{} : v[v.size() / 2];
}

void row(const std::string& stage, Time t, double pixels) {
  std::printf("| %-48s | %9.1f ms | %9.1f ms |", stage.c_str(), t.wall * 1e3, t.cpu * 1e3);
  if (pixels > 0)
    std::printf(" %7.2f Mpixel/s |\n", pixels / t.wall / 1e6);
  else
    std::printf(" %15s |\n", "");
  std::fflush(stdout);
}

// A tube of the local lumen radius around the true centerline, every `step` mm along and
// around; frames by parallel transport of the first normal (rotation minimising).
std::shared_ptr<render::RenderScene> tube_scene(const phantom::Phantom& p, double step = 0.8) {
  const auto& cl = p.truth.centerline;
  const int n = int(cl.size());
  double mean_r = 0;
  for (const auto& c : cl) mean_r += c.radius_mm / n;
  auto scene = std::make_shared<render::RenderScene>();
  scene->ct = std::make_shared<Volume>(p.ct);
  render::FlatMesh& m = scene->mesh;
  m.width_mm = 2 * std::numbers::pi * mean_r;
  m.height_mm = cl.back().arclength_mm;
  const int cols = int(std::round(m.width_mm / step));
  const int rows = int(std::round(m.height_mm / step)) + 1;
  m.positions.resize((cols + 1) * rows, 3);
  m.uv.resize((cols + 1) * rows, 2);
  m.camera_s.resize((cols + 1) * rows);
  Eigen::VectorXf log_area((cols + 1) * rows);
  auto point = [&](double s) {
    const double x = std::clamp(s, 0.0, double(n - 1));
    const int i = std::min(int(x), n - 2);
    const double f = x - i;
    return Eigen::Vector3d((1 - f) * cl[i].point_lps + f * cl[i + 1].point_lps);
  };
  auto radius = [&](double s) { return cl[std::clamp(int(std::round(s)), 0, n - 1)].radius_mm; };
  Eigen::Vector3d tangent = (point(1) - point(0)).normalized();
  Eigen::Vector3d normal = tangent.unitOrthogonal();
  for (int r = 0; r < rows; ++r) {
    const double s = m.height_mm * r / (rows - 1);
    const Eigen::Vector3d t = (point(s + 0.5) - point(s - 0.5)).normalized();
    normal = (normal - normal.dot(t) * t).normalized();  // transported
    const Eigen::Vector3d binormal = t.cross(normal);
    for (int c = 0; c <= cols; ++c) {
      const int i = r * (cols + 1) + c;
      const double theta = 2 * std::numbers::pi * c / cols;
      const Eigen::Vector3d q =
          point(s) + radius(s) * (std::cos(theta) * normal + std::sin(theta) * binormal);
      m.positions.row(i) = q.cast<float>();
      m.uv.row(i) << float(m.width_mm * c / cols), float(s);
      m.camera_s[i] = float(s);
      log_area[i] = float(0.2 * std::sin(theta) * std::cos(s / 50.0));
    }
  }
  m.faces = testing::grid_faces(rows, cols);
  m.scalars["log_area"] = log_area;
  scene->camera_path.resize(n, 3);
  for (int i = 0; i < n; ++i) scene->camera_path.row(i) = cl[i].point_lps.cast<float>();
  return scene;
}

// Deterministic 256×256 tiles over the rectangle at zooms from the whole width to 8 mm.
std::vector<render::FlatRequest> tile_requests(
    const render::RenderScene& scene, int count, render::RenderMode mode,
    render::Reconstruction recon = render::Reconstruction::kCubicBSpline) {
  std::mt19937 rng(42);
  const double w = scene.mesh.width_mm, h = scene.mesh.height_mm;
  std::vector<render::FlatRequest> out;
  for (int i = 0; i < count; ++i) {
    const double side = std::min(w, 8.0 * std::pow(2.0, i % 5));  // 8 … 128 mm
    render::FlatRequest r;
    r.u0 = std::uniform_real_distribution<double>(0, w - side)(rng);
    r.v0 = std::uniform_real_distribution<double>(0, h - side)(rng);
    r.u1 = r.u0 + side;
    r.v1 = r.v0 + side;
    r.width = r.height = 256;
    r.mode = mode;
    r.shading.overlay = "log_area";
    r.shading.reconstruction = recon;
    out.push_back(r);
  }
  return out;
}

// Median render time of `count` tiles of `mode` with each reconstruction, and their ratio.
void bench_reconstructions(render::Renderer& renderer, const render::RenderScene& scene, int count,
                           render::RenderMode mode) {
  Time t[2];
  for (int k = 0; k < 2; ++k) {
    const auto recon =
        k ? render::Reconstruction::kCubicBSpline : render::Reconstruction::kTrilinear;
    const auto requests = tile_requests(scene, count, mode, recon);
    (void)renderer.render_flat(requests[0]);
    std::vector<Time> s;
    for (const auto& req : requests) s.push_back(timed([&] { (void)renderer.render_flat(req); }));
    t[k] = median(s);
    row("flat tile 256² " + render::to_string(mode) + (k ? ", cubic B-spline" : ", trilinear"),
        t[k], 256.0 * 256.0);
  }
  std::printf("|   cubic / trilinear: %.2f× the time |\n", t[1].wall / t[0].wall);
}

void bench_tiles(render::Renderer& renderer, const render::RenderScene& scene, int count) {
  std::vector<Time> render_s, png_s, jpeg_s, webp_s;
  const auto requests = tile_requests(scene, count, render::RenderMode::kEndoluminal);
  (void)renderer.render_flat(requests[0]);  // first draw: llvmpipe compiles the shader
  for (const auto& req : requests) {
    render::RgbaImage tile;
    const Time r = timed([&] { tile = renderer.render_flat(req); });
    render_s.push_back(r);
    auto encode = [&](render::ImageFormat f) {
      return r + timed([&] { (void)render::encode_image(tile, f); });
    };
    png_s.push_back(encode(render::ImageFormat::kPng));
    jpeg_s.push_back(encode(render::ImageFormat::kJpeg));
    webp_s.push_back(encode(render::ImageFormat::kWebp));
  }
  const double px = 256.0 * 256.0;
  const std::string n = " (median of " + std::to_string(count) + ")";
  row("flat tile 256², render + readback" + n, median(render_s), px);
  for (int zoom = 0; zoom < 5; ++zoom) {  // tile_requests cycles the side through 8 … 128 mm
    std::vector<Time> side;
    for (size_t i = size_t(zoom); i < render_s.size(); i += 5) side.push_back(render_s[i]);
    row("  of them " + std::to_string(8 << zoom) + " mm tiles", median(side), px);
  }
  row("flat tile 256² + PNG" + n, median(png_s), px);
  row("flat tile 256² + JPEG q90" + n, median(jpeg_s), px);
  row("flat tile 256² + WebP q90" + n, median(webp_s), px);
}

// The 256² tile's median per tile side on each renderer: llvmpipe (or the GPU) for every zoom,
// the CPU ray caster, and the default policy (coarse tiles on the CPU on a software GPU).
void bench_zooms(render::Renderer& default_renderer,
                 std::shared_ptr<const render::RenderScene> scene, int count) {
  render::RendererOptions gpu_only, cpu_only;
  gpu_only.software_cpu_from_mm_per_pixel = 0;
  cpu_only.backend = render::Backend::kCpu;
  render::Renderer gpu(gpu_only), cpu(cpu_only);
  gpu.set_scene(scene);
  cpu.set_scene(scene);
  render::Renderer* renderers[] = {&gpu, &cpu, &default_renderer};
  const auto requests =
      tile_requests(*scene, std::max(10, count), render::RenderMode::kEndoluminal);
  std::vector<Time> times[3][5];
  for (int k = 0; k < 3; ++k) {
    (void)renderers[k]->render_flat(requests[0]);
    for (size_t i = 0; i < requests.size(); ++i)
      times[k][i % 5].push_back(timed([&] { (void)renderers[k]->render_flat(requests[i]); }));
  }
  std::printf(
      "\n| tile side | GPU path (%s) wall / CPU | CPU ray caster wall / CPU | default wall / CPU "
      "|\n"
      "|---|---|---|---|\n",
      gpu.device().substr(0, 40).c_str());
  for (int zoom = 0; zoom < 5; ++zoom) {
    std::printf("| %d mm |", 8 << zoom);
    for (auto& by_zoom : times) {
      const Time t = median(by_zoom[zoom]);
      std::printf(" %.1f / %.1f ms |", t.wall * 1e3, t.cpu * 1e3);
    }
    std::printf("\n");
  }
  std::printf("\n");
}

void bench_modes(render::Renderer& renderer, const render::RenderScene& scene, int count,
                 const std::string& label) {
  for (const render::RenderMode mode :
       {render::RenderMode::kTranslucent, render::RenderMode::kCurvature,
        render::RenderMode::kDistortion}) {
    const auto requests = tile_requests(scene, count, mode);
    (void)renderer.render_flat(requests[0]);
    std::vector<Time> s;
    for (const auto& req : requests) s.push_back(timed([&] { (void)renderer.render_flat(req); }));
    row(label + "flat tile 256² " + render::to_string(mode), median(s), 256.0 * 256.0);
  }
}

void bench_full_image(render::Renderer& renderer, const render::RenderScene& scene) {
  render::FlatRequest req;
  req.u1 = scene.mesh.width_mm;
  req.v1 = scene.mesh.height_mm;
  req.height = 16384;
  req.width = int(std::round(req.height * req.u1 / req.v1));
  render::RgbaImage image;
  const Time s = timed([&] { image = renderer.render_flat(req); });
  row("full flat image " + std::to_string(req.width) + "×" + std::to_string(req.height), s,
      double(req.width) * req.height);
  render::EncodeOptions fast;
  fast.quality = 85;
  const Time e =
      timed([&] { (void)render::encode_image(image, render::ImageFormat::kJpeg, fast); });
  row("  its JPEG q85 encoding", e, double(req.width) * req.height);
}

std::vector<render::EndoluminalRequest> endo_requests(
    const render::RenderScene& scene, int count,
    render::Reconstruction recon = render::Reconstruction::kCubicBSpline) {
  std::vector<render::EndoluminalRequest> out;
  const auto& path = scene.camera_path;
  const int n = int(path.rows());
  for (int i = 0; i < count; ++i) {
    const int s = int(double(n - 40) * (i + 0.5) / count);
    render::EndoluminalRequest r;
    r.camera_lps = path.row(s).transpose().cast<double>();
    r.target_lps = path.row(s + 30).transpose().cast<double>();
    r.fov_deg = 90;
    r.width = r.height = 512;
    r.shading.reconstruction = recon;
    out.push_back(r);
  }
  return out;
}

void bench_endoluminal(render::Renderer& renderer, const render::RenderScene& scene, int count,
                       const std::string& label,
                       render::Reconstruction recon = render::Reconstruction::kCubicBSpline) {
  const auto requests = endo_requests(scene, count, recon);
  std::vector<Time> s;
  const Time first = timed([&] { (void)renderer.render_endoluminal(requests[0]); });
  row(label + "endoluminal 512², first (skip grid, JIT)", first, 512.0 * 512.0);
  for (const auto& req : requests)
    s.push_back(timed([&] { (void)renderer.render_endoluminal(req); }));
  row(label + "endoluminal 512² (median of " + std::to_string(count) + ")", median(s),
      512.0 * 512.0);
}

}  // namespace

// The scene of a real study, and the VTK comparison's view: centerline sample `at` looking at
// the sample 21 mm further (compare_vtk_raycast.py --at 300 --ahead 20 picks the same).
std::shared_ptr<const render::RenderScene> study_scene(const std::string& dir,
                                                       render::EndoluminalRequest& vtk_view) {
  const StudyView study = open_study(dir);
  const StudySegmentView& seg = study.segments.front();
  const auto& points = seg.centerline.points();
  const size_t at = std::min<size_t>(300, points.size() - 22);
  vtk_view.camera_lps = points[at];
  vtk_view.target_lps = points[at + 21];
  vtk_view.fov_deg = 90;
  vtk_view.mark_target = false;
  std::printf("render benchmark: study %s, CT %lldx%lldx%lld, %u threads\n", dir.c_str(),
              (long long)study.ct->dims()[0], (long long)study.ct->dims()[1],
              (long long)study.ct->dims()[2], std::thread::hardware_concurrency());
  return seg.scene;
}

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "clinical";
  const int tiles = argc > 2 ? std::max(5, std::stoi(argv[2])) : 40;
  std::shared_ptr<const render::RenderScene> scene;
  std::optional<render::EndoluminalRequest> vtk_view;
  if (std::filesystem::is_directory(what)) {
    vtk_view.emplace();
    scene = study_scene(what, *vtk_view);
  } else {
    phantom::PhantomOptions options;
    options.size = phantom::parse_phantom_size(what);
    auto start = Clock::now();
    const phantom::Phantom p = phantom::generate_phantom(options);
    const auto& d = p.ct.dims();
    std::printf("render benchmark: %s phantom %lldx%lldx%lld generated in %.1f s, %u threads\n",
                phantom::to_string(options.size).c_str(), (long long)d[0], (long long)d[1],
                (long long)d[2], seconds_since(start), std::thread::hardware_concurrency());
    const double build = timed([&] { scene = tube_scene(p); }).wall;
    std::printf("synthetic tube scene built in %.2f s\n", build);
  }
  std::printf("scene: %lld vertices, %lld faces, W × H = %.1f × %.1f mm\n",
              (long long)scene->mesh.positions.rows(), (long long)scene->mesh.faces.rows(),
              scene->mesh.width_mm, scene->mesh.height_mm);

  std::unique_ptr<render::Renderer> gpu;
  const Time context = timed([&] { gpu = std::make_unique<render::Renderer>(); });
  std::printf("device: %s; load average %s\n\n", gpu->device().c_str(), load_average().c_str());
  std::printf("| %-48s | %12s | %12s | %15s |\n|---|---|---|---|\n", "stage", "wall", "CPU",
              "pixels/s (wall)");
  row("renderer: EGL context + shader compile", context, 0);
  row("set_scene: indices + upload", timed([&] { gpu->set_scene(scene); }), 0);
  bench_tiles(*gpu, *scene, tiles);
  bench_zooms(*gpu, scene, tiles);
  bench_modes(*gpu, *scene, std::max(5, tiles / 3), "");
  bench_full_image(*gpu, *scene);
  bench_endoluminal(*gpu, *scene, 10, "");
  bench_endoluminal(*gpu, *scene, 10, "trilinear (before): ", render::Reconstruction::kTrilinear);
  for (const render::RenderMode mode :
       {render::RenderMode::kEndoluminal, render::RenderMode::kCurvature})
    bench_reconstructions(*gpu, *scene, std::max(5, tiles / 2), mode);
  if (vtk_view) {
    std::vector<Time> same;
    for (int i = 0; i < 10; ++i)
      same.push_back(timed([&] { (void)gpu->render_endoluminal(*vtk_view); }));
    row("endoluminal 512², VTK comparison's view (median of 10)", median(same), 512.0 * 512.0);
  }

  render::RendererOptions cpu_options;
  cpu_options.backend = render::Backend::kCpu;
  render::Renderer cpu(cpu_options);
  cpu.set_scene(scene);
  std::vector<Time> cpu_tiles;
  for (const auto& req : tile_requests(*scene, 5, render::RenderMode::kEndoluminal))
    cpu_tiles.push_back(timed([&] { (void)cpu.render_flat(req); }));
  row("CPU reference: flat tile 256² (median of 5)", median(cpu_tiles), 256.0 * 256.0);
  bench_endoluminal(cpu, *scene, 3, "CPU reference: ");
  std::printf("\nload average at the end: %s\n", load_average().c_str());
  return 0;
}
