// Endoluminal view: per pixel, a perspective ray from the eye marched through the lumen in voxel
// index space. Blocks of the CT whose (apron-widened) maximum is below the threshold are skipped
// whole, as far as their Chebyshev distance to tissue allows; near the wall the ray steps finely
// and refines the first air -> wall crossing by bisection. Mirrored by cpu_raycaster.cpp
// (endoluminal_pixel).
#include "raycast_common.glsl"

uniform usampler3D u_skip;  // R8UI per block: Chebyshev distance (blocks) to tissue, 0 = tissue
uniform ivec3 u_skip_dims;
uniform float u_block;       // voxels per block side
uniform mat4 u_lps_to_index;
uniform vec3 u_eye;          // LPS mm
uniform vec3 u_forward;      // unit
uniform vec3 u_right;        // scaled by tan(fov / 2) * aspect
uniform vec3 u_up;           // scaled by tan(fov / 2)
uniform vec2 u_size;         // whole image, pixels
uniform vec2 u_offset;       // this chunk's first pixel in the image
uniform float u_step;        // mm
uniform float u_max_distance;  // mm
uniform int u_max_iterations;
uniform vec4 u_background;

layout(location = 0) out vec4 o_colour;
layout(location = 1) out float o_depth;  // mm, -1 for no hit

float hu_index(vec3 x) { return hu_tex((x + 0.5) / u_tex_size); }

// [near, far] ray parameters inside the box [lo, hi]; near > far when the ray misses it.
vec2 ray_box(vec3 x0, vec3 inv_d, vec3 lo, vec3 hi) {
  vec3 t1 = (lo - x0) * inv_d, t2 = (hi - x0) * inv_d;
  vec3 tn = min(t1, t2), tf = max(t1, t2);
  return vec2(max(max(tn.x, tn.y), tn.z), min(min(tf.x, tf.y), tf.z));
}

// Ray parameter (mm from the eye) of the first air -> wall crossing, or -1.
float march(vec3 x0, vec3 dx) {
  vec3 safe = mix(dx, vec3(1e-20), lessThan(abs(dx), vec3(1e-20)));
  vec3 inv_d = 1.0 / safe;
  vec2 span = ray_box(x0, inv_d, vec3(-0.5), u_tex_size - 0.5);
  float t = max(span.x, 0.0);
  float t_end = min(span.y, u_max_distance);
  float ta = t, fa = 0.0;
  bool have_air = false;
  // One loop, one sample per iteration: nested loops (fine steps to a block's end) diverge
  // across llvmpipe's SIMD lanes and measured 1.8× slower.
  for (int i = 0; i < u_max_iterations && t <= t_end; ++i) {
    vec3 x = x0 + dx * t;
    ivec3 b = clamp(ivec3(floor(x / u_block)), ivec3(0), u_skip_dims - 1);
    int d = int(texelFetch(u_skip, b, 0).r);
    if (d > 0) {  // jump to where the ray leaves the empty cube around this block
      vec3 lo = vec3(b - (d - 1)) * u_block, hi = vec3(b + d) * u_block;
      t = max(t, ray_box(x0, inv_d, lo, hi).y);
      if (t > t_end) break;
      x = x0 + dx * t;
    }
    float f = hu_index(x);
    if (f < u_threshold) {
      ta = t;
      fa = f;
      have_air = true;
    } else if (have_air) {
      return refine_hit((x0 + 0.5) / u_tex_size, dx / u_tex_size, ta, fa, t, f);
    }
    t += u_step;
  }
  return -1.0;
}

void main() {
  vec2 pix = gl_FragCoord.xy + u_offset;  // GL row r is image row r (row 0 read back first)
  float sx = 2.0 * pix.x / u_size.x - 1.0;
  float sy = 1.0 - 2.0 * pix.y / u_size.y;
  vec3 dir = normalize(u_forward + sx * u_right + sy * u_up);
  vec3 x0 = (u_lps_to_index * vec4(u_eye, 1.0)).xyz;
  vec3 dx = mat3(u_lps_to_index) * dir;
  float t = march(x0, dx);
  if (t < 0.0) {
    o_colour = u_background;
    o_depth = -1.0;
    return;
  }
  vec3 tc = (x0 + dx * t + 0.5) / u_tex_size;
  o_colour = vec4(wall_colour(tc, dir, dx / u_tex_size, 0.0), 1.0);
  o_depth = t;
}
