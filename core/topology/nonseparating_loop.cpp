#include "core/topology/nonseparating_loop.hpp"

#include <algorithm>
#include <bit>
#include <limits>

#include "core/topology/classed_paths.hpp"

namespace colonflat::topology {
namespace {

using ClassVector = std::vector<uint64_t>;

ClassVector unit_class(int bit, int words) {
  ClassVector c(static_cast<size_t>(words), 0);
  c[static_cast<size_t>(bit / 64)] = uint64_t{1} << (bit % 64);
  return c;
}

// A subspace of Z2^n kept in echelon form: each row has a pivot bit no other later row has.
class Z2Span {
 public:
  bool add(ClassVector v) {
    reduce(v);
    const int p = pivot(v);
    if (p < 0) return false;
    rows_.emplace_back(std::move(v), p);
    return true;
  }
  [[nodiscard]] bool contains(ClassVector v) const {
    reduce(v);
    return pivot(v) < 0;
  }
  [[nodiscard]] size_t rank() const { return rows_.size(); }

 private:
  void reduce(ClassVector& v) const {
    for (const auto& [row, p] : rows_)
      if (v[static_cast<size_t>(p / 64)] >> (p % 64) & 1)
        for (size_t w = 0; w < v.size(); ++w) v[w] ^= row[w];
  }
  static int pivot(const ClassVector& v) {
    for (size_t w = 0; w < v.size(); ++w)
      if (v[w]) return static_cast<int>(w * 64) + std::countr_zero(v[w]);
    return -1;
  }
  std::vector<std::pair<ClassVector, int>> rows_;
};

struct Group {
  Walk walk;
  ClassVector walk_class;
  double lower = 0;  ///< no non-separating loop through the group's bases is shorter
  int loop = -1;     ///< the best loop known for the group (an index into the pool), or -1
};

// One base vertex per `spacing` of arc along the walk (every vertex when spacing is 0).
std::vector<int> sample_walk(const MeshGraph& g, const Walk& walk, double spacing) {
  std::vector<int> out;
  double since = spacing;  // the first vertex is always a base
  const auto& w = walk.vertices;
  for (size_t i = 0; i < w.size(); ++i) {
    if (since >= spacing) {
      out.push_back(w[i]);
      since = 0;
    }
    since += g.length[static_cast<size_t>(edge_between(g, w[i], w[(i + 1) % w.size()]))];
  }
  return out;
}

// The tightened generator walks, shortest first (their loops then bound the searches of longer
// walks that cross them), with their classes. Tightening may change bits of other generators;
// a walk whose class is not independent of the shorter ones falls back to its fundamental
// cycle, whose class is its generator's unit vector, and if even that does not give a basis
// all walks do.
std::vector<std::pair<Walk, ClassVector>> generator_walks(const MeshGraph& g,
                                                          const HomologyBasis& h,
                                                          LoopSearchStats& stats) {
  ParityPaths parity(g);
  std::vector<std::pair<Walk, int>> tight;
  for (int bit = 0; bit < h.rank; ++bit)
    tight.emplace_back(tightened_generator(g, h, bit, parity, &stats.tightening_settled), bit);
  std::stable_sort(tight.begin(), tight.end(),
                   [](const auto& x, const auto& y) { return x.first.length < y.first.length; });
  std::vector<std::pair<Walk, ClassVector>> out;
  Z2Span span;
  for (auto& [walk, bit] : tight) {
    ClassVector c = walk_class(g, h, walk.vertices);
    if (!span.add(c)) {
      const TreeCycle f = fundamental_cycle(g, h, h.generators[static_cast<size_t>(bit)]);
      walk = {f.vertices, f.length};
      c = unit_class(bit, h.words);
      span.add(c);
    }
    out.emplace_back(std::move(walk), std::move(c));
  }
  if (span.rank() < static_cast<size_t>(h.rank)) {
    out.clear();
    for (int bit = 0; bit < h.rank; ++bit) {
      const TreeCycle f = fundamental_cycle(g, h, h.generators[static_cast<size_t>(bit)]);
      out.emplace_back(Walk{f.vertices, f.length}, unit_class(bit, h.words));
    }
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& x, const auto& y) { return x.first.length < y.first.length; });
  return out;
}

class GroupSearch {
 public:
  GroupSearch(const MeshGraph& g, const HomologyBasis& h, const LoopSearchOptions& options,
              LoopSearchStats& stats)
      : g_(g),
        h_(h),
        options_(options),
        stats_(stats),
        paths_(g, h),
        run_bound_(static_cast<size_t>(g.vertices), 0.0),
        through_(static_cast<size_t>(g.vertices), -1) {}

