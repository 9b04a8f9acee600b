// Shared by flat_tile.frag.glsl and endoluminal.frag.glsl: CT sampling (trilinear), the wall's
// normal and curvature (from the precomputed smooth gradient), the first-hit refinement, the
// transfer functions and the Phong headlight.
// core/render/cpu_raycaster.cpp mirrors every function here under the same name (the CPU
// reference and fallback, which must agree with this to PSNR >= 35 dB): change both together.
//
// MODE is defined by the loader: 0 endoluminal, 1 translucent, 2 curvature, 3 distortion.

uniform sampler3D u_volume;   // R16_SNORM = HU / 32767, trilinear, border = air (-1024 HU)
uniform mat4 u_lps_to_tex;    // LPS mm -> normalised texture coordinates
uniform vec3 u_tex_size;      // the volume's texels along each texture axis (both textures)
uniform float u_threshold;    // HU of the air -> wall crossing
uniform float u_gradient_step;   // mm
uniform float u_curvature_step;  // mm
uniform int u_bisection_steps;
uniform float u_ambient;
uniform float u_diffuse;
uniform float u_specular;
uniform float u_shininess;
uniform vec3 u_tissue_rgb;
uniform vec3 u_tagged_rgb;
uniform float u_tagged_hu;
uniform float u_biopsy_depth;   // mm
uniform int u_biopsy_samples;
uniform vec2 u_biopsy_hu;       // low, high
uniform float u_curvature_range;  // 1/mm

const float kHuScale = 32767.0;

float hu_tex(vec3 tc) { return texture(u_volume, tc).r * kHuScale; }

// Texture-space offset of a step of h mm along LPS axis a (a column of the linear part).
vec3 tex_axis(int a, float h) { return mat3(u_lps_to_tex)[a] * h; }

// --- the smooth reconstruction ----------------------------------------------------------------
// RECONSTRUCTION is defined by the loader: 1 (the default) takes the wall's normal and curvature
// from u_gradient, the exact gradient of a cubic B-spline through the CT precomputed at every
// voxel (core/render/gradient_volume.hpp says why); 0 from central differences of
// the trilinear CT, which print the voxel grid as rings on oblique walls (kept to measure
// against). One program each, so that neither pays for the other.
uniform sampler3D u_gradient;  // RGBA8_SNORM: the encoded LPS gradient direction, border = 0

// HU gradient in LPS: its direction (unit at the wall, shorter where the CT is flat) when
// smooth; HU/mm by central differences of step h mm along the LPS axes when trilinear.
vec3 gradient(vec3 tc, float h) {
#if RECONSTRUCTION == 1
  return texture(u_gradient, tc).xyz;
#else
  vec3 g;
  for (int a = 0; a < 3; ++a) {
    vec3 o = tex_axis(a, h);
    g[a] = hu_tex(tc + o) - hu_tex(tc - o);
  }
  return g / (2.0 * h);
#endif
}

// Mean curvature (1/mm) of the iso-surface through tc: -div(g / |g|) / 2. Positive where the
// wall bulges into the lumen (HU grows into the wall), e.g. +1/r on a polyp of radius r,
// -1/(2R) inside a tube of radius R. Smooth: central differences of step h mm of the
// precomputed directions; trilinear: from the gradient g and Hessian H of the CT,
// -(|g|^2 tr H - g^T H g) / (2 |g|^3).
float mean_curvature(vec3 tc, float h) {
#if RECONSTRUCTION == 1
  float div = 0.0;
  for (int a = 0; a < 3; ++a) {
    vec3 o = tex_axis(a, h);
    vec3 np = gradient(tc + o, h), nm = gradient(tc - o, h);
    div += np[a] / max(length(np), 1e-4) - nm[a] / max(length(nm), 1e-4);
  }
  return -div / (4.0 * h);
#else
  float f0 = hu_tex(tc);
  vec3 fp, fm;
  for (int a = 0; a < 3; ++a) {
    fp[a] = hu_tex(tc + tex_axis(a, h));
    fm[a] = hu_tex(tc - tex_axis(a, h));
  }
  vec3 g = (fp - fm) / (2.0 * h);
  mat3 H;
  for (int a = 0; a < 3; ++a) H[a][a] = (fp[a] - 2.0 * f0 + fm[a]) / (h * h);
  for (int a = 0; a < 3; ++a) {
    for (int b = a + 1; b < 3; ++b) {
      vec3 oa = tex_axis(a, h), ob = tex_axis(b, h);
      float m = hu_tex(tc + oa + ob) - hu_tex(tc + oa - ob) - hu_tex(tc - oa + ob) +
                hu_tex(tc - oa - ob);
      H[a][b] = m / (4.0 * h * h);
      H[b][a] = H[a][b];
    }
  }
  float g2 = dot(g, g);
  if (g2 < 1e-6) return 0.0;
  float trace = H[0][0] + H[1][1] + H[2][2];
  return -(g2 * trace - dot(g, H * g)) / (2.0 * g2 * sqrt(g2));
#endif
}

