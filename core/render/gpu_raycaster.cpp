#include "core/render/gpu_raycaster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <unordered_map>

#include "core/common/errors.hpp"
#include "core/render/egl_context.hpp"
#include "core/render/flat_band.hpp"
#include "core/render/flat_surface_image.hpp"
#include "core/render/ray_uniforms.hpp"
#include "core/render/shader_library.hpp"

namespace colonflat::render::detail {
namespace {

// The flat view draws in two passes: the mesh's interpolated wall points (kFlatSurface), then the
// ray cast over the whole viewport (kFlat) — shaders/flat_surface.frag.glsl says why. A coarse
// request reads the wall points from the scene's surface image instead, in one pass
// (kFlatFromSurfaceImage: flat_tile.frag.glsl with SURFACE 1; flat_surface_image.hpp).
enum class View { kFlatSurface, kFlat, kFlatFromSurfaceImage, kEndoluminal };

// The vertex and fragment shader of each view.
std::pair<const char*, const char*> shader_files(View view) {
  switch (view) {
    case View::kFlatSurface:
      return {"flat_tile.vert.glsl", "flat_surface.frag.glsl"};
    case View::kFlat:
    case View::kFlatFromSurfaceImage:
      return {"fullscreen.vert.glsl", "flat_tile.frag.glsl"};
    case View::kEndoluminal:
      break;
  }
  return {"fullscreen.vert.glsl", "endoluminal.frag.glsl"};
}

// Texture units, fixed per sampler.
constexpr GLint kVolumeUnit = 0, kCameraUnit = 1, kSkipUnit = 2, kGradientUnit = 3,
                kSurfaceUnit = 4, kSurfaceScalarUnit = 5, kSurfaceImageUnit = 6,
                kSurfaceCoveredUnit = 7;
constexpr float kHuScale = 32767.0f;  // R16_SNORM: HU = texel · 32767

struct Program {
  GLuint id = 0;
  std::unordered_map<std::string, GLint> locations;
};

// Binds the context for one public call and unbinds it after, so that any thread can bind it
// next (a context is current on at most one thread).
class ScopedCurrent {
 public:
  explicit ScopedCurrent(EglContext& c) : c_(c) { c_.make_current(); }
  ~ScopedCurrent() { c_.release(); }
  ScopedCurrent(const ScopedCurrent&) = delete;
  ScopedCurrent& operator=(const ScopedCurrent&) = delete;

 private:
  EglContext& c_;
};

// A chunk of the output image: pixels [x0, x0 + w) × [y0, y0 + h).
struct Chunk {
  int x0, y0, w, h;
};

std::vector<Chunk> chunks(int width, int height, int max_side) {
  std::vector<Chunk> out;
  for (int y = 0; y < height; y += max_side)
    for (int x = 0; x < width; x += max_side)
      out.push_back({x, y, std::min(max_side, width - x), std::min(max_side, height - y)});
  return out;
}

}  // namespace

struct GpuRayCaster::Impl {
  EglContext context;
  GlApi gl;
  std::filesystem::path shader_dir;
  int chunk_px = 2048;
  std::string device;
  // One program per view, mode and reconstruction (each a #define: no branch pays for another).
  std::map<std::tuple<View, RenderMode, Reconstruction>, Program> programs;

  GLuint volume_tex = 0, skip_tex = 0, camera_buffer = 0, camera_tex = 0, gradient_tex = 0;
  GLuint vertex_buffer = 0, index_buffer = 0, flat_vao = 0, empty_vao = 0;
  std::map<std::string, GLuint> scalar_buffers;
  GLuint fbo = 0, colour_rb = 0, depth_rb = 0;
  // The flat view's first pass: p and s (RGBA32F), overlay scalar and coverage (RG32F).
  GLuint surface_fbo = 0, surface_tex = 0, surface_scalar_tex = 0;
  GLuint surface_image_tex = 0, surface_covered_tex = 0;  // the scene's FlatSurfaceImage
  Eigen::Vector4f surface_map = Eigen::Vector4f::Zero();  // uv -> its texture coordinate
  int fbo_w = 0, fbo_h = 0;
  int camera_count = 0;
  bool skip_valid = false;
  float skip_threshold = 0;
  std::vector<uint32_t> faces, indices;  // per-chunk scratch

