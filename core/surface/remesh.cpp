#include "core/surface/remesh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <vector>

namespace colonflat {
namespace {

using Eigen::Vector3d;
using Mesh = SurfaceMesh;
using VH = Mesh::VertexHandle;
using HH = Mesh::HalfedgeHandle;
using EH = Mesh::EdgeHandle;
using FH = Mesh::FaceHandle;

constexpr double kRad = std::numbers::pi / 180.0;
constexpr double kMinArea = 1e-6;                // mm²: below this, cotangent weights are noise
const double kShapedSin = std::sin(1.0 * kRad);  // a sliver's normal below this means nothing
// Splitting above 4/3 L and collapsing below 4/5 L settles at a mean edge of about 0.93 L, so L
// is the target over that: the target is the mean.
constexpr double kMeanEdgeRatio = 0.93;

// Angles are compared through the sine of a triangle's smallest angle (at most 60°, where the
// sine still grows): sin θ = 2A / (product of the two longer sides), no trigonometry needed.
double sin_min_angle(const Vector3d& a, const Vector3d& b, const Vector3d& c, double twice_area) {
  const double ab = (b - a).squaredNorm(), bc = (c - b).squaredNorm(), ca = (a - c).squaredNorm();
  const double shortest = std::min({ab, bc, ca});
  const double others = shortest == ab ? bc * ca : shortest == bc ? ab * ca : ab * bc;
  return others > 0 ? std::min(1.0, twice_area / std::sqrt(others)) : 0.0;
}

Vector3d unit_or_zero(const Vector3d& v) {
  const double n = v.norm();
  return n > 0 ? Vector3d(v / n) : Vector3d::Zero();
}

// A triangle's corners and shape.
struct Tri {
  Vector3d a, b, c;
  [[nodiscard]] Vector3d normal() const { return (b - a).cross(c - a); }
  [[nodiscard]] double sin_min() const { return sin_min_angle(a, b, c, normal().norm()); }
  [[nodiscard]] Vector3d centroid() const { return (a + b + c) / 3.0; }
};

// Whether a triangle is big and round enough for its normal to mean something.
bool is_shaped(double sin_min, double twice_area) {
  return sin_min > kShapedSin && twice_area > 2 * kMinArea;
}

// Mesh queries, inline on the kernel's handles: the Debian build of OpenMesh's library checks
// every property access with a string comparison, which made its valence, is_collapse_ok and
// face circulators the remesher's bottleneck.
class Topology {
 public:
  explicit Topology(const Mesh& mesh) : m_(mesh) {}

  [[nodiscard]] Vector3d pos(VH v) const {
    const auto& p = m_.point(v);
    return {p[0], p[1], p[2]};
  }
  [[nodiscard]] VH from(HH h) const { return m_.from_vertex_handle(h); }
  [[nodiscard]] VH to(HH h) const { return m_.to_vertex_handle(h); }
  [[nodiscard]] HH next(HH h) const { return m_.next_halfedge_handle(h); }
  [[nodiscard]] HH opp(HH h) const { return m_.opposite_halfedge_handle(h); }
  /// The next outgoing halfedge around from(h).
  [[nodiscard]] HH rotate(HH h) const { return next(opp(h)); }
  /// The triangle left of h: from(h), to(h), to(next(h)).
  [[nodiscard]] Tri triangle(HH h) const { return {pos(from(h)), pos(to(h)), pos(to(next(h)))}; }
  [[nodiscard]] Tri triangle(FH f) const { return triangle(m_.halfedge_handle(f)); }

  /// Calls fn(h) for every outgoing halfedge of v (v must have one).
  template <typename Fn>
  void for_outgoing(VH v, Fn&& fn) const {
    const HH h0 = m_.halfedge_handle(v);
    if (!h0.is_valid()) return;
    HH h = h0;
    do {
      fn(h);
      h = rotate(h);
    } while (h != h0);
  }

  [[nodiscard]] int valence(VH v) const {
    int n = 0;
    for_outgoing(v, [&](HH) { ++n; });
    return n;
  }

  /// Area-weighted unit normal at v.
  [[nodiscard]] Vector3d vertex_normal(VH v) const {
    Vector3d n = Vector3d::Zero();
    for_outgoing(v, [&](HH h) {
      if (!m_.is_boundary(h)) n += triangle(h).normal();
    });
    return unit_or_zero(n);
  }

