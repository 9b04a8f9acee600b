#pragma once
// The shortest non-separating loops of a closed surface mesh (edge cycles of non-zero Z2
// homology class), by bounded Dijkstra runs from a provably sufficient set of base vertices.
//
// Why the base set suffices. The 2g tightened generator walks (generator_cycles.hpp) represent a
// basis of H1(S; Z2), and the intersection form of a closed surface is non-degenerate, so every
// loop of non-zero class crosses one of them an odd number of times — and edge cycles that share
// no vertex do not cross. So the shortest non-separating loop passes through a vertex of some
// generator walk. Through a given base vertex s, one Dijkstra run from s finds a non-separating
// loop at least as short as every one through s (Erickson & Har-Peled): such a loop is two
// shortest paths from s plus an edge (a, b), of class cls(a) ⊕ cls(ab) ⊕ cls(b) with cls
// accumulated along the tree, with a and b within half its length of s; so a run stops at half
// the best length known, and the path shared by a and b is dropped, which leaves a simple cycle.
//
// One pass, several cuts. Each generator's walk is searched on its own (its "group"), which gives
// a candidate loop and a lower bound for every loop through its bases. Candidates are then taken
// shortest first while that is provably what cutting one loop at a time would give: a candidate
// must avoid the vertices of the loops taken before it and have a class independent of theirs
// (then it is still non-separating after those cuts), the groups whose walks survive the cuts
// must still span the homology of the cut surface (so they still form a sufficient base set),
// and no surviving group whose own candidate became unusable may have a lower bound below it.
// Loops crossing the patches of earlier cuts are not considered until the next pass.
//
// With `base_spacing` > 0 only one vertex per that much arc of each walk is a base: a loop found
// is then at most about one spacing longer than the optimum (the optimum crosses a walk between
// two bases; the detour from the nearer one is at most half a spacing each way). On the strand
// tube the loops with 1 mm spacing were within 0.4% of those with every vertex as a base.
#include <optional>
#include <vector>

#include "core/topology/generator_cycles.hpp"
#include "core/topology/homology.hpp"
#include "core/topology/mesh_graph.hpp"

namespace colonflat::topology {

struct LoopSearchOptions {
  double max_length = 200.0;  ///< loops at least this long are not reported
  double base_spacing = 1.0;  ///< arc between base vertices along the generator walks (0: all)
};

struct LoopSearchStats {
  size_t generators = 0;
  size_t base_runs = 0;           ///< Dijkstra runs of the loop search
  size_t settled = 0;             ///< vertices settled by them, summed
  size_t tightening_settled = 0;  ///< vertices settled while tightening the generators
};

/// The loops to cut in this pass, shortest first (see above): pairwise vertex-disjoint, with
/// independent classes. Empty if the genus is 0 or every non-separating loop is too long.
std::vector<Loop> loops_to_cut(const MeshGraph& graph, const HomologyBasis& basis,
                               const LoopSearchOptions& options, LoopSearchStats* stats = nullptr);

/// The shortest non-separating loop: the first of loops_to_cut.
std::optional<Loop> shortest_nonseparating_loop(const MeshGraph& graph, const HomologyBasis& basis,
                                                const LoopSearchOptions& options,
                                                LoopSearchStats* stats = nullptr);

}  // namespace colonflat::topology
