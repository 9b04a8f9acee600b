#pragma once
// Writes that never leave a half-written file behind: data goes to a temporary
// sibling, is flushed to disk, then renamed over the target.
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace colonflat {

/// Writes `bytes` to `path` atomically. Throws IoError.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

/// Calls `write(tmp)` to produce the file at a temporary path next to `path`, fsyncs it and
/// renames it to `path`. If `write` throws, the temporary file is removed and the error rethrown.
void write_atomically_via(const std::filesystem::path& path,
                          const std::function<void(const std::filesystem::path& tmp)>& write);

/// Renames a fully written directory `tmp_dir` onto `target_dir` (which must not exist or is
/// replaced). Throws IoError.
void publish_directory(const std::filesystem::path& tmp_dir,
                       const std::filesystem::path& target_dir);

/// The whole file's bytes. Throws IoError naming the file if it cannot be opened or read.
std::string read_file_bytes(const std::filesystem::path& path);

/// A unique temporary path next to `path` ("<name>.tmp-<pid>-<n>").
std::filesystem::path temporary_sibling(const std::filesystem::path& path);

}  // namespace colonflat
