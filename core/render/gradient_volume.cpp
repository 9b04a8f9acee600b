#include "core/render/gradient_volume.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/errors.hpp"

namespace colonflat::render {
namespace {

constexpr float kBorderHu = -1024.0f;  // the CT texture's border: air outside the grid

// Along one axis, at the knots: the cubic B-spline, (1, 4, 1) / 6, and its derivative,
// (−1, 0, 1) / 2.
constexpr float kSmooth[3] = {1.0f / 6, 4.0f / 6, 1.0f / 6};
constexpr float kDeriv[3] = {-0.5f, 0.0f, 0.5f};

template <size_t N>
constexpr float tap_sum(const float (&taps)[N]) {
  float s = 0;
  for (float t : taps) s += t;
  return s;
}

// A slice in progress, padded by kPad on every side with the value outside the grid (the
// border HU, filtered like the slice), so that the filter loops need no bounds checks.
constexpr int kPad = 1;
struct Slab {
  int nx = 0, ny = 0;
  float border = 0;
  std::vector<float> v;  // (nx + 2 kPad) × (ny + 2 kPad)
  Slab(int x, int y, float outside)
      : nx(x), ny(y), border(outside), v(size_t(x + 2 * kPad) * size_t(y + 2 * kPad), outside) {}
  [[nodiscard]] int stride() const { return nx + 2 * kPad; }
  float* row(int j) { return v.data() + size_t(j + kPad) * stride() + kPad; }
  [[nodiscard]] const float* row(int j) const {
    return v.data() + size_t(j + kPad) * stride() + kPad;
  }
};

// `in` filtered along x (axis 0) or y (axis 1) with `taps` centred at N / 2.
template <size_t N>
Slab filter(const Slab& in, int axis, const float (&taps)[N]) {
  Slab out(in.nx, in.ny, in.border * tap_sum(taps));
  constexpr int r = int(N / 2);
  const ptrdiff_t step = axis == 0 ? 1 : in.stride();
  for (int j = 0; j < in.ny; ++j) {
    const float* src = in.row(j);
    float* dst = out.row(j);
    for (int i = 0; i < in.nx; ++i) {
      float s = 0;
      for (int t = 0; t < int(N); ++t) s += taps[t] * src[i + (t - r) * step];
      dst[i] = s;
    }
  }
  return out;
}

// Slices k + t − N / 2 of the CT combined with `taps` along z (slices outside read the border).
template <size_t N>
Slab along_z(const Volume& ct, int k, const float (&taps)[N]) {
  const auto& d = ct.dims();
  Slab out{int(d[0]), int(d[1]), kBorderHu * tap_sum(taps)};
  for (int j = 0; j < out.ny; ++j) std::fill_n(out.row(j), out.nx, 0.0f);
  for (int t = 0; t < int(N); ++t) {
    const int64_t z = k + t - int(N / 2);
    if (taps[t] == 0.0f) continue;
    const bool inside = z >= 0 && z < d[2];
    for (int j = 0; j < out.ny; ++j) {
      float* dst = out.row(j);
      const int16_t* src = inside ? &ct.voxels()[(size_t(z) * d[1] + j) * d[0]] : nullptr;
      for (int i = 0; i < out.nx; ++i) dst[i] += taps[t] * (inside ? float(src[i]) : kBorderHu);
    }
  }
  return out;
}

}  // namespace

GradientVolume make_gradient_volume(const Volume& ct) {
  const auto& d = ct.dims();
  if (d[0] < 1 || d[1] < 1 || d[2] < 1 || ct.voxels().empty())
    throw InvalidInputError("gradient volume: the CT is empty");
  GradientVolume g;
  g.dims = {int(d[0]), int(d[1]), int(d[2])};
  g.texels.assign(size_t(d[0]) * size_t(d[1]) * size_t(d[2]) * 4, 0);
  // ∂/∂index → ∂/∂LPS: lps = origin + D · diag(spacing) · index, so ∇_lps = D · diag(1/s) · ∇_ijk.
  const Eigen::Matrix3f to_lps =
      (ct.geometry().direction * ct.geometry().spacing.cwiseInverse().asDiagonal()).cast<float>();
  const size_t plane = size_t(d[0]) * size_t(d[1]);
#pragma omp parallel for schedule(dynamic, 1)
  for (int64_t k = 0; k < d[2]; ++k) {
    const Slab smooth_z = along_z(ct, int(k), kSmooth), deriv_z = along_z(ct, int(k), kDeriv);
    const Slab gi = filter(filter(smooth_z, 1, kSmooth), 0, kDeriv);
    const Slab gj = filter(filter(smooth_z, 0, kSmooth), 1, kDeriv);
    const Slab gk = filter(filter(deriv_z, 0, kSmooth), 1, kSmooth);
    int8_t* out = g.texels.data() + size_t(k) * plane * 4;
    for (int j = 0; j < gi.ny; ++j)
      for (int i = 0; i < gi.nx; ++i) {
        const Eigen::Vector3f lps =
            to_lps * Eigen::Vector3f(gi.row(j)[i], gj.row(j)[i], gk.row(j)[i]);
        const Eigen::Vector3f e = lps / std::max(lps.norm(), kGradientReferenceHuPerMm);
        int8_t* texel = out + (size_t(j) * gi.nx + i) * 4;
        for (int a = 0; a < 3; ++a)
          texel[a] = int8_t(std::lround(std::clamp(e[a], -1.0f, 1.0f) * 127.0f));
      }
  }
  return g;
}

}  // namespace colonflat::render
