#include "core/segmentation/components.hpp"

#include <limits>
#include <numeric>
#include <stdexcept>

namespace colonflat::segmentation {
namespace {

// Union-find whose root is always the smallest run index of its set, so that numbering the
// roots in index order numbers the components in order of first appearance. Sets confined to
// disjoint index ranges may be worked on by different threads.
class DisjointRuns {
 public:
  explicit DisjointRuns(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  uint32_t find(uint32_t a) {
    while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];  // path halving
    return a;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a), b = find(b);
    if (a < b) parent_[b] = a;
    if (b < a) parent_[a] = b;
  }

 private:
  std::vector<uint32_t> parent_;
};

// Scans one row; with `out` null it only counts the runs.
size_t row_runs(const uint8_t* row, int64_t ni, const std::array<bool, 256>& accept, Run* out) {
  size_t count = 0;
  for (int64_t i = 0; i < ni;) {
    if (!accept[row[i]]) {
      ++i;
      continue;
    }
    const int64_t start = i;
    while (i < ni && accept[row[i]]) ++i;
    if (out) out[count] = {int32_t(start), int32_t(i - 1)};
    ++count;
  }
  return count;
}

// Unites the overlapping runs of two rows (face neighbours: overlap in i means 6-adjacency).
void unite_rows(const RunComponents& rc, size_t a, size_t b, DisjointRuns& sets) {
  size_t p = rc.row_begin[a], q = rc.row_begin[b];
  const size_t pe = rc.row_begin[a + 1], qe = rc.row_begin[b + 1];
  while (p < pe && q < qe) {
    const Run &x = rc.runs[p], &y = rc.runs[q];
    if (x.i0 <= y.i1 && y.i0 <= x.i1) sets.unite(uint32_t(p), uint32_t(q));
    if (x.i1 < y.i1)
      ++p;
    else
      ++q;
  }
}

}  // namespace

RunComponents label_components(const std::array<int64_t, 3>& dims, const uint8_t* values,
                               const std::array<bool, 256>& accept) {
  RunComponents rc;
  rc.dims = dims;
  const int64_t ni = dims[0], nj = dims[1], rows = dims[1] * dims[2];
  rc.row_begin.assign(size_t(rows) + 1, 0);
#pragma omp parallel for schedule(static)
  for (int64_t r = 0; r < rows; ++r)
    rc.row_begin[r + 1] = row_runs(values + r * ni, ni, accept, nullptr);
  std::partial_sum(rc.row_begin.begin(), rc.row_begin.end(), rc.row_begin.begin());
  if (rc.row_begin.back() >= std::numeric_limits<uint32_t>::max())
    throw std::length_error("label_components: too many runs");
  rc.runs.resize(rc.row_begin.back());
#pragma omp parallel for schedule(static)
  for (int64_t r = 0; r < rows; ++r)
    row_runs(values + r * ni, ni, accept, rc.runs.data() + rc.row_begin[r]);

  DisjointRuns sets(rc.runs.size());
  for (int64_t r = 0; r < rows; ++r) {
    if (r % nj > 0) unite_rows(rc, size_t(r), size_t(r - 1), sets);
    if (r >= nj) unite_rows(rc, size_t(r), size_t(r - nj), sets);
  }
  rc.component.resize(rc.runs.size());
  for (size_t n = 0; n < rc.runs.size(); ++n) {
    const uint32_t root = sets.find(uint32_t(n));
    rc.component[n] = root == n ? rc.count++ : rc.component[root];
  }
  return rc;
}

std::vector<uint8_t> reaches_side_in_slice(const RunComponents& rc) {
  const int64_t ni = rc.dims[0], nj = rc.dims[1], nk = rc.dims[2];
  DisjointRuns sets(rc.runs.size());
  std::vector<uint8_t> side(rc.runs.size(), 0), out(rc.runs.size(), 0);
#pragma omp parallel for schedule(dynamic, 4)
  for (int64_t k = 0; k < nk; ++k) {
    const size_t first = size_t(k * nj);
    for (int64_t j = 1; j < nj; ++j) unite_rows(rc, first + size_t(j), first + size_t(j - 1), sets);
    for (int64_t j = 0; j < nj; ++j)
      for (size_t n = rc.row_begin[first + size_t(j)]; n < rc.row_begin[first + size_t(j) + 1]; ++n)
        if (j == 0 || j == nj - 1 || rc.runs[n].i0 == 0 || rc.runs[n].i1 == ni - 1)
          side[sets.find(uint32_t(n))] = 1;
    for (size_t n = rc.row_begin[first]; n < rc.row_begin[first + size_t(nj)]; ++n)
      out[n] = side[sets.find(uint32_t(n))];
  }
  return out;
}

}  // namespace colonflat::segmentation
