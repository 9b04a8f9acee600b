// Flattened view, first pass: the flat mesh's interpolated wall point p, camera arc length s and
// overlay scalar per pixel, nothing else. The ray cast runs in a second, full-viewport pass
// (flat_tile.frag.glsl) that reads them: at coarse zooms a triangle covers a pixel or less, and a
// rasteriser shades whole pixel blocks per triangle (llvmpipe 4 × 4, GPUs 2 × 2 quads), so an
// expensive per-triangle shader would run several times per pixel.
in vec3 v_p;
in float v_s;
in float v_scalar;
layout(location = 0) out vec4 o_p_s;       // p (LPS mm), s (mm)
layout(location = 1) out vec2 o_scalar;    // overlay scalar, 1 = the mesh covers this pixel

void main() {
  o_p_s = vec4(v_p, v_s);
  o_scalar = vec2(v_scalar, 1.0);
}
