#include "core/io/metaimage.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {

// A text header has short lines; anything longer is binary data or a broken file.
constexpr size_t kMaxLineBytes = 64 * 1024;
// ElementDataFile must appear within this prefix, so a header read never scans a huge file.
constexpr size_t kMaxHeaderBytes = 1024 * 1024;
// Voxel data is decoded through a buffer of this size instead of a full raw copy.
constexpr size_t kChunkBytes = 1 << 20;
// deflate cannot compress better than about 1032:1; a shorter stream cannot hold the voxels.
constexpr uint64_t kMaxDeflateRatio = 1032;

enum class Scalar { kUChar, kChar, kShort, kUShort, kInt, kUInt, kFloat, kDouble };

struct ElementType {
  std::string_view name;
  Scalar scalar;
  size_t bytes;
};

constexpr ElementType kElementTypes[] = {
    {"MET_UCHAR", Scalar::kUChar, 1}, {"MET_CHAR", Scalar::kChar, 1},
    {"MET_SHORT", Scalar::kShort, 2}, {"MET_USHORT", Scalar::kUShort, 2},
    {"MET_INT", Scalar::kInt, 4},     {"MET_UINT", Scalar::kUInt, 4},
    {"MET_FLOAT", Scalar::kFloat, 4}, {"MET_DOUBLE", Scalar::kDouble, 8}};

// One "Key = Value" line; `key` is kept as written for error messages.
struct Field {
  std::string key;
  std::string value;
  int line = 0;
};

// The header's fields by canonical key (synonyms folded) and the byte where the header ends.
struct HeaderText {
  std::map<std::string, Field> fields;
  uint64_t end = 0;
};

// Everything needed to find and decode the voxel data.
struct Header {
  VolumeGeometry geometry;
  const ElementType* type = nullptr;
  bool big_endian = false;
  bool compressed = false;
  uint64_t compressed_size = 0;  // 0: unknown, the stream runs to the end of the file
  int64_t header_size = 0;       // > 0: data starts at this byte; -1: data ends the file
  std::string data_file;         // "LOCAL" or a path
  uint64_t header_end = 0;
};

std::string upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> words(std::string_view s) {
  std::vector<std::string_view> out;
  size_t pos = 0;
  while ((pos = s.find_first_not_of(" \t", pos)) != std::string_view::npos) {
    const size_t end = std::min(s.find_first_of(" \t", pos), s.size());
    out.push_back(s.substr(pos, end - pos));
    pos = end;
  }
  return out;
}

// Keys are matched case-insensitively and synonyms map to one name, as ITK and VTK write both.
std::string canonical_key(std::string_view key) {
  std::string k = upper(key);
  if (k == "ORIGIN" || k == "POSITION") return "OFFSET";
  if (k == "ROTATION" || k == "ORIENTATION") return "TRANSFORMMATRIX";
  if (k == "ELEMENTBYTEORDERMSB") return "BINARYDATABYTEORDERMSB";
  return k;
}

[[noreturn]] void fail(const std::string& where, const Field& f, const std::string& why) {
  throw InvalidInputError(where + " line " + std::to_string(f.line) + ": " + f.key + " " + why);
}

bool is_key_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// Rejects control bytes so binary garbage is reported as such, not as a confusing key.
void check_text_line(const std::string& where, int line_no, std::string_view line) {
  for (char c : line) {
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && c != '\t') || u == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", u);
      throw InvalidInputError(where + " line " + std::to_string(line_no) +
                              ": header contains binary byte " + hex +
                              " (not a MetaImage text header)");
    }
  }
}

Field parse_line(const std::string& where, int line_no, std::string_view line) {
  check_text_line(where, line_no, line);
  const size_t eq = line.find('=');
  const std::string_view key = trim(line.substr(0, eq));
  if (eq == std::string_view::npos || key.empty())
    throw InvalidInputError(where + " line " + std::to_string(line_no) +
                            ": expected 'Key = Value', got '" + std::string(line.substr(0, 80)) +
                            "'");
  if (!std::all_of(key.begin(), key.end(), is_key_char))
    throw InvalidInputError(where + " line " + std::to_string(line_no) + ": '" +
                            std::string(key.substr(0, 80)) + "' is not a MetaImage key");
  return {std::string(key), std::string(trim(line.substr(eq + 1))), line_no};
}

