#pragma once
// Internal to the render stage: the EGL and OpenGL entry points it calls, as function tables.
// libEGL is opened at run time (dlopen), so a machine without it still starts and renders on
// the CPU; GL functions come from eglGetProcAddress (GLVND dispatches them to Mesa or NVIDIA).
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>

#include <string>

namespace colonflat::render::detail {

#define COLONFLAT_EGL_FUNCTIONS(X)               \
  X(PFNEGLGETPROCADDRESSPROC, eglGetProcAddress) \
  X(PFNEGLQUERYSTRINGPROC, eglQueryString)       \
  X(PFNEGLGETERRORPROC, eglGetError)             \
  X(PFNEGLINITIALIZEPROC, eglInitialize)         \
  X(PFNEGLCHOOSECONFIGPROC, eglChooseConfig)     \
  X(PFNEGLBINDAPIPROC, eglBindAPI)               \
  X(PFNEGLCREATECONTEXTPROC, eglCreateContext)   \
  X(PFNEGLDESTROYCONTEXTPROC, eglDestroyContext) \
  X(PFNEGLMAKECURRENTPROC, eglMakeCurrent)       \
  X(PFNEGLGETCURRENTCONTEXTPROC, eglGetCurrentContext)

#define COLONFLAT_GL_FUNCTIONS(X)                                  \
  X(PFNGLGETERRORPROC, glGetError)                                 \
  X(PFNGLGETSTRINGPROC, glGetString)                               \
  X(PFNGLGETINTEGERVPROC, glGetIntegerv)                           \
  X(PFNGLVIEWPORTPROC, glViewport)                                 \
  X(PFNGLDISABLEPROC, glDisable)                                   \
  X(PFNGLCLEARBUFFERFVPROC, glClearBufferfv)                       \
  X(PFNGLREADPIXELSPROC, glReadPixels)                             \
  X(PFNGLPIXELSTOREIPROC, glPixelStorei)                           \
  X(PFNGLREADBUFFERPROC, glReadBuffer)                             \
  X(PFNGLDRAWBUFFERSPROC, glDrawBuffers)                           \
  X(PFNGLGENTEXTURESPROC, glGenTextures)                           \
  X(PFNGLDELETETEXTURESPROC, glDeleteTextures)                     \
  X(PFNGLBINDTEXTUREPROC, glBindTexture)                           \
  X(PFNGLACTIVETEXTUREPROC, glActiveTexture)                       \
  X(PFNGLTEXPARAMETERIPROC, glTexParameteri)                       \
  X(PFNGLTEXPARAMETERFVPROC, glTexParameterfv)                     \
  X(PFNGLTEXIMAGE2DPROC, glTexImage2D)                             \
  X(PFNGLTEXIMAGE3DPROC, glTexImage3D)                             \
  X(PFNGLTEXSUBIMAGE3DPROC, glTexSubImage3D)                       \
  X(PFNGLTEXBUFFERPROC, glTexBuffer)                               \
  X(PFNGLGENBUFFERSPROC, glGenBuffers)                             \
  X(PFNGLDELETEBUFFERSPROC, glDeleteBuffers)                       \
  X(PFNGLBINDBUFFERPROC, glBindBuffer)                             \
  X(PFNGLBUFFERDATAPROC, glBufferData)                             \
  X(PFNGLGENVERTEXARRAYSPROC, glGenVertexArrays)                   \
  X(PFNGLDELETEVERTEXARRAYSPROC, glDeleteVertexArrays)             \
  X(PFNGLBINDVERTEXARRAYPROC, glBindVertexArray)                   \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, glEnableVertexAttribArray)   \
  X(PFNGLDISABLEVERTEXATTRIBARRAYPROC, glDisableVertexAttribArray) \
  X(PFNGLVERTEXATTRIBPOINTERPROC, glVertexAttribPointer)           \
  X(PFNGLVERTEXATTRIB1FPROC, glVertexAttrib1f)                     \
  X(PFNGLDRAWELEMENTSPROC, glDrawElements)                         \
  X(PFNGLDRAWARRAYSPROC, glDrawArrays)                             \
  X(PFNGLGENFRAMEBUFFERSPROC, glGenFramebuffers)                   \
  X(PFNGLDELETEFRAMEBUFFERSPROC, glDeleteFramebuffers)             \
  X(PFNGLBINDFRAMEBUFFERPROC, glBindFramebuffer)                   \
  X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, glFramebufferRenderbuffer)   \
  X(PFNGLFRAMEBUFFERTEXTUREPROC, glFramebufferTexture)             \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, glCheckFramebufferStatus)     \
  X(PFNGLGENRENDERBUFFERSPROC, glGenRenderbuffers)                 \
  X(PFNGLDELETERENDERBUFFERSPROC, glDeleteRenderbuffers)           \
  X(PFNGLBINDRENDERBUFFERPROC, glBindRenderbuffer)                 \
  X(PFNGLRENDERBUFFERSTORAGEPROC, glRenderbufferStorage)           \
  X(PFNGLCREATESHADERPROC, glCreateShader)                         \
  X(PFNGLSHADERSOURCEPROC, glShaderSource)                         \
  X(PFNGLCOMPILESHADERPROC, glCompileShader)                       \
  X(PFNGLGETSHADERIVPROC, glGetShaderiv)                           \
  X(PFNGLGETSHADERINFOLOGPROC, glGetShaderInfoLog)                 \
  X(PFNGLDELETESHADERPROC, glDeleteShader)                         \
  X(PFNGLCREATEPROGRAMPROC, glCreateProgram)                       \
  X(PFNGLATTACHSHADERPROC, glAttachShader)                         \
  X(PFNGLLINKPROGRAMPROC, glLinkProgram)                           \
  X(PFNGLGETPROGRAMIVPROC, glGetProgramiv)                         \
  X(PFNGLGETPROGRAMINFOLOGPROC, glGetProgramInfoLog)               \
  X(PFNGLDELETEPROGRAMPROC, glDeleteProgram)                       \
  X(PFNGLUSEPROGRAMPROC, glUseProgram)                             \
  X(PFNGLGETUNIFORMLOCATIONPROC, glGetUniformLocation)             \
  X(PFNGLUNIFORM1IPROC, glUniform1i)                               \
  X(PFNGLUNIFORM1FPROC, glUniform1f)                               \
  X(PFNGLUNIFORM2FPROC, glUniform2f)                               \
  X(PFNGLUNIFORM3FPROC, glUniform3f)                               \
  X(PFNGLUNIFORM3IPROC, glUniform3i)                               \
  X(PFNGLUNIFORM4FPROC, glUniform4f)                               \
  X(PFNGLUNIFORMMATRIX4FVPROC, glUniformMatrix4fv)

#define COLONFLAT_DECLARE_FUNCTION(type, name) type name = nullptr;

/// libEGL's core entry points; one table per process.
struct EglApi {
  COLONFLAT_EGL_FUNCTIONS(COLONFLAT_DECLARE_FUNCTION)
  // Extensions (null when absent).
  PFNEGLGETPLATFORMDISPLAYEXTPROC eglGetPlatformDisplayEXT = nullptr;
  PFNEGLQUERYDEVICESEXTPROC eglQueryDevicesEXT = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC eglQueryDeviceStringEXT = nullptr;

  /// Opens libEGL.so.1 on first call; nullptr (with `error` set) if it or a function is missing.
  static const EglApi* load(std::string& error);
};

/// The OpenGL 4.5 core functions the ray casters call, for the current context's vendor.
struct GlApi {
  COLONFLAT_GL_FUNCTIONS(COLONFLAT_DECLARE_FUNCTION)

  /// False (with `error` naming the function) if a function is missing.
  bool load(const EglApi& egl, std::string& error);
};

}  // namespace colonflat::render::detail
