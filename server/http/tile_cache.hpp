#pragma once
// Encoded tiles kept in memory, bounded in bytes (least recently used out first), with request
// coalescing: a tile asked for by several clients at once is rendered once, the others wait for
// that render. Tiles of a ready study never change, so entries need no invalidation except when
// the study is deleted.
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

namespace colonflat::server {

class TileCache {
 public:
  explicit TileCache(size_t max_bytes) : max_bytes_(max_bytes) {}

  struct Stats {
    uint64_t hits = 0, misses = 0, coalesced = 0;
    size_t bytes = 0, entries = 0;
  };

  /// The bytes for `key`: from the cache, from a render of the same key already under way, or
  /// from render() (called here, without the cache's lock). If render() throws, every waiter
  /// gets that exception and nothing is cached.
  std::shared_ptr<const std::string> get(const std::string& key,
                                         const std::function<std::string()>& render);
  /// Drops every entry whose key starts with `prefix` (a deleted study's tiles).
  void erase_prefix(const std::string& prefix);
  [[nodiscard]] Stats stats() const;

 private:
  struct Pending {
    bool done = false;
    std::shared_ptr<const std::string> bytes;
    std::exception_ptr error;
  };
  using Lru = std::list<std::pair<std::string, std::shared_ptr<const std::string>>>;

  void insert(const std::string& key, std::shared_ptr<const std::string> bytes);

  size_t max_bytes_;
  mutable std::mutex mutex_;
  std::condition_variable finished_;
  Lru lru_;  // most recent first
  std::unordered_map<std::string, Lru::iterator> index_;
  std::unordered_map<std::string, std::shared_ptr<Pending>> pending_;
  Stats stats_;
};

}  // namespace colonflat::server
