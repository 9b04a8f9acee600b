#pragma once
// Who may call the service: bearer tokens with a read scope (viewing) and a write scope (uploads,
// deletes, annotations). With no token configured only loopback clients are served.
#include <string>
#include <vector>

namespace colonflat::server {

struct AccessPolicy {
  std::vector<std::string> read_tokens, write_tokens;

  [[nodiscard]] bool open_to_loopback_only() const {
    return read_tokens.empty() && write_tokens.empty();
  }
  /// 0 if allowed, else the HTTP status to answer (401 no or unknown token, 403 wrong scope or a
  /// remote client without tokens configured). `authorization` is the header's value.
  [[nodiscard]] int check(const std::string& method, const std::string& authorization,
                          const std::string& remote_addr) const;
};

/// Equality whose time depends on the lengths only, not on where the strings differ.
bool constant_time_equal(const std::string& a, const std::string& b);

/// Comma-separated tokens (from the environment), blanks trimmed, empties dropped.
std::vector<std::string> split_tokens(const std::string& list);

}  // namespace colonflat::server
