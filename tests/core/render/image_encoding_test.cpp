// PNG, JPEG and WebP encoding in memory: decodable, right size, PNG lossless, quality honoured.
#include "core/render/image_encoding.hpp"

#include <gtest/gtest.h>

#include "core/common/errors.hpp"
#include "tests/core/render/render_test_support.hpp"

namespace colonflat::testing {
namespace {

using render::decode_image;
using render::encode_image;
using render::ImageFormat;
using render::RgbaImage;

// A smooth gradient with a disc: compresses like a rendered tile.
RgbaImage test_image(int w, int h) {
  RgbaImage im(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = im.at(x, y);
      const bool disc = std::hypot(x - w / 2.0, y - h / 2.0) < h / 4.0;
      p[0] = uint8_t(255 * x / (w - 1));
      p[1] = uint8_t(255 * y / (h - 1));
      p[2] = disc ? 230 : 40;
      p[3] = uint8_t(disc ? 255 : 128);
    }
  return im;
}

TEST(ImageEncoding, PngRoundTripsExactlyWithAlpha) {
  const RgbaImage im = test_image(67, 45);
  const std::vector<uint8_t> png = encode_image(im, ImageFormat::kPng);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  const RgbaImage back = decode_image(png);
  EXPECT_EQ(back.width, 67);
  EXPECT_EQ(back.height, 45);
  EXPECT_EQ(back.pixels, im.pixels);
}

TEST(ImageEncoding, JpegDecodesCloseAndQualityMatters) {
  const RgbaImage im = test_image(128, 96);
  render::EncodeOptions low, high;
  low.quality = 20;
  high.quality = 95;
  const std::vector<uint8_t> small = encode_image(im, ImageFormat::kJpeg, low);
  const std::vector<uint8_t> large = encode_image(im, ImageFormat::kJpeg, high);
  EXPECT_LT(small.size(), large.size());
  const RgbaImage back = decode_image(large);
  ASSERT_EQ(back.width, 128);
  ASSERT_EQ(back.height, 96);
  EXPECT_EQ(back.at(5, 5)[3], 255);  // JPEG has no alpha: opaque
  EXPECT_GT(psnr(back, im), 30.0);
}

TEST(ImageEncoding, OpaqueImagesEncodeWithoutAlpha) {
  RgbaImage im = test_image(40, 30);
  for (size_t i = 3; i < im.pixels.size(); i += 4) im.pixels[i] = 255;
  const std::vector<uint8_t> rgb = encode_image(im, ImageFormat::kPng);
  EXPECT_EQ(rgb[25], 2) << "PNG colour type 2 (RGB)";
  EXPECT_EQ(decode_image(rgb).pixels, im.pixels);
  EXPECT_EQ(encode_image(test_image(40, 30), ImageFormat::kPng)[25], 6) << "RGBA kept";
}

TEST(ImageEncoding, WebpDecodesWithItsSize) {
  RgbaImage im = test_image(100, 60);
  for (size_t i = 3; i < im.pixels.size(); i += 4) im.pixels[i] = 255;  // WebP is encoded opaque
  render::EncodeOptions low, high;
  low.quality = 10;
  high.quality = 95;
  const std::vector<uint8_t> small = encode_image(im, ImageFormat::kWebp, low);
  const std::vector<uint8_t> webp = encode_image(im, ImageFormat::kWebp, high);
  EXPECT_LT(small.size(), webp.size());
  const RgbaImage back = decode_image(webp);
  EXPECT_EQ(back.width, 100);
  EXPECT_EQ(back.height, 60);
  EXPECT_GT(psnr(back, im), 28.0);
}

TEST(ImageEncoding, EncodesARenderedTile) {
  render::Renderer& r = cylinder_renderer(render::Backend::kCpu);
  render::FlatRequest req;
  req.u1 = 40;
  req.v1 = 40;
  req.width = req.height = 64;
  const RgbaImage tile = r.render_flat(req);
  for (const ImageFormat f : {ImageFormat::kPng, ImageFormat::kJpeg, ImageFormat::kWebp}) {
    const RgbaImage back = decode_image(encode_image(tile, f));
    EXPECT_EQ(back.width, 64);
    EXPECT_EQ(back.height, 64);
  }
}

TEST(ImageEncoding, RejectsBadInput) {
  EXPECT_THROW(encode_image(RgbaImage(), ImageFormat::kPng), InvalidInputError);
  RgbaImage broken(4, 4);
  broken.pixels.resize(10);
  EXPECT_THROW(encode_image(broken, ImageFormat::kPng), InvalidInputError);
  render::EncodeOptions bad;
  bad.quality = 0;
  EXPECT_THROW(encode_image(test_image(8, 8), ImageFormat::kJpeg, bad), InvalidInputError);
  const std::vector<uint8_t> junk = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  EXPECT_THROW(decode_image(junk), InvalidInputError);
  std::vector<uint8_t> png = encode_image(test_image(32, 32), ImageFormat::kPng);
  png.resize(png.size() / 2);  // truncated
  EXPECT_THROW(decode_image(png), InvalidInputError);
}

TEST(ImageEncoding, FormatNamesAndMimeTypes) {
  EXPECT_EQ(render::parse_image_format("PNG"), ImageFormat::kPng);
  EXPECT_EQ(render::parse_image_format("jpeg"), ImageFormat::kJpeg);
  EXPECT_EQ(render::parse_image_format("jpg"), ImageFormat::kJpeg);
  EXPECT_EQ(render::parse_image_format("webp"), ImageFormat::kWebp);
  EXPECT_THROW(render::parse_image_format("gif"), InvalidInputError);
  EXPECT_EQ(render::mime_type(ImageFormat::kWebp), "image/webp");
  EXPECT_EQ(render::mime_type(ImageFormat::kJpeg), "image/jpeg");
}

}  // namespace
}  // namespace colonflat::testing
