// Level-line tracing, face splitting, seam duplication and the unwrapping of ψ into u.
#include "core/conformal/trajectory_cut.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <unordered_map>

#include "core/common/errors.hpp"
#include "core/conformal/triangle_geometry.hpp"

namespace colonflat::conformal {

namespace {

// A crossing this close to an edge's end snaps onto that vertex: it would only make a sliver.
constexpr double kSnap = 1e-4;
// How many start vertices on B0 (in order of preference) to try before giving up.
constexpr int kAttempts = 8;

double wrap(double x, double period) { return x - period * std::floor(x / period + 0.5); }

// A point of the level line: a vertex (id < V) or the crossing on canonical halfedge id − V.
struct Segment {
  int face, p, q;
};

struct LevelLine {
  std::vector<int> path;          ///< nodes from B0 to B1
  std::vector<Segment> segments;  ///< of the path, with the face that holds each
};

class Tracer {
 public:
  Tracer(const Annulus& a, std::vector<double>& d, double period)
      : a_(a), he_(a.he), d_(d), period_(period), nv_(int(a.mesh.points.size())) {}

  [[nodiscard]] bool crosses(int h) const {
    const double x = d_[size_t(he_.tail[size_t(h)])], y = d_[size_t(he_.head(h))];
    return x * y < 0 && std::abs(x) + std::abs(y) < 0.5 * period_;  // not the wrap at ±P/2
  }

  // Moves ψ onto the level at vertices the line would pass within kSnap of.
  void snap() {
    for (int h = 0; h < he_.num_halfedges(); ++h) {
      if (!he_.is_canonical(h) || !crosses(h)) continue;
      const int a = he_.tail[size_t(h)], b = he_.head(h);
      const double t = d_[size_t(a)] / (d_[size_t(a)] - d_[size_t(b)]);
      if (t < kSnap) d_[size_t(a)] = 0;
      if (t > 1 - kSnap) d_[size_t(b)] = 0;
    }
  }

  // The line through `start`, or nothing if the level set there is not a simple path to B1.
  std::optional<LevelLine> trace(int start) {
    adjacency_.clear();
    std::vector<Segment> all;
    for (int f = 0; f < he_.num_faces(); ++f) {
      std::array<int, 3> nodes{};
      int n = 0, zeros = 0;
      for (int h = 3 * f; h < 3 * f + 3; ++h) {
        if (d_[size_t(he_.tail[size_t(h)])] == 0)
          ++zeros, nodes[size_t(std::min(n++, 2))] = he_.tail[size_t(h)];
        if (crosses(h)) nodes[size_t(std::min(n++, 2))] = nv_ + he_.canonical(h);
      }
      if (zeros == 3 || n > 2) return std::nullopt;  // a face inside the level set
      if (n < 2) continue;
      if (zeros == 2 && !edge_segment_first_time(f)) continue;
      all.push_back({f, nodes[0], nodes[1]});
      adjacency_[nodes[0]].push_back(nodes[1]);
      adjacency_[nodes[1]].push_back(nodes[0]);
    }
    LevelLine line;
    line.path.push_back(start);
    for (int prev = -1, cur = start;;) {
      const auto& next = adjacency_[cur];
      const size_t expected = prev < 0 ? 1 : 2;
      if (next.size() != expected) return std::nullopt;
      const int step = next[0] == prev ? next[1] : next[0];
      if (on_loop(step, 0)) return std::nullopt;
      line.path.push_back(step);
      if (on_loop(step, 1)) break;
      prev = cur;
      cur = step;
    }
    std::unordered_map<int, int> position;
    for (size_t i = 0; i < line.path.size(); ++i) position[line.path[i]] = int(i);
    for (const Segment& s : all)
      if (position.count(s.p) && position.count(s.q)) line.segments.push_back(s);
    return line;
  }

 private:
  // A segment along an edge is seen from both its faces; only the first one records it.
  bool edge_segment_first_time(int f) {
    for (int h = 3 * f; h < 3 * f + 3; ++h) {
      if (d_[size_t(he_.tail[size_t(h)])] != 0 || d_[size_t(he_.head(h))] != 0) continue;
      const int t = he_.twin[size_t(h)];
      if (t < 0) return true;
      // The other face records it too unless its third vertex is also on the level.
      return !(Halfedges::face(t) < f && d_[size_t(he_.tail[size_t(Halfedges::prev(t))])] != 0);
    }
    return true;
  }
  [[nodiscard]] bool on_loop(int node, int loop) const {
    if (node < nv_) return a_.loop_of[size_t(node)] == loop;
    const int h = node - nv_;
    return he_.is_boundary(h) && a_.loop_of[size_t(he_.tail[size_t(h)])] == loop;
  }

