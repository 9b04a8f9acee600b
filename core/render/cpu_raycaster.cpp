// The CPU mirror of shaders/raycast_common.glsl, flat_tile.frag.glsl and endoluminal.frag.glsl:
// each member function below has the GLSL function's name and body. Keep them in step.
#include "core/render/cpu_raycaster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/render/flat_band.hpp"
#include "core/render/flat_surface_image.hpp"
#include "core/render/ray_uniforms.hpp"

namespace colonflat::render::detail {
namespace {

using Vec2 = Eigen::Vector2f;
using Vec3 = Eigen::Vector3f;
using Mat3 = Eigen::Matrix3f;

constexpr float kBorderHu = -1024.0f;  // the GPU texture's border colour: air outside the CT

template <typename T>
T mix(const T& a, const T& b, float t) {
  return a * (1.0f - t) + b * t;
}

Vec3 transform_point(const Eigen::Matrix4f& m, const Vec3& p) {
  return m.topLeftCorner<3, 3>() * p + m.topRightCorner<3, 1>();
}

// The gradient texture the smooth reconstruction reads (computed on first use), or none.
const GradientVolume* gradient_for(PreparedScene& scene, const ShadeUniforms& u) {
  return u.reconstruction == 1 ? &scene.gradient() : nullptr;
}

// raycast_common.glsl
class CommonShader {
 public:
  CommonShader(const Volume& ct, const GradientVolume* gradient, const ShadeUniforms& u)
      : u_(u),
        gradient_(gradient ? gradient->texels.data() : nullptr),
        data_(ct.voxels().data()),
        n_{int(ct.dims()[0]), int(ct.dims()[1]), int(ct.dims()[2])},
        axes_(u.lps_to_tex.topLeftCorner<3, 3>()) {}

  // Trilinear as GL filters a texture with a border: texel coordinate tc · size − ½, the eight
  // texels around it (corners(i, j, k, c) fills c[8], x fastest, reading `border` outside the
  // volume), or `border` where tc lies a whole texel outside. Both textures filter this way.
  template <typename T, typename Corners>
  [[nodiscard]] T trilinear(const Vec3& tc, const T& border, Corners&& corners) const {
    const float x = tc.x() * float(n_[0]) - 0.5f, y = tc.y() * float(n_[1]) - 0.5f,
                z = tc.z() * float(n_[2]) - 0.5f;
    if (!(x > -1.0f && y > -1.0f && z > -1.0f && x < float(n_[0]) && y < float(n_[1]) &&
          z < float(n_[2])))
      return border;  // also catches NaN
    const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const float wx = x - fx, wy = y - fy, wz = z - fz;
    T c[8];
    corners(int(fx), int(fy), int(fz), c);
    const T x00 = mix(c[0], c[1], wx), x10 = mix(c[2], c[3], wx);
    const T x01 = mix(c[4], c[5], wx), x11 = mix(c[6], c[7], wx);
    return mix(mix(x00, x10, wy), mix(x01, x11, wy), wz);
  }

  [[nodiscard]] float hu_tex(const Vec3& tc) const {
    return trilinear(tc, kBorderHu, [this](int i, int j, int k, float(&c)[8]) {
      if (i >= 0 && j >= 0 && k >= 0 && i + 1 < n_[0] && j + 1 < n_[1] && k + 1 < n_[2]) {
        const size_t sy = size_t(n_[0]), sz = sy * size_t(n_[1]);
        const int16_t* p = data_ + size_t(k) * sz + size_t(j) * sy + size_t(i);
        c[0] = p[0], c[1] = p[1], c[2] = p[sy], c[3] = p[sy + 1];
        c[4] = p[sz], c[5] = p[sz + 1], c[6] = p[sz + sy], c[7] = p[sz + sy + 1];
        return;
      }
      for (int corner = 0; corner < 8; ++corner)
        c[corner] = texel(i + (corner & 1), j + (corner >> 1 & 1), k + (corner >> 2 & 1));
    });
  }

