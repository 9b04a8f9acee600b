#include "core/topology/generator_cycles.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <unordered_map>

namespace colonflat::topology {
namespace {

double walk_length(const MeshGraph& g, std::span<const int> walk) {
  double sum = 0;
  for (size_t i = 0; i < walk.size(); ++i)
    sum += g.length[static_cast<size_t>(edge_between(g, walk[i], walk[(i + 1) % walk.size()]))];
  return sum;
}

bool is_zero(std::span<const uint64_t> c) {
  for (uint64_t w : c)
    if (w) return false;
  return true;
}

// The ancestors of `a` in the primal tree up to and including `stop`, with their tree distance.
void tree_ancestors(const MeshGraph& g, const HomologyBasis& h, int a, int stop,
                    std::vector<int>& up, std::vector<double>& arc) {
  up.assign(1, a);
  arc.assign(1, 0.0);
  while (up.back() != stop) {
    const int e = h.tree_parent_edge[static_cast<size_t>(up.back())];
    const auto [x, y] = g.edge_vertices[static_cast<size_t>(e)];
    arc.push_back(arc.back() + g.length[static_cast<size_t>(e)]);
    up.push_back(x == up.back() ? y : x);
  }
}

}  // namespace

int edge_between(const MeshGraph& g, int a, int b) {
  for (int s = g.slot_begin(a); s < g.slot_end(a); ++s)
    if (g.slot_vertex[static_cast<size_t>(s)] == b) return g.slot_edge[static_cast<size_t>(s)];
  throw std::logic_error("edge_between: the walk steps between vertices that share no edge");
}

std::vector<uint64_t> walk_class(const MeshGraph& g, const HomologyBasis& h,
                                 std::span<const int> walk) {
  std::vector<uint64_t> c(static_cast<size_t>(h.words), 0);
  for (size_t i = 0; i < walk.size(); ++i) {
    const auto e = h.edge_class(edge_between(g, walk[i], walk[(i + 1) % walk.size()]));
    for (size_t w = 0; w < c.size(); ++w) c[w] ^= e[w];
  }
  return c;
}

ParityPaths::ParityPaths(const MeshGraph& graph)
    : graph_(&graph),
      stamp_(2 * static_cast<size_t>(graph.vertices), 0),
      done_(2 * static_cast<size_t>(graph.vertices), 0),
      distance_(2 * static_cast<size_t>(graph.vertices)),
      parent_(2 * static_cast<size_t>(graph.vertices)) {}

template <class Stop, class OnSettle>
void ParityPaths::run(const std::vector<int>& sources, const std::vector<double>& offsets, int bit,
                      const std::vector<uint64_t>& annotation, int words, Stop&& stop,
                      OnSettle&& on_settle) {
  ++run_;
  heap_.clear();
  auto reach = [&](int state, double d, int parent) {
    const auto i = static_cast<size_t>(state);
    if (done_[i] == run_ || (stamp_[i] == run_ && distance_[i] <= d)) return;
    stamp_[i] = run_;
    distance_[i] = d;
    parent_[i] = parent;
    heap_.emplace_back(d, state);
    std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
  };
  for (size_t i = 0; i < sources.size(); ++i) reach(2 * sources[i], offsets[i], -1);
  const size_t word = static_cast<size_t>(bit / 64);
  const uint64_t mask = uint64_t{1} << (bit % 64);
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), std::greater<>());
    const auto [d, state] = heap_.back();
    heap_.pop_back();
    if (done_[static_cast<size_t>(state)] == run_ || d > distance_[static_cast<size_t>(state)])
      continue;
    if (stop(d)) break;
    done_[static_cast<size_t>(state)] = run_;
    ++settled_count_;
    const int v = state / 2, sheet = state % 2;
    on_settle(v, sheet, d);
    for (int s = graph_->slot_begin(v); s < graph_->slot_end(v); ++s) {
      const int e = graph_->slot_edge[static_cast<size_t>(s)];
      const int flip =
          (annotation[static_cast<size_t>(e) * static_cast<size_t>(words) + word] & mask) ? 1 : 0;
      reach(2 * graph_->slot_vertex[static_cast<size_t>(s)] + (sheet ^ flip),
            d + graph_->length[static_cast<size_t>(e)], state);
    }
  }
}

