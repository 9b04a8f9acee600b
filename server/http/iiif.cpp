#include "server/http/iiif.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <optional>
#include <utility>

namespace colonflat::server {
namespace {

using nlohmann::json;
using Real = long double;  // 64-bit mantissa: every int64 and every product of two extents fits

constexpr int64_t kMaxFullExtent = int64_t(1) << 40;
constexpr int64_t kTileSize = 256;
constexpr std::string_view kContext = "http://iiif.io/api/image/3/context.json";

struct Size2 {
  int64_t w = 0, h = 0;
};

[[noreturn]] void bad_request(std::string detail) { throw IiifError(400, std::move(detail)); }

// Request text is echoed into problem+json details: nlohmann::json::dump() throws on invalid
// UTF-8, and a detail should not carry control characters or a megabyte of input, so only
// printable ASCII is kept, escaped otherwise, and long input is cut.
std::string printable(std::string_view s) {
  constexpr size_t kMaxEcho = 64;
  constexpr char kHex[] = "0123456789ABCDEF";
  std::string out = "'";
  for (const char c : s.substr(0, kMaxEcho)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7F) {
      out += c;
    } else {
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    }
  }
  return out + (s.size() > kMaxEcho ? "...'" : "'");
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string percent_decode(std::string_view s, std::string_view segment) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '%') {
      out += s[i];
      continue;
    }
    const int hi = i + 1 < s.size() ? hex_digit(s[i + 1]) : -1;
    const int lo = i + 2 < s.size() ? hex_digit(s[i + 2]) : -1;
    if (hi < 0 || lo < 0)
      bad_request(std::string(segment) + " " + printable(s) + ": malformed percent-escape");
    out += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
  return out;
}

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// §4: pixel values "MUST be non-negative integers": digits only, so "+1", "-0", " 1", "0x1"
// and "1e3" are all rejected before from_chars (which would accept none of them anyway, but
// whose grammar is not the spec's).
std::optional<int64_t> parse_integer(std::string_view s) {
  if (s.empty() || !std::all_of(s.begin(), s.end(), is_digit)) return std::nullopt;
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;  // beyond int64
  return v;
}

// §4.7: "MUST consist only of decimal digits and '.'"; that grammar alone excludes signs,
// exponents, NaN and inf, so from_chars only has to convert.
std::optional<double> parse_decimal(std::string_view s) {
  const auto dots = std::count(s.begin(), s.end(), '.');
  const auto digits = std::count_if(s.begin(), s.end(), is_digit);
  if (dots > 1 || digits == 0 || dots + digits != std::ssize(s)) return std::nullopt;
  double v = 0;
  const auto [end, ec] =
      std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::fixed);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// Exactly n fields separated by sep (empty fields included, for the caller to reject).
template <size_t N>
std::optional<std::array<std::string_view, N>> split_fields(std::string_view s, char sep) {
  std::array<std::string_view, N> fields;
  for (size_t i = 0; i < N; ++i) {
    const size_t at = i + 1 < N ? s.find(sep) : s.size();
    if (at == std::string_view::npos) return std::nullopt;
    fields[i] = s.substr(0, at);
    s.remove_prefix(std::min(at + 1, s.size()));
    if (i + 1 == N && fields[i].find(sep) != std::string_view::npos) return std::nullopt;
  }
  return fields;
}

// ---- region (§4.1) ----

IiifRegion pixel_region(std::string_view s, int64_t width, int64_t height) {
  const auto fields = split_fields<4>(s, ',');
  if (!fields)
    bad_request("region " + printable(s) + ": expected full, square, x,y,w,h or pct:x,y,w,h");
  std::array<int64_t, 4> v{};
  for (size_t i = 0; i < 4; ++i) {
    const auto n = parse_integer((*fields)[i]);
    if (!n)
      bad_request("region " + printable(s) + ": " + printable((*fields)[i]) +
                  " is not a non-negative integer (digits only, at most 2^63-1)");
    v[i] = *n;
  }
  const auto [x, y, w, h] = v;
  if (w == 0 || h == 0) bad_request("region " + printable(s) + " has zero width or height");
  if (x >= width || y >= height)
    bad_request("region " + printable(s) + " lies outside the " + std::to_string(width) + "x" +
                std::to_string(height) + " image");
  // Subtracting from the extent, never adding to x, cannot overflow.
  return {x, y, std::min(w, width - x), std::min(h, height - y)};
}

