#include "core/topology/homology.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <string>

#include "core/common/errors.hpp"
#include "core/topology/shortest_paths.hpp"

namespace colonflat::topology {
namespace {

class DisjointSets {
 public:
  explicit DisjointSets(int n) : parent_(static_cast<size_t>(n)) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  int find(int x) {
    while (parent_[static_cast<size_t>(x)] != x)
      x = parent_[static_cast<size_t>(x)] =
          parent_[static_cast<size_t>(parent_[static_cast<size_t>(x)])];
    return x;
  }
  bool unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    parent_[static_cast<size_t>(a)] = b;
    return true;
  }

 private:
  std::vector<int> parent_;
};

void build_primal_tree(const MeshGraph& g, int root, HomologyBasis& h) {
  ShortestPaths paths(g);
  const double everywhere = std::numeric_limits<double>::infinity();
  paths.run(root, everywhere, [](int) {});
  if (static_cast<int>(paths.order().size()) != g.vertices)
    throw TopologyError("the surface is not connected (" + std::to_string(paths.order().size()) +
                        " of " + std::to_string(g.vertices) + " vertices reachable)");
  h.tree_parent_edge.resize(static_cast<size_t>(g.vertices));
  h.tree_depth.resize(static_cast<size_t>(g.vertices));
  h.tree_distance.resize(static_cast<size_t>(g.vertices));
  for (int v = 0; v < g.vertices; ++v) {
    h.tree_parent_edge[static_cast<size_t>(v)] = paths.parent_edge(v);
    h.tree_depth[static_cast<size_t>(v)] = paths.depth(v);
    h.tree_distance[static_cast<size_t>(v)] = paths.distance(v);
  }
}

// Kruskal on the dual, longest root loops first: what stays outside C closes the shortest loops.
std::vector<char> build_cotree(const MeshGraph& g, HomologyBasis& h) {
  std::vector<char> in_tree(static_cast<size_t>(g.edges), 0);
  for (int e : h.tree_parent_edge)
    if (e >= 0) in_tree[static_cast<size_t>(e)] = 1;
  std::vector<int> dual;
  std::vector<double> loop(static_cast<size_t>(g.edges), 0);
  for (int e = 0; e < g.edges; ++e) {
    if (in_tree[static_cast<size_t>(e)]) continue;
    const auto [a, b] = g.edge_vertices[static_cast<size_t>(e)];
    loop[static_cast<size_t>(e)] = h.tree_distance[static_cast<size_t>(a)] +
                                   h.tree_distance[static_cast<size_t>(b)] +
                                   g.length[static_cast<size_t>(e)];
    dual.push_back(e);
  }
  std::sort(dual.begin(), dual.end(), [&](int x, int y) {
    return loop[static_cast<size_t>(x)] > loop[static_cast<size_t>(y)];
  });
  std::vector<char> in_cotree(static_cast<size_t>(g.edges), 0);
  DisjointSets faces(g.faces);
  for (int e : dual) {
    const auto [f0, f1] = g.edge_faces[static_cast<size_t>(e)];
    if (faces.unite(f0, f1))
      in_cotree[static_cast<size_t>(e)] = 1;
    else
      h.generators.push_back(e);
  }
  return in_cotree;
}

void xor_into(std::span<uint64_t> out, std::span<const uint64_t> in) {
  for (size_t w = 0; w < out.size(); ++w) out[w] ^= in[w];
}

// Leaves of C first: the edge from a face to its parent in C gets the sum of its other edges.
void annotate(const MeshGraph& g, const std::vector<char>& in_cotree, HomologyBasis& h) {
  const auto words = static_cast<size_t>(h.words);
  h.annotation.assign(static_cast<size_t>(g.edges) * words, 0);
  for (size_t i = 0; i < h.generators.size(); ++i)
    h.annotation[static_cast<size_t>(h.generators[i]) * words + i / 64] |= uint64_t{1} << (i % 64);
  std::vector<int> order{0}, parent_edge(static_cast<size_t>(g.faces), -2);
  parent_edge[0] = -1;
  for (size_t head = 0; head < order.size(); ++head) {
    const int f = order[head];
    for (int e : g.face_edges[static_cast<size_t>(f)]) {
      if (!in_cotree[static_cast<size_t>(e)]) continue;
      const auto [f0, f1] = g.edge_faces[static_cast<size_t>(e)];
      const int next = f0 == f ? f1 : f0;
      if (parent_edge[static_cast<size_t>(next)] != -2) continue;
      parent_edge[static_cast<size_t>(next)] = e;
      order.push_back(next);
    }
  }
  for (size_t i = order.size(); i-- > 1;) {
    const int f = order[i];
    const int up = parent_edge[static_cast<size_t>(f)];
    const std::span<uint64_t> out(h.annotation.data() + static_cast<size_t>(up) * words, words);
    for (int e : g.face_edges[static_cast<size_t>(f)])
      if (e != up) xor_into(out, h.edge_class(e));
  }
}

}  // namespace

HomologyBasis compute_homology(const MeshGraph& g, int root) {
  for (int e = 0; e < g.edges; ++e)
    if (g.edge_faces[static_cast<size_t>(e)][0] < 0 || g.edge_faces[static_cast<size_t>(e)][1] < 0)
      throw TopologyError("the surface has a boundary: homology needs a closed surface");
  HomologyBasis h;
  build_primal_tree(g, root, h);
  const std::vector<char> in_cotree = build_cotree(g, h);
  const int cotree_edges = static_cast<int>(std::count(in_cotree.begin(), in_cotree.end(), 1));
  if (cotree_edges != g.faces - 1)
    throw TopologyError("the surface is not connected across edges (" +
                        std::to_string(g.faces - cotree_edges) + " face components)");
  h.rank = static_cast<int>(h.generators.size());
  h.words = std::max(1, (h.rank + 63) / 64);
  annotate(g, in_cotree, h);
  return h;
}

TreeCycle fundamental_cycle(const MeshGraph& g, const HomologyBasis& h, int edge) {
  const auto [a, b] = g.edge_vertices[static_cast<size_t>(edge)];
  auto parent = [&](int v) {
    const auto& ends =
        g.edge_vertices[static_cast<size_t>(h.tree_parent_edge[static_cast<size_t>(v)])];
    return ends[0] == v ? ends[1] : ends[0];
  };
  auto depth = [&](int v) { return h.tree_depth[static_cast<size_t>(v)]; };
  int ancestor = -1;
  TreeCycle c;
  c.vertices = tree_cycle(a, b, parent, depth, &ancestor);
  const auto dist = [&](int v) { return h.tree_distance[static_cast<size_t>(v)]; };
  c.length = dist(a) + dist(b) + g.length[static_cast<size_t>(edge)] - 2 * dist(ancestor);
  return c;
}

}  // namespace colonflat::topology
