// Fair patches for holes: rings of vertices spaced like the hole's own edges, stitched into a
// triangle strip each, then relaxed to a membrane with the boundary held fixed.
#include <algorithm>
#include <cmath>
#include <string>

#include "core/common/errors.hpp"
#include "core/topology/handles.hpp"

namespace colonflat {
namespace {
using VertexHandle = SurfaceMesh::VertexHandle;
using HalfedgeHandle = SurfaceMesh::HalfedgeHandle;
using FaceHandle = SurfaceMesh::FaceHandle;
using Point = SurfaceMesh::Point;

// A closed ring of patch vertices with their positions along it, in [0, 1), increasing.
struct Ring {
  std::vector<VertexHandle> vertices;
  std::vector<double> params;
};

std::vector<HalfedgeHandle> boundary_loop(const SurfaceMesh& mesh, HalfedgeHandle start) {
  if (!start.is_valid() || static_cast<size_t>(start.idx()) >= mesh.n_halfedges() ||
      !mesh.is_boundary(start))
    throw TopologyError("fill_hole: the halfedge given is not on a boundary");
  std::vector<HalfedgeHandle> loop;
  std::vector<char> seen(mesh.n_vertices(), 0);
  HalfedgeHandle h = start;
  do {
    char& s = seen[static_cast<size_t>(mesh.from_vertex_handle(h).idx())];
    if (s) throw TopologyError("fill_hole: the boundary loop passes a vertex twice (a pinch)");
    s = 1;
    loop.push_back(h);
    h = mesh.next_halfedge_handle(h);
  } while (h != start);
  if (loop.size() < 3) throw TopologyError("fill_hole: a boundary loop with fewer than 3 edges");
  return loop;
}

// The hole's polygon by arc length.
class BoundaryCurve {
 public:
  explicit BoundaryCurve(std::vector<Point> points) : points_(std::move(points)), arc_{0} {
    for (size_t i = 0; i < points_.size(); ++i)
      arc_.push_back(arc_.back() + (points_[(i + 1) % points_.size()] - points_[i]).norm());
  }
  [[nodiscard]] double perimeter() const { return arc_.back(); }
  [[nodiscard]] double param(size_t i) const { return arc_[i] / perimeter(); }
  [[nodiscard]] Point at(double u) const {
    const double s = u * perimeter();
    const size_t i =
        static_cast<size_t>(std::upper_bound(arc_.begin(), arc_.end(), s) - arc_.begin()) - 1;
    const size_t j = std::min(i, points_.size() - 1);
    const double len = arc_[j + 1] - arc_[j];
    const double t = len > 0 ? std::clamp((s - arc_[j]) / len, 0.0, 1.0) : 0.0;
    return points_[j] * (1 - t) + points_[(j + 1) % points_.size()] * t;
  }
  [[nodiscard]] Point centroid() const {  // of the polygon as a wire, so sampling does not bias it
    Point c(0, 0, 0);
    for (size_t i = 0; i < points_.size(); ++i)
      c += (points_[i] + points_[(i + 1) % points_.size()]) * 0.5 * (arc_[i + 1] - arc_[i]);
    return perimeter() > 0 ? c / perimeter() : points_.front();
  }
  [[nodiscard]] double mean_distance(const Point& c) const {
    double sum = 0;
    for (const Point& p : points_) sum += (p - c).norm();
    return sum / static_cast<double>(points_.size());
  }

