#include "core/io/metaimage.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/common/errors.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/volumes.hpp"

namespace colonflat {
namespace {

namespace fs = std::filesystem;
using testing::make_test_volume;
using testing::TempDir;

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string zlib_compress(const std::string& data) {
  uLongf size = compressBound(static_cast<uLong>(data.size()));
  std::string out(size, '\0');
  EXPECT_EQ(compress(reinterpret_cast<Bytef*>(out.data()), &size,
                     reinterpret_cast<const Bytef*>(data.data()), static_cast<uLong>(data.size())),
            Z_OK);
  out.resize(size);
  return out;
}

// Little-endian int16 bytes of `values`.
std::string le_shorts(const std::vector<int16_t>& values) {
  std::string out;
  for (const int16_t v : values) {
    const auto u = static_cast<uint16_t>(v);
    out += static_cast<char>(u & 0xff);
    out += static_cast<char>(u >> 8);
  }
  return out;
}

// A small valid header (3×4×5 MET_SHORT in data.raw) whose fields a test can replace or drop.
class Header {
 public:
  Header& set(const std::string& key, const std::string& value) {
    for (auto& [k, v] : fields_) {
      if (k == key) {
        v = value;
        return *this;
      }
    }
    fields_.insert(fields_.end() - 1, {key, value});  // ElementDataFile stays last
    return *this;
  }
  Header& erase(const std::string& key) {
    std::erase_if(fields_, [&](const auto& kv) { return kv.first == key; });
    return *this;
  }
  [[nodiscard]] std::string str() const {
    std::string out;
    for (const auto& [k, v] : fields_) out += k + " = " + v + "\n";
    return out;
  }

