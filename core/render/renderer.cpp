#include "core/render/renderer.hpp"

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <mutex>

#include "core/common/errors.hpp"
#include "core/render/cpu_raycaster.hpp"
#include "core/render/gpu_raycaster.hpp"
#include "core/render/ray_uniforms.hpp"
#include "core/render/shader_library.hpp"

namespace colonflat::render {
namespace {

// A ring with four ticks around the target's projection, drawn over either backend's image.
void mark_target(const EndoluminalRequest& r, RgbaImage& image) {
  Eigen::Vector2d c;
  if (!project_to_image(r, r.target_lps, c)) return;
  const double radius = std::max(6.0, std::min(image.width, image.height) / 40.0);
  const double reach = radius * 1.6 + 2.0;
  const int x0 = std::max(0, int(std::floor(c.x() - reach))),
            x1 = std::min(image.width - 1, int(std::ceil(c.x() + reach)));
  const int y0 = std::max(0, int(std::floor(c.y() - reach))),
            y1 = std::min(image.height - 1, int(std::ceil(c.y() + reach)));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const double dx = x + 0.5 - c.x(), dy = y + 0.5 - c.y();
      const double ax = std::abs(dx), ay = std::abs(dy);
      const bool ring = std::abs(std::hypot(dx, dy) - radius) <= 0.9;
      const auto tick = [&](double along, double across) {
        return across <= 0.75 && along >= radius + 2.0 && along <= reach;
      };
      if (!ring && !tick(ax, ay) && !tick(ay, ax)) continue;
      uint8_t* p = image.at(x, y);
      p[0] = 255, p[1] = 220, p[2] = 0, p[3] = 255;
    }
  }
}

}  // namespace

struct Renderer::Impl {
  RendererOptions options;
  std::mutex mutex;
  std::unique_ptr<detail::GpuRayCaster> gpu;
  std::unique_ptr<detail::PreparedScene> scene;
  std::string fallback_reason;

  // Drops the GPU for good: kGpu renderers throw instead.
  void fall_back(const std::string& why) {
    if (options.backend == Backend::kGpu) throw Error(why);
    gpu.reset();
    fallback_reason = why;
    if (options.log_to_stderr)
      std::fprintf(stderr, "colonflat render: %s; rendering on the CPU reference instead\n",
                   why.c_str());
  }

  // Whether coarse flat requests go to the CPU ray caster (a software GPU, the option on).
  [[nodiscard]] bool coarse_on_cpu() const {
    return gpu && gpu->software() && options.software_cpu_from_mm_per_pixel > 0;
  }

  // The larger side of a flat request's pixel, mm.
  static double flat_pixel_mm(const FlatRequest& r) {
    return std::max((r.u1 - r.u0) / r.width, (r.v1 - r.v0) / r.height);
  }

  detail::PreparedScene& current_scene() {
    if (!scene) throw Error("render: no scene set (call Renderer::set_scene first)");
    return *scene;
  }

  // Runs the GPU path if there is one, else (or when it fails) the CPU path.
  template <typename Gpu, typename Cpu>
  auto render(Gpu&& on_gpu, Cpu&& on_cpu) {
    if (gpu) {
      try {
        return on_gpu();
      } catch (const InvalidInputError&) {
        throw;
      } catch (const Error& e) {
        fall_back(std::string("GPU rendering failed: ") + e.what());
      }
    }
    return on_cpu();
  }
};

Renderer::Renderer(RendererOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  if (impl_->options.backend == Backend::kCpu) return;
  try {
    impl_->gpu = std::make_unique<detail::GpuRayCaster>(
        detail::resolve_shader_dir(impl_->options.shader_dir),
        std::max(64, impl_->options.max_chunk_px));
  } catch (const Error& e) {
    impl_->fall_back(e.what());
  }
}

Renderer::~Renderer() = default;

void Renderer::set_scene(std::shared_ptr<const RenderScene> scene) {
  std::lock_guard lock(impl_->mutex);
  auto prepared = std::make_unique<detail::PreparedScene>(std::move(scene));  // validates
  impl_->scene.reset();
  if (impl_->gpu) {
    try {
      impl_->gpu->upload(*prepared);
      // The CPU ray caster needs the gradient only if it draws the coarse tiles.
      if (!impl_->coarse_on_cpu()) prepared->release_gradient();
    } catch (const Error& e) {
      impl_->fall_back(std::string("the GPU cannot hold the scene: ") + e.what());
    }
  }
  impl_->scene = std::move(prepared);
}

RgbaImage Renderer::render_flat(const FlatRequest& request) {
  std::lock_guard lock(impl_->mutex);
  detail::PreparedScene& scene = impl_->current_scene();
  validate_flat_request(*scene.scene, request, impl_->options.limits);
  if (impl_->coarse_on_cpu() &&
      Impl::flat_pixel_mm(request) >= impl_->options.software_cpu_from_mm_per_pixel)
    return detail::cpu_render_flat(scene, request);
  return impl_->render([&] { return impl_->gpu->render_flat(scene, request); },
                       [&] { return detail::cpu_render_flat(scene, request); });
}

EndoluminalImage Renderer::render_endoluminal(const EndoluminalRequest& request) {
  std::lock_guard lock(impl_->mutex);
  detail::PreparedScene& scene = impl_->current_scene();
  validate_endoluminal_request(request, impl_->options.limits);
  EndoluminalImage out =
      impl_->render([&] { return impl_->gpu->render_endoluminal(scene, request); },
                    [&] { return detail::cpu_render_endoluminal(scene, request); });
  if (request.mark_target) mark_target(request, out.image);
  return out;
}

Backend Renderer::backend() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->gpu ? Backend::kGpu : Backend::kCpu;
}

std::string Renderer::device() const {
  std::lock_guard lock(impl_->mutex);
  if (impl_->gpu) return impl_->gpu->device();
  return "CPU reference, " + std::to_string(omp_get_max_threads()) + " threads";
}

std::string Renderer::fallback_reason() const {
  std::lock_guard lock(impl_->mutex);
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
