// Intrinsic Delaunay flips on implicit halfedges.
#include "core/conformal/intrinsic_delaunay.hpp"

#include <algorithm>
#include <cmath>

#include "core/conformal/parallel.hpp"

namespace colonflat::conformal {

namespace {

// A flip only fixes a weight that is clearly negative: cocircular quads (α + β = π, common on
// regular grids) would otherwise flip back and forth on rounding noise.
constexpr double kFlipTolerance = 1e-10;

// Flips the edge of interior halfedge h = (a→b) in faces (a, b, c) and (b, a, d) to c–d. The
// two faces keep their slots: h's face becomes (d, c, a), the twin's (c, d, b), so only the four
// outer halfedges move and their twins are re-pointed.
void flip(IntrinsicTriangulation& tri, int h) {
  Halfedges& he = tri.he;
  const int t = he.twin[size_t(h)];
  const int h1 = Halfedges::next(h), h2 = Halfedges::prev(h);  // b→c, c→a
  const int t1 = Halfedges::next(t), t2 = Halfedges::prev(t);  // a→d, d→b
  const int a = he.tail[size_t(h)], b = he.tail[size_t(t)];
  const int c = he.tail[size_t(h2)], d = he.tail[size_t(t2)];
  const double lab = tri.length[size_t(h)];
  const Eigen::Vector2d pc = layout_apex(lab, tri.length[size_t(h2)], tri.length[size_t(h1)]);
  Eigen::Vector2d pd = layout_apex(lab, tri.length[size_t(t1)], tri.length[size_t(t2)]);
  pd.y() = -pd.y();
  const double lcd = (pc - pd).norm();

  struct Outer {
    int twin, tail;
    double length;
  };
  const Outer bc{he.twin[size_t(h1)], b, tri.length[size_t(h1)]};
  const Outer ca{he.twin[size_t(h2)], c, tri.length[size_t(h2)]};
  const Outer ad{he.twin[size_t(t1)], a, tri.length[size_t(t1)]};
  const Outer db{he.twin[size_t(t2)], d, tri.length[size_t(t2)]};
  // An outer halfedge may be the twin of another one (a loop edge): follow it to its new slot.
  auto moved = [&](int g) { return g == h1 ? t2 : g == h2 ? h1 : g == t1 ? h2 : g == t2 ? t1 : g; };
  auto place = [&](int slot, Outer o) {
    o.twin = o.twin >= 0 ? moved(o.twin) : o.twin;
    he.tail[size_t(slot)] = o.tail;
    he.twin[size_t(slot)] = o.twin;
    tri.length[size_t(slot)] = o.length;
    if (o.twin >= 0) he.twin[size_t(o.twin)] = slot;
  };
  he.tail[size_t(h)] = d;  // face of h: d→c, c→a, a→d
  place(h1, ca);
  place(h2, ad);
  he.tail[size_t(t)] = c;  // face of t: c→d, d→b, b→c
  place(t1, db);
  place(t2, bc);
  tri.length[size_t(h)] = tri.length[size_t(t)] = lcd;
}

}  // namespace

Eigen::Vector2d layout_apex(double base, double to_start, double to_end) {
  const double x = (base * base + to_start * to_start - to_end * to_end) / (2 * base);
  return {x, std::sqrt(std::max(0.0, to_start * to_start - x * x))};
}

double triangle_area(double a, double b, double c) {
  if (a < b) std::swap(a, b);
  if (b < c) std::swap(b, c);
  if (a < b) std::swap(a, b);
  const double s = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  return 0.25 * std::sqrt(std::max(0.0, s));
}

double IntrinsicTriangulation::cot_opposite(int h) const {
  const double a = length[size_t(h)];
  const double b = length[size_t(Halfedges::next(h))];
  const double c = length[size_t(Halfedges::prev(h))];
  return (b * b + c * c - a * a) / (4 * triangle_area(a, b, c));
}

double IntrinsicTriangulation::weight(int h) const {
  const int t = he.twin[size_t(h)];
  return 0.5 * (cot_opposite(h) + (t >= 0 ? cot_opposite(t) : 0.0));
}

double IntrinsicTriangulation::face_area(int f) const {
  return triangle_area(length[size_t(3 * f)], length[size_t(3 * f + 1)], length[size_t(3 * f + 2)]);
}

IntrinsicTriangulation intrinsic_from(const std::vector<Eigen::Vector3d>& points,
                                      const Halfedges& he) {
  IntrinsicTriangulation tri;
  tri.he = he;
  tri.length.resize(he.tail.size());
  for (int h = 0; h < he.num_halfedges(); ++h)
    tri.length[size_t(h)] =
        (points[size_t(he.head(h))] - points[size_t(he.tail[size_t(h)])]).norm();
  return tri;
}

long flip_to_delaunay(IntrinsicTriangulation& tri) {
  Halfedges& he = tri.he;
  std::vector<char> queued(he.tail.size(), 0);
  std::vector<int> stack;
  auto push = [&](int h) {
    if (he.is_boundary(h)) return;
    const int c = he.canonical(h);
    if (!queued[size_t(c)]) {
      queued[size_t(c)] = 1;
      stack.push_back(c);
    }
  };
  // Only edges that violate the condition start the queue (found in parallel); the flips then
  // queue the edges around them.
  std::vector<char> bad(he.tail.size(), 0);
#pragma omp parallel for schedule(static) if (he.num_halfedges() > kParallelItems)
  for (int h = 0; h < he.num_halfedges(); ++h)
    bad[size_t(h)] = !he.is_boundary(h) && he.is_canonical(h) && tri.weight(h) < -kFlipTolerance;
  for (int h = 0; h < he.num_halfedges(); ++h)
    if (bad[size_t(h)]) push(h);
  long flips = 0;
  while (!stack.empty()) {
    const int h = stack.back();
    stack.pop_back();
    queued[size_t(h)] = 0;
    // Flips move outer halfedges between slots, so an entry names a slot, not an edge: test
    // whatever edge is there now (its edge was re-queued under its new slot when it moved).
    if (he.is_boundary(h) || tri.weight(h) >= -kFlipTolerance) continue;
    flip(tri, h);
    ++flips;
    const int t = he.twin[size_t(h)];
    for (int g : {Halfedges::next(h), Halfedges::prev(h), Halfedges::next(t), Halfedges::prev(t)})
      push(g);
  }
  return flips;
}

}  // namespace colonflat::conformal