  Impl(const std::filesystem::path& dir, int max_chunk) : shader_dir(dir) {
    ScopedCurrent current(context);
    std::string error;
    if (!gl.load(context.egl(), error)) throw Error(error);
    device = "OpenGL " + gl_string(GL_VERSION) + ", " + gl_string(GL_RENDERER) + ", " +
             context.platform();
    chunk_px = std::min(max_chunk, std::min(get_int(GL_MAX_RENDERBUFFER_SIZE), max_viewport()));
    create_objects();
    // The default programs compile now (a shader error shows at start-up, not on a request).
    program(View::kFlat, RenderMode::kEndoluminal, Reconstruction::kCubicBSpline);
    program(View::kEndoluminal, RenderMode::kEndoluminal, Reconstruction::kCubicBSpline);
    check("initialisation");
  }

  ~Impl() {
    try {
      ScopedCurrent current(context);
      for (auto& [key, p] : programs) gl.glDeleteProgram(p.id);
      for (auto& [name, b] : scalar_buffers) gl.glDeleteBuffers(1, &b);
      const GLuint textures[] = {volume_tex,        skip_tex,           camera_tex,
                                 gradient_tex,      surface_tex,        surface_scalar_tex,
                                 surface_image_tex, surface_covered_tex};
      gl.glDeleteTextures(8, textures);
      const GLuint buffers[] = {camera_buffer, vertex_buffer, index_buffer};
      gl.glDeleteBuffers(3, buffers);
      const GLuint vaos[] = {flat_vao, empty_vao};
      gl.glDeleteVertexArrays(2, vaos);
      const GLuint rbs[] = {colour_rb, depth_rb};
      gl.glDeleteRenderbuffers(2, rbs);
      const GLuint fbos[] = {fbo, surface_fbo};
      gl.glDeleteFramebuffers(2, fbos);
    } catch (const Error&) {  // the context is gone with its objects anyway
    }
  }

  // --- GL helpers -----------------------------------------------------------------------------

  std::string gl_string(GLenum name) const {
    const GLubyte* s = gl.glGetString(name);
    return s ? reinterpret_cast<const char*>(s) : "?";
  }

  GLint get_int(GLenum name) const {
    GLint v = 0;
    gl.glGetIntegerv(name, &v);
    return v;
  }

  int max_viewport() const {
    GLint dims[2] = {0, 0};
    gl.glGetIntegerv(GL_MAX_VIEWPORT_DIMS, dims);
    return std::min(dims[0], dims[1]);
  }

  void check(const std::string& what) const {
    const GLenum e = gl.glGetError();
    if (e == GL_NO_ERROR) return;
    while (gl.glGetError() != GL_NO_ERROR) {
    }
    const std::string name = e == GL_OUT_OF_MEMORY       ? "GL_OUT_OF_MEMORY"
                             : e == GL_INVALID_VALUE     ? "GL_INVALID_VALUE"
                             : e == GL_INVALID_OPERATION ? "GL_INVALID_OPERATION"
                                                         : "GL error " + std::to_string(e);
    throw Error("OpenGL " + name + " during " + what);
  }

  void create_objects() {
    GLuint t[8], b[3], v[2], f[2];
    gl.glGenTextures(8, t);
    volume_tex = t[0], skip_tex = t[1], camera_tex = t[2], gradient_tex = t[3];
    surface_tex = t[4], surface_scalar_tex = t[5], surface_image_tex = t[6];
    surface_covered_tex = t[7];
    gl.glGenBuffers(3, b);
    camera_buffer = b[0], vertex_buffer = b[1], index_buffer = b[2];
    gl.glGenVertexArrays(2, v);
    flat_vao = v[0], empty_vao = v[1];
    gl.glGenFramebuffers(2, f);
    fbo = f[0], surface_fbo = f[1];
    GLuint rb[2];
    gl.glGenRenderbuffers(2, rb);
    colour_rb = rb[0], depth_rb = rb[1];
  }

  // --- programs -----------------------------------------------------------------------------