 private:
  std::vector<std::pair<std::string, std::string>> fields_ = {
      {"ObjectType", "Image"},      {"NDims", "3"},
      {"DimSize", "3 4 5"},         {"ElementSpacing", "1 1 1"},
      {"ElementType", "MET_SHORT"}, {"ElementDataFile", "data.raw"}};
};

constexpr size_t kVoxels = 3 * 4 * 5;

std::string default_raw() {
  std::vector<int16_t> v(kVoxels);
  for (size_t n = 0; n < kVoxels; ++n) v[n] = static_cast<int16_t>(n * 10 - 300);
  return le_shorts(v);
}

// Writes `header` as scan.mhd and `raw` as data.raw; returns the header path.
fs::path write_mhd(const TempDir& dir, const Header& header,
                   const std::string& raw = default_raw()) {
  write_bytes(dir / "data.raw", raw);
  write_bytes(dir / "scan.mhd", header.str());
  return dir / "scan.mhd";
}

// Runs `f`, expecting exactly exception type E with every `needles` entry in what().
template <class E, class F>
void expect_error(F&& f, std::initializer_list<std::string> needles) {
  try {
    f();
    ADD_FAILURE() << "no exception thrown";
  } catch (const E& e) {
    for (const auto& n : needles)
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos)
          << "'" << n << "' not in: " << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

template <class F>
void expect_invalid(F&& f, std::initializer_list<std::string> needles) {
  expect_error<InvalidInputError>(std::forward<F>(f), needles);
}

void expect_same_volume(const Volume& a, const Volume& b) {
  EXPECT_TRUE(a.geometry().approx_equal(b.geometry(), 1e-9));
  EXPECT_TRUE(a.geometry().direction.isApprox(b.geometry().direction, 1e-12));
  ASSERT_EQ(a.voxels().size(), b.voxels().size());
  EXPECT_TRUE(std::equal(a.voxels().begin(), a.voxels().end(), b.voxels().begin()));
}

// ---------------------------------------------------------------------------------------------
// Round trips

TEST(MetaImage, RoundTripMhdRaw) {
  TempDir dir;
  const Volume v = make_test_volume();
  write_metaimage(v, dir / "scan.mhd");
  ASSERT_TRUE(fs::exists(dir / "scan.raw"));
  EXPECT_EQ(fs::file_size(dir / "scan.raw"), v.voxels().size() * 2);
  EXPECT_NE(read_bytes(dir / "scan.mhd").find("ElementDataFile = scan.raw\n"), std::string::npos);
  expect_same_volume(read_metaimage(dir / "scan.mhd"), v);
}

TEST(MetaImage, RoundTripMhaInline) {
  TempDir dir;
  const Volume v = make_test_volume(9, 3, 6);
  write_metaimage(v, dir / "scan.mha");
  const std::string text = read_bytes(dir / "scan.mha");
  EXPECT_NE(text.find("ElementType = MET_SHORT\n"), std::string::npos);
  EXPECT_NE(text.find("ElementDataFile = LOCAL\n"), std::string::npos);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
  expect_same_volume(read_metaimage(dir / "scan.mha"), v);
}

TEST(MetaImage, RoundTripCompressedMhaAndMhd) {
  TempDir dir;
  const Volume v = make_test_volume(16, 11, 7);
  write_metaimage(v, dir / "a.mha", true);
  write_metaimage(v, dir / "b.mhd", true);
  ASSERT_TRUE(fs::exists(dir / "b.zraw"));
  EXPECT_LT(fs::file_size(dir / "b.zraw"), v.voxels().size() * 2);
  EXPECT_NE(read_bytes(dir / "a.mha").find("CompressedData = True\n"), std::string::npos);
  expect_same_volume(read_metaimage(dir / "a.mha"), v);
  expect_same_volume(read_metaimage(dir / "b.mhd"), v);
}

TEST(MetaImage, WriterReplacesExistingFileAndLeavesNoTemporaries) {
  TempDir dir;
  write_metaimage(make_test_volume(2, 2, 2), dir / "scan.mhd");
  const Volume v = make_test_volume();
  write_metaimage(v, dir / "scan.mhd");
  expect_same_volume(read_metaimage(dir / "scan.mhd"), v);
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
}

TEST(MetaImage, WriterRejectsOtherExtensions) {
  TempDir dir;
  expect_invalid([&] { write_metaimage(make_test_volume(), dir / "scan.nii"); }, {".mha or .mhd"});
}

// ---------------------------------------------------------------------------------------------
// Hand-written headers

TEST(MetaImage, BigEndianUShortWithHeaderSizeOriginAndTransformMatrix) {
  TempDir dir;
  // Axis i points along +y (LPS), axis j along -x, axis k along +z.
  Header h;
  h.set("ElementType", "MET_USHORT")
      .set("BinaryDataByteOrderMSB", "True")
      .set("HeaderSize", "16")
      .set("Origin", "10 20 30")
      .set("ElementSpacing", "0.5 2 3")
      .set("TransformMatrix", "0 1 0  -1 0 0  0 0 1")
      .set("AnatomicalOrientation", "PRI");
  std::string raw(16, 'x');  // the 16 bytes HeaderSize skips
  for (size_t n = 0; n < kVoxels; ++n) {
    const uint16_t value = n == 0 ? 40000 : static_cast<uint16_t>(1000 + n);
    raw += static_cast<char>(value >> 8);
    raw += static_cast<char>(value & 0xff);
  }
  const Volume v = read_metaimage(write_mhd(dir, h, raw));
  ASSERT_EQ(v.dims(), (std::array<int64_t, 3>{3, 4, 5}));
  EXPECT_EQ(v.at(0, 0, 0), 32767);  // 40000 clamped to int16
  EXPECT_EQ(v.at(1, 2, 3), 1000 + 1 + 3 * 2 + 12 * 3);
  // (1, 2, 3) → origin + 1·0.5·(0,1,0) + 2·2·(-1,0,0) + 3·3·(0,0,1), by hand.
  const Eigen::Vector3d p = v.geometry().index_to_lps({1, 2, 3});
  EXPECT_NEAR(p.x(), 6.0, 1e-12);
  EXPECT_NEAR(p.y(), 20.5, 1e-12);
  EXPECT_NEAR(p.z(), 39.0, 1e-12);
}

TEST(MetaImage, HeaderSizeMinusOneReadsDataAtEndOfFile) {
  TempDir dir;
  Header h;
  h.set("HeaderSize", "-1").set("Position", "1 2 3");
  const Volume v = read_metaimage(write_mhd(dir, h, "some prefix bytes" + default_raw()));
  EXPECT_EQ(v.at(0, 0, 0), -300);
  EXPECT_EQ(v.at(2, 3, 4), static_cast<int16_t>((kVoxels - 1) * 10 - 300));
  EXPECT_EQ(v.geometry().origin, Eigen::Vector3d(1, 2, 3));
}

TEST(MetaImage, LocalDataWithElementSizeFallbackAndNDims4) {
  TempDir dir;
  Header h;
  h.erase("ElementSpacing")
      .set("NDims", "4")
      .set("DimSize", "3 4 5 1")
      .set("ElementSize", "0.5 0.6 0.7 1")
      .set("ElementDataFile", "LOCAL");
  write_bytes(dir / "scan.mha", h.str() + default_raw());
  const Volume v = read_metaimage(dir / "scan.mha");
  EXPECT_TRUE(v.geometry().spacing.isApprox(Eigen::Vector3d(0.5, 0.6, 0.7)));
  EXPECT_EQ(v.at(1, 0, 0), -290);
}

TEST(MetaImage, DataFileMayBeInASubfolderOrAbsolute) {
  TempDir dir;
  fs::create_directory(dir / "sub");
  write_bytes(dir / "sub" / "voxels.raw", default_raw());
  write_bytes(dir / "rel.mhd", Header().set("ElementDataFile", "sub/voxels.raw").str());
  EXPECT_EQ(read_metaimage(dir / "rel.mhd").at(1, 0, 0), -290);
  const std::string absolute = (dir / "sub" / "voxels.raw").string();
  write_bytes(dir / "abs.mhd", Header().set("ElementDataFile", absolute).str());
  EXPECT_EQ(read_metaimage(dir / "abs.mhd").at(2, 0, 0), -280);
}

TEST(MetaImage, CrLfLinesAndCaseInsensitiveKeys) {
  TempDir dir;
  const std::string text =
      "objecttype = Image\r\nNDIMS = 3\r\nDimSize = 3 4 5\r\nElementType = met_short\r\n"
      "ElementDataFile = local\r\n";
  write_bytes(dir / "scan.mha", text + default_raw());
  EXPECT_EQ(read_metaimage(dir / "scan.mha").at(2, 0, 0), -280);
}

TEST(MetaImage, FloatDataIsRoundedAndClamped) {
  TempDir dir;
  const std::vector<float> values = {1.4f, 1.6f, -2.5f, 1e9f, -1e9f, std::nanf("")};
  std::string raw(values.size() * 4, '\0');
  std::memcpy(raw.data(), values.data(), raw.size());
  Header h;
  h.set("DimSize", "6 1 1").set("ElementType", "MET_FLOAT");
  const Volume v = read_metaimage(write_mhd(dir, h, raw));
  const std::vector<int16_t> expected = {1, 2, -3, 32767, -32768, 0};
  EXPECT_EQ(std::vector<int16_t>(v.voxels().begin(), v.voxels().end()), expected);
}

TEST(MetaImage, ReadsEveryElementType) {
  TempDir dir;
  auto read_one = [&](const char* type, const std::string& raw) {
    Header h;
    h.set("DimSize", "2 1 1").set("ElementType", type);
    const Volume v = read_metaimage(write_mhd(dir, h, raw));
    return std::pair<int, int>(v.voxels()[0], v.voxels()[1]);
  };
  auto bytes = [](auto a, auto b) {
    std::string s(sizeof a * 2, '\0');
    std::memcpy(s.data(), &a, sizeof a);
    std::memcpy(s.data() + sizeof a, &b, sizeof b);
    return s;
  };
  EXPECT_EQ(read_one("MET_UCHAR", bytes(uint8_t{200}, uint8_t{0})), std::pair(200, 0));
  EXPECT_EQ(read_one("MET_CHAR", bytes(int8_t{-5}, int8_t{7})), std::pair(-5, 7));
  EXPECT_EQ(read_one("MET_SHORT", bytes(int16_t{-1024}, int16_t{3071})), std::pair(-1024, 3071));
  EXPECT_EQ(read_one("MET_USHORT", bytes(uint16_t{65535}, uint16_t{5})), std::pair(32767, 5));
  EXPECT_EQ(read_one("MET_INT", bytes(int32_t{-70000}, int32_t{-1000})), std::pair(-32768, -1000));
  EXPECT_EQ(read_one("MET_UINT", bytes(uint32_t{4000000000u}, uint32_t{12})), std::pair(32767, 12));
  EXPECT_EQ(read_one("MET_DOUBLE", bytes(-0.5, 99.5)), std::pair(-1, 100));
}

TEST(MetaImage, ReadsCompressedDataWithoutCompressedDataSize) {
  TempDir dir;
  Header h;
  h.set("CompressedData", "True").set("ElementDataFile", "LOCAL");
  write_bytes(dir / "scan.mha", h.str() + zlib_compress(default_raw()));
  EXPECT_EQ(read_metaimage(dir / "scan.mha").at(1, 1, 1), -140);  // voxel 16
}

// ---------------------------------------------------------------------------------------------
// Bad input: each class throws the documented type and says what is wrong.

TEST(MetaImageErrors, MissingFile) {
  TempDir dir;
  expect_error<IoError>([&] { read_metaimage(dir / "nope.mhd"); }, {"nope.mhd", "No such file"});
}

TEST(MetaImageErrors, MissingRawFile) {
  TempDir dir;
  const fs::path hdr = write_mhd(dir, Header());
  fs::remove(dir / "data.raw");
  expect_error<IoError>([&] { read_metaimage(hdr); }, {"data.raw", "ElementDataFile", "scan.mhd"});
}

TEST(MetaImageErrors, RawFileIsADirectory) {
  TempDir dir;
  const fs::path hdr = write_mhd(dir, Header().set("ElementDataFile", "sub"));
  fs::create_directory(dir / "sub");
  expect_error<IoError>([&] { read_metaimage(hdr); }, {"not a regular file"});
}

TEST(MetaImageErrors, TruncatedRawData) {
  TempDir dir;
  const fs::path hdr = write_mhd(dir, Header(), default_raw().substr(0, 100));
  expect_invalid([&] { read_metaimage(hdr); }, {"data.raw", "truncated", "120 bytes needed"});
}

TEST(MetaImageErrors, TruncatedLocalData) {
  TempDir dir;
  write_bytes(dir / "scan.mha", Header().set("ElementDataFile", "LOCAL").str() + "abc");
  expect_invalid([&] { read_metaimage(dir / "scan.mha"); }, {"truncated"});
}

TEST(MetaImageErrors, HugeDimsWithSmallFileFailBeforeAllocating) {
  TempDir dir;
  // 1.6e9 voxels pass the default limits; the size check must fire before a 3 GiB allocation.
  const fs::path hdr = write_mhd(dir, Header().set("DimSize", "2048 2048 400"));
  expect_invalid([&] { read_metaimage(hdr); }, {"truncated"});
}

TEST(MetaImageErrors, WrongNDims) {
  TempDir dir;
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("NDims", "2"))); },
                 {"scan.mhd", "NDims", "is 2", "3D"});
  expect_invalid(
      [&] { read_metaimage(write_mhd(dir, Header().set("NDims", "4").set("DimSize", "3 4 5 2"))); },
      {"4D"});
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().erase("NDims"))); },
                 {"NDims is missing"});
}

