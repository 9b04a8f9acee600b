// Deterministic mutation fuzzing of every volume reader, run as part of the normal suite.
// Each reader gets a valid small file from the matching writer, then a few hundred seeded
// mutations of it (byte flips, extreme header values, truncation, garbage, zeroed ranges). A
// reader must either return a consistent Volume or throw colonflat::Error: any other exception
// fails the test (and saves the input), a crash or sanitizer report kills it.
#include <dcmtk/oflog/oflog.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"
#include "core/io/metaimage.hpp"
#include "core/io/nifti.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/volumes.hpp"

namespace colonflat {
namespace {

namespace fs = std::filesystem;

// Sanitized builds run each reader ~5× slower, so they get fewer iterations.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif
constexpr int kIterations = kSanitized ? 300 : 600;

// Small enough that no mutated dims can make a reader allocate more than 32 MiB of voxels.
VolumeLimits fuzz_limits() {
  VolumeLimits limits;
  limits.max_voxels = 1u << 24;
  return limits;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// gzip (window bits 15 + 16) in and out, so .nii.gz mutations can reach the NIfTI header.
std::string gzip(const std::string& data) {
  z_stream z{};
  deflateInit2(&z, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  std::string out(deflateBound(&z, static_cast<uLong>(data.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

std::string gunzip(const std::string& data) {
  z_stream z{};
  inflateInit2(&z, 15 + 16);
  std::string out;
  std::vector<char> buf(1 << 16);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  int ret = Z_OK;
  while (ret == Z_OK) {
    z.next_out = reinterpret_cast<Bytef*>(buf.data());
    z.avail_out = static_cast<uInt>(buf.size());
    ret = inflate(&z, Z_NO_FLUSH);
    out.append(buf.data(), buf.size() - z.avail_out);
  }
  inflateEnd(&z);
  return out;
}

// A place in a file worth hitting with extreme values.
struct Field {
  enum Kind { kInt, kFloat, kFixedText, kSpliceText } kind;
  size_t offset;
  size_t width;
};

class Mutator {
 public:
  explicit Mutator(uint64_t seed) : rng_(seed) {}

  size_t below(size_t n) {
    return n == 0 ? 0 : std::uniform_int_distribution<size_t>(0, n - 1)(rng_);
  }

  // Applies one to three mutations; `what` collects a description for failure messages.
  std::string mutate(std::string d, const std::vector<Field>& fields, std::string& what) {
    const size_t count = 1 + below(3);
    for (size_t n = 0; n < count; ++n) mutate_once(d, fields, what);
    return d;
  }

 private:
  void mutate_once(std::string& d, const std::vector<Field>& fields, std::string& what) {
    switch (below(fields.empty() ? 6 : 9)) {
      case 0:
        return flip_bytes(d, what);
      case 1:
        return truncate(d, what);
      case 2:
        return append_garbage(d, what);
      case 3:
        return zero_range(d, what);
      case 4:
        return insert_bytes(d, what);
      case 5:
        return random_bytes(d, what);
      default:
        return overwrite_field(d, fields[below(fields.size())], what);
    }
  }

  void flip_bytes(std::string& d, std::string& what) {
    if (d.empty()) return;
    const size_t n = 1 + below(8);
    for (size_t k = 0; k < n; ++k) d[below(d.size())] ^= static_cast<char>(1 + below(255));
    what += "flip " + std::to_string(n) + " bytes; ";
  }
  void random_bytes(std::string& d, std::string& what) {
    if (d.empty()) return;
    const size_t at = below(d.size()), n = std::min(d.size() - at, 1 + below(16));
    for (size_t k = 0; k < n; ++k) d[at + k] = static_cast<char>(below(256));
    what += "randomise " + std::to_string(n) + " bytes at " + std::to_string(at) + "; ";
  }
  void truncate(std::string& d, std::string& what) {
    d.resize(below(d.size() + 1));
    what += "truncate to " + std::to_string(d.size()) + "; ";
  }
  void append_garbage(std::string& d, std::string& what) {
    const size_t n = 1 + below(4096);
    for (size_t k = 0; k < n; ++k) d += static_cast<char>(below(256));
    what += "append " + std::to_string(n) + " bytes; ";
  }
  void zero_range(std::string& d, std::string& what) {
    if (d.empty()) return;
    const size_t at = below(d.size()), n = std::min(d.size() - at, 1 + below(512));
    std::fill_n(d.begin() + static_cast<std::ptrdiff_t>(at), n, '\0');
    what += "zero " + std::to_string(n) + " bytes at " + std::to_string(at) + "; ";
  }
  void insert_bytes(std::string& d, std::string& what) {
    const size_t at = below(d.size() + 1), n = 1 + below(64);
    std::string bytes;
    for (size_t k = 0; k < n; ++k) bytes += static_cast<char>(below(256));
    d.insert(at, bytes);
    what += "insert " + std::to_string(n) + " bytes at " + std::to_string(at) + "; ";
  }

  void overwrite_field(std::string& d, const Field& f, std::string& what) {
    if (f.offset + f.width > d.size()) return;  // an earlier mutation moved or cut it
    what += "field at " + std::to_string(f.offset) + " := ";
    switch (f.kind) {
      case Field::kInt:
        return put_int(d, f, what);
      case Field::kFloat:
        return put_float(d, f, what);
      case Field::kFixedText:
        return put_text(d, f, what, true);
      case Field::kSpliceText:
        return put_text(d, f, what, false);
    }
  }
  void put_int(std::string& d, const Field& f, std::string& what) {
    static const uint64_t kValues[] = {
        0,      1,      0xffffffffffffffff, 0x7f,       0x80,      0xff, 0x7fff,
        0x8000, 0xffff, 0x7fffffff,         0x80000000, 0xffffffff};
    const uint64_t v = below(13) == 12 ? rng_() : kValues[below(12)];
    for (size_t b = 0; b < f.width; ++b) d[f.offset + b] = static_cast<char>(v >> (8 * b));
    what += std::to_string(v) + "; ";
  }
  void put_float(std::string& d, const Field& f, std::string& what) {
    const float kValues[] = {0.0f,
                             -0.0f,
                             1.0f,
                             -1.0f,
                             std::numeric_limits<float>::quiet_NaN(),
                             std::numeric_limits<float>::infinity(),
                             -std::numeric_limits<float>::infinity(),
                             1e-30f,
                             1e30f,
                             std::numeric_limits<float>::max(),
                             std::numeric_limits<float>::denorm_min(),
                             -1e9f};
    const float v = kValues[below(12)];
    std::memcpy(d.data() + f.offset, &v, std::min<size_t>(4, f.width));
    what += std::to_string(v) + "; ";
  }
  void put_text(std::string& d, const Field& f, std::string& what, bool fixed) {
    static const char* kTokens[] = {"0",
                                    "-1",
                                    "2147483647",
                                    "-2147483648",
                                    "9223372036854775807",
                                    "99999999999999999999999",
                                    "1e308",
                                    "-1e308",
                                    "1e-308",
                                    "nan",
                                    "inf",
                                    "",
                                    "abc",
                                    "100000 100000 100000",
                                    "4096 4096 1",
                                    "1 1",
                                    "1 1 1 1",
                                    "0 0 0 0 0 0 0 0 0",
                                    "1\\0\\0\\0\\1\\0",
                                    "True",
                                    "False",
                                    "LOCAL",
                                    "LIST",
                                    "slice%d.raw",
                                    "/dev/zero",
                                    "..",
                                    "MET_DOUBLE",
                                    "MET_UCHAR",
                                    "-0.0"};
    std::string token = kTokens[below(std::size(kTokens))];
    what += "'" + token + "'; ";
    if (fixed) token.resize(f.width, ' ');
    d.replace(f.offset, f.width, token);
  }

  std::mt19937_64 rng_;
};

// MetaImage: the value of every header line up to ElementDataFile.
std::vector<Field> metaimage_fields(const std::string& d) {
  std::vector<Field> out;
  if (d.compare(0, 10, "ObjectType") != 0) return out;  // a .raw data file has no text fields
  size_t pos = 0;
  while (pos < d.size()) {
    const size_t nl = std::min(d.find('\n', pos), d.size());
    const size_t eq = d.find('=', pos);
    if (eq == std::string::npos || eq > nl) break;
    const size_t value = std::min(eq + 2, nl);
    out.push_back({Field::kSpliceText, value, nl - value});
    if (d.compare(pos, 15, "ElementDataFile") == 0) break;
    pos = nl + 1;
  }
  return out;
}

// NIfTI-1: the header fields a reader interprets (offsets from the NIfTI-1 standard).
std::vector<Field> nifti_fields(const std::string& d) {
  if (d.size() < 352) return {};
  std::vector<Field> out = {{Field::kInt, 0, 4},   {Field::kInt, 70, 2},  {Field::kInt, 72, 2},
                            {Field::kInt, 252, 2}, {Field::kInt, 254, 2}, {Field::kInt, 344, 4},
                            {Field::kInt, 348, 4}, {Field::kInt, 39, 1}};
  for (size_t o = 40; o <= 54; o += 2) out.push_back({Field::kInt, o, 2});      // dim[8]
  for (size_t o = 76; o <= 116; o += 4) out.push_back({Field::kFloat, o, 4});   // pixdim..scl
  for (size_t o = 256; o <= 324; o += 4) out.push_back({Field::kFloat, o, 4});  // quatern, srow
  return out;
}

bool long_form_vr(const std::string& vr) {
  static const char* kLong[] = {"OB", "OW", "OF", "OD", "OL", "OV", "SQ",
                                "UT", "UN", "UC", "UR", "SV", "UV"};
  return std::any_of(std::begin(kLong), std::end(kLong), [&](const char* v) { return vr == v; });
}

// DICOM: the length and value of tags the reader depends on, found by their byte pattern.
std::vector<Field> dicom_fields(const std::string& d) {
  static const uint16_t kTags[][2] = {
      {0x0028, 0x0010}, {0x0028, 0x0011}, {0x0028, 0x0100}, {0x0028, 0x0101}, {0x0028, 0x0102},
      {0x0028, 0x0103}, {0x0028, 0x0002}, {0x0028, 0x0030}, {0x0020, 0x0032}, {0x0020, 0x0037},
      {0x0028, 0x1052}, {0x0028, 0x1053}, {0x7fe0, 0x0010}, {0x0018, 0x0050}, {0x0028, 0x0008},
      {0x0002, 0x0010}, {0x0020, 0x000e}, {0x0008, 0x0060}, {0x0028, 0x0004}, {0x0008, 0x0016}};
  std::vector<Field> out;
  for (const auto& tag : kTags) {
    const char pattern[4] = {static_cast<char>(tag[0] & 0xff), static_cast<char>(tag[0] >> 8),
                             static_cast<char>(tag[1] & 0xff), static_cast<char>(tag[1] >> 8)};
    const size_t at = d.find(std::string(pattern, 4), 128);
    if (at == std::string::npos || at + 12 > d.size()) continue;
    const std::string vr = d.substr(at + 4, 2);
    const bool explicit_vr = std::isupper(static_cast<unsigned char>(vr[0])) &&
                             std::isupper(static_cast<unsigned char>(vr[1]));
    const bool long_len = !explicit_vr || long_form_vr(vr);
    const size_t len_at = explicit_vr ? (long_len ? at + 8 : at + 6) : at + 4;
    const size_t width = long_len ? 4 : 2;
    out.push_back({Field::kInt, len_at, width});
    size_t len = 0;
    for (size_t b = 0; b < width; ++b)
      len |= static_cast<size_t>(static_cast<unsigned char>(d[len_at + b])) << (8 * b);
    const size_t value_at = len_at + width;
    if (len == 0 || len > 64 || value_at + len > d.size()) continue;
    const bool binary = vr == "US" || vr == "SS" || vr == "UL" || vr == "SL" || !explicit_vr;
    out.push_back({binary ? Field::kInt : Field::kFixedText, value_at,
                   binary ? std::min<size_t>(len, 4) : len});
  }
  return out;
}

// One reader under test: the path it is given and the files whose bytes are mutated.
struct FuzzCase {
  std::string name;
  fs::path read_path;
  std::vector<fs::path> files;
  std::function<Volume(const fs::path&)> read;
  std::function<std::vector<Field>(const std::string&)> fields;
  bool gzip_layer = false;  // half the mutations go to the inflated bytes, then recompress
};

struct Outcome {
  int accepted = 0;
  int rejected = 0;
};

// Calls the reader on the current files; anything but a Volume or colonflat::Error is a failure.
void check_one(const FuzzCase& c, Outcome& outcome, const std::string& context,
               const std::string& input, const fs::path& input_name) {
  std::string failure;
  try {
    const Volume v = c.read(c.read_path);
    if (v.voxels().size() == v.geometry().voxel_count())
      ++outcome.accepted;
    else
      failure = "returned " + std::to_string(v.voxels().size()) + " voxels for " +
                std::to_string(v.geometry().voxel_count());
  } catch (const Error&) {
    ++outcome.rejected;
  } catch (const std::exception& e) {
    failure = std::string("threw a non-colonflat exception: ") + e.what();
  } catch (...) {
    failure = "threw a non-std exception";
  }
  if (failure.empty()) return;
  const fs::path repro = fs::temp_directory_path() /
                         ("colonflat-fuzz-repro-" + c.name + "-" + input_name.filename().string());
  write_bytes(repro, input);
  ADD_FAILURE() << c.name << " " << context << ": " << failure << "; input saved to " << repro;
}

std::string mutate_file(Mutator& m, const FuzzCase& c, const std::string& original,
                        const std::vector<Field>& fields, std::string& what) {
  if (c.gzip_layer && m.below(2) == 0) {
    const std::string inflated = gunzip(original);
    what += "(inflated) ";
    return gzip(m.mutate(inflated, c.fields(inflated), what));
  }
  return m.mutate(original, fields, what);
}

void run_fuzz(const FuzzCase& c, uint64_t seed) {
  std::vector<std::string> originals;
  std::vector<std::vector<Field>> fields;
  for (const auto& f : c.files) {
    originals.push_back(read_bytes(f));
    fields.push_back(c.fields(originals.back()));
  }
  ASSERT_NO_THROW(c.read(c.read_path)) << c.name << ": the unmutated seed must read";
  Mutator m(seed);
  Outcome outcome;
  for (int it = 0; it < kIterations; ++it) {
    const size_t idx = m.below(c.files.size());
    std::string what;
    const std::string mutated = mutate_file(m, c, originals[idx], fields[idx], what);
    write_bytes(c.files[idx], mutated);
    check_one(c, outcome,
              "iteration " + std::to_string(it) + " of " + c.files[idx].filename().string() + " (" +
                  what + ")",
              mutated, c.files[idx]);
    write_bytes(c.files[idx], originals[idx]);
  }
  std::cout << "[   fuzz   ] " << c.name << ": " << outcome.accepted << " accepted, "
            << outcome.rejected << " rejected\n";
  EXPECT_EQ(outcome.accepted + outcome.rejected, kIterations);
}

Volume read_nifti_small(const fs::path& p) { return read_nifti(p, fuzz_limits()); }
Volume read_metaimage_small(const fs::path& p) { return read_metaimage(p, fuzz_limits()); }
Volume read_dicom_small(const fs::path& p) { return read_dicom_series(p, fuzz_limits()); }

TEST(ReaderFuzz, NiftiUncompressed) {
  testing::TempDir dir;
  write_nifti(testing::make_test_volume(), dir / "scan.nii");
  run_fuzz({"nii", dir / "scan.nii", {dir / "scan.nii"}, read_nifti_small, nifti_fields}, 1);
}

TEST(ReaderFuzz, NiftiGzip) {
  testing::TempDir dir;
  write_nifti(testing::make_test_volume(), dir / "scan.nii.gz");
  run_fuzz(
      {"nii.gz", dir / "scan.nii.gz", {dir / "scan.nii.gz"}, read_nifti_small, nifti_fields, true},
      2);
}

TEST(ReaderFuzz, MetaImageMha) {
  testing::TempDir dir;
  write_metaimage(testing::make_test_volume(), dir / "scan.mha");
  run_fuzz({"mha", dir / "scan.mha", {dir / "scan.mha"}, read_metaimage_small, metaimage_fields},
           3);
}

TEST(ReaderFuzz, MetaImageCompressedMha) {
  testing::TempDir dir;
  write_metaimage(testing::make_test_volume(), dir / "scan.mha", true);
  run_fuzz({"zmha", dir / "scan.mha", {dir / "scan.mha"}, read_metaimage_small, metaimage_fields},
           4);
}

TEST(ReaderFuzz, MetaImageMhdRaw) {
  testing::TempDir dir;
  write_metaimage(testing::make_test_volume(), dir / "scan.mhd");
  run_fuzz({"mhd",
            dir / "scan.mhd",
            {dir / "scan.mhd", dir / "scan.raw"},
            read_metaimage_small,
            metaimage_fields},
           5);
}

TEST(ReaderFuzz, DicomSeries) {
  // DCMTK logs every parse problem to stderr; thousands of mutated slices would flood the log.
  OFLog::configure(OFLogger::FATAL_LOG_LEVEL);
  testing::TempDir dir;
  write_dicom_series(testing::make_test_volume(6, 5, 3), dir / "series");
  std::vector<fs::path> slices;
  for (const auto& e : fs::recursive_directory_iterator(dir / "series"))
    if (e.is_regular_file()) slices.push_back(e.path());
  std::sort(slices.begin(), slices.end());
  ASSERT_EQ(slices.size(), 3u);
  run_fuzz({"dicom", dir / "series", slices, read_dicom_small, dicom_fields}, 6);
}

}  // namespace
}  // namespace colonflat