// Parses lines up to and including ElementDataFile. `cut` says the file goes on after `text`.
HeaderText parse_header_text(const std::string& where, std::string_view text, bool cut) {
  HeaderText h;
  size_t pos = text.starts_with("\xEF\xBB\xBF") ? 3 : 0;  // a UTF-8 byte order mark
  for (int line_no = 1;; ++line_no) {
    const size_t nl = text.find('\n', pos);
    const size_t end = nl == std::string_view::npos ? text.size() : nl;
    if (end - pos > kMaxLineBytes)
      throw InvalidInputError(where + " line " + std::to_string(line_no) +
                              ": header line longer than 64 KiB (not a MetaImage header)");
    if (pos >= text.size() || (nl == std::string_view::npos && cut))
      throw InvalidInputError(where + ": no ElementDataFile line " +
                              (cut ? std::string("in the first 1 MiB of the header")
                                   : std::string("(the header must end with it)")));
    std::string_view line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = nl == std::string_view::npos ? text.size() : nl + 1;
    if (trim(line).empty()) continue;
    Field f = parse_line(where, line_no, line);
    const std::string key = canonical_key(f.key);
    h.fields[key] = std::move(f);
    if (key == "ELEMENTDATAFILE") {
      h.end = pos;
      return h;
    }
  }
}

const Field* find(const HeaderText& h, const std::string& key) {
  const auto it = h.fields.find(key);
  return it == h.fields.end() ? nullptr : &it->second;
}

const Field& require(const std::string& where, const HeaderText& h, const std::string& key,
                     const char* name) {
  const Field* f = find(h, key);
  if (!f) throw InvalidInputError(where + ": required key " + name + " is missing");
  return *f;
}

template <class T>
T parse_number(const std::string& where, const Field& f, std::string_view word) {
  if (word.size() > 1 && word[0] == '+') word.remove_prefix(1);  // from_chars rejects '+'
  T value{};
  const auto [ptr, ec] = std::from_chars(word.data(), word.data() + word.size(), value);
  if (ec == std::errc::result_out_of_range)
    fail(where, f, "value '" + std::string(word.substr(0, 40)) + "' is out of range");
  if (ec != std::errc() || ptr != word.data() + word.size())
    fail(where, f,
         "value '" + std::string(word.substr(0, 40)) + "' is not " +
             (std::is_integral_v<T> ? "an integer" : "a number"));
  return value;
}

template <class T>
std::vector<T> parse_numbers(const std::string& where, const Field& f, size_t count, int ndims) {
  const auto w = words(f.value);
  if (w.size() != count)
    fail(where, f,
         "has " + std::to_string(w.size()) + " values, NDims " +
             (count == static_cast<size_t>(ndims)
                  ? "is " + std::to_string(ndims)
                  : std::to_string(ndims) + " needs " + std::to_string(count)));
  std::vector<T> out;
  for (const auto word : w) out.push_back(parse_number<T>(where, f, word));
  return out;
}

template <class T>
T parse_single(const std::string& where, const Field& f) {
  const auto w = words(f.value);
  if (w.size() != 1) fail(where, f, "must have exactly one value, has " + std::to_string(w.size()));
  return parse_number<T>(where, f, w[0]);
}

bool parse_bool(const std::string& where, const Field& f) {
  const std::string v = upper(f.value);
  if (v == "TRUE" || v == "T" || v == "1") return true;
  if (v == "FALSE" || v == "F" || v == "0") return false;
  fail(where, f, "is '" + f.value.substr(0, 40) + "', expected True or False");
}

bool optional_bool(const std::string& where, const HeaderText& h, const std::string& key,
                   bool fallback) {
  const Field* f = find(h, key);
  return f ? parse_bool(where, *f) : fallback;
}

int read_ndims(const std::string& where, const HeaderText& h) {
  if (const Field* f = find(h, "OBJECTTYPE"); f && upper(f->value) != "IMAGE")
    fail(where, *f, "is '" + f->value.substr(0, 40) + "'; only Image is supported");
  const Field& f = require(where, h, "NDIMS", "NDims");
  const auto n = parse_single<int64_t>(where, f);
  if (n != 3 && n != 4)
    fail(where, f, "is " + std::to_string(n) + "; only 3D images are supported");
  return static_cast<int>(n);
}