TEST(MetaImageErrors, DimSizeCountMismatch) {
  TempDir dir;
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("DimSize", "3 4"))); },
                 {"scan.mhd", "DimSize has 2 values, NDims is 3"});
  expect_invalid(
      [&] { read_metaimage(write_mhd(dir, Header().set("TransformMatrix", "1 0 0 0 1 0 0 0"))); },
      {"TransformMatrix has 8 values, NDims 3 needs 9"});
}

TEST(MetaImageErrors, ZeroNegativeAndAbsurdDims) {
  TempDir dir;
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("DimSize", "3 0 5"))); },
                 {"dimension j is 0"});
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("DimSize", "-3 4 5"))); },
                 {"dimension i is -3"});
  expect_invalid(
      [&] { read_metaimage(write_mhd(dir, Header().set("DimSize", "100000 100000 100000"))); },
      {"above the limit"});
  VolumeLimits wide;
  wide.max_dim = 1 << 20;
  expect_invalid(
      [&] {
        read_metaimage(write_mhd(dir, Header().set("DimSize", "100000 100000 100000")), wide);
      },
      {"voxels exceed the limit"});
  expect_invalid(
      [&] { read_metaimage(write_mhd(dir, Header().set("DimSize", "99999999999999999999 1 1"))); },
      {"out of range"});
}