  /// OpenMesh's is_collapse_ok for v0 = from(h) → v1 = to(h): the link condition (the rings of
  /// v0 and v1 share only the two vertices opposite the edge) plus its boundary rules.
  [[nodiscard]] bool collapse_ok(HH h, std::vector<VH>& ring) const {
    const HH o = opp(h);
    const VH v0 = from(h), v1 = to(h);
    if (m_.status(m_.edge_handle(h)).deleted() || m_.status(v0).deleted() ||
        m_.status(v1).deleted())
      return false;
    VH vl, vr;
    for (HH side : {h, o}) {
      if (m_.is_boundary(side)) continue;
      const HH h1 = next(side), h2 = next(h1);
      if (m_.is_boundary(opp(h1)) && m_.is_boundary(opp(h2))) return false;
      (side == h ? vl : vr) = to(h1);
    }
    if (vl == vr) return false;
    ring.clear();
    for_outgoing(v1, [&](HH g) { ring.push_back(to(g)); });
    bool shared = false;
    for_outgoing(v0, [&](HH g) {
      const VH w = to(g);
      if (w != vl && w != vr && std::find(ring.begin(), ring.end(), w) != ring.end()) shared = true;
    });
    if (shared) return false;
    return !(m_.is_boundary(v0) && m_.is_boundary(v1) && !m_.is_boundary(h) && !m_.is_boundary(o));
  }

  /// OpenMesh's is_flip_ok: interior edge whose flipped edge does not exist yet.
  [[nodiscard]] bool flip_ok(EH e) const {
    if (m_.is_boundary(e)) return false;
    const VH c = to(next(m_.halfedge_handle(e, 0))), d = to(next(m_.halfedge_handle(e, 1)));
    if (c == d) return false;
    bool exists = false;
    for_outgoing(c, [&](HH g) { exists = exists || to(g) == d; });
    return !exists;
  }

 private:
  const Mesh& m_;
};

// A triangle an operation would create, and the unit normal it must stay close to.
struct NewFace {
  Tri tri;
  Vector3d reference;
};

// What an operation must respect: the smallest angle (as its sine) and area it may create, how
// far a face's normal may turn, the longest edge it may create.
struct Limits {
  double sin_floor;
  double min_cos;
  double max_edge;
  double min_area = kMinArea;
};

class Remesher {
 public:
  Remesher(Mesh& mesh, const SurfaceOracle& oracle, const RemeshOptions& options)
      : mesh_(mesh),
        topo_(mesh),
        oracle_(oracle),
        o_(options),
        lo_(0.8 * options.target_edge_mm / kMeanEdgeRatio),
        hi_(4.0 / 3.0 * options.target_edge_mm / kMeanEdgeRatio),
        sin_soft_(std::sin(options.min_angle_deg * kRad)) {}

  RemeshStats run(const ProgressFn& progress);

 private:
  size_t split_long_edges();
  size_t collapse_short_edges();
  size_t equalize_valences();
  void relax_tangentially();
  [[nodiscard]] bool moved_badly(FH f) const;
  void undo_bad_moves();
  size_t repair(double sin_threshold);
  bool repair_face(FH f, double sin_threshold);

  [[nodiscard]] std::optional<Vector3d> snap(const Vector3d& p, const Vector3d& normal,
                                             double max_move) const;
  bool try_collapse(HH h, const Limits& limits);
  bool try_flip(EH e, const Limits& limits, bool require_better_angles);
  [[nodiscard]] bool acceptable(std::span<const NewFace> faces, std::span<const Tri> old_faces,
                                const Limits& limits, double* new_sin_min) const;
  void finish_stats();