// Fills dims, spacing, origin and direction; NDims 4 is accepted when the 4th axis has size 1.
VolumeGeometry read_geometry(const std::string& where, const HeaderText& h, int ndims) {
  VolumeGeometry g;
  const Field& dim_field = require(where, h, "DIMSIZE", "DimSize");
  const auto dims = parse_numbers<int64_t>(where, dim_field, ndims, ndims);
  if (ndims == 4 && dims[3] != 1)
    fail(where, dim_field,
         "has " + std::to_string(dims[3]) + " volumes; 4D images are not supported");
  for (int a = 0; a < 3; ++a) g.dims[a] = dims[a];
  const Field* spacing = find(h, "ELEMENTSPACING");
  if (!spacing) spacing = find(h, "ELEMENTSIZE");
  if (spacing) {
    const auto s = parse_numbers<double>(where, *spacing, ndims, ndims);
    g.spacing = {s[0], s[1], s[2]};
  }
  if (const Field* f = find(h, "OFFSET")) {
    const auto o = parse_numbers<double>(where, *f, ndims, ndims);
    g.origin = {o[0], o[1], o[2]};
  }
  if (const Field* f = find(h, "TRANSFORMMATRIX")) {
    // ITK order: the a-th group of NDims numbers is the LPS direction of axis a.
    const auto m = parse_numbers<double>(where, *f, ndims * ndims, ndims);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) g.direction(b, a) = m[a * ndims + b];
  }
  return g;
}

const ElementType* read_element_type(const std::string& where, const HeaderText& h) {
  const Field& f = require(where, h, "ELEMENTTYPE", "ElementType");
  const std::string name = upper(f.value);
  for (const auto& t : kElementTypes)
    if (t.name == name) return &t;
  fail(where, f,
       "'" + f.value.substr(0, 40) +
           "' is not supported (expected MET_UCHAR, MET_CHAR, MET_SHORT, MET_USHORT, MET_INT, "
           "MET_UINT, MET_FLOAT or MET_DOUBLE)");
}

void check_channels_and_encoding(const std::string& where, const HeaderText& h) {
  if (const Field* f = find(h, "ELEMENTNUMBEROFCHANNELS")) {
    const auto n = parse_single<int64_t>(where, *f);
    if (n != 1)
      fail(where, *f, "is " + std::to_string(n) + "; only single-channel images are supported");
  }
  if (const Field* f = find(h, "BINARYDATA"); f && !parse_bool(where, *f))
    fail(where, *f, "is False; ASCII voxel data is not supported");
}

std::string read_data_file(const std::string& where, const HeaderText& h) {
  const Field& f = require(where, h, "ELEMENTDATAFILE", "ElementDataFile");
  const std::string v = upper(f.value);
  if (f.value.empty()) fail(where, f, "is empty");
  if (v == "LIST" || v.rfind("LIST ", 0) == 0)
    fail(where, f, "= LIST (one file per slice) is not supported");
  if (f.value.find('%') != std::string::npos)
    fail(where, f,
         "'" + f.value.substr(0, 80) + "' is a file-name pattern, which is not supported");
  return v == "LOCAL" ? "LOCAL" : f.value;
}

void read_layout(const std::string& where, const HeaderText& h, Header& out) {
  check_channels_and_encoding(where, h);
  out.big_endian = optional_bool(where, h, "BINARYDATABYTEORDERMSB", false);
  out.compressed = optional_bool(where, h, "COMPRESSEDDATA", false);
  if (const Field* f = find(h, "COMPRESSEDDATASIZE"); f && out.compressed) {
    const auto n = parse_single<int64_t>(where, *f);
    if (n < 0) fail(where, *f, "is negative");
    out.compressed_size = static_cast<uint64_t>(n);
  }
  if (const Field* f = find(h, "HEADERSIZE")) {
    out.header_size = parse_single<int64_t>(where, *f);
    if (out.header_size < -1)
      fail(where, *f, "is " + std::to_string(out.header_size) + " (must be -1 or more)");
    if (out.header_size == -1 && out.compressed && out.compressed_size == 0)
      fail(where, *f, "= -1 needs CompressedDataSize for compressed data");
  }
  out.data_file = read_data_file(where, h);
}

