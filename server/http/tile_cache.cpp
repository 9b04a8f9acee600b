#include "server/http/tile_cache.hpp"

namespace colonflat::server {

std::shared_ptr<const std::string> TileCache::get(const std::string& key,
                                                  const std::function<std::string()>& render) {
  std::shared_ptr<Pending> pending;
  {
    std::unique_lock lock(mutex_);
    if (const auto it = index_.find(key); it != index_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second);
      ++stats_.hits;
      return it->second->second;
    }
    if (const auto it = pending_.find(key); it != pending_.end()) {
      ++stats_.coalesced;
      const std::shared_ptr<Pending> other = it->second;
      finished_.wait(lock, [&] { return other->done; });
      if (other->error) std::rethrow_exception(other->error);
      return other->bytes;
    }
    ++stats_.misses;
    pending = std::make_shared<Pending>();
    pending_[key] = pending;
  }
  std::shared_ptr<const std::string> bytes;
  std::exception_ptr error;
  try {
    bytes = std::make_shared<const std::string>(render());
  } catch (...) {
    error = std::current_exception();
  }
  {
    std::lock_guard lock(mutex_);
    pending->done = true;
    pending->bytes = bytes;
    pending->error = error;
    pending_.erase(key);
    if (!error) insert(key, bytes);
  }
  finished_.notify_all();
  if (error) std::rethrow_exception(error);
  return bytes;
}

void TileCache::insert(const std::string& key, std::shared_ptr<const std::string> bytes) {
  if (bytes->size() > max_bytes_) return;  // would evict everything for one tile
  lru_.emplace_front(key, bytes);
  index_[key] = lru_.begin();
  stats_.bytes += bytes->size();
  while (stats_.bytes > max_bytes_ && !lru_.empty()) {
    stats_.bytes -= lru_.back().second->size();
    index_.erase(lru_.back().first);
    lru_.pop_back();
  }
  stats_.entries = lru_.size();
}

void TileCache::erase_prefix(const std::string& prefix) {
  std::lock_guard lock(mutex_);
  for (auto it = lru_.begin(); it != lru_.end();) {
    if (it->first.rfind(prefix, 0) == 0) {
      stats_.bytes -= it->second->size();
      index_.erase(it->first);
      it = lru_.erase(it);
    } else {
      ++it;
    }
  }
  stats_.entries = lru_.size();
}

TileCache::Stats TileCache::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace colonflat::server
