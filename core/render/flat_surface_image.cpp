#include "core/render/flat_surface_image.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

#include "core/render/scene_index.hpp"

namespace colonflat::render::detail {
namespace {

int nodes_along(double length_mm) {
  const int n = int(std::ceil(length_mm / kFlatSurfaceSpacingMm)) + 1;
  return std::clamp(n, 2, kFlatSurfaceMaxNodes);
}

// Gives every uncovered node the p and s of its nearest covered node (breadth first, 4-connected).
void extend_to_uncovered(FlatSurfaceImage& im) {
  std::deque<int> frontier;
  std::vector<char> known(im.covered.size());
  for (size_t k = 0; k < known.size(); ++k)
    if (im.covered[k] > 0) {
      known[k] = 1;
      frontier.push_back(int(k));
    }
  while (!frontier.empty()) {
    const int k = frontier.front();
    frontier.pop_front();
    const int i = k % im.nu, j = k / im.nu;
    const int next[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
    for (const auto& [a, b] : next) {
      if (a < 0 || b < 0 || a >= im.nu || b >= im.nv) continue;
      const int n = b * im.nu + a;
      if (known[n]) continue;
      known[n] = 1;
      im.p_s[size_t(n)] = im.p_s[size_t(k)];
      frontier.push_back(n);
    }
  }
}

}  // namespace

FlatSurfaceImage make_flat_surface_image(const FlatMesh& mesh, const UvGrid& grid) {
  FlatSurfaceImage im;
  im.width_mm = mesh.width_mm;
  im.height_mm = mesh.height_mm;
  im.nu = nodes_along(mesh.width_mm);
  im.nv = nodes_along(mesh.height_mm);
  im.p_s.assign(size_t(im.nu) * im.nv, {0, 0, 0, 0});
  im.covered.assign(size_t(im.nu) * im.nv, 0.0f);
#pragma omp parallel for schedule(static)
  for (int j = 0; j < im.nv; ++j) {
    // Nodes on the rectangle's edge, nudged inside by a micrometre: rounding leaves them just
    // outside the boundary faces.
    const double v = std::clamp(im.height_mm * j / (im.nv - 1), 1e-3, im.height_mm - 1e-3);
    for (int i = 0; i < im.nu; ++i) {
      const double u = std::clamp(im.width_mm * i / (im.nu - 1), 1e-3, im.width_mm - 1e-3);
      uint32_t f = 0;
      Eigen::Vector3d w;
      if (!grid.locate(mesh, u, v, f, w)) continue;
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      double s = 0;
      for (int c = 0; c < 3; ++c) {
        p += w[c] * mesh.positions.row(mesh.faces(f, c)).cast<double>().transpose();
        s += w[c] * mesh.camera_s[mesh.faces(f, c)];
      }
      const size_t k = size_t(j) * im.nu + i;
      im.p_s[k] = {float(p.x()), float(p.y()), float(p.z()), float(s)};
      im.covered[k] = 1.0f;
    }
  }
  extend_to_uncovered(im);
  return im;
}

bool reads_flat_surface_image(const FlatSurfaceImage& image, const FlatRequest& r) {
  if (r.mode == RenderMode::kDistortion || image.nu < 2) return false;
  const double pixel_mm = std::min((r.u1 - r.u0) / r.width, (r.v1 - r.v0) / r.height);
  return pixel_mm >= image.spacing_mm();
}

bool sample_flat_surface(const FlatSurfaceImage& im, double u, double v, Eigen::Vector3f& p,
                         float& s) {
  // GL_LINEAR with CLAMP_TO_EDGE at texture coordinate (x + ½) / n: the nodes x = u (n−1) / W.
  const auto axis = [](double t, double length, int n, int& i, float& f) {
    const float x = std::clamp(float(t / length * (n - 1)), 0.0f, float(n - 1));
    i = std::min(int(x), n - 2);
    f = x - float(i);
  };
  int i = 0, j = 0;
  float fu = 0, fv = 0;
  axis(u, im.width_mm, im.nu, i, fu);
  axis(v, im.height_mm, im.nv, j, fv);
  const size_t k00 = size_t(j) * im.nu + i, k10 = k00 + 1, k01 = k00 + im.nu, k11 = k01 + 1;
  const float w00 = (1 - fu) * (1 - fv), w10 = fu * (1 - fv), w01 = (1 - fu) * fv, w11 = fu * fv;
  const float covered =
      w00 * im.covered[k00] + w10 * im.covered[k10] + w01 * im.covered[k01] + w11 * im.covered[k11];
  if (covered < 0.5f) return false;
  Eigen::Vector4f q = Eigen::Vector4f::Zero();
  for (const auto& [k, w] : {std::pair{k00, w00}, {k10, w10}, {k01, w01}, {k11, w11}})
    q += w * Eigen::Map<const Eigen::Vector4f>(im.p_s[k].data());
  p = q.head<3>();
  s = q[3];
  return true;
}

}  // namespace colonflat::render::detail