TEST(MetaImageErrors, NonNumericValues) {
  TempDir dir;
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("ElementSpacing", "1 abc 1"))); },
                 {"line 4", "ElementSpacing", "'abc' is not a number"});
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("DimSize", "3 4.5 5"))); },
                 {"'4.5' is not an integer"});
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("Offset", "1 2 nan"))); },
                 {"origin is not finite"});
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("ElementSpacing", "1 0 1"))); },
                 {"spacing along j"});
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("CompressedData", "maybe"))); },
                 {"CompressedData", "expected True or False"});
}

TEST(MetaImageErrors, NonOrthonormalTransformMatrix) {
  TempDir dir;
  expect_invalid(
      [&] { read_metaimage(write_mhd(dir, Header().set("TransformMatrix", "1 0 0 1 0 0 0 0 1"))); },
      {"orthonormal"});
}

TEST(MetaImageErrors, UnknownElementType) {
  TempDir dir;
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("ElementType", "MET_LONG"))); },
                 {"ElementType", "'MET_LONG' is not supported"});
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().erase("ElementType"))); },
                 {"ElementType is missing"});
}

TEST(MetaImageErrors, ChannelsOtherThanOne) {
  TempDir dir;
  expect_invalid(
      [&] { read_metaimage(write_mhd(dir, Header().set("ElementNumberOfChannels", "3"))); },
      {"ElementNumberOfChannels", "is 3", "single-channel"});
}