// One axis of a pct region: both edges rounded, so that adjacent pct regions share edges.
std::pair<int64_t, int64_t> pct_span(double start, double extent, int64_t full) {
  const Real lo = Real(start) * Real(full) / 100;
  const Real hi = std::min((Real(start) + Real(extent)) * Real(full) / 100, Real(full));
  const int64_t a = std::min<int64_t>(std::llround(lo), full - 1);
  const int64_t b = std::clamp<int64_t>(std::llround(hi), a + 1, full);
  return {a, b - a};
}

IiifRegion pct_region(std::string_view s, int64_t width, int64_t height) {
  const auto fields = split_fields<4>(s.substr(4), ',');
  if (!fields) bad_request("region " + printable(s) + ": expected pct:x,y,w,h");
  std::array<double, 4> v{};
  for (size_t i = 0; i < 4; ++i) {
    const auto n = parse_decimal((*fields)[i]);
    if (!n)
      bad_request("region " + printable(s) + ": " + printable((*fields)[i]) +
                  " is not a non-negative decimal (digits and one '.')");
    v[i] = *n;
  }
  if (v[2] == 0 || v[3] == 0) bad_request("region " + printable(s) + " has zero width or height");
  if (v[0] >= 100 || v[1] >= 100) bad_request("region " + printable(s) + " lies outside the image");
  const auto [x, w] = pct_span(v[0], v[2], width);
  const auto [y, h] = pct_span(v[1], v[3], height);
  return {x, y, w, h};
}

IiifRegion parse_region(std::string_view s, int64_t width, int64_t height) {
  if (s == "full") return {0, 0, width, height};
  if (s == "square") {
    const int64_t side = std::min(width, height);
    return {(width - side) / 2, (height - side) / 2, side, side};
  }
  if (s.starts_with("pct:")) return pct_region(s, width, height);
  return pixel_region(s, width, height);
}

// ---- size (§4.2) ----

// The largest aspect-preserving size within box_w × box_h and area, and within the region
// itself unless upscaling. Never fails: dimensions are at least 1 (a 1-pixel sliver beats an
// error for max, whose answer always exists). box_w and box_h are at most INT_MAX.
Size2 fit_within(const IiifRegion& r, int64_t box_w, int64_t box_h, int64_t area, bool upscale) {
  const bool fits = r.w <= box_w && r.h <= box_h && r.w * r.h <= area;
  if (fits && !upscale) return {r.w, r.h};  // exact: no floating point for the common case
  const Real fit = std::min({Real(box_w) / Real(r.w), Real(box_h) / Real(r.h),
                             std::sqrt(Real(area) / (Real(r.w) * Real(r.h)))});
  const Real scale = upscale ? fit : std::min(fit, Real(1));
  const auto dims = [&](auto rounding) {
    return Size2{std::clamp<int64_t>(int64_t(rounding(Real(r.w) * scale)), 1, box_w),
                 std::clamp<int64_t>(int64_t(rounding(Real(r.h) * scale)), 1, box_h)};
  };
  Size2 s = dims([](Real v) { return std::round(v); });
  if (s.w * s.h > area) s = dims([](Real v) { return std::floor(v); });
  // Only the clamp to 1 pixel can still exceed the area: give the excess to the other side.
  if (s.w * s.h > area) {
    if (s.w >= s.h)
      s.w = std::max<int64_t>(1, area / s.h);
    else
      s.h = std::max<int64_t>(1, area / s.w);
  }
  return s;
}

void require_upscaling_allowed(Size2 s, const IiifRegion& r, const IiifLimits& limits,
                               std::string_view text) {
  if (!limits.allow_upscaling && (s.w > r.w || s.h > r.h))
    throw IiifError(501, "size " + printable(text) + " needs upscaling, which is not offered");
}

std::string upscale_hint(const IiifLimits& limits) {
  return limits.allow_upscaling ? "; prefix it with ^ to upscale" : "";
}