// Unit normal facing the camera (against the ray direction dir): minus the HU gradient.
vec3 wall_normal(vec3 tc, vec3 dir) {
  vec3 g = gradient(tc, u_gradient_step);
  float len = length(g);
  vec3 n = len > 1e-3 ? -g / len : -dir;
  return dot(n, dir) > 0.0 ? -n : n;
}

// Refines a bracketed crossing, hu(ta) < threshold <= hu(tb) along tc0 + t * tdir, by
// bisection and a final linear interpolation of HU. (The hit stays on the trilinear surface, at
// most a few hundredths of a voxel from the B-spline's: refining it there changed no measured
// shading, and would cost each pixel 16 fetches.)
float refine_hit(vec3 tc0, vec3 tdir, float ta, float fa, float tb, float fb) {
  for (int i = 0; i < u_bisection_steps; ++i) {
    float tm = 0.5 * (ta + tb);
    float fm = hu_tex(tc0 + tdir * tm);
    if (fm < u_threshold) {
      ta = tm;
      fa = fm;
    } else {
      tb = tm;
      fb = fm;
    }
  }
  float w = (u_threshold - fa) / max(fb - fa, 1e-6);
  return mix(ta, tb, clamp(w, 0.0, 1.0));
}

vec3 diverging(float t) {  // t in [-1, 1]: blue, grey, red
  const vec3 cold = vec3(0.23, 0.30, 0.75), mid = vec3(0.86, 0.86, 0.86);
  const vec3 warm = vec3(0.71, 0.02, 0.15);
  return t < 0.0 ? mix(mid, cold, -t) : mix(mid, warm, t);
}

vec3 biopsy_ramp(float t) {  // t in [0, 1]: blue, green, red
  const vec3 lo = vec3(0.10, 0.25, 0.90), md = vec3(0.15, 0.80, 0.25);
  const vec3 hi = vec3(0.95, 0.15, 0.10);
  return t < 0.5 ? mix(lo, md, 2.0 * t) : mix(md, hi, 2.0 * t - 1.0);
}

// Opaque transfer function: tissue, or tagged material 1 mm beneath the wall.
vec3 tissue_colour(vec3 tc, vec3 tdir) {
  float below = hu_tex(tc + tdir);
  return mix(u_tissue_rgb, u_tagged_rgb, clamp((below - u_tagged_hu) / 200.0, 0.0, 1.0));
}

// Electronic biopsy: the mean HU over u_biopsy_depth mm beneath the wall.
vec3 biopsy_colour(vec3 tc, vec3 tdir) {
  float step = u_biopsy_depth / float(u_biopsy_samples);
  float sum = 0.0;
  for (int i = 0; i < u_biopsy_samples; ++i) sum += hu_tex(tc + tdir * ((float(i) + 0.5) * step));
  float mean = sum / float(u_biopsy_samples);
  return biopsy_ramp(clamp((mean - u_biopsy_hu.x) / (u_biopsy_hu.y - u_biopsy_hu.x), 0.0, 1.0));
}

// Phong with the light at the camera: the half vector is the light direction l.
vec3 shade(vec3 base, vec3 n, vec3 l) {
  float nl = max(dot(n, l), 0.0);
  return base * (u_ambient + u_diffuse * nl) + vec3(u_specular * pow(nl, u_shininess));
}

// The colour of the wall hit at tc, seen along dir (LPS, unit; tdir the texture-space step of
// 1 mm along it). overlay: the distortion scalar already mapped to [0, 1].
vec3 wall_colour(vec3 tc, vec3 dir, vec3 tdir, float overlay) {
  vec3 n = wall_normal(tc, dir);
  vec3 base;
#if MODE == 0
  base = tissue_colour(tc, tdir);
#elif MODE == 1
  base = biopsy_colour(tc, tdir);
#elif MODE == 2
  base = diverging(clamp(mean_curvature(tc, u_curvature_step) / u_curvature_range, -1.0, 1.0));
#else
  base = diverging(2.0 * clamp(overlay, 0.0, 1.0) - 1.0);
#endif
  return clamp(shade(base, n, -dir), 0.0, 1.0);
}
