// Extrinsic flips with geometric guards, in rounds of independent flips.
#include "core/conformal/extrinsic_flips.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/conformal/triangle_geometry.hpp"

namespace colonflat::conformal {

namespace {

constexpr double kCapCosine = -0.9396926207859084;  // cos 160°
// The new edge may pass at most this fraction of its length away from the old one: the two
// faces must be nearly coplanar (a cap always is: its apex lies almost on the old edge).
constexpr double kMaxBend = 0.05;
constexpr int kMaxRounds = 8;

using Eigen::Vector3d;

// The distance between segments pq and rs (Eberly's clamped closest points).
double segment_distance(const Vector3d& p, const Vector3d& q, const Vector3d& r,
                        const Vector3d& s) {
  const Vector3d d1 = q - p, d2 = s - r, w = p - r;
  const double a = d1.dot(d1), e = d2.dot(d2), f = d2.dot(w), c = d1.dot(w), b = d1.dot(d2);
  const double denom = a * e - b * b;
  double t1 = denom > 1e-300 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  double t2 = (b * t1 + f) / e;
  if (t2 < 0 || t2 > 1) {
    t2 = std::clamp(t2, 0.0, 1.0);
    t1 = std::clamp((b * t2 - c) / a, 0.0, 1.0);
  }
  return (p + t1 * d1 - (r + t2 * d2)).norm();
}

// Whether vertices x and y share an edge (walks x's fan from outgoing halfedge g both ways).
bool adjacent(const Halfedges& he, int g, int y) {
  for (int h = g;;) {
    if (he.head(h) == y || he.tail[size_t(Halfedges::prev(h))] == y) return true;
    const int t = he.twin[size_t(Halfedges::prev(h))];
    if (t < 0 || t == g) break;
    h = t;
  }
  for (int h = g; he.twin[size_t(h)] >= 0;) {
    h = Halfedges::next(he.twin[size_t(h)]);
    if (h == g) break;
    if (he.head(h) == y) return true;
  }
  return false;
}

}  // namespace

FlipCheck check_flip(const Annulus& annulus, int h) {
  const Halfedges& he = annulus.he;
  const std::vector<Vector3d>& p = annulus.mesh.points;
  FlipCheck check;
  const int t = he.twin[size_t(h)];
  if (t < 0) return check;
  const int a = he.tail[size_t(h)], b = he.tail[size_t(t)];
  const int c = he.tail[size_t(Halfedges::prev(h))], d = he.tail[size_t(Halfedges::prev(t))];
  if (c == d || (annulus.loop_of[size_t(c)] >= 0 && annulus.loop_of[size_t(d)] >= 0)) return check;
  if (adjacent(he, Halfedges::prev(h), d)) return check;
  const Vector3d& pa = p[size_t(a)];
  const Vector3d& pb = p[size_t(b)];
  const Vector3d& pc = p[size_t(c)];
  const Vector3d& pd = p[size_t(d)];
  const Vector3d reference = (pb - pa).cross(pc - pa) + (pa - pb).cross(pd - pb);
  if ((pc - pd).cross(pa - pd).dot(reference) <= 0 || (pd - pc).cross(pb - pc).dot(reference) <= 0)
    return check;  // the new faces would fold over
  if (segment_distance(pa, pb, pc, pd) > kMaxBend * (pc - pd).norm()) return check;
  check.old_min_angle = std::min(min_angle(pa, pb, pc), min_angle(pb, pa, pd));
  check.new_min_angle = std::min(min_angle(pd, pc, pa), min_angle(pc, pd, pb));
  check.safe = true;
  return check;
}

void flip_edge(TriMesh& mesh, const Halfedges& he, int h) {
  const int t = he.twin[size_t(h)];
  const int a = he.tail[size_t(h)], b = he.tail[size_t(t)];
  const int c = he.tail[size_t(Halfedges::prev(h))], d = he.tail[size_t(Halfedges::prev(t))];
  mesh.triangles[size_t(Halfedges::face(h))] = {d, c, a};
  mesh.triangles[size_t(Halfedges::face(t))] = {c, d, b};
}

int flip_caps(Annulus& annulus) {
  int total = 0;
  for (int round = 0; round < kMaxRounds; ++round) {
    const Halfedges& he = annulus.he;
    const std::vector<Vector3d>& p = annulus.mesh.points;
    std::vector<char> touched(p.size(), 0);
    int flips = 0;
    for (int h = 0; h < he.num_halfedges(); ++h) {
      const int c = he.tail[size_t(Halfedges::prev(h))];
      const int a = he.tail[size_t(h)], b = he.head(h);
      if (he.is_boundary(h)) continue;
      const Vector3d ca = p[size_t(a)] - p[size_t(c)], cb = p[size_t(b)] - p[size_t(c)];
      if (ca.dot(cb) > kCapCosine * ca.norm() * cb.norm()) continue;  // not wider than 160°
      const int d = he.tail[size_t(Halfedges::prev(he.twin[size_t(h)]))];
      if (touched[size_t(a)] || touched[size_t(b)] || touched[size_t(c)] || touched[size_t(d)])
        continue;
      const FlipCheck check = check_flip(annulus, h);
      if (!check.safe || check.new_min_angle <= check.old_min_angle) continue;
      flip_edge(annulus.mesh, he, h);
      for (int v : {a, b, c, d}) touched[size_t(v)] = 1;
      ++flips;
    }
    if (flips == 0) break;
    annulus.rebuild();
    total += flips;
  }
  return total;
}

}  // namespace colonflat::conformal