  [[nodiscard]] Vec3 tex_axis(int a, float h) const { return axes_.col(a) * h; }

  [[nodiscard]] bool smooth() const { return u_.reconstruction == 1; }  // RECONSTRUCTION == 1

  // The precomputed gradient texture, filtered as GL filters RGBA8_SNORM with a zero border.
  [[nodiscard]] Vec3 smooth_gradient(const Vec3& tc) const {
    return trilinear(tc, Vec3(Vec3::Zero()), [this](int i, int j, int k, Vec3(&c)[8]) {
      for (int corner = 0; corner < 8; ++corner)
        c[corner] = gradient_texel(i + (corner & 1), j + (corner >> 1 & 1), k + (corner >> 2 & 1));
    });
  }

  [[nodiscard]] Vec3 gradient(const Vec3& tc, float h) const {
    if (smooth()) return smooth_gradient(tc);
    Vec3 g;
    for (int a = 0; a < 3; ++a) {
      const Vec3 o = tex_axis(a, h);
      g[a] = hu_tex(tc + o) - hu_tex(tc - o);
    }
    return g / (2.0f * h);
  }

  [[nodiscard]] float mean_curvature(const Vec3& tc, float h) const {
    if (smooth()) {
      float div = 0.0f;
      for (int a = 0; a < 3; ++a) {
        const Vec3 o = tex_axis(a, h);
        const Vec3 np = gradient(tc + o, h), nm = gradient(tc - o, h);
        div += np[a] / std::max(np.norm(), 1e-4f) - nm[a] / std::max(nm.norm(), 1e-4f);
      }
      return -div / (4.0f * h);
    }
    const float f0 = hu_tex(tc);
    Vec3 fp, fm;
    for (int a = 0; a < 3; ++a) {
      fp[a] = hu_tex(tc + tex_axis(a, h));
      fm[a] = hu_tex(tc - tex_axis(a, h));
    }
    const Vec3 g = (fp - fm) / (2.0f * h);
    Mat3 H;
    for (int a = 0; a < 3; ++a) H(a, a) = (fp[a] - 2.0f * f0 + fm[a]) / (h * h);
    for (int a = 0; a < 3; ++a) {
      for (int b = a + 1; b < 3; ++b) {
        const Vec3 oa = tex_axis(a, h), ob = tex_axis(b, h);
        const float m = hu_tex(tc + oa + ob) - hu_tex(tc + oa - ob) - hu_tex(tc - oa + ob) +
                        hu_tex(tc - oa - ob);
        H(a, b) = m / (4.0f * h * h);
        H(b, a) = H(a, b);
      }
    }
    const float g2 = g.dot(g);
    if (g2 < 1e-6f) return 0.0f;
    const float trace = H.trace();
    return -(g2 * trace - g.dot(H * g)) / (2.0f * g2 * std::sqrt(g2));
  }

  [[nodiscard]] Vec3 wall_normal(const Vec3& tc, const Vec3& dir) const {
    const Vec3 g = gradient(tc, u_.gradient_step);
    const float len = g.norm();
    const Vec3 n = len > 1e-3f ? Vec3(-g / len) : Vec3(-dir);
    return n.dot(dir) > 0.0f ? Vec3(-n) : n;
  }

  [[nodiscard]] float refine_hit(const Vec3& tc0, const Vec3& tdir, float ta, float fa, float tb,
                                 float fb) const {
    for (int i = 0; i < u_.bisection_steps; ++i) {
      const float tm = 0.5f * (ta + tb);
      const float fm = hu_tex(tc0 + tdir * tm);
      if (fm < u_.threshold) {
        ta = tm;
        fa = fm;
      } else {
        tb = tm;
        fb = fm;
      }
    }
    const float w = (u_.threshold - fa) / std::max(fb - fa, 1e-6f);
    return mix(ta, tb, std::clamp(w, 0.0f, 1.0f));
  }

