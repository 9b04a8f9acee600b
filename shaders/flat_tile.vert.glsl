// Flattened view: draws the mesh in (u, v) space. The requested region [u0, u1] x [v0, v1] fills
// the viewport, v0 at GL row 0, which glReadPixels returns first: the image's top row. A region
// reaching into the overlap band (u < 0 or u > W) is drawn once per periodic copy of the mesh,
// the region moved by a whole period for each (gpu_raycaster.cpp, draw_flat_chunk).
layout(location = 0) in vec2 a_uv;      // mm
layout(location = 1) in vec3 a_p;       // LPS mm, the wall point
layout(location = 2) in float a_s;      // mm, camera arc length
layout(location = 3) in float a_scalar; // distortion overlay (constant 0 when none)

uniform vec4 u_region;  // u0, v0, 1 / (u1 - u0), 1 / (v1 - v0)

out vec3 v_p;
out float v_s;
out float v_scalar;

void main() {
  v_p = a_p;
  v_s = a_s;
  v_scalar = a_scalar;
  gl_Position = vec4((a_uv - u_region.xy) * u_region.zw * 2.0 - 1.0, 0.0, 1.0);
}