Header interpret(const std::string& where, const HeaderText& h, const VolumeLimits& limits) {
  Header out;
  const int ndims = read_ndims(where, h);
  out.geometry = read_geometry(where, h, ndims);
  out.type = read_element_type(where, h);
  read_layout(where, h, out);
  out.header_end = h.end;
  // Before anything is allocated: dims and spacing must be sane and within the limits.
  validate_geometry(out.geometry, where, limits);
  return out;
}

uint64_t file_size_or_throw(const fs::path& path, const std::string& what) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status))
    throw IoError(path.string() + ": cannot open " + what + ": " +
                  (ec ? ec.message() : std::string("no such file")));
  if (!fs::is_regular_file(status))
    throw IoError(path.string() + ": cannot read " + what + ": not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) throw IoError(path.string() + ": cannot read " + what + ": " + ec.message());
  return size;
}

std::ifstream open_or_throw(const fs::path& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open " + what + ": " + std::strerror(errno));
  return in;
}

HeaderText read_header_text(const fs::path& path) {
  const uint64_t size = file_size_or_throw(path, "MetaImage header");
  std::ifstream in = open_or_throw(path, "MetaImage header");
  std::string text(static_cast<size_t>(std::min<uint64_t>(size, kMaxHeaderBytes)), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<size_t>(in.gcount()));
  return parse_header_text(path.string(), text, size > text.size());
}

// Reads exactly the requested bytes from an uncompressed data file.
class RawSource {
 public:
  RawSource(std::ifstream& in, std::string where) : in_(in), where_(std::move(where)) {}
  void fill(char* out, size_t n) {
    in_.read(out, static_cast<std::streamsize>(n));
    if (static_cast<size_t>(in_.gcount()) != n)
      throw InvalidInputError(where_ + ": voxel data ends early (file changed while reading?)");
  }
  void finish() {}

 private:
  std::ifstream& in_;
  std::string where_;
};

// Inflates a zlib (or gzip) stream of known compressed length, never past the expected output.
class InflateSource {
 public:
  InflateSource(std::ifstream& in, uint64_t compressed_bytes, uint64_t expected, std::string where)
      : in_(in), left_(compressed_bytes), expected_(expected), where_(std::move(where)) {
    if (inflateInit2(&z_, 15 + 32) != Z_OK)  // 15 + 32: zlib or gzip header, detected
      throw IoError(where_ + ": cannot initialise zlib");
  }
  ~InflateSource() { inflateEnd(&z_); }
  InflateSource(const InflateSource&) = delete;
  InflateSource& operator=(const InflateSource&) = delete;

  void fill(char* out, size_t n) {
    z_.next_out = reinterpret_cast<Bytef*>(out);
    z_.avail_out = static_cast<uInt>(n);
    while (z_.avail_out > 0) {
      if (ended_) throw_short();
      step();
    }
  }

  // The stream must end exactly here: more output means the data does not match DimSize.
  void finish() {
    Bytef extra = 0;
    while (!ended_) {
      z_.next_out = &extra;
      z_.avail_out = 1;
      step();
      if (z_.avail_out == 0)
        throw InvalidInputError(where_ + ": compressed voxel data inflates to more than the " +
                                std::to_string(expected_) + " bytes DimSize and ElementType give");
    }
  }

 private:
  void step() {
    if (z_.avail_in == 0 && !refill()) throw_short();
    const int ret = inflate(&z_, Z_NO_FLUSH);
    if (ret == Z_STREAM_END) {
      ended_ = true;
    } else if (ret != Z_OK && !(ret == Z_BUF_ERROR && z_.avail_in == 0)) {
      throw InvalidInputError(where_ + ": compressed voxel data is corrupt (zlib: " +
                              (z_.msg ? z_.msg : "error " + std::to_string(ret)) + ")");
    }
  }

