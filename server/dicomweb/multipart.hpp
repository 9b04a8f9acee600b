#pragma once
// multipart/related bodies (RFC 2046 §5.1, RFC 2387) as DICOMweb uses them: WADO-RS answers a
// series as one part per instance, STOW-RS takes the instances the same way. Pure functions over
// bytes, no I/O, so that a fuzzer can drive them directly (tests/fuzz/fuzz_multipart.cpp).
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace colonflat::server {

/// One body part. Header names are lower-cased; `body` points into the parsed buffer.
struct MultipartPart {
  std::map<std::string, std::string> headers;
  std::string_view body;
};

/// The `boundary` parameter of a Content-Type such as
/// `multipart/related; type="application/dicom"; boundary=XYZ` (quoted or not, any parameter
/// order, case-insensitive names). Throws InvalidInputError if the type is not multipart/* or the
/// boundary is missing, empty or longer than RFC 2046's 70 characters.
std::string multipart_boundary(std::string_view content_type);

/// Splits `body` at `boundary`: the preamble before the first delimiter and the epilogue after
/// the closing one are ignored; each part's headers end at the first empty line. Accepts CRLF
/// line ends (and bare LF, which some servers send). Throws InvalidInputError naming the part if
/// the first delimiter or the closing delimiter is missing (a truncated body) or a part has no
/// end of headers. The returned views point into `body`, which must outlive them.
std::vector<MultipartPart> parse_multipart(std::string_view body, std::string_view boundary);

/// A multipart body of `parts` (each sent with `Content-Type: part_type`) and its closing
/// delimiter. Throws InvalidInputError if `boundary` occurs in a part (it would cut it short).
std::string build_multipart(const std::vector<std::string_view>& parts, std::string_view part_type,
                            std::string_view boundary);

/// A random boundary of 32 hex digits with a fixed prefix.
std::string make_boundary();

}  // namespace colonflat::server