  GLuint compile(GLenum stage, const std::string& name, View view, RenderMode mode,
                 Reconstruction recon) {
    const int smooth = recon == Reconstruction::kCubicBSpline ? 1 : 0;
    const int from_image = view == View::kFlatFromSurfaceImage ? 1 : 0;
    const ShaderSource src = load_shader(
        shader_dir, name,
        {"MODE " + std::to_string(int(mode)), "RECONSTRUCTION " + std::to_string(smooth),
         "SURFACE " + std::to_string(from_image)});
    const GLuint s = gl.glCreateShader(stage);
    const char* text = src.text.c_str();
    gl.glShaderSource(s, 1, &text, nullptr);
    gl.glCompileShader(s);
    GLint ok = 0;
    gl.glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (ok) return s;
    std::string log(4096, '\0');
    GLsizei n = 0;
    gl.glGetShaderInfoLog(s, GLsizei(log.size()), &n, log.data());
    gl.glDeleteShader(s);
    std::string files;
    for (size_t k = 0; k < src.files.size(); ++k)
      files += (k ? ", " : "") + std::to_string(k) + " = " + src.files[k];
    throw Error("shader " + name + " does not compile (source strings: " + files +
                "): " + log.substr(0, size_t(n)));
  }

  Program& program(View view, RenderMode mode, Reconstruction recon) {
    const auto key = std::make_tuple(view, mode, recon);
    if (auto it = programs.find(key); it != programs.end()) return it->second;
    const auto [vertex, fragment] = shader_files(view);
    const GLuint vs = compile(GL_VERTEX_SHADER, vertex, view, mode, recon);
    const GLuint fs = compile(GL_FRAGMENT_SHADER, fragment, view, mode, recon);
    Program p;
    p.id = gl.glCreateProgram();
    gl.glAttachShader(p.id, vs);
    gl.glAttachShader(p.id, fs);
    gl.glLinkProgram(p.id);
    gl.glDeleteShader(vs);
    gl.glDeleteShader(fs);
    GLint ok = 0;
    gl.glGetProgramiv(p.id, GL_LINK_STATUS, &ok);
    if (!ok) {
      std::string log(4096, '\0');
      GLsizei n = 0;
      gl.glGetProgramInfoLog(p.id, GLsizei(log.size()), &n, log.data());
      gl.glDeleteProgram(p.id);
      throw Error("shader program does not link: " + log.substr(0, size_t(n)));
    }
    return programs.emplace(key, std::move(p)).first->second;
  }

  GLint location(Program& p, const char* name) {
    auto it = p.locations.find(name);
    if (it == p.locations.end())
      it = p.locations.emplace(name, gl.glGetUniformLocation(p.id, name)).first;
    return it->second;
  }

  void set(Program& p, const char* n, float v) { gl.glUniform1f(location(p, n), v); }
  void set(Program& p, const char* n, int v) { gl.glUniform1i(location(p, n), v); }
  void set(Program& p, const char* n, const Eigen::Vector2f& v) {
    gl.glUniform2f(location(p, n), v.x(), v.y());
  }
  void set(Program& p, const char* n, const Eigen::Vector3f& v) {
    gl.glUniform3f(location(p, n), v.x(), v.y(), v.z());
  }
  void set(Program& p, const char* n, const Eigen::Vector3i& v) {
    gl.glUniform3i(location(p, n), v.x(), v.y(), v.z());
  }
  void set(Program& p, const char* n, const Eigen::Vector4f& v) {
    gl.glUniform4f(location(p, n), v[0], v[1], v[2], v[3]);
  }
  void set(Program& p, const char* n, const std::array<float, 4>& v) {
    gl.glUniform4f(location(p, n), v[0], v[1], v[2], v[3]);
  }
  void set(Program& p, const char* n, const Eigen::Matrix4f& m) {
    gl.glUniformMatrix4fv(location(p, n), 1, GL_FALSE, m.data());  // column-major, as GLSL
  }

  void set_shading(Program& p, const ShadeUniforms& u) {
    set(p, "u_volume", kVolumeUnit);
    set(p, "u_gradient", kGradientUnit);
    set(p, "u_lps_to_tex", u.lps_to_tex);
    set(p, "u_tex_size", u.tex_size);
    set(p, "u_threshold", u.threshold);
    set(p, "u_gradient_step", u.gradient_step);
    set(p, "u_curvature_step", u.curvature_step);
    set(p, "u_bisection_steps", u.bisection_steps);
    set(p, "u_ambient", u.ambient);
    set(p, "u_diffuse", u.diffuse);
    set(p, "u_specular", u.specular);
    set(p, "u_shininess", u.shininess);
    set(p, "u_tissue_rgb", u.tissue_rgb);
    set(p, "u_tagged_rgb", u.tagged_rgb);
    set(p, "u_tagged_hu", u.tagged_hu);
    set(p, "u_biopsy_depth", u.biopsy_depth);
    set(p, "u_biopsy_samples", u.biopsy_samples);
    set(p, "u_biopsy_hu", u.biopsy_hu);
    set(p, "u_curvature_range", u.curvature_range);
  }