  const Annulus& a_;
  const Halfedges& he_;
  std::vector<double>& d_;
  double period_;
  int nv_;
  std::unordered_map<int, std::vector<int>> adjacency_;
};

// The mesh being cut: the annulus' arrays plus the crossing vertices, with d and φ.
struct Builder {
  CutMesh out;
  std::vector<double> d, phi;

  int add_crossing(const Halfedges& he, int h) {
    const int a = he.tail[size_t(h)], b = he.head(h);
    const double t = d[size_t(a)] / (d[size_t(a)] - d[size_t(b)]);
    out.points.push_back((1 - t) * out.points[size_t(a)] + t * out.points[size_t(b)]);
    out.source_vertex.push_back(-1);
    phi.push_back((1 - t) * phi[size_t(a)] + t * phi[size_t(b)]);
    d.push_back(0);
    return int(out.points.size()) - 1;
  }

  // Replaces face f, crossed by the segment, by the pieces on either side of it.
  void split(const Halfedges& he, int f, const std::unordered_map<int, int>& crossing_vertex) {
    const Triangle t = out.triangles[size_t(f)];
    std::array<int, 3> m{-1, -1, -1};  // m[k]: the crossing on edge k → k + 1
    for (int k = 0; k < 3; ++k)
      if (auto it = crossing_vertex.find(he.canonical(3 * f + k)); it != crossing_vertex.end())
        m[size_t(k)] = it->second;
    const int crossings = int(std::count_if(m.begin(), m.end(), [](int x) { return x >= 0; }));
    for (size_t k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      if (crossings == 1 && m[(k + 1) % 3] >= 0) {  // the line runs from corner a to edge b–c
        const int x = m[(k + 1) % 3];
        out.triangles[size_t(f)] = {a, b, x};
        out.triangles.push_back({a, x, c});
        return;
      }
      if (crossings == 2 && m[k] >= 0 && m[(k + 2) % 3] >= 0) {  // corner a cut off
        const int x = m[k], y = m[(k + 2) % 3];
        out.triangles[size_t(f)] = {a, x, y};
        const auto& p = out.points;
        const double keep_xc = std::min(min_angle(p[size_t(x)], p[size_t(b)], p[size_t(c)]),
                                        min_angle(p[size_t(x)], p[size_t(c)], p[size_t(y)]));
        const double keep_by = std::min(min_angle(p[size_t(x)], p[size_t(b)], p[size_t(y)]),
                                        min_angle(p[size_t(b)], p[size_t(c)], p[size_t(y)]));
        if (keep_xc >= keep_by) {
          out.triangles.push_back({x, b, c});
          out.triangles.push_back({x, c, y});
        } else {
          out.triangles.push_back({x, b, y});
          out.triangles.push_back({b, c, y});
        }
        return;
      }
    }
  }
};

// Gives the faces on the far side of the seam (ψ just below the level, u near W) their own
// copies of the seam vertices.
void duplicate_seam(Builder& b, const std::vector<int>& seam) {
  const size_t n = b.out.points.size();
  std::vector<int> copy(n, -1);
  for (int v : seam) copy[size_t(v)] = 0;
  b.out.seam_twin.assign(n, -1);
  for (Triangle& t : b.out.triangles) {
    double side = 0;
    bool touches = false;
    for (int v : t) {
      if (copy[size_t(v)] >= 0)
        touches = true;
      else
        side += b.d[size_t(v)];
    }
    if (!touches || side >= 0) continue;
    for (int& v : t) {
      if (copy[size_t(v)] < 0) continue;
      if (copy[size_t(v)] == 0) {
        copy[size_t(v)] = int(b.out.points.size());
        b.out.points.push_back(b.out.points[size_t(v)]);
        b.out.source_vertex.push_back(b.out.source_vertex[size_t(v)]);
        b.phi.push_back(b.phi[size_t(v)]);
        b.d.push_back(0);
        b.out.seam_twin.push_back(v);
        b.out.seam_twin[size_t(v)] = copy[size_t(v)];
      }
      v = copy[size_t(v)];
    }
  }
}

// u from d by continuity over the cut disk, starting at the seam: 0 on the near copies, P on
// the far ones. Continuity (rather than d mod P) keeps u smooth even where ψ would dip across
// the level away from the seam.
std::vector<double> unwrap(const Builder& b, double period) {
  const auto& tris = b.out.triangles;
  const size_t nv = b.out.points.size();
  std::vector<double> u(nv, std::nan(""));
  std::vector<int> start(nv + 1, 0), faces(3 * tris.size());  // faces around each vertex
  for (const Triangle& t : tris)
    for (int v : t) ++start[size_t(v) + 1];
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (size_t f = 0; f < tris.size(); ++f)
    for (int v : tris[f]) faces[size_t(fill[size_t(v)]++)] = int(f);
  auto queue_faces_of = [&](size_t v, std::vector<int>& queue, std::vector<char>& queued) {
    for (int k = start[v]; k < start[v + 1]; ++k)
      if (!queued[size_t(faces[size_t(k)])])
        queued[size_t(faces[size_t(k)])] = 1, queue.push_back(faces[size_t(k)]);
  };
  std::vector<int> queue;
  std::vector<char> queued(tris.size(), 0);
  for (size_t v = 0; v < nv; ++v) {
    if (b.out.seam_twin[v] < 0) continue;
    u[v] = size_t(b.out.seam_twin[v]) > v ? 0.0 : period;  // the far copy was added later
    queue_faces_of(v, queue, queued);
  }
  for (size_t q = 0; q < queue.size(); ++q) {
    const Triangle& t = tris[size_t(queue[q])];
    int known = 0;
    while (std::isnan(u[size_t(t[size_t(known)])])) ++known;
    const int k = t[size_t(known)];
    for (int v : t) {
      if (!std::isnan(u[size_t(v)])) continue;
      u[size_t(v)] = u[size_t(k)] + wrap(b.d[size_t(v)] - b.d[size_t(k)], period);
      queue_faces_of(size_t(v), queue, queued);
    }
  }
  return u;
}

}  // namespace

CutMesh cut_along_trajectory(const Annulus& annulus, const HarmonicPair& pair,
                             const Eigen::Vector3d& direction, double height) {
  const double period = pair.period;
  std::vector<int> starts;
  for (int h : annulus.loops[0]) starts.push_back(annulus.he.tail[size_t(h)]);
  std::sort(starts.begin(), starts.end(), [&](int x, int y) {
    return annulus.mesh.points[size_t(x)].dot(direction) >
           annulus.mesh.points[size_t(y)].dot(direction);
  });
  for (int attempt = 0; attempt < kAttempts && attempt < int(starts.size()); ++attempt) {
    const int start = starts[size_t(attempt)];
    Builder b;
    b.d.resize(annulus.mesh.points.size());
    for (size_t v = 0; v < b.d.size(); ++v)
      b.d[v] = wrap(pair.psi[Eigen::Index(v)] - pair.psi[start], period);
    b.d[size_t(start)] = 0;
    Tracer tracer(annulus, b.d, period);
    tracer.snap();
    const std::optional<LevelLine> line = tracer.trace(start);
    if (!line) continue;

    b.out.points = annulus.mesh.points;
    b.out.triangles = annulus.mesh.triangles;
    b.out.source_vertex = annulus.mesh.source_vertex;
    b.phi.assign(pair.phi.data(), pair.phi.data() + pair.phi.size());
    const int nv = int(annulus.mesh.points.size());
    std::unordered_map<int, int> crossing_vertex;  // canonical halfedge → new vertex
    std::vector<int> seam;
    for (int node : line->path) {
      if (node >= nv) crossing_vertex[node - nv] = b.add_crossing(annulus.he, node - nv);
      seam.push_back(node < nv ? node : crossing_vertex[node - nv]);
    }
    for (const Segment& s : line->segments)
      if (s.p >= nv || s.q >= nv) b.split(annulus.he, s.face, crossing_vertex);
    duplicate_seam(b, seam);
    const std::vector<double> u = unwrap(b, period);
    b.out.uv.resize(b.out.points.size());
    for (size_t v = 0; v < u.size(); ++v)
      b.out.uv[v] = {height * u[v], height * std::clamp(b.phi[v], 0.0, 1.0)};
    return std::move(b.out);
  }
  throw SolverError(
      "conformal: no level line of ψ runs simply from B0 to B1 near the cut "
      "direction (the harmonic fields are inconsistent)");
}

}  // namespace colonflat::conformal
