#include "core/render/gl_api.hpp"

#include <dlfcn.h>

namespace colonflat::render::detail {
namespace {

struct LoadedEgl {
  EglApi api;
  std::string error;
  bool ok = false;
};

LoadedEgl load_egl() {
  LoadedEgl out;
  // Never closed: EGL vendor libraries keep threads and atexit handlers.
  void* lib = dlopen("libEGL.so.1", RTLD_NOW | RTLD_LOCAL);
  if (!lib) {
    const char* why = dlerror();
    out.error = std::string("cannot open libEGL.so.1: ") + (why ? why : "unknown error");
    return out;
  }
  EglApi& api = out.api;
#define COLONFLAT_LOAD_EGL(type, name)                  \
  api.name = reinterpret_cast<type>(dlsym(lib, #name)); \
  if (!api.name) {                                      \
    out.error = "libEGL.so.1 lacks " #name;             \
    return out;                                         \
  }
  COLONFLAT_EGL_FUNCTIONS(COLONFLAT_LOAD_EGL)
#undef COLONFLAT_LOAD_EGL
  api.eglGetPlatformDisplayEXT = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      api.eglGetProcAddress("eglGetPlatformDisplayEXT"));
  api.eglQueryDevicesEXT =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(api.eglGetProcAddress("eglQueryDevicesEXT"));
  api.eglQueryDeviceStringEXT = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      api.eglGetProcAddress("eglQueryDeviceStringEXT"));
  out.ok = true;
  return out;
}

}  // namespace

const EglApi* EglApi::load(std::string& error) {
  static const LoadedEgl loaded = load_egl();  // thread-safe once
  if (!loaded.ok) {
    error = loaded.error;
    return nullptr;
  }
  return &loaded.api;
}

bool GlApi::load(const EglApi& egl, std::string& error) {
#define COLONFLAT_LOAD_GL(type, name)                          \
  name = reinterpret_cast<type>(egl.eglGetProcAddress(#name)); \
  if (!name) {                                                 \
    error = "the OpenGL implementation lacks " #name;          \
    return false;                                              \
  }
  COLONFLAT_GL_FUNCTIONS(COLONFLAT_LOAD_GL)
#undef COLONFLAT_LOAD_GL
  return true;
}

}  // namespace colonflat::render::detail