std::vector<int> ParityPaths::path_back(int v, int sheet) const {
  std::vector<int> path;
  for (int state = 2 * v + sheet; state >= 0; state = parent_[static_cast<size_t>(state)])
    path.push_back(state / 2);
  return path;
}

Walk tightened_generator(const MeshGraph& g, const HomologyBasis& h, int generator,
                         ParityPaths& scratch, size_t* settled) {
  const int edge = h.generators[static_cast<size_t>(generator)];
  const TreeCycle fundamental = fundamental_cycle(g, h, edge);
  const auto [a, b] = g.edge_vertices[static_cast<size_t>(edge)];
  const double w = g.length[static_cast<size_t>(edge)];
  std::vector<int> up_a, up_b;
  std::vector<double> arc_a, arc_b;
  tree_ancestors(g, h, a, fundamental.vertices.front(), up_a, arc_a);
  tree_ancestors(g, h, b, fundamental.vertices.front(), up_b, arc_b);
  std::unordered_map<int, size_t> on_a;
  for (size_t i = 0; i < up_a.size(); ++i) on_a.emplace(up_a[i], i);
  double best = fundamental.length;
  int best_x = -1;
  const size_t before = scratch.settled_count();
  // The first class-preserving return found is kept: a slightly longer walk only adds a few base
  // vertices, while searching on for the best one would cover a disk of the walk's size.
  scratch.run(
      up_b, arc_b, generator, h.annotation, h.words,
      [&](double d) { return best_x >= 0 || d + w >= best; },
      [&](int v, int sheet, double d) {
        const auto it = on_a.find(v);
        // The common ancestor is on both paths: returning to it just rebuilds the long cycle.
        if (sheet != 0 || it == on_a.end() || it->second + 1 == up_a.size()) return;
        const double length = arc_a[it->second] + w + d;
        if (length < best) {
          best = length;
          best_x = static_cast<int>(it->second);
        }
      });
  if (settled) *settled += scratch.settled_count() - before;
  if (best_x < 0) return {fundamental.vertices, fundamental.length};
  // x .. a, then b .. y, then the cover path from y back to x (without its ends).
  const std::vector<int> back = scratch.path_back(up_a[static_cast<size_t>(best_x)], 0);  // x .. y
  const int y = back.back();
  Walk walk;
  walk.length = best;
  for (int i = best_x; i >= 0; --i) walk.vertices.push_back(up_a[static_cast<size_t>(i)]);
  for (int v : up_b) {
    walk.vertices.push_back(v);
    if (v == y) break;
  }
  for (size_t k = back.size() - 1; k-- > 1;) walk.vertices.push_back(back[k]);
  return walk;
}

std::optional<Loop> shortest_simple_nonzero_part(const MeshGraph& g, const HomologyBasis& h,
                                                 const Walk& walk) {
  std::optional<Loop> best;
  auto consider = [&](std::vector<int> cycle) {
    if (cycle.size() < 3) return;  // there and back along one edge: class zero
    std::vector<uint64_t> c = walk_class(g, h, cycle);
    if (is_zero(c)) return;
    const double length = walk_length(g, cycle);
    if (!best || length < best->length) best = Loop{std::move(cycle), length, std::move(c)};
  };
  const std::vector<int>& w = walk.vertices;
  std::vector<int> stack;
  std::unordered_map<int, size_t> position;
  for (size_t i = 0; i <= w.size(); ++i) {
    const int v = w[i % w.size()];
    if (const auto it = position.find(v); it != position.end()) {
      const size_t from = it->second;
      for (size_t k = from; k < stack.size(); ++k) position.erase(stack[k]);
      consider(std::vector<int>(stack.begin() + static_cast<ptrdiff_t>(from), stack.end()));
      stack.resize(from);
    }
    if (i < w.size()) {
      position[v] = stack.size();
      stack.push_back(v);
    }
  }
  return best;
}

}  // namespace colonflat::topology
