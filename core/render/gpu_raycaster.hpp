#pragma once
// Internal to the render stage: the OpenGL ray casters (shaders/*.glsl) with their context,
// programs and the scene's textures and buffers.
#include <filesystem>
#include <memory>
#include <string>

#include "core/render/render_request.hpp"
#include "core/render/scene_index.hpp"

namespace colonflat::render::detail {

class GpuRayCaster {
 public:
  /// Starts EGL, loads the GL functions and compiles the endoluminal-mode programs (the other
  /// modes compile on first use). Throws Error saying what failed. Requests larger than
  /// max_chunk_px per side are drawn in chunks.
  GpuRayCaster(const std::filesystem::path& shader_dir, int max_chunk_px);
  ~GpuRayCaster();
  GpuRayCaster(const GpuRayCaster&) = delete;
  GpuRayCaster& operator=(const GpuRayCaster&) = delete;

  /// Uploads the scene's CT and its smooth gradient (3D textures), mesh (vertex buffers) and
  /// camera path (buffer texture), replacing the previous scene's. Throws Error if the GPU
  /// cannot hold them.
  void upload(PreparedScene& scene);
  /// The scene must be the one uploaded, the request validated. Throw Error on a GL failure.
  RgbaImage render_flat(PreparedScene& scene, const FlatRequest& request);
  EndoluminalImage render_endoluminal(PreparedScene& scene, const EndoluminalRequest& request);

  /// "OpenGL 4.5 (Core Profile) Mesa 22.3.6, llvmpipe (LLVM 15.0.6, 256 bits), Mesa surfaceless"
  [[nodiscard]] const std::string& device() const;
  /// Whether the GL renderer rasterises in software (llvmpipe, softpipe).
  [[nodiscard]] bool software() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace colonflat::render::detail