  bool refill() {
    if (left_ == 0) return false;
    buffer_.resize(64 * 1024);
    const auto n = static_cast<size_t>(std::min<uint64_t>(left_, buffer_.size()));
    in_.read(buffer_.data(), static_cast<std::streamsize>(n));
    const auto got = static_cast<size_t>(in_.gcount());
    left_ = got == n ? left_ - n : 0;
    z_.next_in = reinterpret_cast<Bytef*>(buffer_.data());
    z_.avail_in = static_cast<uInt>(got);
    return got > 0;
  }

  [[noreturn]] void throw_short() const {
    if (z_.total_out >= expected_)
      throw InvalidInputError(where_ +
                              ": compressed voxel data ends without its end-of-stream "
                              "marker (truncated stream)");
    throw InvalidInputError(where_ + ": compressed voxel data ends early: inflated " +
                            std::to_string(z_.total_out) + " of the " + std::to_string(expected_) +
                            " bytes DimSize and ElementType give");
  }

  std::ifstream& in_;
  uint64_t left_;
  uint64_t expected_;
  std::string where_;
  std::vector<char> buffer_;
  z_stream z_{};
  bool ended_ = false;
};

template <class T>
int16_t to_hu(T v) {
  if constexpr (std::is_same_v<T, int16_t>)
    return v;
  else
    return clamp_to_int16(static_cast<double>(v));
}

template <class T>
void convert_as(const char* raw, size_t count, bool swap, int16_t* out) {
  for (size_t n = 0; n < count; ++n) {
    std::array<char, sizeof(T)> b;
    std::memcpy(b.data(), raw + n * sizeof(T), sizeof(T));
    if (swap) std::reverse(b.begin(), b.end());
    T v;
    std::memcpy(&v, b.data(), sizeof(T));
    out[n] = to_hu(v);
  }
}

void convert(const char* raw, size_t count, Scalar s, bool swap, int16_t* out) {
  switch (s) {
    case Scalar::kUChar:
      return convert_as<uint8_t>(raw, count, false, out);
    case Scalar::kChar:
      return convert_as<int8_t>(raw, count, false, out);
    case Scalar::kShort:
      return convert_as<int16_t>(raw, count, swap, out);
    case Scalar::kUShort:
      return convert_as<uint16_t>(raw, count, swap, out);
    case Scalar::kInt:
      return convert_as<int32_t>(raw, count, swap, out);
    case Scalar::kUInt:
      return convert_as<uint32_t>(raw, count, swap, out);
    case Scalar::kFloat:
      return convert_as<float>(raw, count, swap, out);
    case Scalar::kDouble:
      return convert_as<double>(raw, count, swap, out);
  }
}

template <class Source>
std::vector<int16_t> decode(Source& source, const Header& h) {
  const uint64_t count = h.geometry.voxel_count();
  const size_t per_chunk = kChunkBytes / h.type->bytes;
  const bool swap = h.big_endian != (std::endian::native == std::endian::big);
  std::vector<int16_t> voxels(count);
  std::vector<char> raw(per_chunk * h.type->bytes);
  for (uint64_t done = 0; done < count;) {
    const auto n = static_cast<size_t>(std::min<uint64_t>(per_chunk, count - done));
    source.fill(raw.data(), n * h.type->bytes);
    convert(raw.data(), n, h.type->scalar, swap, voxels.data() + done);
    done += n;
  }
  source.finish();
  return voxels;
}

// Where the voxel bytes live.
struct DataLocation {
  fs::path path;
  uint64_t offset = 0;
  uint64_t bytes = 0;  // bytes to read: raw size, or the compressed stream length
};

[[noreturn]] void throw_truncated(const DataLocation& loc, uint64_t need, uint64_t file_size) {
  throw InvalidInputError(loc.path.string() + ": voxel data is truncated: " + std::to_string(need) +
                          " bytes needed from byte " + std::to_string(loc.offset) +
                          ", but the file has " + std::to_string(file_size) + " bytes");
}

