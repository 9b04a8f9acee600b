#pragma once
// Internal to the render stage: the CPU reference of the GPU ray cast — the same math as
// shaders/*.glsl, function by function, in float (OpenMP over rows). The tests hold the GPU to
// it, and a Renderer falls back to it when the GPU cannot start.
#include "core/render/render_request.hpp"
#include "core/render/scene_index.hpp"

namespace colonflat::render::detail {

/// The request must have been validated against the scene.
RgbaImage cpu_render_flat(PreparedScene& scene, const FlatRequest& request);
/// The request must have been validated. No target mark (the Renderer adds it).
EndoluminalImage cpu_render_endoluminal(PreparedScene& scene, const EndoluminalRequest& request);

/// Colour in [0, 1] → an 8-bit channel as GL stores it in an RGBA8 target (round to nearest).
inline uint8_t to_unorm8(float c) {
  return uint8_t(c <= 0.0f ? 0.0f : c >= 1.0f ? 255.0f : c * 255.0f + 0.5f);
}

}  // namespace colonflat::render::detail