  static Vec3 diverging(float t) {
    const Vec3 cold(0.23f, 0.30f, 0.75f), mid(0.86f, 0.86f, 0.86f), warm(0.71f, 0.02f, 0.15f);
    return t < 0.0f ? mix(mid, cold, -t) : mix(mid, warm, t);
  }

  static Vec3 biopsy_ramp(float t) {
    const Vec3 lo(0.10f, 0.25f, 0.90f), md(0.15f, 0.80f, 0.25f), hi(0.95f, 0.15f, 0.10f);
    return t < 0.5f ? mix(lo, md, 2.0f * t) : mix(md, hi, 2.0f * t - 1.0f);
  }

  [[nodiscard]] Vec3 tissue_colour(const Vec3& tc, const Vec3& tdir) const {
    const float below = hu_tex(tc + tdir);
    return mix(u_.tissue_rgb, u_.tagged_rgb,
               std::clamp((below - u_.tagged_hu) / 200.0f, 0.0f, 1.0f));
  }

  [[nodiscard]] Vec3 biopsy_colour(const Vec3& tc, const Vec3& tdir) const {
    const float step = u_.biopsy_depth / float(u_.biopsy_samples);
    float sum = 0.0f;
    for (int i = 0; i < u_.biopsy_samples; ++i)
      sum += hu_tex(tc + tdir * ((float(i) + 0.5f) * step));
    const float mean = sum / float(u_.biopsy_samples);
    return biopsy_ramp(
        std::clamp((mean - u_.biopsy_hu.x()) / (u_.biopsy_hu.y() - u_.biopsy_hu.x()), 0.0f, 1.0f));
  }

  [[nodiscard]] Vec3 shade(const Vec3& base, const Vec3& n, const Vec3& l) const {
    const float nl = std::max(n.dot(l), 0.0f);
    return base * (u_.ambient + u_.diffuse * nl) +
           Vec3::Constant(u_.specular * std::pow(nl, u_.shininess));
  }

  [[nodiscard]] Vec3 wall_colour(const Vec3& tc, const Vec3& dir, const Vec3& tdir,
                                 float overlay) const {
    const Vec3 n = wall_normal(tc, dir);
    Vec3 base = Vec3::Zero();
    switch (u_.mode) {
      case RenderMode::kEndoluminal:
        base = tissue_colour(tc, tdir);
        break;
      case RenderMode::kTranslucent:
        base = biopsy_colour(tc, tdir);
        break;
      case RenderMode::kCurvature:
        base = diverging(
            std::clamp(mean_curvature(tc, u_.curvature_step) / u_.curvature_range, -1.0f, 1.0f));
        break;
      case RenderMode::kDistortion:
        base = diverging(2.0f * std::clamp(overlay, 0.0f, 1.0f) - 1.0f);
        break;
    }
    return shade(base, n, -dir).cwiseMax(0.0f).cwiseMin(1.0f);
  }

 protected:
  const ShadeUniforms& u_;

 private:
  [[nodiscard]] Vec3 gradient_texel(int i, int j, int k) const {
    if (i < 0 || j < 0 || k < 0 || i >= n_[0] || j >= n_[1] || k >= n_[2]) return Vec3::Zero();
    const int8_t* t =
        gradient_ + ((size_t(k) * size_t(n_[1]) + size_t(j)) * size_t(n_[0]) + size_t(i)) * 4;
    return Vec3(std::max(t[0] / 127.0f, -1.0f), std::max(t[1] / 127.0f, -1.0f),
                std::max(t[2] / 127.0f, -1.0f));
  }

  [[nodiscard]] float texel(int i, int j, int k) const {
    if (i < 0 || j < 0 || k < 0 || i >= n_[0] || j >= n_[1] || k >= n_[2]) return kBorderHu;
    return data_[(size_t(k) * size_t(n_[1]) + size_t(j)) * size_t(n_[0]) + size_t(i)];
  }

