#pragma once
// Internal helpers shared by the surface stage's triangle-list code: compressed adjacency lists
// and a union-find over vertex indices.
#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

namespace colonflat::surface_detail {

/// Items grouped by key: items[start[k] .. start[k + 1]) belong to key k.
template <typename T>
struct Lists {
  std::vector<uint32_t> start;
  std::vector<T> items;
  [[nodiscard]] std::span<const T> of(size_t key) const {
    return {items.data() + start[key], items.data() + start[key + 1]};
  }
  [[nodiscard]] std::span<T> of(size_t key) {
    return {items.data() + start[key], items.data() + start[key + 1]};
  }
};

/// Files `count` items under `keys` keys: key(i) < keys names the list, item(i) the value.
template <typename T, typename KeyFn, typename ItemFn>
Lists<T> build_lists(size_t keys, size_t count, KeyFn key, ItemFn item) {
  Lists<T> lists;
  lists.start.assign(keys + 1, 0);
  for (size_t i = 0; i < count; ++i) ++lists.start[key(i) + 1];
  std::partial_sum(lists.start.begin(), lists.start.end(), lists.start.begin());
  lists.items.resize(count);
  std::vector<uint32_t> fill(lists.start.begin(), lists.start.end() - 1);
  for (size_t i = 0; i < count; ++i) lists.items[fill[key(i)]++] = item(i);
  return lists;
}

/// Disjoint sets; a set's root is its smallest member.
struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace colonflat::surface_detail
