#pragma once
// Versions that change with what a response shows: a study's tiles depend on its flattening
// (study.json, rewritten by every precompute) and on the renderer that draws them, so their
// validators (ETag) and versioned URLs are hashes of both — stable across builds and machines,
// unlike std::hash.
#include <filesystem>
#include <string>
#include <string_view>

namespace colonflat::server {

/// SHA-256 of `bytes`, 64 lowercase hex digits.
[[nodiscard]] std::string sha256_hex(std::string_view bytes);

/// The version of a ready study's rendered content: 16 hex digits of the SHA-256 of its
/// study.json and `renderer` (the renderer's version and device). Throws IoError if study.json
/// cannot be read.
[[nodiscard]] std::string study_content_version(const std::filesystem::path& study_dir,
                                                std::string_view renderer);

}  // namespace colonflat::server
