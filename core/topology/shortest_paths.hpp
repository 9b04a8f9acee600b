#pragma once
// Dijkstra on a MeshGraph, reusable across many small runs: its arrays are allocated once and
// invalidated by a run counter, so a run costs only what it reaches, not the mesh size.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "core/topology/mesh_graph.hpp"

namespace colonflat::topology {

class ShortestPaths {
 public:
  explicit ShortestPaths(const MeshGraph& graph)
      : graph_(&graph),
        stamp_(static_cast<size_t>(graph.vertices), 0),
        settled_stamp_(static_cast<size_t>(graph.vertices), 0),
        distance_(static_cast<size_t>(graph.vertices)),
        parent_edge_(static_cast<size_t>(graph.vertices)),
        depth_(static_cast<size_t>(graph.vertices)) {}

  /// Settles the vertices within `radius` of `source` in order of distance, calling
  /// `on_settle(v)` for each once its distance and parent are final. `radius` is re-read after
  /// every call, so the callback may shrink it to cut the run short.
  template <class OnSettle>
  void run(int source, const double& radius, OnSettle&& on_settle) {
    ++run_;
    order_.clear();
    heap_.clear();
    reach(source, 0.0, -1, 0);
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end(), std::greater<>());
      const auto [d, v] = heap_.back();
      heap_.pop_back();
      if (settled(v) || d > distance(v)) continue;  // a stale entry
      if (d > radius) break;
      settled_stamp_[static_cast<size_t>(v)] = run_;
      order_.push_back(v);
      on_settle(v);
      relax(v, radius);
    }
  }

  [[nodiscard]] bool reached(int v) const { return stamp_[static_cast<size_t>(v)] == run_; }
  [[nodiscard]] bool settled(int v) const { return settled_stamp_[static_cast<size_t>(v)] == run_; }
  [[nodiscard]] double distance(int v) const {
    return reached(v) ? distance_[static_cast<size_t>(v)] : std::numeric_limits<double>::infinity();
  }
  /// Edge to the parent in the shortest-path tree, -1 at the source.
  [[nodiscard]] int parent_edge(int v) const { return parent_edge_[static_cast<size_t>(v)]; }
  [[nodiscard]] int parent(int v) const {
    const int e = parent_edge(v);
    if (e < 0) return -1;
    const auto& ends = graph_->edge_vertices[static_cast<size_t>(e)];
    return ends[0] == v ? ends[1] : ends[0];
  }
  /// Edges from the source along the tree.
  [[nodiscard]] int depth(int v) const { return depth_[static_cast<size_t>(v)]; }
  /// The settled vertices of the last run, nearest first.
  [[nodiscard]] const std::vector<int>& order() const { return order_; }

 private:
  void reach(int v, double d, int edge, int depth) {
    const auto i = static_cast<size_t>(v);
    stamp_[i] = run_;
    distance_[i] = d;
    parent_edge_[i] = edge;
    depth_[i] = depth;
    heap_.emplace_back(d, v);
    std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
  }

  void relax(int v, double radius) {
    const double dv = distance_[static_cast<size_t>(v)];
    for (int s = graph_->slot_begin(v); s < graph_->slot_end(v); ++s) {
      const int w = graph_->slot_vertex[static_cast<size_t>(s)];
      const int e = graph_->slot_edge[static_cast<size_t>(s)];
      const double d = dv + graph_->length[static_cast<size_t>(e)];
      if (d > radius || settled(w) || (reached(w) && d >= distance_[static_cast<size_t>(w)]))
        continue;
      reach(w, d, e, depth_[static_cast<size_t>(v)] + 1);
    }
  }

  const MeshGraph* graph_;
  uint32_t run_ = 0;
  std::vector<uint32_t> stamp_, settled_stamp_;
  std::vector<double> distance_;
  std::vector<int> parent_edge_, depth_;
  std::vector<int> order_;
  std::vector<std::pair<double, int>> heap_;
};

/// The simple cycle that edge (a, b) closes in a tree given by `parent` and `depth`: the tree
/// path from their lowest common ancestor down to a, then from b back up to just below it.
/// The stem from the root to the ancestor is left out: walked twice, it adds nothing in Z2.
template <class Parent, class Depth>
std::vector<int> tree_cycle(int a, int b, Parent&& parent, Depth&& depth, int* ancestor = nullptr) {
  std::vector<int> down, up;  // a side (reversed later), b side
  while (depth(a) > depth(b)) down.push_back(std::exchange(a, parent(a)));
  while (depth(b) > depth(a)) up.push_back(std::exchange(b, parent(b)));
  while (a != b) {
    down.push_back(std::exchange(a, parent(a)));
    up.push_back(std::exchange(b, parent(b)));
  }
  if (ancestor) *ancestor = a;
  down.push_back(a);
  std::reverse(down.begin(), down.end());
  down.insert(down.end(), up.begin(), up.end());
  return down;
}

}  // namespace colonflat::topology