  // --- scene upload -------------------------------------------------------------------------

  void upload_volume(const Volume& ct) {
    const auto& d = ct.dims();
    const GLint max3d = get_int(GL_MAX_3D_TEXTURE_SIZE);
    if (d[0] > max3d || d[1] > max3d || d[2] > max3d)
      throw Error("the CT (" + std::to_string(d[0]) + "×" + std::to_string(d[1]) + "×" +
                  std::to_string(d[2]) + ") exceeds the GPU's 3D texture size " +
                  std::to_string(max3d));
    gl.glActiveTexture(GL_TEXTURE0 + kVolumeUnit);
    gl.glBindTexture(GL_TEXTURE_3D, volume_tex);
    gl.glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.glTexImage3D(GL_TEXTURE_3D, 0, GL_R16_SNORM, GLsizei(d[0]), GLsizei(d[1]), GLsizei(d[2]), 0,
                    GL_RED, GL_SHORT, ct.voxels().data());
    gl.glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    for (const GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
      gl.glTexParameteri(GL_TEXTURE_3D, wrap, GL_CLAMP_TO_BORDER);
    const float air = -1024.0f / kHuScale;  // the CPU reference's border too
    const float border[4] = {air, air, air, air};
    gl.glTexParameterfv(GL_TEXTURE_3D, GL_TEXTURE_BORDER_COLOR, border);
    check("the CT upload");
  }

  void upload_gradient(const GradientVolume& g) {
    gl.glActiveTexture(GL_TEXTURE0 + kGradientUnit);
    gl.glBindTexture(GL_TEXTURE_3D, gradient_tex);
    gl.glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.glTexImage3D(GL_TEXTURE_3D, 0, GL_RGBA8_SNORM, g.dims.x(), g.dims.y(), g.dims.z(), 0,
                    GL_RGBA, GL_BYTE, g.texels.data());
    gl.glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    for (const GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
      gl.glTexParameteri(GL_TEXTURE_3D, wrap, GL_CLAMP_TO_BORDER);
    const float none[4] = {0, 0, 0, 0};  // no gradient outside the CT (the CPU reference's too)
    gl.glTexParameterfv(GL_TEXTURE_3D, GL_TEXTURE_BORDER_COLOR, none);
    check("the gradient upload");
  }

  void upload_surface_texture(GLint unit, GLuint texture, GLenum format, int w, int h,
                              GLenum layout, const void* data) {
    gl.glActiveTexture(GL_TEXTURE0 + unit);
    gl.glBindTexture(GL_TEXTURE_2D, texture);
    gl.glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.glTexImage2D(GL_TEXTURE_2D, 0, GLint(format), w, h, 0, layout,
                    layout == GL_RED ? GL_UNSIGNED_BYTE : GL_FLOAT, data);
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    for (const GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T})
      gl.glTexParameteri(GL_TEXTURE_2D, wrap, GL_CLAMP_TO_EDGE);
  }

  void upload_surface_image(const FlatSurfaceImage& im) {
    const GLint max2d = get_int(GL_MAX_TEXTURE_SIZE);
    if (im.nu > max2d || im.nv > max2d)
      throw Error("the flat surface image (" + std::to_string(im.nu) + "×" + std::to_string(im.nv) +
                  ") exceeds the GPU's texture size " + std::to_string(max2d));
    upload_surface_texture(kSurfaceImageUnit, surface_image_tex, GL_RGBA32F, im.nu, im.nv, GL_RGBA,
                           im.p_s.data());
    std::vector<uint8_t> covered(im.covered.size());
    for (size_t k = 0; k < covered.size(); ++k) covered[k] = im.covered[k] > 0 ? 255 : 0;
    upload_surface_texture(kSurfaceCoveredUnit, surface_covered_tex, GL_R8, im.nu, im.nv, GL_RED,
                           covered.data());
    // Node i sits at texel centre (i + ½) / n, at u = i W / (n − 1).
    surface_map = {float((im.nu - 1) / (im.width_mm * im.nu)),
                   float((im.nv - 1) / (im.height_mm * im.nv)), float(0.5 / im.nu),
                   float(0.5 / im.nv)};
    check("the flat surface image upload");
  }

  void upload_camera_path(const Points3f& path) {
    if (path.rows() > get_int(GL_MAX_TEXTURE_BUFFER_SIZE))
      throw Error("the camera path has more samples than the GPU's buffer texture holds");
    std::vector<float> rgba(size_t(path.rows()) * 4, 1.0f);
    for (Eigen::Index i = 0; i < path.rows(); ++i)
      for (int a = 0; a < 3; ++a) rgba[size_t(i) * 4 + a] = path(i, a);
    gl.glBindBuffer(GL_TEXTURE_BUFFER, camera_buffer);
    gl.glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(rgba.size() * sizeof(float)), rgba.data(),
                    GL_STATIC_DRAW);
    gl.glActiveTexture(GL_TEXTURE0 + kCameraUnit);
    gl.glBindTexture(GL_TEXTURE_BUFFER, camera_tex);
    gl.glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, camera_buffer);
    camera_count = int(path.rows());
    check("the camera path upload");
  }