TEST(MetaImageErrors, UnsupportedLayouts) {
  TempDir dir;
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("ElementDataFile", "LIST"))); },
                 {"LIST", "not supported"});
  expect_invalid(
      [&] {
        read_metaimage(write_mhd(dir, Header().set("ElementDataFile", "slice%03d.raw 1 5 1")));
      },
      {"pattern", "not supported"});
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("BinaryData", "False"))); },
                 {"ASCII"});
  expect_invalid([&] { read_metaimage(write_mhd(dir, Header().set("ObjectType", "Mesh"))); },
                 {"ObjectType", "Mesh"});
  expect_invalid(
      [&] {
        read_metaimage(
            write_mhd(dir, Header().set("CompressedData", "True").set("HeaderSize", "-1")));
      },
      {"CompressedDataSize"});
}

class MetaImageCompressedErrors : public ::testing::Test {
 protected:
  // scan.mha: the default 3×4×5 header, compressed, followed by `stream`.
  fs::path write(const std::string& stream) {
    Header h;
    h.set("CompressedData", "True").set("ElementDataFile", "LOCAL");
    write_bytes(dir_ / "scan.mha", h.str() + stream);
    return dir_ / "scan.mha";
  }
  TempDir dir_;
};

TEST_F(MetaImageCompressedErrors, CorruptStream) {
  std::string z = zlib_compress(default_raw());
  for (size_t n = 2; n < z.size(); ++n) z[n] = static_cast<char>(z[n] ^ 0x5a);
  expect_invalid([&] { read_metaimage(write(z)); }, {"scan.mha", "corrupt"});
  expect_invalid([&] { read_metaimage(write(std::string(100, 'Q'))); }, {"corrupt"});
}

TEST_F(MetaImageCompressedErrors, StreamTooShort) {
  expect_invalid([&] { read_metaimage(write(zlib_compress(default_raw().substr(0, 50)))); },
                 {"ends early", "inflated 50 of the 120 bytes"});
  const std::string z = zlib_compress(default_raw());
  expect_invalid([&] { read_metaimage(write(z.substr(0, z.size() / 2))); }, {"ends early"});
  expect_invalid([&] { read_metaimage(write(z.substr(0, z.size() - 2))); }, {"end-of-stream"});
}

TEST_F(MetaImageCompressedErrors, StreamInflatesToMoreThanExpected) {
  expect_invalid([&] { read_metaimage(write(zlib_compress(default_raw() + "x"))); },
                 {"inflates to more than the 120 bytes"});
}

