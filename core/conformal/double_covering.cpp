// The double covering T = M ∪ M', its harmonic 1-forms, the conjugate and the integration.
#include "core/conformal/double_covering.hpp"

#include <cmath>
#include <functional>

#include "core/common/errors.hpp"
#include "core/conformal/cotan_laplacian.hpp"
#include "core/conformal/dual_cut.hpp"
#include "core/conformal/one_forms.hpp"
#include "core/conformal/sparse_cholesky.hpp"

namespace colonflat::conformal {

namespace {

// M keeps its vertices, faces and halfedges; M' appends a copy of each interior vertex and each
// face with its corners reversed. Halfedge 3f + k of M has its reversed copy at
// mirror(3f + k) = 3 (F + f) + 2 − k. Twins come from M's (not from vertex pairs, which the
// intrinsic triangulation may repeat); a boundary halfedge's twin is its own mirror: the glue.
struct Torus {
  IntrinsicTriangulation tri;
  int faces_of_m = 0;
  [[nodiscard]] int mirror(int h) const { return 3 * (faces_of_m + h / 3) + 2 - h % 3; }
};

Torus double_cover(const IntrinsicTriangulation& m, const std::vector<int>& loop_of) {
  const Halfedges& he = m.he;
  Torus t;
  t.faces_of_m = he.num_faces();
  std::vector<int> copy(size_t(he.num_vertices));
  int nv = he.num_vertices;
  for (size_t v = 0; v < copy.size(); ++v) copy[v] = loop_of[v] >= 0 ? int(v) : nv++;
  Halfedges& th = t.tri.he;
  th.num_vertices = nv;
  th.tail.resize(2 * he.tail.size());
  th.twin.resize(2 * he.tail.size());
  t.tri.length.resize(2 * he.tail.size());
  for (int h = 0; h < he.num_halfedges(); ++h) {
    const int r = t.mirror(h);
    th.tail[size_t(h)] = he.tail[size_t(h)];
    th.tail[size_t(r)] = copy[size_t(he.head(h))];
    t.tri.length[size_t(h)] = t.tri.length[size_t(r)] = m.length[size_t(h)];
    const int tw = he.twin[size_t(h)];
    th.twin[size_t(h)] = tw >= 0 ? tw : r;
    th.twin[size_t(r)] = tw >= 0 ? t.mirror(tw) : h;
  }
  return t;
}

// The gradient of a 1-form on face f in the face's own frame (i at the origin, j on the x axis,
// k above), from its values on i→j and i→k.
Eigen::Vector2d face_gradient(const IntrinsicTriangulation& tri, int f, double ij, double ik,
                              Eigen::Vector2d* pj, Eigen::Vector2d* pk) {
  const double l0 = tri.length[size_t(3 * f)], l1 = tri.length[size_t(3 * f + 1)];
  const double l2 = tri.length[size_t(3 * f + 2)];
  *pj = {l0, 0.0};
  *pk = layout_apex(l0, l2, l1);
  const double gx = ij / l0;
  return {gx, (ik - gx * pk->x()) / pk->y()};
}

// ∫ a ∧ (−*b) with *b taken face by face as b's gradient rotated by +90° about the normal
// (eq. 3): the rotated field's values on the face's edges, wedged with a's.
template <class A, class B>
double wedge_with_rotated(const IntrinsicTriangulation& tri, A&& a, B&& b) {
  double sum = 0;
  for (int f = 0; f < tri.he.num_faces(); ++f) {
    Eigen::Vector2d pj, pk;
    const Eigen::Vector2d g = face_gradient(tri, f, b(3 * f), -b(3 * f + 2), &pj, &pk);
    const Eigen::Vector2d minus_jg(g.y(), -g.x());
    const double c_ij = minus_jg.dot(pj), c_ik = minus_jg.dot(pk);
    const double a_ij = a(3 * f), a_ik = -a(3 * f + 2);
    sum += 0.5 * (a_ij * c_ik - a_ik * c_ij);
  }
  return sum;
}

// Integrates a closed 1-form over M's faces from `root` (value 0), face by face.
Eigen::VectorXd integrate(const Halfedges& he, int root, const std::function<double(int)>& form) {
  Eigen::VectorXd value = Eigen::VectorXd::Constant(he.num_vertices, std::nan(""));
  value[root] = 0;
  std::vector<char> queued(size_t(he.num_faces()), 0);
  std::vector<int> queue;
  for (int h = 0; h < he.num_halfedges(); ++h)
    if (he.tail[size_t(h)] == root) {
      queue.push_back(Halfedges::face(h));
      queued[size_t(Halfedges::face(h))] = 1;
      break;
    }
  for (size_t q = 0; q < queue.size(); ++q) {
    const int f = queue[q];
    int known = 3 * f;
    while (std::isnan(value[he.tail[size_t(known)]])) ++known;
    for (int h = known, k = 0; k < 2; ++k, h = Halfedges::next(h))
      if (std::isnan(value[he.head(h)])) value[he.head(h)] = value[he.tail[size_t(h)]] + form(h);
    for (int h = 3 * f; h < 3 * f + 3; ++h) {
      const int t = he.twin[size_t(h)];
      if (t >= 0 && !queued[size_t(Halfedges::face(t))]) {
        queued[size_t(Halfedges::face(t))] = 1;
        queue.push_back(Halfedges::face(t));
      }
    }
  }
  return value;
}

}  // namespace

HarmonicPair double_covering_pair(const IntrinsicTriangulation& tri,
                                  const std::vector<int>& loop_of, Timings& timings) {
  Stopwatch watch;
  const Torus torus = double_cover(tri, loop_of);
  const Halfedges& th = torus.tri.he;
  const int mh = tri.he.num_halfedges();
  watch.record(timings, "double_cover");

  // Closed cochains for the homology basis. Around (γ1 = B0): the dual cut of M, and its mirror
  // with the sign that makes it symmetric under the reflection. Along (γ2): dg on M with g = 0
  // on B0 and 1 elsewhere — it counts crossings of a loop just inside B0 — and 0 on M'.
  const std::vector<double> kappa_m = dual_cut(tri.he, loop_of).kappa;
  std::vector<double> around(th.tail.size(), 0.0), along(th.tail.size(), 0.0);
  for (int h = 0; h < mh; ++h) {
    around[size_t(h)] = kappa_m[size_t(h)];
    around[size_t(torus.mirror(h))] = -kappa_m[size_t(h)];
    const double g_tail = loop_of[size_t(tri.he.tail[size_t(h)])] == 0 ? 0.0 : 1.0;
    const double g_head = loop_of[size_t(tri.he.head(h))] == 0 ? 0.0 : 1.0;
    along[size_t(h)] = g_head - g_tail;
  }

  // ω = cochain + df with f minimising the cotangent energy: L f = δ(k · cochain). T is closed,
  // so L is singular on constants; vertex 0 is pinned.
  const std::vector<double> weight = cotan_weights(torus.tri);
  std::vector<int> unknown(size_t(th.num_vertices));
  for (size_t v = 0; v < unknown.size(); ++v) unknown[v] = int(v) - 1;
  const int n = th.num_vertices - 1;
  const Eigen::SparseMatrix<double> lower = laplacian_block(th, weight, unknown, n);
  watch.record(timings, "laplacian");
  SparseCholesky cholesky;
  cholesky.factorize(lower, "cotangent Laplacian of the double covering");
  add_timing(timings, "analyse", cholesky.analyse_s);
  add_timing(timings, "factorize", cholesky.factor_s);
  watch.lap();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(th.num_vertices);
  auto harmonic = [&](const std::vector<double>& cochain) {
    const Eigen::VectorXd x =
        cholesky.solve(laplacian_rhs(th, weight, unknown, n, zero, &cochain, 1.0));
    Eigen::VectorXd f(th.num_vertices);
    f[0] = 0;
    f.tail(n) = x;
    return f;
  };
  const Eigen::VectorXd f2 = harmonic(along);
  auto omega2 = [&](int h) { return along[size_t(h)] + f2[th.head(h)] - f2[th.tail[size_t(h)]]; };
  watch.record(timings, "solve_phi");
  const Eigen::VectorXd f1 = harmonic(around);
  auto omega1 = [&](int h) { return around[size_t(h)] + f1[th.head(h)] - f1[th.tail[size_t(h)]]; };

  // ω* = λ1 ω1 + λ2 ω2 with ∫ ωi ∧ ω* = ∫ ωi ∧ (−*ω2) for both basis forms (Gu & Yau): the
  // harmonic form that pairs with the homology basis as the rotated ω2 does, signed so that
  // (ψ, φ) keeps the orientation. ∫ ω1 ∧ ω1 = ∫ ω2 ∧ ω2 = 0. (Matching wedges gives the period
  // 2 λ1 = E(φ), the annulus formulation's flux; an L² projection of the rotated form would give
  // 1 / E(ψ̂) instead, which differs at O(h²).)
  const double w12 = wedge(th, omega1, omega2);
  const double r1 = wedge_with_rotated(torus.tri, omega1, omega2);
  const double r2 = wedge_with_rotated(torus.tri, omega2, omega2);
  if (!(std::abs(w12) > 1e-9))
    throw SolverError("conformal: degenerate homology basis on the double covering");
  const double lambda1 = -r2 / w12, lambda2 = r1 / w12;

  // Each half of γ2 carries half of ω2's period, so on M: φ = 2 ∫ ω2, ψ = 2 ∫ ω*.
  const int root = tri.he.tail[size_t([&] {
    int h = 0;
    while (!(tri.he.is_boundary(h) && loop_of[size_t(tri.he.tail[size_t(h)])] == 0)) ++h;
    return h;
  }())];
  auto dphi = [&](int h) { return 2 * omega2(h); };
  auto dpsi = [&](int h) { return 2 * (lambda1 * omega1(h) + lambda2 * omega2(h)); };
  HarmonicPair pair;
  pair.phi = integrate(tri.he, root, dphi);
  pair.psi = integrate(tri.he, root, dpsi);
  pair.period = 2 * lambda1;
  pair.factor_nonzeros = cholesky.factor_nonzeros;
  pair.factor_flops = cholesky.factor_flops;
  pair.nested_dissection = cholesky.nested_dissection_chosen;
  pair.conformal_energy = conformal_energy(tri.he, cotan_weights(tri), dpsi, dphi);
  watch.record(timings, "solve_psi");
  return pair;
}

}  // namespace colonflat::conformal