  void upload_mesh(const FlatMesh& mesh) {
    const Eigen::Index nv = mesh.positions.rows();
    std::vector<float> interleaved(size_t(nv) * 6);  // u, v, x, y, z, s
    for (Eigen::Index i = 0; i < nv; ++i) {
      float* o = interleaved.data() + size_t(i) * 6;
      o[0] = mesh.uv(i, 0), o[1] = mesh.uv(i, 1);
      o[2] = mesh.positions(i, 0), o[3] = mesh.positions(i, 1), o[4] = mesh.positions(i, 2);
      o[5] = mesh.camera_s[i];
    }
    gl.glBindVertexArray(flat_vao);
    gl.glBindBuffer(GL_ARRAY_BUFFER, vertex_buffer);
    gl.glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(interleaved.size() * sizeof(float)),
                    interleaved.data(), GL_STATIC_DRAW);
    const GLsizei stride = 6 * sizeof(float);
    const auto offset = [](size_t floats) { return reinterpret_cast<void*>(floats * 4); };
    gl.glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, stride, offset(0));
    gl.glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, offset(2));
    gl.glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, stride, offset(5));
    for (GLuint a = 0; a < 3; ++a) gl.glEnableVertexAttribArray(a);
    gl.glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, index_buffer);  // VAO state
    for (auto& [name, b] : scalar_buffers) gl.glDeleteBuffers(1, &b);
    scalar_buffers.clear();
    for (const auto& [name, values] : mesh.scalars) {
      GLuint b = 0;
      gl.glGenBuffers(1, &b);
      gl.glBindBuffer(GL_ARRAY_BUFFER, b);
      gl.glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(values.size() * sizeof(float)), values.data(),
                      GL_STATIC_DRAW);
      scalar_buffers[name] = b;
    }
    gl.glBindVertexArray(0);
    check("the mesh upload");
  }

  void upload_skip(PreparedScene& scene, float threshold) {
    if (skip_valid && skip_threshold == threshold) return;
    const std::vector<uint8_t>& skip = scene.skip_for(threshold);
    const Eigen::Vector3i n = scene.blocks.dims;
    gl.glActiveTexture(GL_TEXTURE0 + kSkipUnit);
    gl.glBindTexture(GL_TEXTURE_3D, skip_tex);
    gl.glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.glTexImage3D(GL_TEXTURE_3D, 0, GL_R8UI, n[0], n[1], n[2], 0, GL_RED_INTEGER,
                    GL_UNSIGNED_BYTE, skip.data());
    gl.glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);  // integer texture
    gl.glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    check("the skip grid upload");
    skip_valid = true;
    skip_threshold = threshold;
  }

  // --- drawing ------------------------------------------------------------------------------

  void allocate_surface_texture(GLint unit, GLuint texture, GLenum format) {
    gl.glActiveTexture(GL_TEXTURE0 + unit);  // its own unit: never rebind another sampler's
    gl.glBindTexture(GL_TEXTURE_2D, texture);
    gl.glTexImage2D(GL_TEXTURE_2D, 0, GLint(format), fbo_w, fbo_h, 0,
                    format == GL_RGBA32F ? GL_RGBA : GL_RG, GL_FLOAT, nullptr);
    // texelFetch only, but a texture with a mipmapping filter and one level is incomplete.
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  }

  void allocate_targets(int w, int h) {
    fbo_w = std::max(fbo_w, w);
    fbo_h = std::max(fbo_h, h);
    allocate_surface_texture(kSurfaceUnit, surface_tex, GL_RGBA32F);
    allocate_surface_texture(kSurfaceScalarUnit, surface_scalar_tex, GL_RG32F);
    gl.glBindFramebuffer(GL_FRAMEBUFFER, surface_fbo);
    gl.glFramebufferTexture(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, surface_tex, 0);
    gl.glFramebufferTexture(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, surface_scalar_tex, 0);
    if (gl.glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error("the flat surface target " + std::to_string(fbo_w) + "×" + std::to_string(fbo_h) +
                  " is incomplete");
  }

  // Binds the flat view's first-pass target (p, s; scalar, coverage), at least w × h, cleared.
  void bind_surface_target(int w, int h) {
    if (w > fbo_w || h > fbo_h) bind_target(w, h);
    gl.glBindFramebuffer(GL_FRAMEBUFFER, surface_fbo);
    const GLenum draw[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    gl.glDrawBuffers(2, draw);
    gl.glViewport(0, 0, w, h);
    const float zero[4] = {0, 0, 0, 0};
    gl.glClearBufferfv(GL_COLOR, 0, zero);
    gl.glClearBufferfv(GL_COLOR, 1, zero);
  }

  // Binds an FBO of at least w × h: RGBA8 colour, and an R32F depth-in-mm attachment if asked.
  void bind_target(int w, int h) {
    if (w > fbo_w || h > fbo_h) {
      allocate_targets(w, h);
      gl.glBindRenderbuffer(GL_RENDERBUFFER, colour_rb);
      gl.glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, fbo_w, fbo_h);
      gl.glBindRenderbuffer(GL_RENDERBUFFER, depth_rb);
      gl.glRenderbufferStorage(GL_RENDERBUFFER, GL_R32F, fbo_w, fbo_h);
      gl.glBindFramebuffer(GL_FRAMEBUFFER, fbo);
      gl.glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                   colour_rb);
      gl.glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, depth_rb);
      if (gl.glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw Error("the render target " + std::to_string(fbo_w) + "×" + std::to_string(fbo_h) +
                    " is incomplete");
      check("the render target allocation");
    }
    gl.glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    const GLenum draw[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    gl.glDrawBuffers(2, draw);
    gl.glViewport(0, 0, w, h);
  }

  // Reads the chunk's attachment into `dst` (the whole image's row-major buffer of width `row`).
  void read_back(GLenum attachment, GLenum format, GLenum type, const Chunk& c, int row,
                 void* dst) {
    gl.glReadBuffer(attachment);
    gl.glPixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.glPixelStorei(GL_PACK_ROW_LENGTH, row);
    gl.glReadPixels(0, 0, c.w, c.h, format, type, dst);
    gl.glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  }

  void bind_overlay(const FlatRequest& r) {
    gl.glBindVertexArray(flat_vao);
    if (r.mode == RenderMode::kDistortion) {
      gl.glBindBuffer(GL_ARRAY_BUFFER, scalar_buffers.at(r.shading.overlay));
      gl.glVertexAttribPointer(3, 1, GL_FLOAT, GL_FALSE, sizeof(float), nullptr);
      gl.glEnableVertexAttribArray(3);
    } else {
      gl.glDisableVertexAttribArray(3);
      gl.glVertexAttrib1f(3, 0.0f);
    }
  }

  // The chunk's u range (it may reach into the overlap band) is drawn one periodic piece at a
  // time (flat_band.hpp): the faces over the piece's part of the rectangle, with the region
  // moved by −period · W rather than the mesh by +period · W, so that a band pixel and its twin
  // get the same uniforms, hence the same fragments.
  void draw_flat_surface(Program& p, const PreparedScene& scene, const FlatRequest& r,
                         const Chunk& c) {
    const double du = (r.u1 - r.u0) / r.width, dv = (r.v1 - r.v0) / r.height;
    const double u0 = r.u0 + c.x0 * du, u1 = u0 + c.w * du;
    const double v0 = r.v0 + c.y0 * dv, v1 = v0 + c.h * dv;
    const double w = scene.scene->mesh.width_mm;
    const Faces& f = scene.scene->mesh.faces;
    for (const FlatPeriodicPiece& piece : flat_periodic_pieces(u0, u1, w)) {
      scene.grid.faces_in_region(piece.u0, piece.u1, v0, v1, faces);
      if (faces.empty()) continue;
      indices.resize(faces.size() * 3);
      for (size_t k = 0; k < faces.size(); ++k)
        for (int j = 0; j < 3; ++j) indices[k * 3 + j] = uint32_t(f(faces[k], j));
      gl.glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(indices.size() * sizeof(uint32_t)),
                      indices.data(), GL_STREAM_DRAW);
      const double shift = double(piece.period) * w;
      gl.glUniform4f(location(p, "u_region"), float(u0 - shift), float(v0), float(1.0 / (u1 - u0)),
                     float(1.0 / (v1 - v0)));
      gl.glDrawElements(GL_TRIANGLES, GLsizei(indices.size()), GL_UNSIGNED_INT, nullptr);
    }
  }

  RgbaImage render_flat(PreparedScene& scene, const FlatRequest& r) {
    const bool from_image = reads_flat_surface_image(scene.surface_image, r);
    // The first pass is the same for every mode and reconstruction.
    Program& surface =
        program(View::kFlatSurface, RenderMode::kEndoluminal, Reconstruction::kCubicBSpline);
    Program& p = program(from_image ? View::kFlatFromSurfaceImage : View::kFlat, r.mode,
                         r.shading.reconstruction);
    gl.glUseProgram(p.id);
    const ShadeUniforms su = make_shade_uniforms(scene, r.shading, r.mode);
    const FlatUniforms fu = make_flat_uniforms(scene, r);
    set_shading(p, su);
    set(p, "u_camera_path", kCameraUnit);
    set(p, "u_camera_count", camera_count);
    set(p, "u_search_back", fu.search_back);
    set(p, "u_search_step", fu.search_step);
    set(p, "u_back_steps", fu.back_steps);
    set(p, "u_forward_steps", fu.forward_steps);
    set(p, "u_overlay_map", fu.overlay_map);
    set(p, "u_background", su.background);
    if (from_image) {
      set(p, "u_surface_image", kSurfaceImageUnit);
      set(p, "u_surface_image_covered", kSurfaceCoveredUnit);
      set(p, "u_surface_map", surface_map);
      set(p, "u_width", float(scene.scene->mesh.width_mm));
    } else {
      set(p, "u_surface", kSurfaceUnit);
      set(p, "u_surface_scalar", kSurfaceScalarUnit);
    }
    RgbaImage image(r.width, r.height);
    const double du = (r.u1 - r.u0) / r.width, dv = (r.v1 - r.v0) / r.height;
    for (const Chunk& c : chunks(r.width, r.height, chunk_px)) {
      if (from_image) {
        bind_target(c.w, c.h);
        gl.glUniform4f(location(p, "u_pixel_uv"), float(r.u0 + c.x0 * du), float(r.v0 + c.y0 * dv),
                       float(du), float(dv));
        gl.glBindVertexArray(empty_vao);
        gl.glDrawArrays(GL_TRIANGLES, 0, 3);
        read_back(GL_COLOR_ATTACHMENT0, GL_RGBA, GL_UNSIGNED_BYTE, c, r.width,
                  image.at(c.x0, c.y0));
        continue;
      }
      bind_surface_target(c.w, c.h);
      gl.glUseProgram(surface.id);
      bind_overlay(r);
      draw_flat_surface(surface, scene, r, c);
      bind_target(c.w, c.h);
      gl.glUseProgram(p.id);
      gl.glActiveTexture(GL_TEXTURE0 + kSurfaceUnit);
      gl.glBindTexture(GL_TEXTURE_2D, surface_tex);
      gl.glActiveTexture(GL_TEXTURE0 + kSurfaceScalarUnit);
      gl.glBindTexture(GL_TEXTURE_2D, surface_scalar_tex);
      gl.glBindVertexArray(empty_vao);
      gl.glDrawArrays(GL_TRIANGLES, 0, 3);
      read_back(GL_COLOR_ATTACHMENT0, GL_RGBA, GL_UNSIGNED_BYTE, c, r.width, image.at(c.x0, c.y0));
    }
    gl.glBindVertexArray(0);
    check("a flat render");
    return image;
  }

  EndoluminalImage render_endoluminal(PreparedScene& scene, const EndoluminalRequest& r) {
    Program& p = program(View::kEndoluminal, r.mode, r.shading.reconstruction);
    const ShadeUniforms su = make_shade_uniforms(scene, r.shading, r.mode);
    upload_skip(scene, su.threshold);
    const EndoUniforms eu = make_endo_uniforms(r);
    gl.glUseProgram(p.id);
    set_shading(p, su);
    set(p, "u_skip", kSkipUnit);
    set(p, "u_skip_dims", scene.blocks.dims);
    set(p, "u_block", float(scene.blocks.block));
    set(p, "u_lps_to_index", scene.frame.lps_to_index);
    set(p, "u_eye", eu.eye);
    set(p, "u_forward", eu.forward);
    set(p, "u_right", eu.right);
    set(p, "u_up", eu.up);
    set(p, "u_size", eu.size);
    set(p, "u_step", eu.step);
    set(p, "u_max_distance", eu.max_distance);
    set(p, "u_max_iterations", eu.max_iterations);
    set(p, "u_background", su.background);
    gl.glBindVertexArray(empty_vao);
    EndoluminalImage out;
    out.image = RgbaImage(r.width, r.height);
    out.depth_mm.resize(size_t(r.width) * r.height);
    const float no_hit[4] = {-1.0f, -1.0f, -1.0f, -1.0f};
    for (const Chunk& c : chunks(r.width, r.height, chunk_px)) {
      bind_target(c.w, c.h);
      gl.glClearBufferfv(GL_COLOR, 0, su.background.data());
      gl.glClearBufferfv(GL_COLOR, 1, no_hit);
      gl.glUniform2f(location(p, "u_offset"), float(c.x0), float(c.y0));
      gl.glDrawArrays(GL_TRIANGLES, 0, 3);
      read_back(GL_COLOR_ATTACHMENT0, GL_RGBA, GL_UNSIGNED_BYTE, c, r.width,
                out.image.at(c.x0, c.y0));
      read_back(GL_COLOR_ATTACHMENT1, GL_RED, GL_FLOAT, c, r.width,
                out.depth_mm.data() + size_t(c.y0) * r.width + c.x0);
    }
    gl.glBindVertexArray(0);
    check("an endoluminal render");
    for (float& d : out.depth_mm)
      if (d < 0.0f) d = std::numeric_limits<float>::infinity();
    return out;
  }
};