 private:
  std::vector<Point> points_;
  std::vector<double> arc_;
};

void add_triangle(SurfaceMesh& mesh, VertexHandle a, VertexHandle b, VertexHandle c,
                  std::vector<FaceHandle>& faces) {
  const FaceHandle f = mesh.add_face(a, b, c);
  if (!f.is_valid()) throw TopologyError("fill_hole: a patch triangle could not be linked");
  faces.push_back(f);
}

// Zips two rings into a strip, always advancing the ring whose next vertex comes first. The
// outer ring's edges run along the hole (a → a+1 in every triangle); the inner ring is left
// with the same free direction for the next strip.
void stitch(SurfaceMesh& mesh, const Ring& outer, const Ring& inner,
            std::vector<FaceHandle>& faces) {
  const size_t na = outer.vertices.size(), nb = inner.vertices.size();
  auto next_param = [](const Ring& r, size_t i) {
    return i + 1 < r.params.size() ? r.params[i + 1] : 1.0 + r.params[0];
  };
  size_t i = 0, j = 0;
  while (i < na || j < nb) {
    const VertexHandle a = outer.vertices[i % na], b = inner.vertices[j % nb];
    if (j == nb || (i < na && next_param(outer, i) <= next_param(inner, j))) {
      add_triangle(mesh, a, outer.vertices[(i + 1) % na], b, faces);
      ++i;
    } else {
      add_triangle(mesh, a, inner.vertices[(j + 1) % nb], b, faces);
      ++j;
    }
  }
}

// Umbrella (uniform Laplacian) smoothing, Gauss–Seidel: converges to a discrete membrane.
void fair(SurfaceMesh& mesh, const std::vector<VertexHandle>& interior, int iterations) {
  for (int it = 0; it < iterations; ++it)
    for (VertexHandle v : interior) {
      Point sum(0, 0, 0);
      int n = 0;
      for (VertexHandle w : mesh.vv_range(v)) {
        sum += mesh.point(w);
        ++n;
      }
      if (n > 0) mesh.set_point(v, sum / n);
    }
}

double area(const SurfaceMesh& mesh, const std::vector<FaceHandle>& faces) {
  double sum = 0;
  for (FaceHandle f : faces) {
    const HalfedgeHandle h = mesh.halfedge_handle(f);
    const Point& a = mesh.point(mesh.from_vertex_handle(h));
    const Point& b = mesh.point(mesh.to_vertex_handle(h));
    const Point& c = mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h)));
    sum += 0.5 * OpenMesh::cross(b - a, c - a).norm();
  }
  return sum;
}

}  // namespace

double fill_hole(SurfaceMesh& mesh, HalfedgeHandle boundary) {
  const std::vector<HalfedgeHandle> loop = boundary_loop(mesh, boundary);
  const size_t k = loop.size();
  Ring ring;
  std::vector<Point> points;
  for (HalfedgeHandle h : loop) {
    ring.vertices.push_back(mesh.from_vertex_handle(h));
    points.push_back(mesh.point(ring.vertices.back()));
  }
  const BoundaryCurve curve(std::move(points));
  for (size_t i = 0; i < k; ++i) ring.params.push_back(curve.param(i));
  const Point center = curve.centroid();
  const double edge = curve.perimeter() / static_cast<double>(k);
  const int rings =
      std::clamp(static_cast<int>(std::lround(curve.mean_distance(center) / edge)), 1, 500);

  std::vector<VertexHandle> interior;
  std::vector<FaceHandle> faces;
  for (int j = 1; j < rings; ++j) {
    const double t = static_cast<double>(j) / rings;
    const auto count = static_cast<size_t>(std::lround(static_cast<double>(k) * (1 - t)));
    if (count < 3) break;
    Ring inner;
    for (size_t q = 0; q < count; ++q) {
      const double u = (static_cast<double>(q) + 0.5 * (j % 2)) / static_cast<double>(count);
      inner.vertices.push_back(mesh.add_vertex(curve.at(u) * (1 - t) + center * t));
      inner.params.push_back(u);
      interior.push_back(inner.vertices.back());
    }
    stitch(mesh, ring, inner, faces);
    ring = std::move(inner);
  }
  const VertexHandle hub = mesh.add_vertex(center);
  interior.push_back(hub);
  for (size_t i = 0; i < ring.vertices.size(); ++i)
    add_triangle(mesh, ring.vertices[i], ring.vertices[(i + 1) % ring.vertices.size()], hub, faces);
  fair(mesh, interior, std::min(2000, 20 + 2 * rings * rings));
  return area(mesh, faces);
}

}  // namespace colonflat