  const int8_t* gradient_;  // GradientVolume texels; null when trilinear
  const int16_t* data_;
  int n_[3];
  Mat3 axes_;  // texture-space offset of +1 mm along each LPS axis
};

// flat_tile.frag.glsl
class FlatShader : public CommonShader {
 public:
  FlatShader(PreparedScene& scene, const ShadeUniforms& su, const FlatUniforms& fu)
      : CommonShader(*scene.scene->ct, gradient_for(scene, su), su),
        f_(fu),
        path_(scene.scene->camera_path) {}

  [[nodiscard]] Vec3 camera_at(float s) const {
    const int count = int(path_.rows());
    const float x = std::clamp(s, 0.0f, float(count - 1));
    const int i = std::min(int(x), std::max(count - 2, 0));
    const Vec3 a = path_.row(i).transpose();
    const Vec3 b = path_.row(std::min(i + 1, count - 1)).transpose();
    return mix(a, b, x - float(i));
  }

  [[nodiscard]] float find_wall(const Vec3& tc0, const Vec3& tdir) const {
    float ta = -f_.search_back;
    float fa = hu_tex(tc0 + tdir * ta);
    float tb = ta, fb = fa;
    int j = 0;
    while (fa >= u_.threshold && j < f_.back_steps) {
      tb = ta;
      fb = fa;
      ++j;
      ta = -f_.search_back - float(j) * f_.search_step;
      fa = hu_tex(tc0 + tdir * ta);
    }
    if (fa >= u_.threshold) return 0.0f;
    if (j > 0) return refine_hit(tc0, tdir, ta, fa, tb, fb);
    for (int i = 1; i <= f_.forward_steps; ++i) {
      const float t = -f_.search_back + float(i) * f_.search_step;
      const float f = hu_tex(tc0 + tdir * t);
      if (f >= u_.threshold) return refine_hit(tc0, tdir, ta, fa, t, f);
      ta = t;
      fa = f;
    }
    return 0.0f;
  }

  // main(): p, s and the overlay scalar interpolated at the pixel centre.
  [[nodiscard]] Vec3 pixel(const Vec3& p, float s, float scalar) const {
    const Vec3 d = p - camera_at(s);
    const float len = d.norm();
    const Vec3 dir = len > 1e-4f ? Vec3(d / len) : Vec3(0.0f, 0.0f, 1.0f);
    const Vec3 tc0 = transform_point(u_.lps_to_tex, p);
    const Vec3 tdir = u_.lps_to_tex.topLeftCorner<3, 3>() * dir;
    const float t = find_wall(tc0, tdir);
    const float overlay = (scalar - f_.overlay_map.x()) * f_.overlay_map.y();
    return wall_colour(tc0 + tdir * t, dir, tdir, overlay);
  }

 private:
  const FlatUniforms& f_;
  const Points3f& path_;
};

// endoluminal.frag.glsl
class EndoShader : public CommonShader {
 public:
  EndoShader(PreparedScene& scene, const std::vector<uint8_t>& skip, const ShadeUniforms& su,
             const EndoUniforms& eu)
      : CommonShader(*scene.scene->ct, gradient_for(scene, su), su),
        e_(eu),
        skip_(skip),
        skip_dims_(scene.blocks.dims),
        block_(float(scene.blocks.block)),
        dims_(scene.frame.dims),
        lps_to_index_(scene.frame.lps_to_index) {}

  [[nodiscard]] float hu_index(const Vec3& x) const {
    return hu_tex(((x.array() + 0.5f) / dims_.array()).matrix());
  }

