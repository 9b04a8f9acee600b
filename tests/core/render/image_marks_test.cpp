// The "here" mark (core/render/image_marks.hpp): a ring at its radius with four ticks, the centre
// left as it was, clipped at the image's edges.
#include "core/render/image_marks.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace colonflat::render {
namespace {

bool marked(const RgbaImage& image, int x, int y) {
  const uint8_t* p = image.at(x, y);
  return p[0] == 255 && p[1] == 220 && p[2] == 0 && p[3] == 255;
}

TEST(ImageMarks, ARingWithTicksAroundThePointAndNothingAtIt) {
  RgbaImage image(400, 400);  // radius max(6, 400 / 40) = 10 pixels
  draw_target_mark(image, {200.0, 120.0});
  EXPECT_FALSE(marked(image, 200, 120));
  EXPECT_FALSE(marked(image, 204, 123));
  for (double angle = 0; angle < 6.28; angle += 0.3) {
    const int x = int(std::floor(200 + 10 * std::cos(angle))),
              y = int(std::floor(120 + 10 * std::sin(angle)));
    EXPECT_TRUE(marked(image, x, y) || marked(image, x - 1, y) || marked(image, x, y - 1))
        << "ring at " << angle;
  }
  EXPECT_TRUE(marked(image, 214, 120));  // a tick to the right, beyond the ring
  EXPECT_TRUE(marked(image, 200, 105));  // and one above
  int count = 0;
  for (int y = 0; y < 400; ++y)
    for (int x = 0; x < 400; ++x) count += marked(image, x, y);
  EXPECT_GT(count, 60);
  EXPECT_LT(count, 200);  // a mark, not a blot
}

TEST(ImageMarks, IsCutAtTheEdgesAndSkippedFarOutside) {
  RgbaImage image(40, 30);
  draw_target_mark(image, {1.0, 1.0});  // the part inside is drawn
  int inside = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) inside += marked(image, x, y);
  EXPECT_GT(inside, 5);
  RgbaImage untouched(40, 30);
  draw_target_mark(untouched, {-500.0, 900.0});
  for (uint8_t b : untouched.pixels) ASSERT_EQ(b, 0);
}

}  // namespace
}  // namespace colonflat::render
