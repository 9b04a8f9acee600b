// flat-<id>.ply: what is written is read back bit for bit, and damaged files are refused clearly.
#include "core/study/flat_mesh_file.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat {
namespace {
namespace fs = std::filesystem;

FlatMeshFile two_triangles() {
  FlatMeshFile m;
  m.width_mm = 10.5;
  m.height_mm = 1203.25;
  m.position_lps = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0.5f}};
  m.uv = {{0, 0}, {10.5f, 0}, {0, 1203.25f}, {10.5f, 1203.25f}};
  m.arclength_mm = {0, 0, 1203, 1203};
  m.qc = {1, 1.01f, 1.02f, 1.5f};
  m.log_area = {0, -0.1f, 0.2f, -3};
  m.triangles = {{0, 1, 2}, {1, 3, 2}};
  return m;
}

void expect_refused(const std::string& bytes, const std::string& needle) {
  testing::TempDir tmp;
  const fs::path p = tmp.path() / "flat.ply";
  std::ofstream(p, std::ios::binary) << bytes;
  try {
    (void)read_flat_mesh(p);
    ADD_FAILURE() << "accepted: " << needle;
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(FlatMeshFile, RoundTripsExactly) {
  testing::TempDir tmp;
  const FlatMeshFile m = two_triangles();
  write_flat_mesh(m, tmp.path() / "flat.ply");
  const FlatMeshFile r = read_flat_mesh(tmp.path() / "flat.ply");
  EXPECT_EQ(r.width_mm, m.width_mm);
  EXPECT_EQ(r.height_mm, m.height_mm);
  EXPECT_EQ(r.position_lps, m.position_lps);
  EXPECT_EQ(r.uv, m.uv);
  EXPECT_EQ(r.arclength_mm, m.arclength_mm);
  EXPECT_EQ(r.qc, m.qc);
  EXPECT_EQ(r.log_area, m.log_area);
  EXPECT_EQ(r.triangles, m.triangles);
}

TEST(FlatMeshFile, WritesNothingForInconsistentArrays) {
  testing::TempDir tmp;
  FlatMeshFile m = two_triangles();
  m.triangles[1][2] = 4;
  EXPECT_THROW(write_flat_mesh(m, tmp.path() / "flat.ply"), InvalidInputError);
  m = two_triangles();
  m.uv.pop_back();
  EXPECT_THROW(write_flat_mesh(m, tmp.path() / "flat.ply"), InvalidInputError);
  m = two_triangles();
  m.qc[0] = NAN;
  EXPECT_THROW(write_flat_mesh(m, tmp.path() / "flat.ply"), InvalidInputError);
  EXPECT_FALSE(fs::exists(tmp.path() / "flat.ply"));
}

TEST(FlatMeshFile, RefusesDamagedFilesSayingWhy) {
  testing::TempDir tmp;
  write_flat_mesh(two_triangles(), tmp.path() / "flat.ply");
  const std::string good = read_file_bytes(tmp.path() / "flat.ply");
  expect_refused("hello", "not a PLY file");
  expect_refused(good.substr(0, good.size() - 3), "bytes of data");
  std::string other = good;
  other.replace(other.find("colonflat-flat/1"), 16, "something-else/1");
  expect_refused(other, "not a colonflat flat mesh");
  std::string bad_index = good;
  bad_index[bad_index.size() - 4] = 9;  // the last face's last index
  expect_refused(bad_index, "names vertex");
  std::string huge = good;
  huge.replace(huge.find("element vertex 4"), 16, "element vertex 999999999999");
  expect_refused(huge, "bytes of data");
  std::string ascii = good;
  ascii.replace(ascii.find("binary_little_endian"), 20, "ascii               ");
  expect_refused(ascii, "expected binary_little_endian");
}

TEST(FlatMeshFile, MissingFileIsAnIoError) {
  EXPECT_THROW(read_flat_mesh("/nonexistent/flat.ply"), IoError);
}

}  // namespace
}  // namespace colonflat
