#pragma once
// A JSON file read whole, for tests that check what a stage wrote.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/common/atomic_file.hpp"

namespace colonflat::testing {

/// The file's JSON document; throws nlohmann::json::parse_error if it is not JSON.
inline nlohmann::json read_json(const std::filesystem::path& path) {
  return nlohmann::json::parse(read_file_bytes(path));
}

}  // namespace colonflat::testing
