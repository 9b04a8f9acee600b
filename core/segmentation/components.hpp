#pragma once
// 6-connected components of a voxel mask, stored as runs along i: memory proportional to the
// number of runs rather than voxels, linear time (union-find over overlapping runs).
// Private to core/segmentation.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace colonflat::segmentation {

struct Run {
  int32_t i0 = 0, i1 = 0;  ///< first and last i of the run, inclusive
};

struct RunComponents {
  std::array<int64_t, 3> dims{0, 0, 0};
  std::vector<size_t> row_begin;  ///< runs of row r = j + k·nj are [row_begin[r], row_begin[r+1])
  std::vector<Run> runs;          ///< row by row, by increasing i
  std::vector<uint32_t> component;  ///< per run: its component, 0..count-1
  uint32_t count = 0;

  [[nodiscard]] size_t rows() const { return row_begin.empty() ? 0 : row_begin.size() - 1; }
  /// The run holding voxel (i, row), if any (binary search within the row).
  [[nodiscard]] std::optional<size_t> find_run(int64_t i, size_t row) const {
    const auto first = runs.begin() + ptrdiff_t(row_begin[row]),
               last = runs.begin() + ptrdiff_t(row_begin[row + 1]);
    const auto it =
        std::upper_bound(first, last, i, [](int64_t v, const Run& r) { return v < r.i0; });
    if (it == first || std::prev(it)->i1 < i) return std::nullopt;
    return size_t(std::prev(it) - runs.begin());
  }
  /// Calls fn(j, k, run, component) for every run, in row order.
  template <class Fn>
  void for_each_run(Fn&& fn) const {
    for (size_t r = 0; r < rows(); ++r)
      for (size_t n = row_begin[r]; n < row_begin[r + 1]; ++n)
        fn(int64_t(r) % dims[1], int64_t(r) / dims[1], runs[n], component[n]);
  }
};

/// Labels the 6-connected components of the voxels whose value v has accept[v] set; `values`
/// holds one byte per voxel, i fastest. Components are numbered in order of first appearance.
RunComponents label_components(const std::array<int64_t, 3>& dims, const uint8_t* values,
                               const std::array<bool, 256>& accept);

/// Per run of `rc`: whether its blob within its slice (the runs 4-connected in that slice alone)
/// reaches the slice's side edges (i or j at the grid's border). Air outside the body does in
/// every slice; a colon that the field of view cuts does only where it is cut.
std::vector<uint8_t> reaches_side_in_slice(const RunComponents& rc);

}  // namespace colonflat::segmentation