  static Vec2 ray_box(const Vec3& x0, const Vec3& inv_d, const Vec3& lo, const Vec3& hi) {
    const Vec3 t1 = (lo - x0).cwiseProduct(inv_d), t2 = (hi - x0).cwiseProduct(inv_d);
    const Vec3 tn = t1.cwiseMin(t2), tf = t1.cwiseMax(t2);
    return {tn.maxCoeff(), tf.minCoeff()};
  }

  [[nodiscard]] float march(const Vec3& x0, const Vec3& dx) const {
    Vec3 safe = dx;
    for (int a = 0; a < 3; ++a)
      if (std::abs(safe[a]) < 1e-20f) safe[a] = 1e-20f;
    const Vec3 inv_d = safe.cwiseInverse();
    const Vec2 span = ray_box(x0, inv_d, Vec3::Constant(-0.5f), dims_ - Vec3::Constant(0.5f));
    float t = std::max(span.x(), 0.0f);
    const float t_end = std::min(span.y(), e_.max_distance);
    float ta = t, fa = 0.0f;
    bool have_air = false;
    for (int i = 0; i < e_.max_iterations && t <= t_end; ++i) {
      Vec3 x = x0 + dx * t;
      Eigen::Vector3i b;
      for (int a = 0; a < 3; ++a)
        b[a] = std::clamp(int(std::floor(x[a] / block_)), 0, skip_dims_[a] - 1);
      const int d = skip_[(size_t(b[2]) * skip_dims_[1] + b[1]) * skip_dims_[0] + b[0]];
      if (d > 0) {
        const Vec3 lo = (b.array() - (d - 1)).cast<float>() * block_;
        const Vec3 hi = (b.array() + d).cast<float>() * block_;
        t = std::max(t, ray_box(x0, inv_d, lo, hi).y());
        if (t > t_end) break;
        x = x0 + dx * t;
      }
      const float f = hu_index(x);
      if (f < u_.threshold) {
        ta = t;
        fa = f;
        have_air = true;
      } else if (have_air) {
        return refine_hit(((x0.array() + 0.5f) / dims_.array()).matrix(),
                          (dx.array() / dims_.array()).matrix(), ta, fa, t, f);
      }
      t += e_.step;
    }
    return -1.0f;
  }

  // main() at pixel centre (px, py) of the whole image; returns the depth, -1 for no hit.
  float pixel(float px, float py, Vec3& colour) const {
    const float sx = 2.0f * px / e_.size.x() - 1.0f;
    const float sy = 1.0f - 2.0f * py / e_.size.y();
    const Vec3 dir = (e_.forward + sx * e_.right + sy * e_.up).normalized();
    const Vec3 x0 = transform_point(lps_to_index_, e_.eye);
    const Vec3 dx = lps_to_index_.topLeftCorner<3, 3>() * dir;
    const float t = march(x0, dx);
    if (t < 0.0f) return -1.0f;
    const Vec3 tc = ((x0 + dx * t).array() + 0.5f) / dims_.array();
    colour = wall_colour(tc, dir, (dx.array() / dims_.array()).matrix(), 0.0f);
    return t;
  }

