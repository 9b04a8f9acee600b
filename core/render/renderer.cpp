#include "core/render/renderer.hpp"

#include <omp.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>

#include "core/common/errors.hpp"
#include "core/render/cpu_raycaster.hpp"
#include "core/render/gpu_raycaster.hpp"
#include "core/render/image_marks.hpp"
#include "core/render/ray_uniforms.hpp"
#include "core/render/shader_library.hpp"

namespace colonflat::render {
namespace {

// The target's mark over either backend's image, where the target projects.
void mark_target(const EndoluminalRequest& r, RgbaImage& image) {
  Eigen::Vector2d c;
  if (project_to_image(r, r.target_lps, c)) draw_target_mark(image, c);
}

}  // namespace

// Two lanes that run at the same time: the GPU (its context, uploads and programs) and the CPU
// ray caster, one render each (either keeps every core busy on a large draw, but a small
// llvmpipe tile uses about one core, so a coarse tile on the CPU beside it fills the other).
// Lock order: gpu_mutex, then cpu_mutex; state_mutex is a leaf held only to copy or swap state.
struct Renderer::Impl {
  RendererOptions options;
  std::mutex gpu_mutex;  // the GL context and `gpu` itself
  // The CPU ray caster. With a GPU present it draws flat tiles only, which read nothing the GPU
  // lane writes (the scene's grid, frame and gradient are fixed once the scene is set); without
  // one it also guards the scene's lazily built caches (skip distances, gradient).
  std::mutex cpu_mutex;
  mutable std::mutex state_mutex;
  std::unique_ptr<detail::GpuRayCaster> gpu;     // guarded by gpu_mutex
  std::shared_ptr<detail::PreparedScene> scene;  // guarded by state_mutex; swapped whole
  std::atomic<bool> has_gpu{false};              // gpu != null, readable without gpu_mutex
  std::atomic<bool> coarse_on_cpu{false};        // see wants_cpu_lane
  std::string device_name, fallback_reason;      // guarded by state_mutex

  // Drops the GPU for good: kGpu renderers throw instead. Needs gpu_mutex.
  void fall_back(const std::string& why) {
    if (options.backend == Backend::kGpu) throw Error(why);
    gpu.reset();
    has_gpu = false;
    coarse_on_cpu = false;
    std::lock_guard lock(state_mutex);
    fallback_reason = why;
    device_name = cpu_device_name();
    if (options.log_to_stderr)
      std::fprintf(stderr, "colonflat render: %s; rendering on the CPU reference instead\n",
                   why.c_str());
  }

  static std::string cpu_device_name() {
    return "CPU reference, " + std::to_string(omp_get_max_threads()) + " threads";
  }

  // The larger side of a flat request's pixel, mm.
  static double flat_pixel_mm(const FlatRequest& r) {
    return std::max((r.u1 - r.u0) / r.width, (r.v1 - r.v0) / r.height);
  }

  // Whether a flat request goes to the CPU ray caster: always without a GPU; on a software GPU
  // (llvmpipe) for coarse tiles, whose time there grows with their footprint.
  [[nodiscard]] bool wants_cpu_lane(const FlatRequest& r) const {
    return !has_gpu ||
           (coarse_on_cpu && flat_pixel_mm(r) >= options.software_cpu_from_mm_per_pixel);
  }

  std::shared_ptr<detail::PreparedScene> current_scene() const {
    std::lock_guard lock(state_mutex);
    if (!scene) throw Error("render: no scene set (call Renderer::set_scene first)");
    return scene;
  }

  // Runs on the CPU lane.
  template <typename Cpu>
  auto on_cpu_lane(Cpu&& on_cpu) {
    std::lock_guard lock(cpu_mutex);
    return on_cpu(*current_scene());
  }