// An explicit size (w, ,h, w,h, pct:n): its errors are the request's, nothing is adjusted.
Size2 checked_size(Real w, Real h, bool upscale, const IiifRegion& r, const IiifLimits& limits,
                   std::string_view text) {
  w = std::round(w);
  h = std::round(h);
  if (!upscale && (w > Real(r.w) || h > Real(r.h)))
    bad_request("size " + printable(text) + " is larger than the " + std::to_string(r.w) + "x" +
                std::to_string(r.h) + " region" + upscale_hint(limits));
  if (w < 1 || h < 1) bad_request("size " + printable(text) + " is under one pixel");
  if (w > Real(limits.max_width) || h > Real(limits.max_height))
    bad_request("size " + printable(text) + " exceeds maxWidth " +
                std::to_string(limits.max_width) + " or maxHeight " +
                std::to_string(limits.max_height));
  const Size2 s{int64_t(w), int64_t(h)};  // now ≤ INT_MAX each: the product fits int64
  if (s.w * s.h > limits.max_area)
    bad_request("size " + printable(text) + " exceeds maxArea " + std::to_string(limits.max_area));
  require_upscaling_allowed(s, r, limits, text);
  return s;
}

Size2 fitted_size(int64_t box_w, int64_t box_h, bool upscale, const IiifRegion& r,
                  const IiifLimits& limits, std::string_view text) {
  const Size2 s = fit_within(r, std::min<int64_t>(box_w, limits.max_width),
                             std::min<int64_t>(box_h, limits.max_height), limits.max_area, upscale);
  require_upscaling_allowed(s, r, limits, text);
  return s;
}

int64_t size_integer(std::string_view field, std::string_view text) {
  const auto n = parse_integer(field);
  if (!n)
    bad_request("size " + printable(text) + ": " + printable(field) +
                " is not a non-negative integer");
  return *n;
}

Size2 confined_size(std::string_view body, bool upscale, const IiifRegion& r,
                    const IiifLimits& limits, std::string_view text) {
  const auto fields = split_fields<2>(body, ',');
  if (!fields) bad_request("size " + printable(text) + ": expected !w,h");
  const int64_t w = size_integer((*fields)[0], text), h = size_integer((*fields)[1], text);
  if (w == 0 || h == 0) bad_request("size " + printable(text) + " is under one pixel");
  return fitted_size(w, h, upscale, r, limits, text);
}

Size2 pct_size(std::string_view body, bool upscale, const IiifRegion& r, const IiifLimits& limits,
               std::string_view text) {
  const auto n = parse_decimal(body);
  if (!n || *n == 0) bad_request("size " + printable(text) + ": expected pct:n with n > 0");
  if (!upscale && *n > 100)
    bad_request("size " + printable(text) + " is over 100%" + upscale_hint(limits));
  return checked_size(Real(r.w) * Real(*n) / 100, Real(r.h) * Real(*n) / 100, upscale, r, limits,
                      text);
}

Size2 wh_size(std::string_view body, bool upscale, const IiifRegion& r, const IiifLimits& limits,
              std::string_view text) {
  const auto fields = split_fields<2>(body, ',');
  if (!fields || ((*fields)[0].empty() && (*fields)[1].empty()))
    bad_request("size " + printable(text) +
                ": expected max, w, ,h, pct:n, w,h or !w,h, optionally prefixed by ^");
  const auto [wf, hf] = *fields;
  if (hf.empty()) {
    const Real w = Real(size_integer(wf, text));
    return checked_size(w, Real(r.h) * w / Real(r.w), upscale, r, limits, text);
  }
  if (wf.empty()) {
    const Real h = Real(size_integer(hf, text));
    return checked_size(Real(r.w) * h / Real(r.h), h, upscale, r, limits, text);
  }
  return checked_size(Real(size_integer(wf, text)), Real(size_integer(hf, text)), upscale, r,
                      limits, text);
}

Size2 parse_size(std::string_view text, const IiifRegion& r, const IiifLimits& limits) {
  std::string_view body = text;
  const bool upscale = body.starts_with('^');
  if (upscale) body.remove_prefix(1);
  if (body == "max")
    return fitted_size(limits.max_width, limits.max_height, upscale, r, limits, text);
  if (body.starts_with("pct:")) return pct_size(body.substr(4), upscale, r, limits, text);
  if (body.starts_with('!')) return confined_size(body.substr(1), upscale, r, limits, text);
  return wh_size(body, upscale, r, limits, text);
}

