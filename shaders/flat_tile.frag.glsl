// Flattened view, second pass (a full-viewport triangle): per pixel, the ray from the camera c(s)
// through the wall point p that the first pass (flat_surface.frag.glsl) interpolated from the flat
// mesh, searched for the wall only around p (never from the camera, so that a fold in front of p
// cannot hide the wall behind it), then shaded. Mirrored by cpu_raycaster.cpp (flat_pixel).
#include "raycast_common.glsl"

uniform samplerBuffer u_camera_path;  // RGBA32F, one camera position (LPS mm) per mm of s
uniform int u_camera_count;
uniform float u_search_back;  // mm in front of p where the search starts
uniform float u_search_step;  // mm
uniform int u_back_steps;     // steps to back up while the start is inside tissue
uniform int u_forward_steps;  // steps from the start to search_forward beyond p
uniform vec2 u_overlay_map;   // overlay -> (overlay - x) * y in [0, 1]
uniform vec4 u_background;
#if SURFACE == 1
// A coarse request (pixels at least one grid spacing across, no overlay) reads p and s from the
// surface image instead, a grid over the rectangle filtered bilinearly (no first pass:
// core/render/flat_surface_image.hpp).
uniform sampler2D u_surface_image;          // RGBA32F per grid node: p (LPS mm), s (mm)
uniform sampler2D u_surface_image_covered;  // R8: 1 where the mesh covers the node
uniform vec4 u_pixel_uv;     // uv (mm) of this chunk's first pixel corner; mm a pixel in u, v
uniform vec4 u_surface_map;  // uv (mm) -> texture coordinate: uv * xy + zw
uniform float u_width;       // W, mm: the overlap band wraps onto the rectangle
#else
uniform sampler2D u_surface;         // RGBA32F from the first pass: p (LPS mm), s (mm)
uniform sampler2D u_surface_scalar;  // RG32F: overlay scalar, coverage (1: the mesh is here)
#endif

layout(location = 0) out vec4 o_colour;

vec3 camera_at(float s) {
  float x = clamp(s, 0.0, float(u_camera_count - 1));
  int i = min(int(x), max(u_camera_count - 2, 0));
  vec3 a = texelFetch(u_camera_path, i).xyz;
  vec3 b = texelFetch(u_camera_path, min(i + 1, u_camera_count - 1)).xyz;
  return mix(a, b, x - float(i));
}

// Ray parameter (mm from p, negative towards the camera) of the first air -> wall crossing in
// [-back, +forward]; a start inside tissue first backs up to air. 0 (p itself) if none.
float find_wall(vec3 tc0, vec3 tdir) {
  float ta = -u_search_back;
  float fa = hu_tex(tc0 + tdir * ta);
  float tb = ta, fb = fa;
  int j = 0;
  while (fa >= u_threshold && j < u_back_steps) {
    tb = ta;
    fb = fa;
    ++j;
    ta = -u_search_back - float(j) * u_search_step;
    fa = hu_tex(tc0 + tdir * ta);
  }
  if (fa >= u_threshold) return 0.0;
  if (j > 0) return refine_hit(tc0, tdir, ta, fa, tb, fb);
  for (int i = 1; i <= u_forward_steps; ++i) {
    float t = -u_search_back + float(i) * u_search_step;
    float f = hu_tex(tc0 + tdir * t);
    if (f >= u_threshold) return refine_hit(tc0, tdir, ta, fa, t, f);
    ta = t;
    fa = f;
  }
  return 0.0;
}

// The wall point p, camera arc length s and overlay scalar under this pixel; false where the
// mesh does not cover it.
bool surface_at(out vec3 p, out float s, out float scalar) {
#if SURFACE == 1
  vec2 uv = u_pixel_uv.xy + gl_FragCoord.xy * u_pixel_uv.zw;
  if (uv.x < 0.0 || uv.x > u_width) uv.x -= u_width * floor(uv.x / u_width);
  vec2 tc = uv * u_surface_map.xy + u_surface_map.zw;
  if (textureLod(u_surface_image_covered, tc, 0.0).r < 0.5) return false;
  vec4 q = textureLod(u_surface_image, tc, 0.0);
  scalar = 0.0;
#else
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec2 c = texelFetch(u_surface_scalar, pixel, 0).xy;
  if (c.y == 0.0) return false;
  vec4 q = texelFetch(u_surface, pixel, 0);
  scalar = c.x;
#endif
  p = q.xyz;
  s = q.w;
  return true;
}

void main() {
  vec3 p;
  float s, scalar;
  if (!surface_at(p, s, scalar)) {
    o_colour = u_background;
    return;
  }
  vec3 d = p - camera_at(s);
  float len = length(d);
  vec3 dir = len > 1e-4 ? d / len : vec3(0.0, 0.0, 1.0);  // a camera on the wall: any ray
  vec3 tc0 = (u_lps_to_tex * vec4(p, 1.0)).xyz;
  vec3 tdir = mat3(u_lps_to_tex) * dir;
  float t = find_wall(tc0, tdir);
  float overlay = (scalar - u_overlay_map.x) * u_overlay_map.y;
  o_colour = vec4(wall_colour(tc0 + tdir * t, dir, tdir, overlay), 1.0);
}