  // Runs on the GPU lane if there is a GPU, else (or when it fails) on the CPU lane. The scene is
  // read under the GPU lock: the one its context holds.
  template <typename Gpu, typename Cpu>
  auto render(Gpu&& on_gpu, Cpu&& on_cpu) {
    std::unique_lock lock(gpu_mutex);
    if (gpu) {
      try {
        return on_gpu(*current_scene());
      } catch (const InvalidInputError&) {
        throw;
      } catch (const Error& e) {
        fall_back(std::string("GPU rendering failed: ") + e.what());
      }
    }
    lock.unlock();
    return on_cpu_lane(on_cpu);
  }
};

Renderer::Renderer(RendererOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->device_name = Impl::cpu_device_name();
  if (impl_->options.backend == Backend::kCpu) return;
  std::lock_guard lock(impl_->gpu_mutex);
  try {
    impl_->gpu = std::make_unique<detail::GpuRayCaster>(
        detail::resolve_shader_dir(impl_->options.shader_dir),
        std::max(64, impl_->options.max_chunk_px));
    impl_->has_gpu = true;
    impl_->device_name = impl_->gpu->device();
  } catch (const Error& e) {
    impl_->fall_back(e.what());
  }
}

Renderer::~Renderer() = default;

void Renderer::set_scene(std::shared_ptr<const RenderScene> scene) {
  std::lock_guard gpu_lock(impl_->gpu_mutex);
  std::lock_guard cpu_lock(impl_->cpu_mutex);
  auto prepared = std::make_shared<detail::PreparedScene>(  // validates
      std::move(scene), impl_->options.flat_surface_image);
  {
    std::lock_guard lock(impl_->state_mutex);
    impl_->scene.reset();
  }
  if (impl_->gpu) {
    try {
      impl_->gpu->upload(*prepared);
      impl_->coarse_on_cpu =
          impl_->gpu->software() && impl_->options.software_cpu_from_mm_per_pixel > 0;
      // The CPU lane needs the gradient only if it draws the coarse tiles; it is built here so
      // that the lane never writes to the scene while the GPU lane reads it.
      if (!impl_->coarse_on_cpu) prepared->release_gradient();
    } catch (const Error& e) {
      impl_->fall_back(std::string("the GPU cannot hold the scene: ") + e.what());
    }
  }
  std::lock_guard lock(impl_->state_mutex);
  impl_->scene = std::move(prepared);
}

RgbaImage Renderer::render_flat(const FlatRequest& request) {
  validate_flat_request(*impl_->current_scene()->scene, request, impl_->options.limits);
  const auto on_cpu = [&](detail::PreparedScene& s) { return detail::cpu_render_flat(s, request); };
  if (impl_->wants_cpu_lane(request)) return impl_->on_cpu_lane(on_cpu);
  return impl_->render(
      [&](detail::PreparedScene& s) { return impl_->gpu->render_flat(s, request); }, on_cpu);
}

EndoluminalImage Renderer::render_endoluminal(const EndoluminalRequest& request) {
  validate_endoluminal_request(request, impl_->options.limits);
  EndoluminalImage out = impl_->render(
      [&](detail::PreparedScene& s) { return impl_->gpu->render_endoluminal(s, request); },
      [&](detail::PreparedScene& s) { return detail::cpu_render_endoluminal(s, request); });
  if (request.mark_target) mark_target(request, out.image);
  return out;
}

Backend Renderer::backend() const { return impl_->has_gpu ? Backend::kGpu : Backend::kCpu; }

std::string Renderer::device() const {
  std::lock_guard lock(impl_->state_mutex);
  return impl_->device_name;
}

std::string Renderer::fallback_reason() const {
  std::lock_guard lock(impl_->state_mutex);
  return impl_->fallback_reason;
}

namespace {

// The scene of a one-off call, borrowed: the aliasing constructor owns nothing.
RendererOptions options_for(Backend backend) {
  RendererOptions options;
  options.backend = backend;
  return options;
}

std::shared_ptr<const RenderScene> borrow(const RenderScene& scene) {
  return std::shared_ptr<const RenderScene>(std::shared_ptr<const RenderScene>(), &scene);
}

}  // namespace

Backend parse_backend(const std::string& name) {
  if (name == "auto") return Backend::kAuto;
  if (name == "gpu") return Backend::kGpu;
  if (name == "cpu") return Backend::kCpu;
  throw InvalidInputError("--backend must be auto, gpu or cpu, not '" + name + "'");
}

bool project_to_image(const EndoluminalRequest& request, const Eigen::Vector3d& lps,
                      Eigen::Vector2d& pixel) {
  return detail::project_to_pixel(request, lps, pixel);
}

RgbaImage render_flat(const RenderScene& scene, const FlatRequest& request, Backend backend) {
  Renderer renderer(options_for(backend));
  renderer.set_scene(borrow(scene));
  return renderer.render_flat(request);
}

EndoluminalImage render_endoluminal(const RenderScene& scene, const EndoluminalRequest& request,
                                    Backend backend) {
  Renderer renderer(options_for(backend));
  renderer.set_scene(borrow(scene));
  return renderer.render_endoluminal(request);
}

}  // namespace colonflat::render