GpuRayCaster::GpuRayCaster(const std::filesystem::path& shader_dir, int max_chunk_px)
    : impl_(std::make_unique<Impl>(shader_dir, max_chunk_px)) {}

GpuRayCaster::~GpuRayCaster() = default;

void GpuRayCaster::upload(PreparedScene& scene) {
  ScopedCurrent current(impl_->context);
  impl_->skip_valid = false;
  impl_->upload_volume(*scene.scene->ct);
  impl_->upload_gradient(scene.gradient());
  impl_->upload_camera_path(scene.scene->camera_path);
  impl_->upload_surface_image(scene.surface_image);
  impl_->upload_mesh(scene.scene->mesh);
}

RgbaImage GpuRayCaster::render_flat(PreparedScene& scene, const FlatRequest& request) {
  ScopedCurrent current(impl_->context);
  return impl_->render_flat(scene, request);
}

EndoluminalImage GpuRayCaster::render_endoluminal(PreparedScene& scene,
                                                  const EndoluminalRequest& request) {
  ScopedCurrent current(impl_->context);
  return impl_->render_endoluminal(scene, request);
}

const std::string& GpuRayCaster::device() const { return impl_->device; }

bool GpuRayCaster::software() const {
  return impl_->device.find("llvmpipe") != std::string::npos ||
         impl_->device.find("softpipe") != std::string::npos;
}

}  // namespace colonflat::render::detail
