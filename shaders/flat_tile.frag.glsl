// Flattened view: per pixel, the ray from the camera c(s) through the interpolated wall point p,
// searched for the wall only around p (never from the camera, so that a fold in front of p
// cannot hide the wall behind it), then shaded. Mirrored by cpu_raycaster.cpp (flat_pixel).
#include "raycast_common.glsl"

uniform samplerBuffer u_camera_path;  // RGBA32F, one camera position (LPS mm) per mm of s
uniform int u_camera_count;
uniform float u_search_back;  // mm in front of p where the search starts
uniform float u_search_step;  // mm
uniform int u_back_steps;     // steps to back up while the start is inside tissue
uniform int u_forward_steps;  // steps from the start to search_forward beyond p
uniform vec2 u_overlay_map;   // overlay -> (overlay - x) * y in [0, 1]

in vec3 v_p;
in float v_s;
in float v_scalar;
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

void main() {
  vec3 d = v_p - camera_at(v_s);
  float len = length(d);
  vec3 dir = len > 1e-4 ? d / len : vec3(0.0, 0.0, 1.0);  // a camera on the wall: any ray
  vec3 tc0 = (u_lps_to_tex * vec4(v_p, 1.0)).xyz;
  vec3 tdir = mat3(u_lps_to_tex) * dir;
  float t = find_wall(tc0, tdir);
  float overlay = (v_scalar - u_overlay_map.x) * u_overlay_map.y;
  o_colour = vec4(wall_colour(tc0 + tdir * t, dir, tdir, overlay), 1.0);
}