  Group search(Walk walk, ClassVector walk_class) {
    Group group;
    group.walk = std::move(walk);
    group.walk_class = std::move(walk_class);
    if (auto part = shortest_simple_nonzero_part(g_, h_, group.walk)) add_loop(std::move(*part));
    bound_ = options_.max_length;
    best_ = -1;
    for (int v : group.walk.vertices) consider(through_[static_cast<size_t>(v)]);
    for (int s : sample_walk(g_, group.walk, options_.base_spacing)) run_from(s);
    group.lower = bound_;
    group.loop = best_;
    return group;
  }

  [[nodiscard]] const std::vector<Loop>& pool() const { return pool_; }

 private:
  void consider(int loop) {
    if (loop >= 0 && pool_[static_cast<size_t>(loop)].length < bound_) {
      bound_ = pool_[static_cast<size_t>(loop)].length;
      best_ = loop;
    }
  }

  int add_loop(Loop loop) {
    const int id = static_cast<int>(pool_.size());
    for (int v : loop.vertices) {
      int& t = through_[static_cast<size_t>(v)];
      if (t < 0 || pool_[static_cast<size_t>(t)].length > loop.length) t = id;
    }
    pool_.push_back(std::move(loop));
    return id;
  }

  // Afterwards no non-separating loop through s is shorter than run_bound_[s].
  void run_from(int s) {
    if (run_bound_[static_cast<size_t>(s)] >= bound_) return;
    radius_ = bound_ / 2;
    paths_.run(s, radius_, [&](int a) { settle(a); });
    run_bound_[static_cast<size_t>(s)] = bound_;
    ++stats_.base_runs;
    stats_.settled += paths_.paths().order().size();
  }

  void settle(int a) {
    const ShortestPaths& p = paths_.paths();
    const int up = p.parent_edge(a);
    for (int s = g_.slot_begin(a); s < g_.slot_end(a); ++s) {
      const int b = g_.slot_vertex[static_cast<size_t>(s)];
      const int e = g_.slot_edge[static_cast<size_t>(s)];
      if (e == up || !p.settled(b)) continue;
      if (p.distance(a) + g_.length[static_cast<size_t>(e)] + p.distance(b) >= bound_) continue;
      const auto ca = paths_.path_class(a), cb = paths_.path_class(b), ce = h_.edge_class(e);
      bool zero = true;
      for (size_t w = 0; w < ca.size(); ++w) zero = zero && (ca[w] ^ cb[w] ^ ce[w]) == 0;
      if (zero) continue;
      ClassVector c(ca.size());
      for (size_t w = 0; w < ca.size(); ++w) c[w] = ca[w] ^ cb[w] ^ ce[w];
      consider(add_loop(close_loop(a, b, e, std::move(c))));
      radius_ = bound_ / 2;
    }
  }

  Loop close_loop(int a, int b, int e, ClassVector c) const {
    const ShortestPaths& p = paths_.paths();
    int ancestor = -1;
    Loop loop;
    loop.vertices = tree_cycle(
        a, b, [&](int v) { return p.parent(v); }, [&](int v) { return p.depth(v); }, &ancestor);
    loop.length = p.distance(a) + p.distance(b) + g_.length[static_cast<size_t>(e)] -
                  2 * p.distance(ancestor);
    loop.homology_class = std::move(c);
    return loop;
  }

