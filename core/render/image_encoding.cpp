#include "core/render/image_encoding.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cstring>

#include "core/common/errors.hpp"

namespace colonflat::render {
namespace {

// OpenImageIO picks the codec by the file name's extension; the bytes go through an IOProxy.
const char* proxy_name(ImageFormat format) {
  switch (format) {
    case ImageFormat::kPng:
      return "image.png";
    case ImageFormat::kJpeg:
      return "image.jpg";
    case ImageFormat::kWebp:
      return "image.webp";
  }
  return "image";
}

std::string format_name(ImageFormat format) {
  return format == ImageFormat::kPng ? "PNG" : format == ImageFormat::kJpeg ? "JPEG" : "WebP";
}

void check_image(const RgbaImage& image) {
  if (image.width < 1 || image.height < 1 ||
      image.pixels.size() != size_t(image.width) * size_t(image.height) * 4)
    throw InvalidInputError("encode_image: the image is empty or its buffer does not hold " +
                            std::to_string(image.width) + "×" + std::to_string(image.height) +
                            " RGBA pixels");
}

bool opaque(const RgbaImage& image) {
  for (size_t i = 3; i < image.pixels.size(); i += 4)
    if (image.pixels[i] != 255) return false;
  return true;
}

OIIO::ImageSpec output_spec(const RgbaImage& image, ImageFormat format,
                            const EncodeOptions& options) {
  const bool alpha = options.keep_alpha && format == ImageFormat::kPng && !opaque(image);
  OIIO::ImageSpec spec(image.width, image.height, alpha ? 4 : 3, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:UnassociatedAlpha", 1);  // our pixels are not premultiplied
  switch (format) {
    case ImageFormat::kPng:
      spec.attribute("png:compressionLevel", options.png_compression);
      spec.attribute("Compression", "zip:" + std::to_string(options.png_compression));
      break;
    case ImageFormat::kJpeg:
      spec.attribute("Compression", "jpeg:" + std::to_string(options.quality));
      break;
    case ImageFormat::kWebp:
      spec.attribute("Compression", "webp:" + std::to_string(options.quality));
      break;
  }
  return spec;
}

// Which codec wrote these bytes, from the file signature.
bool detect_format(std::span<const uint8_t> b, ImageFormat& format) {
  static const uint8_t png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (b.size() >= 8 && std::memcmp(b.data(), png, 8) == 0) return format = ImageFormat::kPng, true;
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF)
    return format = ImageFormat::kJpeg, true;
  if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 &&
      std::memcmp(b.data() + 8, "WEBP", 4) == 0)
    return format = ImageFormat::kWebp, true;
  return false;
}

}  // namespace

ImageFormat parse_image_format(std::string_view name) {
  std::string n(name);
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::tolower(c); });
  if (n == "png") return ImageFormat::kPng;
  if (n == "jpg" || n == "jpeg") return ImageFormat::kJpeg;
  if (n == "webp") return ImageFormat::kWebp;
  throw InvalidInputError("unknown image format \"" + std::string(name) + "\" (png, jpg or webp)");
}

std::string mime_type(ImageFormat format) {
  switch (format) {
    case ImageFormat::kPng:
      return "image/png";
    case ImageFormat::kJpeg:
      return "image/jpeg";
    case ImageFormat::kWebp:
      return "image/webp";
  }
  return "application/octet-stream";
}

std::vector<uint8_t> encode_image(const RgbaImage& image, ImageFormat format,
                                  const EncodeOptions& options) {
  check_image(image);
  if (options.quality < 1 || options.quality > 100)
    throw InvalidInputError("encode_image: quality " + std::to_string(options.quality) +
                            " is outside 1..100");
  if (options.png_compression < 0 || options.png_compression > 9)
    throw InvalidInputError("encode_image: PNG compression " +
                            std::to_string(options.png_compression) + " is outside 0..9");
  const OIIO::ImageSpec spec = output_spec(image, format, options);
  std::vector<uint8_t> bytes;
  OIIO::Filesystem::IOVecOutput proxy(bytes);
  auto out = OIIO::ImageOutput::create(proxy_name(format));
  if (!out) throw Error("no " + format_name(format) + " encoder: " + OIIO::geterror());
  out->set_ioproxy(&proxy);
  // Channels beyond spec.nchannels (alpha) are skipped by the 4-byte pixel stride.
  const bool ok = out->open(proxy_name(format), spec) &&
                  out->write_image(OIIO::TypeDesc::UINT8, image.pixels.data(), 4);
  const bool closed = out->close();
  if (!ok || !closed) throw Error(format_name(format) + " encoding failed: " + out->geterror());
  return bytes;
}

RgbaImage decode_image(std::span<const uint8_t> bytes) {
  ImageFormat format;
  if (!detect_format(bytes, format))
    throw InvalidInputError("decode_image: not a PNG, JPEG or WebP file");
  OIIO::Filesystem::IOMemReader proxy(const_cast<uint8_t*>(bytes.data()), bytes.size());
  auto in = OIIO::ImageInput::create(proxy_name(format), false, nullptr, &proxy);
  if (!in) throw Error("no " + format_name(format) + " decoder: " + OIIO::geterror());
  in->set_ioproxy(&proxy);
  OIIO::ImageSpec spec, config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // keep the file's alpha, do not premultiply
  if (!in->open(proxy_name(format), spec, config))
    throw InvalidInputError("decode_image: corrupt " + format_name(format) + ": " + in->geterror());
  if (spec.width < 1 || spec.height < 1 || spec.nchannels < 1 || spec.nchannels > 4 ||
      int64_t(spec.width) * spec.height > (int64_t(1) << 28))
    throw InvalidInputError("decode_image: unsupported " + format_name(format) + " size or " +
                            "channel count");
  RgbaImage image(spec.width, spec.height);
  std::fill(image.pixels.begin(), image.pixels.end(), uint8_t(255));  // alpha where none
  const int channels = std::min(spec.nchannels, 4);
  const bool ok = in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, image.pixels.data(), 4);
  const std::string why = ok ? std::string() : in->geterror();  // before close() resets it
  in->close();
  if (!ok) throw InvalidInputError("decode_image: corrupt " + format_name(format) + ": " + why);
  // Grey images: replicate the one channel (two: grey and alpha).
  if (channels <= 2)
    for (size_t p = 0; p < image.pixels.size(); p += 4) {
      if (channels == 2) image.pixels[p + 3] = image.pixels[p + 1];
      image.pixels[p + 1] = image.pixels[p + 2] = image.pixels[p];
    }
  return image;
}

}  // namespace colonflat::render
