#pragma once
// IIIF Image API 3.0 (https://iiif.io/api/image/3.0/) as pure functions: parsing and validating
// the {region}/{size}/{rotation}/{quality}.{format} segments of an image request against the
// full image and the server's limits, and building the image information (info.json). No HTTP
// here, so that every rule is testable (and fuzzable) without a server.
//
// Compliance: `level1` (spec §6, compliance §3) — every region form (level1 needs full, x,y,w,h
// and square; pct:x,y,w,h is extra), every size form (level1 needs max, w, ,h and w,h; pct:n,
// !w,h and ^ are extra), rotation 0 only, qualities default and color (plus the extra render
// qualities), format jpg (png and webp extra). Not level2: that needs rotation by 90s and gray.
// Level1 also requires the HTTP features cors, baseUriRedirect and jsonldMediaType: the HTTP
// layer must provide those (Access-Control-Allow-Origin, a 303 from the base URI to info.json,
// and info_content_type()), or the profile claims too much.
//
// Error statuses (spec §4.1-§4.5, §7.3). The spec's parameter sections say which status applies
// and they are stricter than the generic 501 "valid request not implemented" of §7.3:
//   400 every syntax error, and also: a zero-size or wholly-outside region (§4.1); a size that
//       needs upscaling without `^`, a result under 1 pixel or over maxWidth/maxHeight/maxArea
//       (§4.2); any rotation but 0, mirroring included — "out of range or unsupported SHOULD
//       result in a 400" (§4.3); a quality not offered, gray and bitonal included (§4.4); a
//       format not offered, tif/gif/jp2/pdf included (§4.5).
//   501 only a `^` size that needs upscaling while IiifLimits::allow_upscaling is false, the one
//       case the spec gives 501 for (§4.2).
// The detail always says which segment failed and why, since 400 alone tells a client little.
//
// Parsing is strict and overflow-safe (§10 asks servers to sanitise against overflow): integers
// are ASCII digits only (no sign, space, exponent or hex) and must fit int64; decimals (pct
// values, rotation) are digits with at most one '.' (§4.7: "MUST consist only of decimal digits
// and '.'", so no NaN, inf or exponent can get through); anything left over is an error.
// Matching is case-sensitive, as in the spec ("JPG", "Full" are 400).
//
// Percent-encoding: every segment is percent-decoded once here (§9: encoding characters other
// than the identifier's "introduces no ambiguity"; browsers send `^` as %5E, some clients send
// %2C and %21). Input the HTTP layer already decoded is safe to pass: no valid parameter
// contains '%', so a second decoding changes nothing valid (it only lets a doubly-encoded
// "%252C" through as ','). A malformed escape ("%", "%2", "%zz") is 400.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace colonflat::server {

/// What the server will render for one request (info.json's maxWidth, maxHeight, maxArea, §5.2).
/// Each must be ≥ 1. The default area bounds one render at 2^26 pixels (256 MiB of RGBA).
struct IiifLimits {
  int max_width = 16384;
  int max_height = 16384;
  int64_t max_area = int64_t(1) << 26;
  /// Whether `^` sizes may enlarge the region (feature sizeUpscaling, §4.2). The ray caster
  /// renders any resolution, so upscaling costs nothing but pixels; false turns it into 501.
  bool allow_upscaling = true;
};

/// An error of the request: its HTTP status (400, or 501 for disabled upscaling — see the file
/// comment) and a human-readable detail for problem+json (what() returns the detail).
class IiifError : public std::runtime_error {
 public:
  IiifError(int status, std::string detail);
  [[nodiscard]] int status() const { return status_; }

 private:
  int status_;
};

/// A rectangle in full-image pixels, already clipped to the image: 0 ≤ x < width,
/// 0 ≤ y < height, 1 ≤ w ≤ width − x, 1 ≤ h ≤ height − y.
struct IiifRegion {
  int64_t x = 0, y = 0, w = 0, h = 0;
  friend bool operator==(const IiifRegion&, const IiifRegion&) = default;
};

struct IiifImageRequest {
  IiifRegion region;
  int width = 0, height = 0;  ///< output pixels: ≥ 1 and within the limits
  std::string quality;        ///< "default", "color", or one of extra_qualities
  std::string format;         ///< "jpg", "png" or "webp"
};