  Mesh& mesh_;
  Topology topo_;
  const SurfaceOracle& oracle_;
  RemeshOptions o_;
  double lo_, hi_, sin_soft_;
  std::vector<NewFace> new_faces_;
  std::vector<Tri> old_faces_;
  std::vector<VH> ring_;
  std::vector<Vector3d> before_, face_normal_;  // per vertex and face, before a relaxation
  std::vector<double> face_sin_;
  RemeshStats stats_;
};

// Onto the surface: Newton steps, or a search along the mesh normal where they fail.
std::optional<Vector3d> Remesher::snap(const Vector3d& p, const Vector3d& normal,
                                       double max_move) const {
  if (auto q = oracle_.project(p, max_move)) return q;
  return oracle_.project_along(p, normal, max_move);
}

bool Remesher::acceptable(std::span<const NewFace> faces, std::span<const Tri> old_faces,
                          const Limits& limits, double* new_sin_min) const {
  double smallest = 1.0;
  for (const NewFace& f : faces) {
    const Vector3d n = f.tri.normal();
    const double twice_area = n.norm();
    const double s = sin_min_angle(f.tri.a, f.tri.b, f.tri.c, twice_area);
    if (s < limits.sin_floor || twice_area < 2 * limits.min_area) return false;
    // A sliver's normal is noise, and a sliver is removed later anyway: only real faces may
    // not fold over.
    if (is_shaped(s, twice_area) && f.reference.dot(n) < limits.min_cos * twice_area) return false;
    smallest = std::min(smallest, s);
  }
  // The costliest test last. Where the extracted surface itself strays from the field's (a fold
  // thinner than a voxel), the faces there may stray as far, but no further.
  double allowed = o_.max_deviation_mm;
  bool widened = false;
  for (const NewFace& f : faces) {
    const double d = oracle_.distance(f.tri.centroid());
    if (d <= allowed) continue;
    if (!widened)
      for (const Tri& t : old_faces) allowed = std::max(allowed, oracle_.distance(t.centroid()));
    widened = true;
    if (d > allowed) return false;
  }
  if (new_sin_min) *new_sin_min = smallest;
  return true;
}

// Halfedge collapse v0 → v1: v0 goes, its faces are re-attached to v1, which stays where it is
// (on the surface). The link condition keeps the topology.
bool Remesher::try_collapse(HH h, const Limits& limits) {
  const VH v0 = topo_.from(h), v1 = topo_.to(h);
  const Vector3d p1 = topo_.pos(v1);
  bool too_long = false;  // the cheapest test first: it refuses most collapses
  topo_.for_outgoing(v0, [&](HH g) {
    too_long =
        too_long || (topo_.pos(topo_.to(g)) - p1).squaredNorm() > limits.max_edge * limits.max_edge;
  });
  if (too_long || !topo_.collapse_ok(h, ring_)) return false;
  const HH gone_right = topo_.next(topo_.opp(h));  // v0 → vr, in the face right of h
  double old_sin = 1.0, old_area = std::numeric_limits<double>::infinity();
  Vector3d around = Vector3d::Zero();
  new_faces_.clear();
  old_faces_.clear();
  topo_.for_outgoing(v0, [&](HH g) {
    if (mesh_.is_boundary(g)) return;
    Tri t = topo_.triangle(g);  // (v0, w, x)
    old_faces_.push_back(t);
    const Vector3d n = t.normal();
    const double s = sin_min_angle(t.a, t.b, t.c, n.norm());
    old_sin = std::min(old_sin, s);
    old_area = std::min(old_area, 0.5 * n.norm());
    around += n;
    if (g == h || g == gone_right) return;  // the two faces the collapse removes
    t.a = p1;
    new_faces_.push_back({t, is_shaped(s, n.norm()) ? unit_or_zero(n) : Vector3d::Zero()});
  });
  around = unit_or_zero(around);
  for (NewFace& f : new_faces_)
    if (f.reference == Vector3d::Zero()) f.reference = around;
  // Never worse than before: the limits give way only to what is already there.
  Limits local = limits;
  local.sin_floor = std::min(limits.sin_floor, old_sin);
  local.min_area = std::min(limits.min_area, old_area);
  if (!acceptable(new_faces_, old_faces_, local, nullptr)) return false;
  mesh_.collapse(h);
  ++stats_.collapses;
  return true;
}

// Flip of edge a–b between faces (a, b, c) and (b, a, d) into (a, d, c) and (d, b, c).
bool Remesher::try_flip(EH e, const Limits& limits, bool require_better_angles) {
  if (!topo_.flip_ok(e)) return false;
  const HH h = mesh_.halfedge_handle(e, 0), g = mesh_.halfedge_handle(e, 1);
  const Tri left = topo_.triangle(h), right = topo_.triangle(g);
  const Vector3d &a = left.a, &b = left.b, &c = left.c, &d = right.c;
  const double old_sin = std::min(left.sin_min(), right.sin_min());
  const Vector3d reference =
      unit_or_zero(unit_or_zero(left.normal()) + unit_or_zero(right.normal()));
  const NewFace faces[2] = {{{a, d, c}, reference}, {{d, b, c}, reference}};
  Limits local = limits;
  local.sin_floor = std::min(limits.sin_floor, old_sin);
  local.min_area =
      std::min(limits.min_area, 0.5 * std::min(left.normal().norm(), right.normal().norm()));
  double new_sin = 0;
  const Tri old[2] = {left, right};
  if (!acceptable(faces, old, local, &new_sin)) return false;
  if (require_better_angles && new_sin <= old_sin) return false;
  const double allowed = std::max({o_.max_deviation_mm, oracle_.distance(0.5 * (a + b))});
  if (oracle_.distance(0.5 * (c + d)) > allowed) return false;  // the new edge's sagitta
  mesh_.flip(e);
  ++stats_.flips;
  return true;
}

size_t Remesher::split_long_edges() {
  size_t count = 0;
  // The halves are not split again in this pass: a projected midpoint could otherwise run away
  // across a thin gap, each split making longer edges than the last.
  const size_t edges = mesh_.n_edges();
  for (size_t i = 0; i < edges; ++i) {
    const EH e{int(i)};
    if (mesh_.status(e).deleted()) continue;
    const HH h = mesh_.halfedge_handle(e, 0);
    const Vector3d p0 = topo_.pos(topo_.from(h)), p1 = topo_.pos(topo_.to(h));
    const double length = (p1 - p0).norm();
    if (length <= hi_) continue;
    const Vector3d mid = 0.5 * (p0 + p1);
    const Vector3d normal = topo_.triangle(h).normal() + topo_.triangle(topo_.opp(h)).normal();
    // Every vertex stays on the surface: a midpoint that finds none near it (across a thin
    // fold) stays unsplit this time.
    const auto p = snap(mid, normal, 0.25 * length);
    if (!p) continue;
    mesh_.split(e, Mesh::Point(p->x(), p->y(), p->z()));
    ++count;
  }
  stats_.splits += count;
  return count;
}

size_t Remesher::collapse_short_edges() {
  const Limits limits{sin_soft_, 0.5, hi_};
  size_t count = 0;
  for (size_t i = 0; i < mesh_.n_edges(); ++i) {
    const EH e{int(i)};
    if (mesh_.status(e).deleted()) continue;
    const HH h = mesh_.halfedge_handle(e, 0);
    if ((topo_.pos(topo_.to(h)) - topo_.pos(topo_.from(h))).squaredNorm() >= lo_ * lo_) continue;
    count += try_collapse(h, limits) || try_collapse(topo_.opp(h), limits);
  }
  return count;
}

size_t Remesher::equalize_valences() {
  std::vector<int> valence(mesh_.n_vertices());
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < int64_t(valence.size()); ++v) {
    const VH vh(static_cast<int>(v));
    valence[size_t(v)] = mesh_.status(vh).deleted() ? 0 : topo_.valence(vh);
  }
  const Limits limits{sin_soft_, 0.5, std::numeric_limits<double>::infinity()};
  size_t count = 0;
  auto deviation = [](int val) { return (val - 6) * (val - 6); };
  for (size_t i = 0; i < mesh_.n_edges(); ++i) {
    const EH e{int(i)};
    if (mesh_.status(e).deleted() || mesh_.is_boundary(e)) continue;
    const HH h = mesh_.halfedge_handle(e, 0), g = mesh_.halfedge_handle(e, 1);
    int& va = valence[size_t(topo_.from(h).idx())];
    int& vb = valence[size_t(topo_.to(h).idx())];
    int& vc = valence[size_t(topo_.to(topo_.next(h)).idx())];
    int& vd = valence[size_t(topo_.to(topo_.next(g)).idx())];
    if (va <= 3 || vb <= 3) continue;
    const int before = deviation(va) + deviation(vb) + deviation(vc) + deviation(vd);
    const int after = deviation(va - 1) + deviation(vb - 1) + deviation(vc + 1) + deviation(vd + 1);
    if (after >= before || !try_flip(e, limits, false)) continue;
    --va, --vb, ++vc, ++vd;
    ++count;
  }
  return count;
}

// Moves every vertex towards the centroid of its neighbours within its tangent plane, then back
// onto the surface. Moves that fold a face, shrink it to nothing, make a new needle or take it
// off the surface are undone.
void Remesher::relax_tangentially() {
  const size_t nv = mesh_.n_vertices(), nf = mesh_.n_faces();
  const bool parallel = nv >= 4096;
  before_.resize(nv);
  face_normal_.resize(nf);
  face_sin_.resize(nf);
#pragma omp parallel for schedule(static) if (parallel)
  for (int64_t f = 0; f < int64_t(nf); ++f) {
    const FH fh(static_cast<int>(f));
    if (mesh_.status(fh).deleted()) continue;
    const Tri t = topo_.triangle(fh);
    face_normal_[size_t(f)] = t.normal();
    face_sin_[size_t(f)] = t.sin_min();
  }
  const double max_move = o_.target_edge_mm;
  std::vector<Vector3d> after(nv);
#pragma omp parallel for schedule(dynamic, 4096) if (parallel)
  for (int64_t i = 0; i < int64_t(nv); ++i) {
    const VH v(static_cast<int>(i));
    const Vector3d p = topo_.pos(v);
    before_[size_t(i)] = after[size_t(i)] = p;
    if (mesh_.status(v).deleted()) continue;
    Vector3d q = Vector3d::Zero(), normal = Vector3d::Zero();
    int n = 0;
    topo_.for_outgoing(v, [&](HH h) {
      q += topo_.pos(topo_.to(h));
      ++n;
      if (!mesh_.is_boundary(h)) normal += face_normal_[size_t(mesh_.face_handle(h).idx())];
    });
    if (n == 0 || mesh_.is_boundary(v)) continue;
    normal = unit_or_zero(normal);
    const Vector3d move = q / n - p;
    const Vector3d target = p + 0.6 * (move - normal.dot(move) * normal);
    if (auto projected = snap(target, normal, max_move)) after[size_t(i)] = *projected;
  }
  for (size_t i = 0; i < nv; ++i)
    mesh_.set_point(VH(static_cast<int>(i)), Mesh::Point(after[i].x(), after[i].y(), after[i].z()));
  undo_bad_moves();
}

// Worse than before the move: turned by more than 60°, shrunk to nothing, a new needle, or
// further off the surface than allowed (or than it was).
bool Remesher::moved_badly(FH f) const {
  const Tri t = topo_.triangle(f);
  const Vector3d n = t.normal(), &n0 = face_normal_[size_t(f.idx())];
  const double twice_area = n.norm(), s0 = face_sin_[size_t(f.idx())];
  const double s = sin_min_angle(t.a, t.b, t.c, twice_area);
  if ((is_shaped(s0, n0.norm()) && !(n.dot(n0) > 0.5 * twice_area * n0.norm())) ||
      (twice_area < 2 * kMinArea && n0.norm() >= 2 * kMinArea) || (s < sin_soft_ && s < s0))
    return true;
  const double d = oracle_.distance(t.centroid());
  if (d <= o_.max_deviation_mm) return false;
  const HH h = mesh_.halfedge_handle(f);
  const Vector3d old = (before_[size_t(topo_.from(h).idx())] + before_[size_t(topo_.to(h).idx())] +
                        before_[size_t(topo_.to(topo_.next(h)).idx())]) /
                       3.0;
  return d > oracle_.distance(old);
}

// Puts back the vertices of every face that moved badly, then checks the faces around them
// again, until none is left (all faces first, then only those next to a reverted vertex).
void Remesher::undo_bad_moves() {
  const size_t nf = mesh_.n_faces();
  std::vector<uint8_t> bad(nf, 0);
#pragma omp parallel for schedule(static) if (nf >= 4096)
  for (int64_t f = 0; f < int64_t(nf); ++f) {
    const FH fh(static_cast<int>(f));
    bad[size_t(f)] = !mesh_.status(fh).deleted() && moved_badly(fh);
  }
  std::vector<FH> suspects;
  for (size_t f = 0; f < nf; ++f)
    if (bad[f]) suspects.emplace_back(static_cast<int>(f));
  for (int round = 0; round < 16 && !suspects.empty(); ++round) {
    std::vector<VH> reverted;
    for (FH f : suspects) {
      if (round > 0 && !moved_badly(f)) continue;
      const HH h0 = mesh_.halfedge_handle(f);
      for (HH h : {h0, topo_.next(h0), topo_.next(topo_.next(h0))}) {
        const VH v = topo_.to(h);
        const Vector3d& p = before_[size_t(v.idx())];
        if (topo_.pos(v) == p) continue;
        mesh_.set_point(v, Mesh::Point(p.x(), p.y(), p.z()));
        reverted.push_back(v);
      }
    }
    suspects.clear();
    for (VH v : reverted)
      topo_.for_outgoing(v, [&](HH h) {
        if (!mesh_.is_boundary(h)) suspects.push_back(mesh_.face_handle(h));
      });
  }
}

// Removes one face below the angle threshold by the operation that improves it most directly:
// a cap (one angle near 180°) loses its longest edge by a flip, a needle its shortest by a
// collapse; whatever is done must leave the neighbourhood better than this face.
bool Remesher::repair_face(FH f, double sin_threshold) {
  const Tri t = topo_.triangle(f);
  const double s = t.sin_min();
  if (s >= sin_threshold && t.normal().norm() >= 2 * kMinArea) return false;
  const HH h0 = mesh_.halfedge_handle(f);
  HH hs[3] = {h0, topo_.next(h0), topo_.next(topo_.next(h0))};
  std::sort(hs, hs + 3, [&](HH x, HH y) {
    return (topo_.pos(topo_.to(x)) - topo_.pos(topo_.from(x))).squaredNorm() <
           (topo_.pos(topo_.to(y)) - topo_.pos(topo_.from(y))).squaredNorm();
  });
  const Limits limits{s + 1e-9, 0.0, 2.0 * hi_};
  auto collapse_either = [&](HH h) {
    return try_collapse(h, limits) || try_collapse(topo_.opp(h), limits);
  };
  return try_flip(mesh_.edge_handle(hs[2]), limits, true) || collapse_either(hs[0]) ||
         try_flip(mesh_.edge_handle(hs[1]), limits, true) ||
         try_flip(mesh_.edge_handle(hs[0]), limits, true) || collapse_either(hs[1]);
}

size_t Remesher::repair(double sin_threshold) {
  size_t total = 0;
  for (int round = 0; round < 10; ++round) {
    size_t fixed = 0;
    for (size_t i = 0; i < mesh_.n_faces(); ++i) {
      const FH f{int(i)};
      if (!mesh_.status(f).deleted()) fixed += repair_face(f, sin_threshold);
    }
    total += fixed;
    if (fixed == 0) break;
  }
  stats_.repairs += total;
  return total;
}

void Remesher::finish_stats() {
  const size_t nf = mesh_.n_faces();
  double smallest = 1.0;
  size_t needles = 0, below = 0;
  const double sin_needle = std::sin(o_.needle_angle_deg * kRad);
#pragma omp parallel for schedule(static) reduction(min : smallest) reduction(+ : needles, below)
  for (int64_t f = 0; f < int64_t(nf); ++f) {
    const Tri t = topo_.triangle(FH(static_cast<int>(f)));
    const double s = t.sin_min();
    smallest = std::min(smallest, s);
    needles += s < sin_needle || t.normal().norm() < 2 * kMinArea;
    below += s < sin_soft_;
  }
  double deviation = 0;
#pragma omp parallel for schedule(static) reduction(max : deviation)
  for (int64_t v = 0; v < int64_t(mesh_.n_vertices()); ++v)
    deviation = std::max(deviation, oracle_.distance(topo_.pos(VH(static_cast<int>(v)))));
  stats_.faces_after = nf;
  stats_.min_angle_deg = std::asin(smallest) / kRad;
  stats_.needles_left = needles;
  stats_.below_min_angle_fraction = nf ? double(below) / double(nf) : 0;
  stats_.max_vertex_deviation_mm = deviation;
}

RemeshStats Remesher::run(const ProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  auto timed = [](double& seconds, auto&& work) {
    const auto t0 = std::chrono::steady_clock::now();
    work();
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  stats_.faces_before = mesh_.n_faces();
  const int iterations = std::max(o_.iterations, 1);
  for (int it = 0; it < iterations; ++it) {
    timed(stats_.split_s, [&] { split_long_edges(); });
    timed(stats_.collapse_s, [&] {
      // The extracted mesh is much finer than the target: thin it out before anything else.
      for (int pass = 0; pass < (it == 0 ? 4 : 1); ++pass)
        if (collapse_short_edges() < mesh_.n_faces() / 100) break;
    });
    timed(stats_.flip_s, [&] { equalize_valences(); });
    timed(stats_.relax_s, [&] { relax_tangentially(); });
    report_progress(progress, "remesh", 0.9 * (it + 1) / iterations);
  }
  timed(stats_.repair_s, [&] { repair(std::sin(2.0 * o_.needle_angle_deg * kRad)); });
  // Deleted elements are skipped until here: OpenMesh's collection is costly.
  mesh_.garbage_collection();
  finish_stats();
  stats_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report_progress(progress, "remesh", 1.0);
  return stats_;
}

}  // namespace

double min_angle_deg(const SurfaceMesh& mesh, SurfaceMesh::FaceHandle face) {
  return std::asin(Topology(mesh).triangle(face).sin_min()) / kRad;
}

RemeshStats remesh_isotropic(SurfaceMesh& mesh, const SurfaceOracle& oracle,
                             const RemeshOptions& options, const ProgressFn& progress) {
  return Remesher(mesh, oracle, options).run(progress);
}

}  // namespace colonflat
