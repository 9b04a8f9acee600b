#pragma once
// Z2 homology of a closed connected surface mesh from a greedy tree–cotree decomposition
// (Eppstein; Erickson & Whittlesey, "Greedy optimal homotopy and homology generators", 2005).
//
// T is the shortest-path tree from a root; C is a maximum spanning tree of the dual graph over
// the edges not in T, weighted by the length of the loop each edge closes through the root; the
// 2g edges left over (L) are the generators. Each edge gets an annotation in Z2^{2g}: the unit
// vector of its own index for an L edge, zero for a T edge, and for a C edge the sum over the
// other edges of the face beyond it in C (peeled from the leaves), so that the annotations of
// the three edges of every face sum to zero. The annotation of a closed edge walk, the XOR over
// its edges, is then its homology class: a simple loop separates the surface iff it is zero.
#include <cstdint>
#include <span>
#include <vector>

#include "core/topology/mesh_graph.hpp"

namespace colonflat::topology {

struct HomologyBasis {
  int rank = 0;                      ///< 2g
  int words = 0;                     ///< 64-bit words per annotation (at least 1)
  std::vector<uint64_t> annotation;  ///< `words` words per edge
  std::vector<int> generators;       ///< the L edges, generator i is bit i
  // The primal tree T.
  std::vector<int> tree_parent_edge, tree_depth;
  std::vector<double> tree_distance;

  [[nodiscard]] std::span<const uint64_t> edge_class(int e) const {
    return {annotation.data() + static_cast<size_t>(e) * static_cast<size_t>(words),
            static_cast<size_t>(words)};
  }
};

/// Throws TopologyError if the graph is not one closed connected surface.
HomologyBasis compute_homology(const MeshGraph& graph, int root = 0);

/// A generator's fundamental cycle in T (simple), with its length.
struct TreeCycle {
  std::vector<int> vertices;
  double length = 0;
};
TreeCycle fundamental_cycle(const MeshGraph& graph, const HomologyBasis& basis, int edge);

}  // namespace colonflat::topology
