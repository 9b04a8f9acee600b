#include "core/common/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/common/errors.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {

void fsync_path(const fs::path& path, bool directory) {
  int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return;  // best effort: some filesystems refuse directory fds
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

fs::path temporary_sibling(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  fs::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  return tmp;
}

void write_atomically_via(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  const fs::path tmp = temporary_sibling(path);
  try {
    write(tmp);
    fsync_path(tmp, false);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec)
      throw IoError("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
    fsync_path(path.parent_path().empty() ? fs::path(".") : path.parent_path(), true);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

void write_file_atomically(const fs::path& path, std::string_view bytes) {
  write_atomically_via(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot create " + tmp.string() + ": " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError("cannot write " + tmp.string() + " (disk full?)");
  });
}

void publish_directory(const fs::path& tmp_dir, const fs::path& target_dir) {
  std::error_code ec;
  if (fs::exists(target_dir)) {
    const fs::path old = temporary_sibling(target_dir);
    fs::rename(target_dir, old, ec);
    if (ec) throw IoError("cannot replace " + target_dir.string() + ": " + ec.message());
    fs::rename(tmp_dir, target_dir, ec);
    if (ec) {
      fs::rename(old, target_dir);
      throw IoError("cannot rename " + tmp_dir.string() + " to " + target_dir.string() + ": " +
                    ec.message());
    }
    fs::remove_all(old, ec);
  } else {
    fs::rename(tmp_dir, target_dir, ec);
    if (ec)
      throw IoError("cannot rename " + tmp_dir.string() + " to " + target_dir.string() + ": " +
                    ec.message());
  }
  fsync_path(target_dir.parent_path().empty() ? fs::path(".") : target_dir.parent_path(), true);
}

std::string read_file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open: " + std::strerror(errno));
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) throw IoError(path.string() + ": read error");
  return std::move(bytes).str();
}

}  // namespace colonflat
