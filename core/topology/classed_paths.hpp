#pragma once
// Shortest paths that also carry their Z2 homology class: the class of the tree path from the
// source to v is the XOR of the annotations of its edges, accumulated as v is settled.
#include <cstdint>
#include <span>
#include <vector>

#include "core/topology/homology.hpp"
#include "core/topology/shortest_paths.hpp"

namespace colonflat::topology {

class ClassedPaths {
 public:
  ClassedPaths(const MeshGraph& graph, const HomologyBasis& basis)
      : basis_(&basis),
        paths_(graph),
        class_(static_cast<size_t>(graph.vertices) * static_cast<size_t>(basis.words), 0) {}

  template <class OnSettle>
  void run(int source, const double& radius, OnSettle&& on_settle) {
    paths_.run(source, radius, [&](int v) {
      const int up = paths_.parent_edge(v);
      uint64_t* c = mutable_class(v);
      for (int w = 0; w < basis_->words; ++w)
        c[w] = up < 0 ? 0
                      : path_class(paths_.parent(v))[static_cast<size_t>(w)] ^
                            basis_->edge_class(up)[static_cast<size_t>(w)];
      on_settle(v);
    });
  }

  /// Class of the tree path from the source to the settled vertex v.
  [[nodiscard]] std::span<const uint64_t> path_class(int v) const {
    return {class_.data() + static_cast<size_t>(v) * static_cast<size_t>(basis_->words),
            static_cast<size_t>(basis_->words)};
  }
  [[nodiscard]] const ShortestPaths& paths() const { return paths_; }

 private:
  uint64_t* mutable_class(int v) {
    return class_.data() + static_cast<size_t>(v) * static_cast<size_t>(basis_->words);
  }

  const HomologyBasis* basis_;
  ShortestPaths paths_;
  std::vector<uint64_t> class_;
};

}  // namespace colonflat::topology
