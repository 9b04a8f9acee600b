#pragma once
// The render stage's entry points: a Renderer that keeps its EGL context, compiled shaders and
// uploaded scene for repeated requests (a context and shader compile cost ~250 ms on Mesa
// llvmpipe), and free functions for one-off use.
//
// GPU path: headless EGL (an NVIDIA or other hardware EGL device if one is enumerated, else
// Mesa's surfaceless platform, i.e. llvmpipe), an OpenGL 4.5 core context without surface,
// rendering into an FBO. The GLSL is read at run time from the shader directory:
// RendererOptions::shader_dir, else $COLONFLAT_SHADER_DIR, else the source tree's shaders/.
// CPU path: the reference implementation of the same ray cast (OpenMP over rows). When the GPU
// path cannot start (no libEGL, no 4.5 context, shaders missing or not compiling, a volume too
// large for a 3D texture) a kAuto renderer falls back to the CPU and says why on stderr.
#include <filesystem>
#include <memory>
#include <string>

#include "core/render/render_request.hpp"
#include "core/render/render_scene.hpp"

namespace colonflat::render {

enum class Backend {
  kAuto,  ///< the GPU when it starts, else the CPU (logged once on stderr)
  kGpu,   ///< the GPU or an Error from the constructor / set_scene
  kCpu,   ///< the CPU reference only
};

/// What the renderer draws, as a version: a change that alters rendered pixels gives it a new
/// value. It is part of every tile's validator (ETag) and versioned URL in the service.
inline constexpr const char* kRendererVersion =
    "colonflat-render 2026-12-20: cubic B-spline gradient, two-pass flat view, 0.25 mm surface "
    "image";

/// "auto", "gpu" or "cpu" (exactly, lower case); InvalidInputError naming the accepted values
/// otherwise.
[[nodiscard]] Backend parse_backend(const std::string& name);

struct RendererOptions {
  Backend backend = Backend::kAuto;
  std::filesystem::path shader_dir;  ///< empty: $COLONFLAT_SHADER_DIR, else the source tree's
  ImageLimits limits;
  /// Largest side (pixels) of one GPU draw; bigger requests are drawn in chunks and stitched
  /// (bounds the FBO and per-draw memory; results do not depend on it).
  int max_chunk_px = 2048;
  bool log_to_stderr = true;  ///< the fallback notice
  /// Flat requests whose pixels are at least 0.25 mm across (and show no overlay) read the wall
  /// point under each pixel from a grid resampled from the flat mesh every 0.25 mm, instead of
  /// rasterising the mesh, whose triangles are then smaller than a pixel (a 256² tile of the
  /// colon's whole width: 37 → 5 ms on llvmpipe; the same image to PSNR > 50 dB;
  /// core/render/flat_surface_image.hpp). False: every request rasterises the mesh.
  bool flat_surface_image = true;
  /// On a software rasteriser (llvmpipe), flat requests of at least this many mm a pixel run on
  /// the CPU ray caster instead (the CPU lane, beside the GPU's; same image to ±1 grey level).
  /// 0 (the default) turns it off: since the surface image, llvmpipe draws coarse tiles in a
  /// third of the CPU ray caster's core time (docs/BENCHMARKS.md). A hardware GPU is always used.
  double software_cpu_from_mm_per_pixel = 0;
};

/// Thread-safe, with two lanes that run at the same time: the GPU's draws are serialised (run one
/// Renderer per GPU for more), and so are the CPU ray caster's (each uses every core through
/// OpenMP). On llvmpipe a 256² tile keeps about one core busy while the CPU lane draws a coarse
/// tile beside it (docs/BENCHMARKS.md, issue 13). Any thread may call; the context is bound per
/// call. set_scene waits for both lanes.
class Renderer {
 public:
  /// Starts EGL and compiles the shaders (kAuto, kGpu). kGpu throws Error if that fails.
  explicit Renderer(RendererOptions options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Validates the scene (InvalidInputError, leaving the previous scene set), builds its
  /// spatial indices and uploads the CT, mesh and camera path once, replacing the previous
  /// scene. The scene must stay unchanged while set. A scene the GPU cannot hold makes a kAuto
  /// renderer fall back to the CPU (kGpu: Error).
  void set_scene(std::shared_ptr<const RenderScene> scene);

  /// Ray casts a region of the flat rectangle; u outside [0, W] (the overlap band) shows the
  /// wall periodically, u ± W being the same wall point, on both backends. Throws
  /// InvalidInputError for a bad request (a region empty or outside [−W, 2W] × [0, H], a size of
  /// 0 or beyond the limits, an unknown overlay) and Error if no scene is set.
  [[nodiscard]] RgbaImage render_flat(const FlatRequest& request);
  /// Ray casts an endoluminal view. Throws InvalidInputError for a bad request (camera at the
  /// target, fov outside (0, 170), a size beyond the limits, kDistortion) and Error without scene.
  [[nodiscard]] EndoluminalImage render_endoluminal(const EndoluminalRequest& request);

  /// kGpu or kCpu: what renders now.
  [[nodiscard]] Backend backend() const;
  /// E.g. "OpenGL 4.5 (Core Profile) Mesa 22.3.6, llvmpipe (LLVM 15.0.6, 256 bits)" or
  /// "CPU reference, 2 threads".
  [[nodiscard]] std::string device() const;
  /// Why the GPU is not used (empty when it is, or when kCpu was asked for).
  [[nodiscard]] std::string fallback_reason() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-off rendering: creates a Renderer (context and shaders, ~250 ms on llvmpipe), renders
/// and releases it. Same errors as the Renderer's methods.
[[nodiscard]] RgbaImage render_flat(const RenderScene& scene, const FlatRequest& request,
                                    Backend backend = Backend::kAuto);
[[nodiscard]] EndoluminalImage render_endoluminal(const RenderScene& scene,
                                                  const EndoluminalRequest& request,
                                                  Backend backend = Backend::kAuto);

/// Where an LPS point appears in an endoluminal request's image, in pixels (x right, y down;
/// pixel (i, j) covers [i, i + 1) × [j, j + 1)); false if it lies behind the camera. For marks
/// and picking on the client side.
[[nodiscard]] bool project_to_image(const EndoluminalRequest& request, const Eigen::Vector3d& lps,
                                    Eigen::Vector2d& pixel);

/// Throws InvalidInputError unless the request fits `scene` and `limits` (see render_flat).
void validate_flat_request(const RenderScene& scene, const FlatRequest& request,
                           const ImageLimits& limits = {});
/// Throws InvalidInputError unless the request is well formed (see render_endoluminal).
void validate_endoluminal_request(const EndoluminalRequest& request,
                                  const ImageLimits& limits = {});

}  // namespace colonflat::render