DataLocation locate_data(const fs::path& header_path, const Header& h, uint64_t raw_bytes) {
  DataLocation loc;
  const bool local = h.data_file == "LOCAL";
  const fs::path file(h.data_file);
  loc.path = local ? header_path : file.is_absolute() ? file : header_path.parent_path() / file;
  const uint64_t size = file_size_or_throw(
      loc.path,
      local ? "MetaImage data" : "data file named by ElementDataFile in " + header_path.string());
  const uint64_t need = h.compressed ? h.compressed_size : raw_bytes;
  if (h.header_size == -1) {
    if (need > size) throw_truncated(loc, need, size);
    loc.offset = size - need;
  } else {
    loc.offset = h.header_size > 0 ? static_cast<uint64_t>(h.header_size)
                 : local           ? h.header_end
                                   : 0;
  }
  if (loc.offset > size) throw_truncated(loc, need, size);
  loc.bytes = h.compressed && need == 0 ? size - loc.offset : need;
  if (loc.bytes > size - loc.offset) throw_truncated(loc, loc.bytes, size);
  if (h.compressed && loc.bytes * kMaxDeflateRatio + 1024 < raw_bytes)
    throw InvalidInputError(loc.path.string() +
                            ": compressed voxel data is too short: " + std::to_string(loc.bytes) +
                            " bytes cannot inflate to " + std::to_string(raw_bytes));
  return loc;
}

std::vector<int16_t> read_voxels(const fs::path& header_path, const Header& h) {
  const uint64_t count = h.geometry.voxel_count();
  if (count > std::numeric_limits<uint64_t>::max() / h.type->bytes)
    throw InvalidInputError(header_path.string() + ": image size overflows");
  const uint64_t raw_bytes = count * h.type->bytes;
  const DataLocation loc = locate_data(header_path, h, raw_bytes);
  std::ifstream in = open_or_throw(loc.path, "voxel data");
  in.seekg(static_cast<std::streamoff>(loc.offset));
  if (!in) throw IoError(loc.path.string() + ": cannot seek to byte " + std::to_string(loc.offset));
  if (h.compressed) {
    InflateSource source(in, loc.bytes, raw_bytes, loc.path.string());
    return decode(source, h);
  }
  RawSource source(in, loc.path.string());
  return decode(source, h);
}

// ---------------------------------------------------------------------------------------------
// Writing

std::string format_numbers(std::initializer_list<double> values) {
  std::string out;
  for (const double v : values) {
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest exact round trip
    if (!out.empty()) out += ' ';
    out.append(buf, res.ptr);
  }
  return out;
}

// ITK's letters name the side each axis runs *from* (identity LPS is "RAI"); omitted if ambiguous.
std::string anatomical_orientation(const Eigen::Matrix3d& d) {
  static const char kFrom[3][2] = {{'R', 'L'}, {'A', 'P'}, {'I', 'S'}};
  std::string out;
  std::array<bool, 3> used{};
  for (int a = 0; a < 3; ++a) {
    Eigen::Index c = 0;
    d.col(a).cwiseAbs().maxCoeff(&c);
    if (used[c]) return {};
    used[c] = true;
    out += kFrom[c][d(c, a) > 0 ? 0 : 1];
  }
  return out;
}

std::string header_text(const VolumeGeometry& g, bool compressed, uint64_t compressed_size,
                        const std::string& data_file) {
  const Eigen::Matrix3d& d = g.direction;
  std::string h =
      "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n";
  h += std::string("CompressedData = ") + (compressed ? "True\n" : "False\n");
  if (compressed) h += "CompressedDataSize = " + std::to_string(compressed_size) + "\n";
  h += "TransformMatrix = " +
       format_numbers(
           {d(0, 0), d(1, 0), d(2, 0), d(0, 1), d(1, 1), d(2, 1), d(0, 2), d(1, 2), d(2, 2)}) +
       "\n";
  h += "Offset = " + format_numbers({g.origin[0], g.origin[1], g.origin[2]}) + "\n";
  h += "CenterOfRotation = 0 0 0\n";
  if (const auto o = anatomical_orientation(d); !o.empty())
    h += "AnatomicalOrientation = " + o + "\n";
  h += "ElementSpacing = " + format_numbers({g.spacing[0], g.spacing[1], g.spacing[2]}) + "\n";
  h += "DimSize = " + std::to_string(g.dims[0]) + " " + std::to_string(g.dims[1]) + " " +
       std::to_string(g.dims[2]) + "\n";
  h += "ElementType = MET_SHORT\nElementDataFile = " + data_file + "\n";
  return h;
}

