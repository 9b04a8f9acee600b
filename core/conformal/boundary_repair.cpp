// Sliver trimming, chord flips and splits, cap flips, and midpoint splits of boundary edges with
// obtuse opposite corners alternating with intrinsic Delaunay flips.
#include "core/conformal/boundary_repair.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "core/common/errors.hpp"
#include "core/conformal/extrinsic_flips.hpp"
#include "core/conformal/parallel.hpp"
#include "core/conformal/triangle_geometry.hpp"

namespace colonflat::conformal {

namespace {

// Boundary refinement halves an edge per round; 30 rounds shrink it by 1e9, far past any mesh.
constexpr int kMaxRounds = 30;
constexpr double kPi = std::numbers::pi;
// Boundary faces with an angle this wide opposite the boundary are slivers.
constexpr double kSliverAngle = 160.0 * kPi / 180.0;
// Ears with an angle below this (needles) are slivers too: splitting their chord would only make
// worse ones.
constexpr double kEarMinAngle = 10.0 * kPi / 180.0;
// A chord is flipped rather than split only if the new faces have no angle below this.
constexpr double kMinFlipAngle = 10.0 * kPi / 180.0;

// Splits the edge of halfedge h = (a→b) at its midpoint m: face (a, b, c) becomes (a, m, c) +
// (m, b, c), the twin's face (b, a, d) becomes (b, m, d) + (m, a, d); orientation is kept.
void split_edge(TriMesh& mesh, const Halfedges& he, int h) {
  const int a = he.tail[size_t(h)], b = he.head(h);
  const int m = int(mesh.points.size());
  mesh.points.push_back(0.5 * (mesh.points[size_t(a)] + mesh.points[size_t(b)]));
  mesh.source_vertex.push_back(-1);
  for (int g : {h, he.twin[size_t(h)]}) {
    if (g < 0) continue;
    Triangle& t = mesh.triangles[size_t(Halfedges::face(g))];
    const auto k = size_t(g % 3);
    const int end = t[(k + 1) % 3];
    const int apex = t[(k + 2) % 3];
    t[(k + 1) % 3] = m;
    mesh.triangles.push_back({m, end, apex});
  }
}

// Splits (or, where `flip` says so, flips) the edges of the canonical halfedges `which` returns
// true for, then rebuilds the annulus. Edits are independent within a round: an edge that shares
// a face or a vertex with one already edited waits for the next round, since the halfedges are
// stale until the rebuild. Returns the number of edits.
template <class Which, class Flip>
int split_round(Annulus& annulus, Which&& which, Flip&& flip) {
  const Halfedges& he = annulus.he;
  std::vector<char> touched(annulus.mesh.points.size(), 0);
  int edits = 0;
  for (int h = 0; h < he.num_halfedges(); ++h) {
    if (!he.is_canonical(h) || !which(h)) continue;
    const int t = he.twin[size_t(h)];
    std::array<int, 4> quad{he.tail[size_t(h)], he.head(h), he.tail[size_t(Halfedges::prev(h))],
                            t >= 0 ? he.tail[size_t(Halfedges::prev(t))] : he.tail[size_t(h)]};
    if (std::any_of(quad.begin(), quad.end(), [&](int v) { return touched[size_t(v)] != 0; }))
      continue;
    for (int v : quad) touched[size_t(v)] = 1;
    if (flip(h)) {
      flip_edge(annulus.mesh, he, h);
    } else {
      split_edge(annulus.mesh, he, h);
    }
    ++edits;
  }
  if (edits > 0) annulus.rebuild();
  return edits;
}

bool on_one_loop(const Annulus& annulus, int f) {
  const int loop = annulus.loop_of[size_t(annulus.he.tail[size_t(3 * f)])];
  for (int h = 3 * f; h < 3 * f + 3; ++h)
    if (annulus.loop_of[size_t(annulus.he.tail[size_t(h)])] != loop || loop < 0) return false;
  return true;
}

// Drops the vertices no face uses any more and renumbers the faces.
void drop_unused_vertices(TriMesh& mesh) {
  std::vector<int> index(mesh.points.size(), -1);
  for (const Triangle& t : mesh.triangles)
    for (int v : t) index[size_t(v)] = 0;
  TriMesh kept;
  for (size_t v = 0; v < index.size(); ++v) {
    if (index[v] < 0) continue;
    index[v] = int(kept.points.size());
    kept.points.push_back(mesh.points[v]);
    kept.source_vertex.push_back(mesh.source_vertex[v]);
  }
  kept.triangles = std::move(mesh.triangles);
  for (Triangle& t : kept.triangles)
    for (int& v : t) v = index[size_t(v)];
  mesh = std::move(kept);
}

double corner_angle(const TriMesh& mesh, const Triangle& t, int k) {
  const Eigen::Vector3d& p = mesh.points[size_t(t[size_t(k)])];
  return angle_between(mesh.points[size_t(t[size_t((k + 1) % 3)])] - p,
                       mesh.points[size_t(t[size_t((k + 2) % 3)])] - p);
}

// Whether face f is a sliver hanging on the boundary, to be removed:
//  - an ear (two boundary edges, all corners on one loop) that is part of a fin, a flap of
//    faces with every corner on that loop: the conformal map squeezes a fin to an exponentially
//    thin sliver (in the discrete map its inner vertices see only boundary values: zero area);
//  - an ear that is a needle or a cap (a sliver of a triangle: nothing visible is lost), or whose
//    chord cannot be flipped away into decent triangles (splitting it next to a needle makes
//    worse slivers than the ear itself); the remaining ears are flipped by remove_chords;
//  - an ear, or a face with one boundary edge and an interior apex, that is a cap (the angle
//    opposite the boundary edge above kSliverAngle): its apex lies almost on the boundary, and
//    removing it moves the boundary by less than the cap's height.
bool is_boundary_sliver(const Annulus& annulus, int f) {
  const Halfedges& he = annulus.he;
  int boundary = 0, inner = -1, edge = -1;
  for (int h = 3 * f; h < 3 * f + 3; ++h) he.is_boundary(h) ? (++boundary, edge = h) : inner = h;
  const Triangle& t = annulus.mesh.triangles[size_t(f)];
  if (boundary == 2 && on_one_loop(annulus, f)) {
    double smallest = kPi, largest = 0;
    for (int k = 0; k < 3; ++k) {
      smallest = std::min(smallest, corner_angle(annulus.mesh, t, k));
      largest = std::max(largest, corner_angle(annulus.mesh, t, k));
    }
    return on_one_loop(annulus, Halfedges::face(he.twin[size_t(inner)])) ||
           smallest < kEarMinAngle || largest > kSliverAngle ||
           check_flip(annulus, inner).new_min_angle <= kMinFlipAngle;
  }
  if (boundary != 1) return false;
  const int apex = (edge - 3 * f + 2) % 3;
  return annulus.loop_of[size_t(t[size_t(apex)])] < 0 &&
         corner_angle(annulus.mesh, t, apex) > kSliverAngle;
}

// Removes boundary slivers (see is_boundary_sliver) round by round, independent ones at a time:
// trimming an ear can make its neighbour the next ear of a fin.
void trim_slivers(Annulus& annulus, RepairStats& stats) {
  for (int round = 0; round < kMaxRounds; ++round) {
    const Halfedges& he = annulus.he;
    std::vector<char> drop(size_t(he.num_faces()), 0), touched(annulus.mesh.points.size(), 0);
    int n = 0;
    for (int f = 0; f < he.num_faces(); ++f) {
      const Triangle& t = annulus.mesh.triangles[size_t(f)];
      if (std::any_of(t.begin(), t.end(), [&](int v) { return touched[size_t(v)] != 0; }) ||
          !is_boundary_sliver(annulus, f))
        continue;
      for (int v : t) touched[size_t(v)] = 1;
      drop[size_t(f)] = 1;
      ++n;
    }
    if (n == 0) return;
    int b0 = -1, b1 = -1;  // loop representatives that survive (an ear's tip goes)
    std::vector<Triangle> kept;
    for (int f = 0; f < he.num_faces(); ++f) {
      if (drop[size_t(f)]) continue;
      kept.push_back(annulus.mesh.triangles[size_t(f)]);
      for (int v : kept.back()) {
        if (annulus.loop_of[size_t(v)] == 0) b0 = v;
        if (annulus.loop_of[size_t(v)] == 1) b1 = v;
      }
    }
    annulus.mesh.triangles = std::move(kept);
    const std::vector<Eigen::Vector3d> old_points = annulus.mesh.points;
    drop_unused_vertices(annulus.mesh);
    for (size_t v = 0; v < annulus.mesh.points.size(); ++v) {  // find the survivors again
      if (annulus.mesh.points[v] == old_points[size_t(b0)]) annulus.b0_vertex = int(v);
      if (annulus.mesh.points[v] == old_points[size_t(b1)]) annulus.b1_vertex = int(v);
    }
    annulus.rebuild();
    stats.sliver_faces_trimmed += n;
  }
}

bool is_chord(const Annulus& annulus, int h) {
  return !annulus.he.is_boundary(h) && annulus.loop_of[size_t(annulus.he.tail[size_t(h)])] >= 0 &&
         annulus.loop_of[size_t(annulus.he.head(h))] >= 0;
}

// A chord is flipped away where that is safe and leaves decent triangles (an ear and its
// neighbour usually are nearly coplanar), and split otherwise.
void remove_chords(Annulus& annulus, RepairStats& stats) {
  for (int round = 0; round < kMaxRounds; ++round) {
    std::vector<char> flip(annulus.he.tail.size(), 0);
    for (int h = 0; h < annulus.he.num_halfedges(); ++h)
      if (annulus.he.is_canonical(h) && is_chord(annulus, h))
        flip[size_t(h)] = check_flip(annulus, h).new_min_angle > kMinFlipAngle ? 1 : 2;
    const int n = split_round(
        annulus, [&](int h) { return flip[size_t(h)] != 0; },
        [&](int h) {
          ++(flip[size_t(h)] == 1 ? stats.chords_flipped : stats.chords_split);
          return flip[size_t(h)] == 1;
        });
    if (n == 0) return;
  }
  throw TopologyError("conformal: boundary chords could not be removed");
}

int count_negative_weights(const IntrinsicTriangulation& tri) {
  int n = 0;
  const int halfedges = tri.he.num_halfedges();
#pragma omp parallel for reduction(+ : n) schedule(static) if (halfedges > kParallelItems)
  for (int h = 0; h < halfedges; ++h)
    if (!tri.he.is_boundary(h) && tri.he.is_canonical(h) && tri.weight(h) < 0) ++n;
  return n;
}

}  // namespace

int split_longest_edges(Annulus& annulus, const std::vector<char>& faces) {
  const Halfedges& he = annulus.he;
  std::vector<char> longest(he.tail.size(), 0);
  for (int f = 0; f < he.num_faces(); ++f) {
    if (!faces[size_t(f)]) continue;
    int best = 3 * f;
    double best_length = 0;
    for (int h = 3 * f; h < 3 * f + 3; ++h) {
      const double l = (annulus.mesh.points[size_t(he.head(h))] -
                        annulus.mesh.points[size_t(he.tail[size_t(h)])])
                           .norm();
      if (l > best_length) best = h, best_length = l;
    }
    longest[size_t(he.canonical(best))] = 1;
  }
  return split_round(
      annulus, [&](int h) { return longest[size_t(h)] != 0; }, [](int) { return false; });
}

IntrinsicTriangulation repair_and_triangulate(Annulus& annulus, RepairStats& stats) {
  trim_slivers(annulus, stats);
  remove_chords(annulus, stats);
  for (int round = 0;; ++round) {
    stats.caps_flipped += flip_caps(annulus);
    IntrinsicTriangulation tri = intrinsic_from(annulus.mesh.points, annulus.he);
    if (stats.negative_weights_before == 0)  // of the input (bar boundary slivers), once
      stats.negative_weights_before = count_negative_weights(tri);
    stats.flips += flip_to_delaunay(tri);
    if (round == kMaxRounds) return tri;  // pathological slivers: keep what there is
    // Intrinsic boundary halfedges are the extrinsic ones (flips never touch them), so the
    // obtuse ones can be split in the extrinsic mesh, found by their tail vertex.
    std::vector<int> boundary_out(annulus.mesh.points.size(), -1);
    for (int h = 0; h < annulus.he.num_halfedges(); ++h)
      if (annulus.he.is_boundary(h)) boundary_out[size_t(annulus.he.tail[size_t(h)])] = h;
    std::vector<char> obtuse(annulus.he.tail.size(), 0);
    bool any = false;
    for (int h = 0; h < tri.he.num_halfedges(); ++h) {
      if (!tri.he.is_boundary(h) || tri.cot_opposite(h) >= -1e-9) continue;
      obtuse[size_t(boundary_out[size_t(tri.he.tail[size_t(h)])])] = 1;
      any = true;
    }
    if (!any) return tri;
    stats.boundary_edges_split += split_round(
        annulus, [&](int h) { return obtuse[size_t(h)] != 0; }, [](int) { return false; });
  }
}

}  // namespace colonflat::conformal
