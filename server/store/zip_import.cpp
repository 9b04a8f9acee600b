#include "server/store/zip_import.hpp"

#include <zip.h>

#include <fstream>
#include <memory>
#include <vector>

#include "core/common/errors.hpp"

namespace colonflat::server {
namespace fs = std::filesystem;

namespace {

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct EntryCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};

// Symbolic links are stored with the Unix mode in the upper 16 bits of the external attributes.
bool is_symlink(zip_t* z, zip_uint64_t i) {
  zip_uint8_t system = 0;
  zip_uint32_t attributes = 0;
  if (zip_file_get_external_attributes(z, i, 0, &system, &attributes) != 0) return false;
  return system == ZIP_OPSYS_UNIX && ((attributes >> 16) & 0170000) == 0120000;
}

void copy_entry(zip_t* z, zip_uint64_t i, const fs::path& target, const std::string& name,
                int64_t& budget) {
  std::unique_ptr<zip_file_t, EntryCloser> in(zip_fopen_index(z, i, 0));
  if (!in) throw InvalidInputError("zip entry '" + name + "' cannot be read: " + zip_strerror(z));
  fs::create_directories(target.parent_path());
  std::ofstream out(target, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError(target.string() + ": cannot create");
  std::vector<char> buffer(1 << 16);
  for (;;) {
    const zip_int64_t n = zip_fread(in.get(), buffer.data(), buffer.size());
    if (n < 0) throw InvalidInputError("zip entry '" + name + "' is corrupt");
    if (n == 0) break;
    budget -= n;  // the real bytes, whatever the header claimed
    if (budget < 0) throw InvalidInputError("the zip unpacks to more than its size limit");
    out.write(buffer.data(), std::streamsize(n));
  }
  out.close();
  if (!out) throw IoError(target.string() + ": write failed (disk full?)");
}

}  // namespace

bool safe_entry_name(const std::string& name) {
  if (name.empty() || name.front() == '/' || name.find('\\') != std::string::npos ||
      name.find('\0') != std::string::npos || name.find(':') != std::string::npos)
    return false;
  size_t start = 0;
  while (start < name.size()) {
    size_t end = name.find('/', start);
    if (end == std::string::npos) end = name.size();
    const std::string part = name.substr(start, end - start);
    if ((part.empty() && end != name.size()) || part == "." || part == ".." || part.size() > 255)
      return false;
    start = end + 1;
  }
  return true;
}

int64_t unpack_zip(const fs::path& archive, const fs::path& dir, const ZipLimits& limits) {
  int error = 0;
  std::unique_ptr<zip_t, ZipCloser> z(
      zip_open(archive.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &error));
  if (!z) throw InvalidInputError("the upload is not a readable zip archive");
  const zip_int64_t entries = zip_get_num_entries(z.get(), 0);
  if (entries < 0 || entries > limits.max_entries)
    throw InvalidInputError("the zip has " + std::to_string(entries) + " entries, more than " +
                            std::to_string(limits.max_entries));
  int64_t declared = 0;
  for (zip_int64_t i = 0; i < entries; ++i) {
    zip_stat_t st;
    if (zip_stat_index(z.get(), zip_uint64_t(i), 0, &st) != 0)
      throw InvalidInputError("zip entry " + std::to_string(i) + " is corrupt");
    const std::string name = st.name ? st.name : "";
    if (!safe_entry_name(name) || is_symlink(z.get(), zip_uint64_t(i)))
      throw InvalidInputError("zip entry '" + name + "' would leave the study's directory");
    declared += int64_t(st.size);
    if (declared > limits.max_total_bytes)
      throw InvalidInputError("the zip unpacks to more than " +
                              std::to_string(limits.max_total_bytes) + " bytes");
  }
  const double compressed = double(std::max<std::uintmax_t>(1, fs::file_size(archive)));
  if (double(declared) / compressed > limits.max_ratio)
    throw InvalidInputError("the zip's compression ratio " +
                            std::to_string(int(double(declared) / compressed)) + ":1 is beyond " +
                            std::to_string(int(limits.max_ratio)) + ":1 (a zip bomb?)");
  int64_t budget = std::min(declared, limits.max_total_bytes), written = 0;
  try {
    for (zip_int64_t i = 0; i < entries; ++i) {
      const std::string name = zip_get_name(z.get(), zip_uint64_t(i), 0);
      if (name.back() == '/') continue;  // a directory entry
      copy_entry(z.get(), zip_uint64_t(i), dir / name, name, budget);
      ++written;
    }
  } catch (...) {
    std::error_code ec;
    fs::remove_all(dir, ec);
    throw;
  }
  return written;
}

}  // namespace colonflat::server
