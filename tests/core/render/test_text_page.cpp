// Report pages: the built-in bitmap font draws text black on white, wraps long lines, draws
// lower case as capitals and unknown characters as '?'.
#include <gtest/gtest.h>

#include "core/common/errors.hpp"
#include "core/render/text_page.hpp"

namespace colonflat::render {
namespace {

size_t ink(const RgbaImage& image) {
  size_t dark = 0;
  for (size_t p = 0; p < image.pixels.size(); p += 4) dark += image.pixels[p] < 128;
  return dark;
}

TEST(TextPage, DrawsTextBlackOnWhiteAtTheRequestedWidth) {
  const RgbaImage page = render_text_page({"colonflat findings: 1", "1. sessile polyp, 300 mm"});
  EXPECT_EQ(page.width, 1024);
  EXPECT_GE(page.height, 256);
  EXPECT_GT(ink(page), 500u);
  EXPECT_EQ(page.at(0, 0)[0], 255);  // the margin stays white
  EXPECT_EQ(page.at(0, 0)[3], 255);
  EXPECT_EQ(ink(render_text_page({})), 0u);
}

TEST(TextPage, WrapsLongLinesAndGrows) {
  const std::string word = "polyp ";
  std::string long_line;
  for (int i = 0; i < 200; ++i) long_line += word;
  const RgbaImage page = render_text_page({"title", long_line});
  EXPECT_GT(page.height, 600);
  EXPECT_EQ(page.width, 1024);
}

TEST(TextPage, LowerCaseIsDrawnAsCapitalsAndUnknownCharactersAsQuestionMarks) {
  EXPECT_EQ(render_text_page({"abc xyz"}).pixels, render_text_page({"ABC XYZ"}).pixels);
  EXPECT_EQ(render_text_page({"\xc3\xa9t\x01"}).pixels, render_text_page({"?T?"}).pixels);
}

TEST(TextPage, APageTooNarrowForOneCharacterIsAnError) {
  TextPageOptions o;
  o.width = 40;
  EXPECT_THROW(render_text_page({"x"}, o), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::render
