#include "server/http/access.hpp"

#include <algorithm>

namespace colonflat::server {

namespace {

bool is_loopback(const std::string& addr) {
  return addr == "127.0.0.1" || addr == "::1" || addr.rfind("127.", 0) == 0 ||
         addr == "::ffff:127.0.0.1";
}

bool any_equal(const std::vector<std::string>& tokens, const std::string& token) {
  bool found = false;
  for (const auto& t : tokens) found |= constant_time_equal(t, token);  // no early exit
  return found;
}

}  // namespace

bool constant_time_equal(const std::string& a, const std::string& b) {
  const size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < n; ++i) diff |= (i < a.size() ? a[i] : 0) ^ (i < b.size() ? b[i] : 0);
  return diff == 0;
}

std::vector<std::string> split_tokens(const std::string& list) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= list.size()) {
    size_t end = list.find(',', start);
    if (end == std::string::npos) end = list.size();
    std::string t = list.substr(start, end - start);
    t.erase(0, t.find_first_not_of(" \t"));
    t.erase(t.find_last_not_of(" \t") + 1);
    if (!t.empty()) out.push_back(t);
    start = end + 1;
  }
  return out;
}

int AccessPolicy::check(const std::string& method, const std::string& authorization,
                        const std::string& remote_addr) const {
  if (open_to_loopback_only()) return is_loopback(remote_addr) ? 0 : 403;
  const std::string prefix = "Bearer ";
  if (authorization.rfind(prefix, 0) != 0) return 401;
  const std::string token = authorization.substr(prefix.size());
  const bool reading = method == "GET" || method == "HEAD" || method == "OPTIONS";
  if (any_equal(write_tokens, token)) return 0;
  if (any_equal(read_tokens, token)) return reading ? 0 : 403;
  return 401;
}

}  // namespace colonflat::server
