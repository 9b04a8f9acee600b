// Level-structure nested dissection on the adjacency graph, with an explicit work stack.
#include "core/conformal/nested_dissection.hpp"

#include <algorithm>

namespace colonflat::conformal {

namespace {

// Pieces this small are eliminated as they are (in breadth-first order, which keeps fill local).
constexpr size_t kLeaf = 64;

struct Graph {
  std::vector<int> start, adjacent;
};

Graph graph_of(const Eigen::SparseMatrix<double>& lower) {
  const int n = int(lower.rows());
  std::vector<int> degree(size_t(n), 0);
  for (int c = 0; c < n; ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(lower, c); it; ++it)
      if (it.row() != c) ++degree[size_t(c)], ++degree[size_t(it.row())];
  Graph g;
  g.start.assign(size_t(n) + 1, 0);
  for (int v = 0; v < n; ++v) g.start[size_t(v) + 1] = g.start[size_t(v)] + degree[size_t(v)];
  g.adjacent.resize(size_t(g.start.back()));
  std::vector<int> fill(g.start.begin(), g.start.end() - 1);
  for (int c = 0; c < n; ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(lower, c); it; ++it)
      if (it.row() != c) {
        g.adjacent[size_t(fill[size_t(c)]++)] = int(it.row());
        g.adjacent[size_t(fill[size_t(it.row())]++)] = c;
      }
  return g;
}

class Dissection {
 public:
  explicit Dissection(const Graph& g)
      : g_(g), owner_(g.start.size() - 1, -1), level_(owner_.size(), 0) {}

  std::vector<int> run() {
    std::vector<int> all(owner_.size());
    for (size_t v = 0; v < all.size(); ++v) all[v] = int(v);
    // Pieces are ordered children first, separators after them: the stack holds pieces to split
    // and separators waiting for their pieces, which are emitted in reverse at the end.
    std::vector<std::vector<int>> stack;
    for (std::vector<int>& piece : components(all)) stack.push_back(std::move(piece));
    std::vector<std::vector<int>> reversed;  // blocks in reverse elimination order
    while (!stack.empty()) {
      std::vector<int> piece = std::move(stack.back());
      stack.pop_back();
      if (piece.size() <= kLeaf) {
        reversed.push_back(std::move(piece));
        continue;
      }
      std::vector<int> separator = split(piece);
      if (separator.empty()) {  // no useful separator: a clique-like piece
        reversed.push_back(std::move(piece));
        continue;
      }
      reversed.push_back(separator);
      for (int v : separator) owner_[size_t(v)] = -2;  // out of every later piece
      std::vector<int> rest;
      for (int v : piece)
        if (owner_[size_t(v)] != -2) rest.push_back(v);
      for (std::vector<int>& part : components(rest)) stack.push_back(std::move(part));
    }
    std::vector<int> perm;
    perm.reserve(owner_.size());
    for (auto it = reversed.rbegin(); it != reversed.rend(); ++it)
      perm.insert(perm.end(), it->begin(), it->end());
    return perm;
  }

 private:
  // Breadth-first order of the piece marked `tag` from `root`; levels into level_. Each search
  // marks what it reached with a mark of its own, so that a piece can be searched repeatedly.
  std::vector<int> bfs(int root, int tag) {
    std::vector<int> order{root};
    std::vector<int>& visited = seen_;
    visited.resize(owner_.size(), -1);
    const int mark = ++search_;
    visited[size_t(root)] = mark;
    level_[size_t(root)] = 0;
    for (size_t head = 0; head < order.size(); ++head) {
      const int v = order[head];
      for (int k = g_.start[size_t(v)]; k < g_.start[size_t(v) + 1]; ++k) {
        const int w = g_.adjacent[size_t(k)];
        if (owner_[size_t(w)] != tag || visited[size_t(w)] == mark) continue;
        visited[size_t(w)] = mark;
        level_[size_t(w)] = level_[size_t(v)] + 1;
        order.push_back(w);
      }
    }
    return order;
  }

  // The middle level of a BFS from a pseudo-peripheral vertex (the far end of repeated BFS).
  std::vector<int> split(const std::vector<int>& piece) {
    const int tag = ++tag_;
    for (int v : piece) owner_[size_t(v)] = tag;
    int root = piece.front();
    std::vector<int> order = bfs(root, tag);
    for (int round = 0; round < 3; ++round) {
      const int depth = level_[size_t(order.back())];
      const int far = order.back();
      std::vector<int> next = bfs(far, tag);
      if (level_[size_t(next.back())] <= depth) {
        order = bfs(root, tag);  // level_ must be the kept search's
        break;
      }
      root = far;
      order = std::move(next);
    }
    const int depth = level_[size_t(order.back())];
    if (depth < 2) return {};
    std::vector<int> separator;
    for (int v : order)
      if (level_[size_t(v)] == depth / 2) separator.push_back(v);
    return separator;
  }

  // The connected pieces of `vertices` (which must not include separator vertices).
  std::vector<std::vector<int>> components(const std::vector<int>& vertices) {
    const int tag = ++tag_;
    for (int v : vertices) owner_[size_t(v)] = tag;
    std::vector<std::vector<int>> pieces;
    for (int v : vertices) {
      if (owner_[size_t(v)] != tag) continue;
      std::vector<int> piece = bfs(v, tag);
      const int own = ++tag_;
      for (int w : piece) owner_[size_t(w)] = own;
      pieces.push_back(std::move(piece));
    }
    return pieces;
  }

  const Graph& g_;
  std::vector<int> owner_, level_, seen_;
  int tag_ = 0, search_ = 0;
};

}  // namespace

std::vector<int> nested_dissection(const Eigen::SparseMatrix<double>& lower) {
  const Graph g = graph_of(lower);
  return Dissection(g).run();
}

}  // namespace colonflat::conformal
