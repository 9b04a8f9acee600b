// Cotangent weights and a direct compressed-column assembly of the Laplacian: one pass to count,
// one to fill, then a short sort per column. Triplets would sort ~4 entries per vertex globally.
#include "core/conformal/cotan_laplacian.hpp"

#include <algorithm>

#include "core/conformal/parallel.hpp"

namespace colonflat::conformal {

std::vector<double> cotan_weights(const IntrinsicTriangulation& tri) {
  const int n = tri.he.num_halfedges();
  std::vector<double> half(static_cast<size_t>(n));
#pragma omp parallel for schedule(static) if (n > kParallelItems)
  for (int h = 0; h < n; ++h) half[size_t(h)] = 0.5 * tri.cot_opposite(h);
  std::vector<double> weight(static_cast<size_t>(n));
#pragma omp parallel for schedule(static) if (n > kParallelItems)
  for (int h = 0; h < n; ++h) {
    const int t = tri.he.twin[size_t(h)];
    weight[size_t(h)] = half[size_t(h)] + (t >= 0 ? half[size_t(t)] : 0.0);
  }
  return weight;
}

Eigen::SparseMatrix<double> laplacian_block(const Halfedges& he, const std::vector<double>& weight,
                                            const std::vector<int>& index, int unknowns) {
  std::vector<int> outer(size_t(unknowns) + 1, 0);
  std::vector<double> diag(size_t(unknowns), 0.0);
  auto for_each_edge = [&](auto&& visit) {
    for (int h = 0; h < he.num_halfedges(); ++h) {
      if (!he.is_canonical(h)) continue;
      const int a = index[size_t(he.tail[size_t(h)])], b = index[size_t(he.head(h))];
      if (he.tail[size_t(h)] != he.head(h)) visit(a, b, weight[size_t(h)]);
    }
  };
  for_each_edge([&](int a, int b, double w) {
    if (a >= 0) diag[size_t(a)] += w;
    if (b >= 0) diag[size_t(b)] += w;
    if (a >= 0 && b >= 0) ++outer[size_t(std::min(a, b)) + 1];
  });
  for (size_t c = 0; c < size_t(unknowns); ++c) outer[c + 1] += outer[c] + 1;  // + the diagonal
  std::vector<int> rows(size_t(outer.back()));
  std::vector<double> values(rows.size());
  std::vector<int> fill(outer.begin(), outer.end() - 1);
  for (size_t c = 0; c < size_t(unknowns); ++c) {
    rows[size_t(fill[c])] = int(c);
    values[size_t(fill[c]++)] = diag[c];
  }
  for_each_edge([&](int a, int b, double w) {
    if (a < 0 || b < 0) return;
    const auto c = size_t(std::min(a, b));
    rows[size_t(fill[c])] = std::max(a, b);
    values[size_t(fill[c]++)] = -w;
  });
  // Sort each column by row and merge multi-edges (the diagonal, row = column, comes first),
  // in place and in parallel; then close the gaps.
  std::vector<int> kept(static_cast<size_t>(unknowns));
#pragma omp parallel for schedule(static) if (unknowns > kParallelItems)
  for (int c = 0; c < unknowns; ++c) {
    const int begin = outer[size_t(c)], end = outer[size_t(c) + 1];
    for (int k = begin + 1; k < end; ++k)  // insertion sort: a column has ~4 entries
      for (int j = k; j > begin && rows[size_t(j - 1)] > rows[size_t(j)]; --j) {
        std::swap(rows[size_t(j - 1)], rows[size_t(j)]);
        std::swap(values[size_t(j - 1)], values[size_t(j)]);
      }
    int last = begin;
    for (int k = begin + 1; k < end; ++k) {
      if (rows[size_t(k)] == rows[size_t(last)]) {
        values[size_t(last)] += values[size_t(k)];
      } else {
        ++last;
        rows[size_t(last)] = rows[size_t(k)];
        values[size_t(last)] = values[size_t(k)];
      }
    }
    kept[size_t(c)] = last - begin + 1;
  }
  std::vector<int> compact_outer(outer.size(), 0);
  int out = 0;
  for (size_t c = 0; c < size_t(unknowns); ++c) {
    for (int k = 0; k < kept[c]; ++k) {
      rows[size_t(out + k)] = rows[size_t(outer[c] + k)];
      values[size_t(out + k)] = values[size_t(outer[c] + k)];
    }
    out += kept[c];
    compact_outer[c + 1] = out;
  }
  return Eigen::Map<const Eigen::SparseMatrix<double>>(
      unknowns, unknowns, out, compact_outer.data(), rows.data(), values.data());
}

Eigen::VectorXd laplacian_rhs(const Halfedges& he, const std::vector<double>& weight,
                              const std::vector<int>& index, int unknowns,
                              const Eigen::VectorXd& values, const std::vector<double>* kappa,
                              double period) {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(unknowns);
  for (int h = 0; h < he.num_halfedges(); ++h) {
    if (!he.is_canonical(h)) continue;
    const int a = he.tail[size_t(h)], b = he.head(h);
    if (a == b) continue;  // a loop edge: f_a − f_a does not depend on f
    const int ia = index[size_t(a)], ib = index[size_t(b)];
    const double w = weight[size_t(h)];
    if (ia >= 0 && ib < 0) r[ia] += w * values[b];
    if (ib >= 0 && ia < 0) r[ib] += w * values[a];
    if (kappa && (*kappa)[size_t(h)] != 0) {
      // The term k (f_b − f_a + P κ)² moves P κ k to a's side and −P κ k to b's.
      const double jump = period * w * (*kappa)[size_t(h)];
      if (ia >= 0) r[ia] += jump;
      if (ib >= 0) r[ib] -= jump;
    }
  }
  return r;
}

}  // namespace colonflat::conformal