TEST_F(MetaImageCompressedErrors, ZlibBombIsCutOffAtTheExpectedSize) {
  // 256 MiB of zeros in a ~256 KiB stream, for a 120-byte image: must stop after 120 bytes.
  z_stream z{};
  ASSERT_EQ(deflateInit(&z, 9), Z_OK);
  std::string zeros(1 << 20, '\0'), out;
  std::vector<char> buf(1 << 16);
  for (int n = 0; n < 256; ++n) {
    z.next_in = reinterpret_cast<Bytef*>(zeros.data());
    z.avail_in = static_cast<uInt>(zeros.size());
    const int flush = n == 255 ? Z_FINISH : Z_NO_FLUSH;
    do {
      z.next_out = reinterpret_cast<Bytef*>(buf.data());
      z.avail_out = static_cast<uInt>(buf.size());
      deflate(&z, flush);
      out.append(buf.data(), buf.size() - z.avail_out);
    } while (z.avail_out == 0);
  }
  deflateEnd(&z);
  expect_invalid([&] { read_metaimage(write(out)); }, {"inflates to more than"});
}

TEST_F(MetaImageCompressedErrors, CompressedDataSizeBeyondFile) {
  Header h;
  h.set("CompressedData", "True")
      .set("CompressedDataSize", "100000")
      .set("ElementDataFile", "LOCAL");
  write_bytes(dir_ / "scan.mha", h.str() + zlib_compress(default_raw()));
  expect_invalid([&] { read_metaimage(dir_ / "scan.mha"); }, {"truncated", "100000 bytes needed"});
}

TEST_F(MetaImageCompressedErrors, StreamTooShortForDimsIsRejectedBeforeAllocating) {
  Header h;
  h.set("DimSize", "2048 2048 400").set("CompressedData", "True").set("ElementDataFile", "LOCAL");
  write_bytes(dir_ / "scan.mha", h.str() + zlib_compress(default_raw()));
  expect_invalid([&] { read_metaimage(dir_ / "scan.mha"); }, {"too short"});
}

TEST(MetaImageErrors, HeaderWithoutElementDataFile) {
  TempDir dir;
  write_bytes(dir / "scan.mhd", Header().erase("ElementDataFile").str());
  expect_invalid([&] { read_metaimage(dir / "scan.mhd"); }, {"scan.mhd", "no ElementDataFile"});
  write_bytes(dir / "empty.mhd", "");
  expect_invalid([&] { read_metaimage(dir / "empty.mhd"); }, {"no ElementDataFile"});
}

TEST(MetaImageErrors, ElementDataFileBeyondFirstMegabyte) {
  TempDir dir;
  std::string text;
  while (text.size() < (3u << 19)) text += "Comment = padding padding padding padding\n";
  write_bytes(dir / "scan.mhd", text + Header().str());
  expect_invalid([&] { read_metaimage(dir / "scan.mhd"); }, {"first 1 MiB"});
}

TEST(MetaImageErrors, OverlongHeaderLine) {
  TempDir dir;
  write_bytes(dir / "scan.mhd", "Comment = " + std::string(70000, 'a') + "\n" + Header().str());
  expect_invalid([&] { read_metaimage(dir / "scan.mhd"); }, {"line 1", "64 KiB"});
}

TEST(MetaImageErrors, BinaryGarbageAsHeader) {
  TempDir dir;
  std::string garbage(4096, '\0');
  uint32_t x = 12345;
  for (char& c : garbage) c = static_cast<char>((x = x * 1664525u + 1013904223u) >> 24);
  write_bytes(dir / "scan.mha", garbage);
  expect_invalid([&] { read_metaimage(dir / "scan.mha"); }, {"scan.mha", "line 1"});
  write_bytes(dir / "text.mha", "this is not a header\n");
  expect_invalid([&] { read_metaimage(dir / "text.mha"); }, {"expected 'Key = Value'"});
  write_bytes(dir / "key.mha", "Dim Size = 3\n");
  expect_invalid([&] { read_metaimage(dir / "key.mha"); }, {"'Dim Size' is not a MetaImage key"});
}

}  // namespace
}  // namespace colonflat
