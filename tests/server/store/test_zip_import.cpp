// Unpacking uploaded zips: the files arrive, and unsafe names, links, bombs and garbage are
// refused leaving nothing behind. The archives are made here with libzip.
#include "server/store/zip_import.hpp"

#include <gtest/gtest.h>
#include <zip.h>

#include <fstream>

#include "core/common/errors.hpp"
#include "tests/support/temp_dir.hpp"

namespace colonflat::server {
namespace {
namespace fs = std::filesystem;

// Writes a zip with the given (name, content) entries; `link` adds a Unix symlink entry.
void make_zip(const fs::path& path, const std::vector<std::pair<std::string, std::string>>& files,
              const std::string& link = "") {
  int error = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &error);
  ASSERT_NE(z, nullptr);
  std::vector<std::string> keep;  // libzip reads the buffers at close
  keep.reserve(files.size() + 1);
  for (const auto& [name, content] : files) {
    keep.push_back(content);
    zip_source_t* src = zip_source_buffer(z, keep.back().data(), keep.back().size(), 0);
    ASSERT_GE(zip_file_add(z, name.c_str(), src, ZIP_FL_ENC_UTF_8), 0) << name;
  }
  if (!link.empty()) {
    keep.push_back("/etc/passwd");
    zip_source_t* src = zip_source_buffer(z, keep.back().data(), keep.back().size(), 0);
    const zip_int64_t i = zip_file_add(z, link.c_str(), src, 0);
    zip_file_set_external_attributes(z, zip_uint64_t(i), 0, ZIP_OPSYS_UNIX, (0120777u) << 16);
  }
  ASSERT_EQ(zip_close(z), 0);
}

TEST(ZipImport, UnpacksASeriesKeepingItsFolders) {
  testing::TempDir tmp;
  make_zip(tmp.path() / "a.zip", {{"series/IM0001.dcm", "one"}, {"series/IM0002.dcm", "two"}});
  EXPECT_EQ(unpack_zip(tmp.path() / "a.zip", tmp.path() / "out"), 2);
  std::ifstream in(tmp.path() / "out" / "series" / "IM0002.dcm");
  std::string text;
  in >> text;
  EXPECT_EQ(text, "two");
}

TEST(ZipImport, EntriesThatWouldEscapeAreRefused) {
  testing::TempDir tmp;
  for (const std::string bad : {"../evil.dcm", "/etc/evil", "a/../../evil", "a\\..\\evil"}) {
    make_zip(tmp.path() / "bad.zip", {{"ok.dcm", "x"}, {bad, "x"}});
    EXPECT_THROW(unpack_zip(tmp.path() / "bad.zip", tmp.path() / "out"), InvalidInputError) << bad;
    EXPECT_FALSE(fs::exists(tmp.path() / "out")) << bad;
    EXPECT_FALSE(fs::exists(tmp.path() / "evil.dcm"));
  }
  make_zip(tmp.path() / "link.zip", {{"ok.dcm", "x"}}, "link");
  EXPECT_THROW(unpack_zip(tmp.path() / "link.zip", tmp.path() / "out"), InvalidInputError);
}

TEST(ZipImport, BombsAndOversizedArchivesAreRefused) {
  testing::TempDir tmp;
  make_zip(tmp.path() / "bomb.zip", {{"zeros.dcm", std::string(20 << 20, '\0')}});
  try {
    unpack_zip(tmp.path() / "bomb.zip", tmp.path() / "out");
    ADD_FAILURE() << "a 1000:1 archive was unpacked";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("zip bomb"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp.path() / "out"));
  make_zip(tmp.path() / "many.zip", {{"a", "1"}, {"b", "2"}, {"c", "3"}});
  ZipLimits few;
  few.max_entries = 2;
  EXPECT_THROW(unpack_zip(tmp.path() / "many.zip", tmp.path() / "out", few), InvalidInputError);
  ZipLimits small;
  small.max_total_bytes = 2;
  EXPECT_THROW(unpack_zip(tmp.path() / "many.zip", tmp.path() / "out", small), InvalidInputError);
}

TEST(ZipImport, GarbageIsNotAZip) {
  testing::TempDir tmp;
  std::ofstream(tmp.path() / "x.zip") << "PK but not really";
  EXPECT_THROW(unpack_zip(tmp.path() / "x.zip", tmp.path() / "out"), InvalidInputError);
}

TEST(ZipImport, SafeNames) {
  EXPECT_TRUE(safe_entry_name("a/b/c.dcm"));
  EXPECT_TRUE(safe_entry_name("dir/"));
  for (const std::string bad : {"", "/a", "../a", "a/../b", "a/./b", "a//b", "c:/x", "a\\b"})
    EXPECT_FALSE(safe_entry_name(bad)) << bad;
}

}  // namespace
}  // namespace colonflat::server