 private:
  const EndoUniforms& e_;
  const std::vector<uint8_t>& skip_;
  Eigen::Vector3i skip_dims_;
  float block_;
  Vec3 dims_;
  Eigen::Matrix4f lps_to_index_;
};

void store(uint8_t* rgba, const Vec3& c) {
  for (int i = 0; i < 3; ++i) rgba[i] = to_unorm8(c[i]);
  rgba[3] = 255;
}

void store(uint8_t* rgba, const std::array<float, 4>& c) {
  for (int i = 0; i < 4; ++i) rgba[i] = to_unorm8(c[i]);
}

// The rasteriser's part: the face under pixel centre (u, v) and the interpolated p, s, scalar.
struct Fragment {
  Vec3 p;
  float s = 0, scalar = 0;
};

bool interpolate(const PreparedScene& ps, const Eigen::VectorXf* scalar, double u, double v,
                 Fragment& out) {
  const FlatMesh& m = ps.scene->mesh;
  uint32_t f = 0;
  Eigen::Vector3d w;
  if (!ps.grid.locate(m, u, v, f, w)) return false;
  const int ia = m.faces(f, 0), ib = m.faces(f, 1), ic = m.faces(f, 2);
  const Eigen::Vector3d p = w[0] * m.positions.row(ia).cast<double>() +
                            w[1] * m.positions.row(ib).cast<double>() +
                            w[2] * m.positions.row(ic).cast<double>();
  out.p = p.cast<float>().transpose();
  out.s = float(w[0] * m.camera_s[ia] + w[1] * m.camera_s[ib] + w[2] * m.camera_s[ic]);
  out.scalar =
      scalar ? float(w[0] * (*scalar)[ia] + w[1] * (*scalar)[ib] + w[2] * (*scalar)[ic]) : 0.0f;
  return true;
}

// The fragment at (u, v) as the GPU's passes find it: from the surface image for a coarse
// request, else from the mesh (flat_surface_image.hpp).
bool fragment_at(const PreparedScene& ps, const Eigen::VectorXf* scalar, bool from_image, double u,
                 double v, Fragment& out) {
  if (!from_image) return interpolate(ps, scalar, u, v, out);
  out.scalar = 0.0f;
  return sample_flat_surface(ps.surface_image, u, v, out.p, out.s);
}

}  // namespace

RgbaImage cpu_render_flat(PreparedScene& scene, const FlatRequest& request) {
  const ShadeUniforms su = make_shade_uniforms(scene, request.shading, request.mode);
  const FlatUniforms fu = make_flat_uniforms(scene, request);
  const Eigen::VectorXf* scalar = nullptr;
  if (request.mode == RenderMode::kDistortion)
    scalar = &scene.scene->mesh.scalars.at(request.shading.overlay);
  const FlatShader shader(scene, su, fu);
  const bool from_image = reads_flat_surface_image(scene.surface_image, request);
  RgbaImage image(request.width, request.height);
#pragma omp parallel for schedule(dynamic, 1)
  for (int y = 0; y < request.height; ++y) {
    for (int x = 0; x < request.width; ++x) {
      const Eigen::Vector2d uv = flat_pixel_uv(request, x, y);
      // The wall is periodic in u: a pixel of the overlap band shows its twin in the rectangle.
      const double u = flat_wrap_u(uv.x(), scene.scene->mesh.width_mm);
      Fragment frag;
      if (fragment_at(scene, scalar, from_image, u, uv.y(), frag))
        store(image.at(x, y), shader.pixel(frag.p, frag.s, frag.scalar));
      else
        store(image.at(x, y), su.background);
    }
  }
  return image;
}

EndoluminalImage cpu_render_endoluminal(PreparedScene& scene, const EndoluminalRequest& request) {
  const ShadeUniforms su = make_shade_uniforms(scene, request.shading, request.mode);
  const EndoUniforms eu = make_endo_uniforms(request);
  const EndoShader shader(scene, scene.skip_for(su.threshold), su, eu);
  EndoluminalImage out;
  out.image = RgbaImage(request.width, request.height);
  out.depth_mm.resize(size_t(request.width) * request.height);
#pragma omp parallel for schedule(dynamic, 1)
  for (int y = 0; y < request.height; ++y) {
    for (int x = 0; x < request.width; ++x) {
      Vec3 colour;
      const float t = shader.pixel(float(x) + 0.5f, float(y) + 0.5f, colour);
      const size_t i = size_t(y) * request.width + x;
      if (t < 0.0f) {
        store(out.image.at(x, y), su.background);
        out.depth_mm[i] = std::numeric_limits<float>::infinity();
      } else {
        store(out.image.at(x, y), colour);
        out.depth_mm[i] = t;
      }
    }
  }
  return out;
}

}  // namespace colonflat::render::detail