// ---- rotation, quality, format (§4.3-§4.5) ----

void check_rotation(std::string_view text) {
  std::string_view body = text;
  const bool mirror = body.starts_with('!');
  if (mirror) body.remove_prefix(1);
  const auto degrees = parse_decimal(body);
  if (!degrees)
    bad_request("rotation " + printable(text) + ": expected n or !n, n a decimal from 0 to 360");
  if (*degrees > 360) bad_request("rotation " + printable(text) + " is out of range 0 to 360");
  if (mirror) bad_request("rotation " + printable(text) + ": mirroring is not offered");
  if (*degrees != 0 && *degrees != 360)
    bad_request("rotation " + printable(text) + " is not offered; only 0 is");
}

constexpr std::array<std::string_view, 3> kFormats = {"jpg", "png", "webp"};

std::string offered_qualities(const std::vector<std::string>& extra) {
  std::string list = "default, color";
  for (const auto& q : extra)
    if (!q.empty()) list += ", " + q;
  return list;
}

bool quality_offered(std::string_view q, const std::vector<std::string>& extra) {
  return q == "default" || q == "color" ||
         (!q.empty() && std::find(extra.begin(), extra.end(), q) != extra.end());
}

std::pair<std::string, std::string> parse_quality_format(std::string_view text,
                                                         const std::vector<std::string>& extra) {
  const size_t dot = text.rfind('.');
  if (dot == std::string_view::npos) bad_request(printable(text) + ": expected {quality}.{format}");
  const std::string_view quality = text.substr(0, dot), format = text.substr(dot + 1);
  if (!quality_offered(quality, extra))
    bad_request("quality " + printable(quality) +
                " is not offered; offered: " + offered_qualities(extra));
  if (std::find(kFormats.begin(), kFormats.end(), format) == kFormats.end())
    bad_request("format " + printable(format) + " is not offered; offered: jpg, png, webp");
  return {std::string(quality), std::string(format)};
}

// ---- arguments and info.json ----

void check_image(int64_t width, int64_t height, const IiifLimits& limits) {
  if (width < 1 || height < 1 || width > kMaxFullExtent || height > kMaxFullExtent)
    throw std::invalid_argument("IIIF image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " is outside [1, 2^40]");
  if (limits.max_width < 1 || limits.max_height < 1 || limits.max_area < 1)
    throw std::invalid_argument("IIIF limits must all be at least 1");
}

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }

// Divisions, not squares, so that v near INT64_MAX cannot overflow.
int64_t isqrt(int64_t v) {
  auto r = int64_t(std::sqrt(Real(v)));
  while (r > 0 && r > v / r) --r;
  while (r + 1 <= v / (r + 1)) ++r;
  return r;
}

// §5.2: sizes and tiles must lie within the limits, so tiny limits shrink the tile.
int64_t tile_size(const IiifLimits& limits) {
  return std::min(
      {kTileSize, int64_t(limits.max_width), int64_t(limits.max_height), isqrt(limits.max_area)});
}

std::vector<int64_t> scale_factors(int64_t width, int64_t height, int64_t tile) {
  std::vector<int64_t> factors = {1};
  while (ceil_div(width, factors.back()) > tile || ceil_div(height, factors.back()) > tile)
    factors.push_back(factors.back() * 2);
  return factors;
}

json whole_image_sizes(int64_t width, int64_t height, const std::vector<int64_t>& factors,
                       const IiifLimits& limits) {
  json sizes = json::array();
  for (auto s = factors.rbegin(); s != factors.rend(); ++s) {
    const int64_t w = ceil_div(width, *s), h = ceil_div(height, *s);
    if (w <= limits.max_width && h <= limits.max_height && w * h <= limits.max_area)
      sizes.push_back({{"width", w}, {"height", h}});
  }
  return sizes;
}

json extra_quality_list(const std::vector<std::string>& extra) {
  json list = json::array({"color"});
  for (const auto& q : extra)
    if (!q.empty() && q != "default" && std::find(list.begin(), list.end(), q) == list.end())
      list.push_back(q);
  return list;
}

