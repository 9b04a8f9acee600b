#include "core/render/image_marks.hpp"

#include <algorithm>
#include <cmath>

namespace colonflat::render {

void draw_target_mark(RgbaImage& image, const Eigen::Vector2d& c) {
  const double radius = std::max(6.0, std::min(image.width, image.height) / 40.0);
  const double reach = radius * 1.6 + 2.0;
  const int x0 = std::max(0, int(std::floor(c.x() - reach))),
            x1 = std::min(image.width - 1, int(std::ceil(c.x() + reach)));
  const int y0 = std::max(0, int(std::floor(c.y() - reach))),
            y1 = std::min(image.height - 1, int(std::ceil(c.y() + reach)));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const double dx = x + 0.5 - c.x(), dy = y + 0.5 - c.y();
      const double ax = std::abs(dx), ay = std::abs(dy);
      const bool ring = std::abs(std::hypot(dx, dy) - radius) <= 0.9;
      const auto tick = [&](double along, double across) {
        return across <= 0.75 && along >= radius + 2.0 && along <= reach;
      };
      if (!ring && !tick(ax, ay) && !tick(ay, ax)) continue;
      uint8_t* p = image.at(x, y);
      p[0] = 255, p[1] = 220, p[2] = 0, p[3] = 255;
    }
  }
}

}  // namespace colonflat::render
