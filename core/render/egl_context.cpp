#include "core/render/egl_context.hpp"

#include <cstring>
#include <utility>
#include <vector>

#include "core/common/errors.hpp"

namespace colonflat::render::detail {
namespace {

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

std::string egl_error(const EglApi& egl) {
  const EGLint e = egl.eglGetError();
  switch (e) {
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    default:
      return "EGL error " + std::to_string(e);
  }
}

// (display, name) to try, hardware devices first.
std::vector<std::pair<EGLDisplay, std::string>> candidate_displays(const EglApi& egl) {
  std::vector<std::pair<EGLDisplay, std::string>> out;
  const char* client = egl.eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!egl.eglGetPlatformDisplayEXT) return out;
  if (egl.eglQueryDevicesEXT && egl.eglQueryDeviceStringEXT &&
      has_extension(client, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (egl.eglQueryDevicesEXT(16, devices, &count)) {
      for (EGLint i = 0; i < count; ++i) {
        const char* ext = egl.eglQueryDeviceStringEXT(devices[i], EGL_EXTENSIONS);
        if (has_extension(ext, "EGL_MESA_device_software")) continue;
        std::string name = "EGL device " + std::to_string(i);
        if (has_extension(ext, "EGL_EXT_device_drm"))
          if (const char* file = egl.eglQueryDeviceStringEXT(devices[i], EGL_DRM_DEVICE_FILE_EXT))
            name += " (" + std::string(file) + ")";
        const EGLDisplay d =
            egl.eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (d != EGL_NO_DISPLAY) out.emplace_back(d, name);
      }
    }
  }
  if (has_extension(client, "EGL_MESA_platform_surfaceless")) {
    const EGLDisplay d = egl.eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA,
                                                      (void*)EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY) out.emplace_back(d, "Mesa surfaceless");
  }
  return out;
}

}  // namespace

EglContext::EglContext() {
  std::string error;
  egl_ = EglApi::load(error);
  if (!egl_) throw Error("EGL unavailable: " + error);
  const auto candidates = candidate_displays(*egl_);
  if (candidates.empty())
    throw Error("EGL offers neither a hardware device nor Mesa's surfaceless platform");
  std::string failures;
  for (const auto& [display, name] : candidates) {
    if (try_display(display, error)) {
      platform_ = name;
      return;
    }
    failures += (failures.empty() ? "" : "; ") + name + ": " + error;
  }
  throw Error("no OpenGL 4.5 core context through EGL (" + failures + ")");
}

bool EglContext::try_display(EGLDisplay display, std::string& error) {
  const EglApi& egl = *egl_;
  EGLint major = 0, minor = 0;
  if (!egl.eglInitialize(display, &major, &minor)) {
    error = "eglInitialize failed (" + egl_error(egl) + ")";
    return false;
  }
  const char* ext = egl.eglQueryString(display, EGL_EXTENSIONS);
  if (!has_extension(ext, "EGL_KHR_surfaceless_context")) {
    error = "no EGL_KHR_surfaceless_context";
    return false;
  }
  // eglBindAPI is per thread: this thread creates the context, others bind in make_current.
  if (!egl.eglBindAPI(EGL_OPENGL_API)) {
    error = "eglBindAPI(EGL_OPENGL_API) failed (" + egl_error(egl) + ")";
    return false;
  }
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (!has_extension(ext, "EGL_KHR_no_config_context")) {
    const EGLint want[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLint n = 0;
    if (!egl.eglChooseConfig(display, want, &config, 1, &n) || n < 1) {
      error = "no EGL config for desktop OpenGL (" + egl_error(egl) + ")";
      return false;
    }
  }
  const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                            4,
                            EGL_CONTEXT_MINOR_VERSION,
                            5,
                            EGL_CONTEXT_OPENGL_PROFILE_MASK,
                            EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                            EGL_NONE};
  const EGLContext context = egl.eglCreateContext(display, config, EGL_NO_CONTEXT, attribs);
  if (context == EGL_NO_CONTEXT) {
    error = "eglCreateContext(OpenGL 4.5 core) failed (" + egl_error(egl) + ")";
    return false;
  }
  display_ = display;
  context_ = context;
  return true;
}

EglContext::~EglContext() {
  // The display stays initialised: EGL displays are shared by every context of the process.
  if (context_ != EGL_NO_CONTEXT) {
    if (egl_->eglGetCurrentContext() == context_)
      egl_->eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    egl_->eglDestroyContext(display_, context_);
  }
}

void EglContext::make_current() {
  if (!egl_->eglBindAPI(EGL_OPENGL_API) ||
      !egl_->eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
    throw Error("cannot make the EGL context current (" + egl_error(*egl_) + ")");
}

void EglContext::release() {
  egl_->eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

}  // namespace colonflat::render::detail