  const MeshGraph& g_;
  const HomologyBasis& h_;
  const LoopSearchOptions& options_;
  LoopSearchStats& stats_;
  ClassedPaths paths_;
  std::vector<double> run_bound_;
  std::vector<int> through_;  ///< the shortest pool loop through each vertex
  std::vector<Loop> pool_;
  double bound_ = 0, radius_ = 0;
  int best_ = -1;
};

// Takes candidates shortest first while that provably equals cutting one loop at a time.
class CutSelection {
 public:
  CutSelection(const MeshGraph& g, const HomologyBasis& h, std::vector<Group> groups,
               const std::vector<Loop>& pool)
      : h_(h),
        groups_(std::move(groups)),
        pool_(pool),
        retained_(groups_.size(), 1),
        cut_(static_cast<size_t>(g.vertices), 0) {}

  std::vector<Loop> select() {
    std::vector<Loop> cuts;
    while (true) {
      if (!cuts.empty() && !survivors_span(cuts.size())) break;
      const int next = next_candidate();
      if (next < 0) break;
      const Loop& loop = pool_[static_cast<size_t>(next)];
      for (int v : loop.vertices) cut_[static_cast<size_t>(v)] = 1;
      taken_.add(loop.homology_class);
      cuts.push_back(loop);
      drop_broken_groups();
    }
    return cuts;
  }

 private:
  [[nodiscard]] bool usable(int loop) const {
    if (loop < 0) return false;
    const Loop& l = pool_[static_cast<size_t>(loop)];
    for (int v : l.vertices)
      if (cut_[static_cast<size_t>(v)]) return false;
    return !taken_.contains(l.homology_class);
  }

  // The shortest usable candidate, unless a group whose candidate is unusable might hide a
  // shorter loop (its lower bound is below).
  [[nodiscard]] int next_candidate() const {
    double best = std::numeric_limits<double>::infinity(), blocked = best;
    int chosen = -1;
    for (size_t i = 0; i < groups_.size(); ++i) {
      if (!retained_[i]) continue;
      const Group& gr = groups_[i];
      if (!usable(gr.loop))
        blocked = std::min(blocked, gr.lower);
      else if (gr.lower < best) {
        best = gr.lower;
        chosen = gr.loop;
      }
    }
    return best <= blocked ? chosen : -1;
  }

  // A group whose walk meets a cut, or whose class the cuts already span, no longer gives a
  // cycle of the cut surface that helps to span its homology.
  void drop_broken_groups() {
    for (size_t i = 0; i < groups_.size(); ++i) {
      if (!retained_[i]) continue;
      bool broken = taken_.contains(groups_[i].walk_class);
      for (int v : groups_[i].walk.vertices) broken = broken || cut_[static_cast<size_t>(v)];
      if (broken) retained_[i] = 0;
    }
  }

  // After m cuts H1 is M⊥/M (M the cuts' span, dim 2g − m): the surviving walks, all in M⊥,
  // span it iff together with M they span 2g − m dimensions.
  [[nodiscard]] bool survivors_span(size_t m) const {
    Z2Span span = taken_;
    for (size_t i = 0; i < groups_.size(); ++i)
      if (retained_[i]) span.add(groups_[i].walk_class);
    return span.rank() == static_cast<size_t>(h_.rank) - m;
  }

  const HomologyBasis& h_;
  std::vector<Group> groups_;
  const std::vector<Loop>& pool_;
  std::vector<char> retained_, cut_;
  Z2Span taken_;
};

}  // namespace

std::vector<Loop> loops_to_cut(const MeshGraph& g, const HomologyBasis& h,
                               const LoopSearchOptions& options, LoopSearchStats* stats_out) {
  if (h.rank == 0) return {};
  LoopSearchStats stats;
  GroupSearch search(g, h, options, stats);
  std::vector<std::pair<Walk, ClassVector>> walks = generator_walks(g, h, stats);
  std::vector<Group> groups;
  for (auto& [walk, walk_class] : walks)
    groups.push_back(search.search(std::move(walk), std::move(walk_class)));
  stats.generators = groups.size();
  if (stats_out) *stats_out = stats;
  return CutSelection(g, h, std::move(groups), search.pool()).select();
}

std::optional<Loop> shortest_nonseparating_loop(const MeshGraph& g, const HomologyBasis& h,
                                                const LoopSearchOptions& options,
                                                LoopSearchStats* stats) {
  std::vector<Loop> cuts = loops_to_cut(g, h, options, stats);
  if (cuts.empty()) return std::nullopt;
  return std::move(cuts.front());
}

}  // namespace colonflat::topology