/// Parses and validates the four path segments of an image request (§2.1, §4); throws IiifError.
///
/// region (§4.1):
///   full          the whole image.
///   square        min(width, height) square, centred in the longer dimension (offset rounded
///                 down), the position the spec leaves to the server.
///   x,y,w,h       pixels. w or h = 0 → 400; x ≥ width or y ≥ height (wholly outside) → 400;
///                 a region reaching past the edge is clipped (§4.1: "cropped at the image's
///                 edge"), which is how viewers request the partial last tile.
///   pct:x,y,w,h   percent of the full size, decimals allowed. Edges x and x+w are each rounded
///                 to the nearest pixel (so adjacent pct regions share edges), then clipped; a
///                 zero w or h → 400, x ≥ 100 or y ≥ 100 → 400, and a positive w or h that starts
///                 inside the image covers at least one pixel.
/// size (§4.2), of the region; `^` may prefix every form and permits upscaling:
///   max           the region, shrunk if needed to fit maxWidth, maxHeight, maxArea.
///   ^max          the region scaled as large as the limits permit (upscaled if they allow).
///   w,  ,h        that width (height), the other keeps the region's aspect ratio (rounded to
///                 nearest).
///   pct:n         n percent of the region, each side rounded to nearest; n > 0.
///   w,h           exactly w × h (the aspect ratio may change).
///   !w,h          the largest aspect-preserving size within w × h, the region (unless `^`) and
///                 the limits. Never an error for being too large: §4.2 says it is bounded by all
///                 three (the IIIF validator's size_noup test expects !2000,3000 to fail on a
///                 1000 px image; the spec text wins here).
///   Without `^`, a result larger than the region in either dimension (or pct:n with n > 100)
///   → 400. A result under 1 pixel (including w = 0, h = 0) → 400. An explicit size beyond
///   maxWidth, maxHeight or maxArea → 400 (max, ^max and !w,h fit themselves instead). The
///   spec's example ",^240" is an erratum of "^,h" and is 400 here. v2's "full" is 400 (§4.2 of
///   3.0 removed it).
/// rotation (§4.3): a decimal 0 ≤ n ≤ 360, optionally prefixed by "!" (mirror). Only the
///   identity is offered: "0" (also "0.0", "360"). Everything else is 400: malformed ("abc",
///   "-5", "+0", "1e2"), out of range ("400") and unsupported ("90", "22.5", "!0").
/// quality.format (§4.4, §4.5): split at the last '.'. quality is "default", "color" (§4.4: a
///   request for color "MUST NOT result in an error") or one of extra_qualities; format is jpg,
///   png or webp. Anything else → 400.
/// full_width and full_height must be in [1, 2^40] and limits as documented, else
/// std::invalid_argument (a caller bug, not a bad request).
[[nodiscard]] IiifImageRequest parse_image_request(std::string_view region, std::string_view size,
                                                   std::string_view rotation,
                                                   std::string_view quality_format,
                                                   int64_t full_width, int64_t full_height,
                                                   const IiifLimits& limits,
                                                   const std::vector<std::string>& extra_qualities);

/// The image information document (§5) for an image of full_width × full_height at id (the base
/// URI without a trailing slash): @context, id, type ImageService3, protocol, profile level1,
/// width, height, maxWidth, maxHeight, maxArea (§5.2); tiles: one square tile size, 256 or the
/// largest that fits the limits, with scaleFactors 1, 2, 4, … up to the first at which the whole
/// image fits one tile (§5.4); sizes: the whole image at each scale factor, ceil(full / s), in
/// ascending order and within the limits (§5.3); extraQualities: color then extra_qualities;
/// extraFormats png, webp; preferredFormats jpg (§5.5); extraFeatures: the features beyond
/// level1 that parse_image_request supports (§5.7), sizeUpscaling only if allowed.
/// Throws std::invalid_argument for dimensions or limits out of range.
[[nodiscard]] nlohmann::json info_json(const std::string& id, int64_t full_width,
                                       int64_t full_height, const IiifLimits& limits,
                                       const std::vector<std::string>& extra_qualities);

/// The media type of info.json (§5.1), JSON-LD with the context as profile:
/// application/ld+json;profile="http://iiif.io/api/image/3/context.json".
[[nodiscard]] std::string info_content_type();

/// The media type of an offered format (§4.5): "image/jpeg", "image/png", "image/webp";
/// IiifError 400 for any other format.
[[nodiscard]] std::string format_media_type(std::string_view format);

/// The canonical form (§4.8) of a parsed request, "{region}/{size}/0/{quality}.{format}": region
/// "full" or x,y,w,h; size "max", "^max", w,h or ^w,h. Equivalent spellings of one request map
/// to one string, so it suits cache keys, ETags and a Link rel="canonical" header.
[[nodiscard]] std::string canonical_request_path(const IiifImageRequest& request,
                                                 int64_t full_width, int64_t full_height,
                                                 const IiifLimits& limits);

}  // namespace colonflat::server
