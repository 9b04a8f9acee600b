// The tile cache: bounded in bytes, least recently used out first, and one render for a tile that
// several threads ask for at once.
#include "server/http/tile_cache.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

namespace colonflat::server {
namespace {

TEST(TileCache, HitsAfterTheFirstRender) {
  TileCache cache(1000);
  int renders = 0;
  auto render = [&] {
    ++renders;
    return std::string(100, 'x');
  };
  EXPECT_EQ(*cache.get("a", render), std::string(100, 'x'));
  EXPECT_EQ(cache.get("a", render)->size(), 100u);
  EXPECT_EQ(renders, 1);
  EXPECT_EQ(cache.stats().hits, 1u);
  EXPECT_EQ(cache.stats().misses, 1u);
}

TEST(TileCache, EvictsTheLeastRecentlyUsedToStayWithinItsBytes) {
  TileCache cache(300);
  auto tile = [](char c) { return [c] { return std::string(100, c); }; };
  cache.get("a", tile('a'));
  cache.get("b", tile('b'));
  cache.get("c", tile('c'));
  cache.get("a", tile('a'));  // a is now the most recent; b the least
  cache.get("d", tile('d'));
  EXPECT_LE(cache.stats().bytes, 300u);
  int renders = 0;
  cache.get("b", [&] {
    ++renders;
    return std::string(100, 'b');
  });
  EXPECT_EQ(renders, 1);  // b was evicted
  cache.get("a", [&] {
    ++renders;
    return std::string(100, 'a');
  });
  EXPECT_EQ(renders, 1);  // a was kept
}

TEST(TileCache, ConcurrentRequestsForOneTileRenderOnce) {
  TileCache cache(1 << 20);
  std::atomic<int> renders{0};
  std::vector<std::thread> clients;
  std::vector<std::string> got(16);
  for (int i = 0; i < 16; ++i)
    clients.emplace_back([&, i] {
      got[size_t(i)] = *cache.get("tile", [&] {
        ++renders;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        return std::string("pixels");
      });
    });
  for (auto& t : clients) t.join();
  EXPECT_EQ(renders.load(), 1);
  for (const auto& g : got) EXPECT_EQ(g, "pixels");
  EXPECT_EQ(cache.stats().coalesced + cache.stats().hits, 15u);
}

TEST(TileCache, AFailedRenderReachesEveryWaiterAndIsNotCached) {
  TileCache cache(1000);
  EXPECT_THROW(cache.get("bad", []() -> std::string { throw std::runtime_error("no"); }),
               std::runtime_error);
  EXPECT_EQ(*cache.get("bad", [] { return std::string("ok"); }), "ok");
}

TEST(TileCache, ErasePrefixDropsADeletedStudysTiles) {
  TileCache cache(1000);
  cache.get("s1/a", [] { return std::string(10, 'a'); });
  cache.get("s2/a", [] { return std::string(10, 'b'); });
  cache.erase_prefix("s1/");
  EXPECT_EQ(cache.stats().entries, 1u);
  EXPECT_EQ(cache.stats().bytes, 10u);
}

}  // namespace
}  // namespace colonflat::server