json extra_feature_list(const IiifLimits& limits) {
  // Beyond level1.json's regionByPx, regionSquare, sizeByW, sizeByH, sizeByWh.
  json list = json::array({"regionByPct", "sizeByConfinedWh", "sizeByPct"});
  if (limits.allow_upscaling) list.push_back("sizeUpscaling");  // needs maxWidth: given
  return list;
}

std::string size_path(const IiifImageRequest& q, const IiifRegion& r, const IiifLimits& limits) {
  const auto is = [&](Size2 s) { return s.w == q.width && s.h == q.height; };
  const bool upscaled = q.width > r.w || q.height > r.h;
  if (is(fit_within(r, limits.max_width, limits.max_height, limits.max_area, false))) return "max";
  if (upscaled && limits.allow_upscaling &&
      is(fit_within(r, limits.max_width, limits.max_height, limits.max_area, true)))
    return "^max";
  return (upscaled ? "^" : "") + std::to_string(q.width) + "," + std::to_string(q.height);
}

}  // namespace

IiifError::IiifError(int status, std::string detail)
    : std::runtime_error(std::move(detail)), status_(status) {}

IiifImageRequest parse_image_request(std::string_view region, std::string_view size,
                                     std::string_view rotation, std::string_view quality_format,
                                     int64_t full_width, int64_t full_height,
                                     const IiifLimits& limits,
                                     const std::vector<std::string>& extra_qualities) {
  check_image(full_width, full_height, limits);
  // Decode everything before using anything, so that the first error reported is a syntax one.
  const std::string region_text = percent_decode(region, "region");
  const std::string size_text = percent_decode(size, "size");
  const std::string rotation_text = percent_decode(rotation, "rotation");
  const std::string quality_text = percent_decode(quality_format, "quality.format");
  IiifImageRequest request;
  request.region = parse_region(region_text, full_width, full_height);
  const Size2 out = parse_size(size_text, request.region, limits);
  request.width = int(out.w);
  request.height = int(out.h);
  check_rotation(rotation_text);
  std::tie(request.quality, request.format) = parse_quality_format(quality_text, extra_qualities);
  return request;
}

json info_json(const std::string& id, int64_t full_width, int64_t full_height,
               const IiifLimits& limits, const std::vector<std::string>& extra_qualities) {
  check_image(full_width, full_height, limits);
  const int64_t tile = tile_size(limits);
  const std::vector<int64_t> factors = scale_factors(full_width, full_height, tile);
  // nlohmann::json orders keys alphabetically, which puts "@context" first as §5.2 asks.
  return {{"@context", std::string(kContext)},
          {"id", id},
          {"type", "ImageService3"},
          {"protocol", "http://iiif.io/api/image"},
          {"profile", "level1"},
          {"width", full_width},
          {"height", full_height},
          {"maxWidth", limits.max_width},
          {"maxHeight", limits.max_height},
          {"maxArea", limits.max_area},
          {"tiles", json::array({{{"width", tile}, {"scaleFactors", factors}}})},
          {"sizes", whole_image_sizes(full_width, full_height, factors, limits)},
          {"extraQualities", extra_quality_list(extra_qualities)},
          {"extraFormats", json::array({"png", "webp"})},
          {"preferredFormats", json::array({"jpg"})},
          {"extraFeatures", extra_feature_list(limits)}};
}

std::string info_content_type() {
  return "application/ld+json;profile=\"" + std::string(kContext) + "\"";
}

std::string format_media_type(std::string_view format) {
  if (format == "jpg") return "image/jpeg";
  if (format == "png") return "image/png";
  if (format == "webp") return "image/webp";
  bad_request("format " + printable(format) + " is not offered; offered: jpg, png, webp");
}

std::string canonical_request_path(const IiifImageRequest& request, int64_t full_width,
                                   int64_t full_height, const IiifLimits& limits) {
  check_image(full_width, full_height, limits);
  const IiifRegion& r = request.region;
  const std::string region = r == IiifRegion{0, 0, full_width, full_height}
                                 ? "full"
                                 : std::to_string(r.x) + "," + std::to_string(r.y) + "," +
                                       std::to_string(r.w) + "," + std::to_string(r.h);
  return region + "/" + size_path(request, r, limits) + "/0/" + request.quality + "." +
         request.format;
}

}  // namespace colonflat::server
