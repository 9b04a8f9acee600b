#include "core/render/image_quality.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/common/errors.hpp"

namespace colonflat::render {
namespace {

std::vector<double> gaussian_kernel(double sigma) {
  const int radius = int(std::ceil(3 * sigma));
  std::vector<double> k(size_t(2 * radius + 1));
  for (int i = -radius; i <= radius; ++i)
    k[size_t(i + radius)] = std::exp(-0.5 * i * i / (sigma * sigma));
  double sum = 0;
  for (double w : k) sum += w;
  for (double& w : k) w /= sum;
  return k;
}

// Separable convolution with zero outside the image.
std::vector<double> blur(const std::vector<double>& in, int w, int h,
                         const std::vector<double>& k) {
  const int r = int(k.size() / 2);
  std::vector<double> tmp(in.size(), 0.0), out(in.size(), 0.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int i = std::max(-r, -x); i <= std::min(r, w - 1 - x); ++i)
        s += k[size_t(i + r)] * in[size_t(y) * w + x + i];
      tmp[size_t(y) * w + x] = s;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int i = std::max(-r, -y); i <= std::min(r, h - 1 - y); ++i)
        s += k[size_t(i + r)] * tmp[size_t(y + i) * w + x];
      out[size_t(y) * w + x] = s;
    }
  return out;
}

}  // namespace

TerraceEnergy terrace_energy(const RgbaImage& image, const std::vector<uint8_t>& mask,
                             double sigma_px) {
  const size_t n = size_t(image.width) * size_t(image.height);
  if (mask.size() != n)
    throw InvalidInputError("terrace_energy: the mask has " + std::to_string(mask.size()) +
                            " pixels, the image " + std::to_string(n));
  if (!(sigma_px > 0 && sigma_px <= 256))
    throw InvalidInputError("terrace_energy: sigma must lie in (0, 256] pixels");
  std::vector<double> luma(n), weight(n);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = image.pixels.data() + 4 * i;
    weight[i] = mask[i] ? 1.0 : 0.0;
    luma[i] = weight[i] * (0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]);
  }
  const std::vector<double> k = gaussian_kernel(sigma_px);
  const std::vector<double> low = blur(luma, image.width, image.height, k);
  const std::vector<double> cover = blur(weight, image.width, image.height, k);
  std::vector<double> residual;
  double sum = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!mask[i] || cover[i] < 0.99) continue;
    residual.push_back(luma[i] - low[i] / cover[i]);
    sum += luma[i];
  }
  if (residual.empty())
    throw InvalidInputError("terrace_energy: no pixel lies far enough inside the mask");
  TerraceEnergy e;
  e.pixels = int64_t(residual.size());
  e.mean_luma = sum / double(residual.size());
  double mean = 0, sq = 0;
  for (double r : residual) mean += r;
  mean /= double(residual.size());
  for (double& r : residual) {
    sq += (r - mean) * (r - mean);
    r = std::abs(r);
  }
  const size_t at = std::min(residual.size() - 1, size_t(0.99 * double(residual.size())));
  std::nth_element(residual.begin(), residual.begin() + std::ptrdiff_t(at), residual.end());
  const double scale = e.mean_luma > 0 ? 100.0 / e.mean_luma : 0.0;
  e.residual_percent = std::sqrt(sq / double(e.pixels)) * scale;
  e.p99_percent = residual[at] * scale;
  return e;
}

std::vector<uint8_t> smooth_depth_mask(const std::vector<float>& depth_mm, int width, int height,
                                       double max_relative_jump, int margin_px) {
  if (width < 1 || height < 1 || depth_mm.size() != size_t(width) * size_t(height))
    throw InvalidInputError("smooth_depth_mask: the depth has " + std::to_string(depth_mm.size()) +
                            " values for " + std::to_string(width) + "×" + std::to_string(height));
  auto at = [&](int x, int y) { return depth_mm[size_t(y) * width + x]; };
  std::vector<uint8_t> edge(depth_mm.size(), 0);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float d = at(x, y);
      bool jump = !std::isfinite(d);
      for (auto [dx, dy] : {std::pair{1, 0}, {0, 1}}) {
        if (x + dx >= width || y + dy >= height) continue;
        const float e = at(x + dx, y + dy);
        if (!std::isfinite(e) || std::abs(e - d) > max_relative_jump * std::min(d, e)) jump = true;
      }
      edge[size_t(y) * width + x] = jump;
    }
  std::vector<uint8_t> mask(depth_mm.size(), 1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      if (!edge[size_t(y) * width + x]) continue;
      for (int j = std::max(0, y - margin_px - 1); j <= std::min(height - 1, y + margin_px + 1);
           ++j)
        for (int i = std::max(0, x - margin_px - 1); i <= std::min(width - 1, x + margin_px + 1);
             ++i)
          mask[size_t(j) * width + i] = 0;
    }
  return mask;
}

}  // namespace colonflat::render
