#pragma once
// Short representatives of the generators' homology classes, and simple non-separating loops
// extracted from closed walks.
//
// A generator's fundamental cycle in a shortest-path tree is two tree paths that part near the
// root and run side by side to the handle: hundreds of mm on a colon, though the handle is small.
// Tightening drops the side-by-side part: it keeps the tree paths from ancestors x of a and y of
// b down to the generator edge ab, and closes the walk with a shortest path from y to x that
// does not cross the generator's cocycle (the edges whose annotation has the generator's bit)
// an odd number of times — which is what keeps it from taking the short way back around the
// handle. Such paths are shortest paths in the two-sheeted cover of that bit, searched from all
// ancestors of b at once. Other bits may change, so the caller checks that the tightened walks
// still span H1 (see loops_to_cut).
#include <optional>
#include <span>
#include <vector>

#include "core/topology/homology.hpp"
#include "core/topology/mesh_graph.hpp"

namespace colonflat::topology {

/// A closed walk (consecutive vertices share an edge, and so do the last and the first).
struct Walk {
  std::vector<int> vertices;
  double length = 0;
};

struct Loop {
  std::vector<int> vertices;  ///< simple: no vertex twice
  double length = 0;
  std::vector<uint64_t> homology_class;  ///< never zero
};

/// The edge between consecutive walk vertices a and b (they must share one).
int edge_between(const MeshGraph& graph, int a, int b);

/// XOR of the annotations along a closed walk.
std::vector<uint64_t> walk_class(const MeshGraph& graph, const HomologyBasis& basis,
                                 std::span<const int> walk);

/// Dijkstra scratch on the two-sheeted cover (vertex, parity of one annotation bit).
class ParityPaths {
 public:
  explicit ParityPaths(const MeshGraph& graph);

  /// From every `sources[i]` at distance `offsets[i]` on sheet 0, settling states in order of
  /// distance until `stop(distance)` is true; `on_settle(vertex, sheet, distance)` for each.
  template <class Stop, class OnSettle>
  void run(const std::vector<int>& sources, const std::vector<double>& offsets, int bit,
           const std::vector<uint64_t>& annotation, int words, Stop&& stop, OnSettle&& on_settle);

  /// The vertices from state (v, sheet) back to its source, v first.
  [[nodiscard]] std::vector<int> path_back(int v, int sheet) const;
  [[nodiscard]] size_t settled_count() const { return settled_count_; }

 private:
  const MeshGraph* graph_;
  uint32_t run_ = 0;
  std::vector<uint32_t> stamp_, done_;
  std::vector<double> distance_;
  std::vector<int> parent_;  // parent state, -1 at a source
  std::vector<std::pair<double, int>> heap_;
  size_t settled_count_ = 0;
};

/// The walk in the class of generator `generator` (an index into basis.generators), tightened;
/// its class is the generator's own or differs only in other generators' bits.
Walk tightened_generator(const MeshGraph& graph, const HomologyBasis& basis, int generator,
                         ParityPaths& scratch, size_t* settled = nullptr);

/// Splits a closed walk at repeated vertices into simple cycles (their classes sum to the
/// walk's) and returns the shortest one whose class is not zero, if any.
std::optional<Loop> shortest_simple_nonzero_part(const MeshGraph& graph, const HomologyBasis& basis,
                                                 const Walk& walk);

}  // namespace colonflat::topology