// Calls `sink` with successive little-endian chunks of the voxels (no full copy).
template <class Sink>
void for_each_le_chunk(std::span<const int16_t> voxels, Sink&& sink) {
  constexpr size_t kVoxelsPerChunk = kChunkBytes / 2;
  std::vector<int16_t> chunk;
  for (size_t done = 0; done < voxels.size(); done += kVoxelsPerChunk) {
    auto part = voxels.subspan(done, std::min(kVoxelsPerChunk, voxels.size() - done));
    if constexpr (std::endian::native == std::endian::big) {
      chunk.assign(part.begin(), part.end());
      for (auto& v : chunk) {
        const auto u = static_cast<uint16_t>(v);
        v = static_cast<int16_t>(static_cast<uint16_t>(u << 8 | u >> 8));
      }
      part = chunk;
    }
    sink(reinterpret_cast<const char*>(part.data()), part.size() * 2);
  }
}

std::string deflate_voxels(std::span<const int16_t> voxels, const fs::path& path) {
  z_stream z{};
  if (deflateInit(&z, Z_DEFAULT_COMPRESSION) != Z_OK)
    throw IoError(path.string() + ": cannot initialise zlib");
  struct End {
    z_stream& z;
    ~End() { deflateEnd(&z); }
  } end{z};
  std::string out;
  std::array<char, 64 * 1024> buf;
  auto pump = [&](const char* data, size_t n, int flush) {
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
    z.avail_in = static_cast<uInt>(n);
    do {
      z.next_out = reinterpret_cast<Bytef*>(buf.data());
      z.avail_out = static_cast<uInt>(buf.size());
      deflate(&z, flush);
      out.append(buf.data(), buf.size() - z.avail_out);
    } while (z.avail_out == 0);
  };
  for_each_le_chunk(voxels, [&](const char* data, size_t n) { pump(data, n, Z_NO_FLUSH); });
  pump(nullptr, 0, Z_FINISH);
  return out;
}

void write_stream(const fs::path& tmp, const std::string& header, std::span<const int16_t> voxels,
                  const std::string* compressed) {
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError("cannot create " + tmp.string() + ": " + std::strerror(errno));
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  if (compressed)
    out.write(compressed->data(), static_cast<std::streamsize>(compressed->size()));
  else
    for_each_le_chunk(
        voxels, [&](const char* d, size_t n) { out.write(d, static_cast<std::streamsize>(n)); });
  out.close();
  if (!out) throw IoError("cannot write " + tmp.string() + " (disk full?)");
}

}  // namespace

Volume read_metaimage(const fs::path& path, const VolumeLimits& limits) {
  const std::string where = path.string();
  const Header header = interpret(where, read_header_text(path), limits);
  std::vector<int16_t> voxels = read_voxels(path, header);
  return Volume(header.geometry, std::move(voxels));
}

void write_metaimage(const Volume& volume, const fs::path& path, bool compressed) {
  const std::string ext = upper(path.extension().string());
  if (ext != ".MHA" && ext != ".MHD")
    throw InvalidInputError(path.string() + ": MetaImage file name must end in .mha or .mhd");
  const std::string data_name = path.stem().string() + (compressed ? ".zraw" : ".raw");
  if (ext == ".MHD" && data_name.find('%') != std::string::npos)
    throw InvalidInputError(path.string() + ": '%' in the name would read back as a file pattern");
  validate_geometry(volume.geometry(), path.string());
  const auto voxels = volume.voxels();
  const std::string packed = compressed ? deflate_voxels(voxels, path) : std::string();
  const std::string* payload = compressed ? &packed : nullptr;
  const std::string header = header_text(volume.geometry(), compressed, packed.size(),
                                         ext == ".MHA" ? "LOCAL" : data_name);
  if (ext == ".MHA") {
    write_atomically_via(path,
                         [&](const fs::path& tmp) { write_stream(tmp, header, voxels, payload); });
    return;
  }
  // The data file first, so a header never points at a missing or partial data file.
  write_atomically_via(path.parent_path() / data_name,
                       [&](const fs::path& tmp) { write_stream(tmp, "", voxels, payload); });
  write_file_atomically(path, header);
}

}  // namespace colonflat
