#pragma once
// Internal to the render stage: a headless OpenGL 4.5 core context through EGL, with no
// surface (rendering goes to FBOs).
#include <string>

#include "core/render/gl_api.hpp"

namespace colonflat::render::detail {

class EglContext {
 public:
  /// Tries, in order: each hardware EGL device (EGL_EXT_device_enumeration +
  /// EGL_EXT_platform_device; devices with EGL_MESA_device_software are skipped), then Mesa's
  /// surfaceless platform (llvmpipe without a GPU). Throws Error listing why each one failed.
  EglContext();
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  /// Binds the context to the calling thread (eglBindAPI is per thread, so every call binds it).
  /// Throws Error if EGL refuses.
  void make_current();
  /// Unbinds it from the calling thread, so another thread may bind it.
  void release();

  [[nodiscard]] const EglApi& egl() const { return *egl_; }
  /// Which display was chosen, e.g. "EGL device /dev/dri/renderD128" or "Mesa surfaceless".
  [[nodiscard]] const std::string& platform() const { return platform_; }

 private:
  bool try_display(EGLDisplay display, std::string& error);

  const EglApi* egl_ = nullptr;
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  std::string platform_;
};

}  // namespace colonflat::render::detail
