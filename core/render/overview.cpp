#include "core/render/overview.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "core/common/errors.hpp"

namespace colonflat::render {
namespace {

constexpr int kMaxSide = 4096;
// Image rows per binning strip: one thread owns a strip's pixels, so the z-buffer needs no locks
// and the result does not depend on the thread count.
constexpr int kStripRows = 16;
constexpr std::array<float, 3> kTissueRgb{0.87f, 0.58f, 0.50f};
constexpr float kAmbient = 0.3f, kDiffuse = 0.7f;

struct Rgb {
  uint8_t r, g, b;
};
constexpr Rgb kCutRgb{255, 255, 0};
constexpr Rgb kCenterlineRgb{0, 255, 255};
constexpr Rgb kLocationRgb{255, 0, 0};
constexpr Rgb kRimRgb{255, 255, 255};
constexpr double kLocationRadiusPx = 4, kRimRadiusPx = 5.5;
constexpr double kDashOnPx = 5, kDashPeriodPx = 10;

[[noreturn]] void reject(const std::string& what) {
  throw InvalidInputError("overview request: " + what);
}

// The orthographic camera fitted to the mesh.
struct ViewTransform {
  Eigen::Vector3d right, up, back;
  double scale = 1;                 // pixels per mm
  Eigen::Vector2d centre_mm{0, 0};  // bounding box centre in (right, up) coordinates
  Eigen::Vector2d centre_px{0, 0};  // image centre

  [[nodiscard]] Eigen::Vector2d pixel(const Eigen::Vector3d& p) const {
    return {centre_px.x() + scale * (p.dot(right) - centre_mm.x()),
            centre_px.y() - scale * (p.dot(up) - centre_mm.y())};
  }
  /// mm along the view direction: smaller is nearer the viewer.
  [[nodiscard]] double depth(const Eigen::Vector3d& p) const { return -p.dot(back); }
};

void check_direction(const Eigen::Vector3d& d, const char* name) {
  if (!d.allFinite() || d.norm() < 1e-12)
    reject(std::string(name) + " must be finite and non-zero");
}

void validate_view(const OverviewRequest& r) {
  if (r.width < 1 || r.width > kMaxSide || r.height < 1 || r.height > kMaxSide)
    reject("the output size " + std::to_string(r.width) + "×" + std::to_string(r.height) +
           " is outside [1, " + std::to_string(kMaxSide) + "] per side");
  check_direction(r.view_from_lps, "view_from_lps");
  check_direction(r.up_lps, "up_lps");
  if (r.view_from_lps.normalized().cross(r.up_lps.normalized()).norm() < 1e-6)
    reject("up_lps is parallel to view_from_lps");
}

ViewTransform make_transform(const Points3f& vertices, const OverviewRequest& r) {
  validate_view(r);
  if (vertices.rows() == 0) reject("the mesh has no vertices");
  ViewTransform t;
  t.back = r.view_from_lps.normalized();
  t.up = (r.up_lps - r.up_lps.dot(t.back) * t.back).normalized();
  t.right = t.up.cross(t.back);
  const Eigen::Vector3f right = t.right.cast<float>(), up = t.up.cast<float>();
  float x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  bool finite = true;
#pragma omp parallel for reduction(min : x0, y0) reduction(max : x1, y1) reduction(&& : finite)
  for (Eigen::Index v = 0; v < vertices.rows(); ++v) {
    const Eigen::Vector3f p = vertices.row(v).transpose();
    finite = finite && p.allFinite();
    const float x = p.dot(right), y = p.dot(up);
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  if (!finite) reject("a vertex is not finite");
  const double margin = kOverviewMargin * std::min(r.width, r.height);
  const double ex = std::max<double>(x1 - x0, 0), ey = std::max<double>(y1 - y0, 0);
  const double extent = std::max(ex, ey) > 0 ? 0 : 1.0;  // a point: 1 mm
  t.scale = std::min(std::max(r.width - 2 * margin, 1.0) / std::max(ex, extent),
                     std::max(r.height - 2 * margin, 1.0) / std::max(ey, extent));
  t.centre_mm = {0.5 * (double(x0) + x1), 0.5 * (double(y0) + y1)};
  t.centre_px = {0.5 * r.width, 0.5 * r.height};
  return t;
}

void validate_faces(const Faces& faces, Eigen::Index vertex_count) {
  if (faces.rows() == 0) reject("the mesh has no faces");
  const int32_t n = int32_t(std::min<Eigen::Index>(vertex_count, INT32_MAX));
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (faces(f, c) < 0 || faces(f, c) >= n)
        reject("face " + std::to_string(f) + " has vertex index " + std::to_string(faces(f, c)) +
               " outside [0, " + std::to_string(vertex_count) + ")");
}

void validate_marks(const OverviewRequest& r) {
  if (r.location_lps && !r.location_lps->allFinite()) reject("location_lps is not finite");
  for (const auto* line : {&r.cut_lps, &r.centerline_lps})
    for (const Eigen::Vector3d& p : *line)
      if (!p.allFinite()) reject("a cut or centerline point is not finite");
}

// --- the surface --------------------------------------------------------------------------

struct ScreenVertex {
  double x, y, z;  // pixels, pixels, depth mm
};

std::vector<ScreenVertex> project_vertices(const Points3f& vertices, const ViewTransform& t) {
  std::vector<ScreenVertex> out(size_t(vertices.rows()));
#pragma omp parallel for schedule(static)
  for (Eigen::Index v = 0; v < vertices.rows(); ++v) {
    const Eigen::Vector3d p = vertices.row(v).transpose().cast<double>();
    const Eigen::Vector2d px = t.pixel(p);
    out[size_t(v)] = {px.x(), px.y(), t.depth(p)};
  }
  return out;
}

// The pixel rows / columns whose centres (i + ½) lie in [lo, hi], clamped to [0, n).
std::pair<int, int> covered(double lo, double hi, int n) {
  const double a = std::max(std::ceil(lo - 0.5), 0.0), b = std::min(std::floor(hi - 0.5), n - 1.0);
  return a <= b ? std::pair{int(a), int(b)} : std::pair{1, 0};
}

struct Box {
  int x0, x1, y0, y1;  // inclusive pixel ranges; empty when x0 > x1 or y0 > y1
};

Box face_box(const std::array<const ScreenVertex*, 3>& v, int width, int height) {
  const auto [xmin, xmax] = std::minmax({v[0]->x, v[1]->x, v[2]->x});
  const auto [ymin, ymax] = std::minmax({v[0]->y, v[1]->y, v[2]->y});
  const auto [x0, x1] = covered(xmin, xmax, width);
  const auto [y0, y1] = covered(ymin, ymax, height);
  return {x0, x1, y0, y1};
}

// Faces listed per strip of rows, each list in ascending face order (compressed rows).
struct Bins {
  std::vector<int64_t> start;  // #strips + 1
  std::vector<int32_t> faces;
};

template <typename Visit>
void for_each_face_strip(const Faces& faces, const std::vector<ScreenVertex>& sv, int width,
                         int height, Visit visit) {
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Box b = face_box({&sv[faces(f, 0)], &sv[faces(f, 1)], &sv[faces(f, 2)]}, width, height);
    if (b.x0 > b.x1 || b.y0 > b.y1) continue;
    for (int s = b.y0 / kStripRows; s <= b.y1 / kStripRows; ++s) visit(s, int32_t(f));
  }
}

Bins bin_faces(const Faces& faces, const std::vector<ScreenVertex>& sv, int width, int height) {
  const int strips = (height + kStripRows - 1) / kStripRows;
  Bins bins;
  bins.start.assign(size_t(strips) + 1, 0);
  for_each_face_strip(faces, sv, width, height, [&](int s, int32_t) { ++bins.start[s + 1]; });
  for (int s = 0; s < strips; ++s) bins.start[s + 1] += bins.start[s];
  bins.faces.resize(size_t(bins.start[strips]));
  std::vector<int64_t> next(bins.start.begin(), bins.start.end() - 1);
  for_each_face_strip(faces, sv, width, height,
                      [&](int s, int32_t f) { bins.faces[size_t(next[s]++)] = f; });
  return bins;
}

struct DepthBuffer {
  int width = 0, height = 0;
  std::vector<float> depth;   // mm, +inf where no face
  std::vector<int32_t> face;  // nearest face, −1 where none

  DepthBuffer(int w, int h)
      : width(w), height(h), depth(size_t(w) * h, INFINITY), face(size_t(w) * h, -1) {}
  [[nodiscard]] size_t index(int x, int y) const { return size_t(y) * width + x; }
};

// Twice the signed area of (sv[u], sv[v], p), evaluated from the lower vertex index whichever
// way the edge is walked: the two faces sharing an edge see bitwise opposite values, so a pixel
// centre on the edge is inside both or neither (no cracks), and reversing a face's orientation
// changes nothing.
double edge(const std::vector<ScreenVertex>& sv, int32_t u, int32_t v, double px, double py) {
  if (u > v) return -edge(sv, v, u, px, py);
  const ScreenVertex &a = sv[size_t(u)], &b = sv[size_t(v)];
  return (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
}

// The face's vertex indices in ascending order: the same face always rasterizes the same way.
std::array<int32_t, 3> sorted_face(const Faces& faces, int32_t f) {
  std::array<int32_t, 3> v{faces(f, 0), faces(f, 1), faces(f, 2)};
  std::sort(v.begin(), v.end());
  return v;
}

// Rasterizes one face into rows [row0, row1]: pixel centres on an edge count as inside, and a
// strictly nearer depth wins, so on ties the face met first (the lower index) stays.
void rasterize_face(const std::vector<ScreenVertex>& sv, const Faces& faces, int32_t f, int row0,
                    int row1, DepthBuffer& buffer) {
  const auto [ia, ib, ic] = sorted_face(faces, f);
  const ScreenVertex &a = sv[size_t(ia)], &b = sv[size_t(ib)], &c = sv[size_t(ic)];
  const double area = edge(sv, ia, ib, c.x, c.y);
  if (std::abs(area) < 1e-12) return;  // edge-on: its neighbours cover its pixels
  const double sign = area > 0 ? 1.0 : -1.0, inv_area = 1.0 / area;
  const Box box = face_box({&a, &b, &c}, buffer.width, buffer.height);
  for (int y = std::max(box.y0, row0); y <= std::min(box.y1, row1); ++y)
    for (int x = box.x0; x <= box.x1; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      const double wa = edge(sv, ib, ic, px, py), wb = edge(sv, ic, ia, px, py),
                   wc = edge(sv, ia, ib, px, py);
      if (wa * sign < 0 || wb * sign < 0 || wc * sign < 0) continue;
      const float z = float((wa * a.z + wb * b.z + wc * c.z) * inv_area);
      const size_t i = buffer.index(x, y);
      if (z < buffer.depth[i]) buffer.depth[i] = z, buffer.face[i] = f;
    }
}

DepthBuffer rasterize(const Faces& faces, const std::vector<ScreenVertex>& sv, int width,
                      int height) {
  const Bins bins = bin_faces(faces, sv, width, height);
  DepthBuffer buffer(width, height);
  const int strips = int(bins.start.size()) - 1;
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < strips; ++s) {
    const int row0 = s * kStripRows, row1 = std::min(row0 + kStripRows, height) - 1;
    for (int64_t k = bins.start[s]; k < bins.start[s + 1]; ++k) {
      rasterize_face(sv, faces, bins.faces[size_t(k)], row0, row1, buffer);
    }
  }
  return buffer;
}

// Unit normal of face f, turned towards the viewer (the lighting is two-sided, and the faces may
// have either orientation).
Eigen::Vector3d facing_normal(const Points3f& vertices, const Faces& faces, Eigen::Index f,
                              const Eigen::Vector3d& back) {
  const Eigen::Vector3d p0 = vertices.row(faces(f, 0)).transpose().cast<double>();
  const Eigen::Vector3d p1 = vertices.row(faces(f, 1)).transpose().cast<double>();
  const Eigen::Vector3d p2 = vertices.row(faces(f, 2)).transpose().cast<double>();
  const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);  // |n| = twice the area: area weights
  return n.dot(back) < 0 ? Eigen::Vector3d(-n) : n;
}

// Per vertex, the area-weighted mean of its faces' viewer-facing normals: shading interpolates
// them across each face (Phong), so the wall's triangles and the voxel steps its mesh still
// carries do not show as facets.
std::vector<Eigen::Vector3d> vertex_normals(const Points3f& vertices, const Faces& faces,
                                            const Eigen::Vector3d& back) {
  std::vector<Eigen::Vector3d> n(size_t(vertices.rows()), Eigen::Vector3d::Zero());
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d fn = facing_normal(vertices, faces, f, back);
    for (int j = 0; j < 3; ++j) n[size_t(faces(f, j))] += fn;
  }
  for (auto& v : n) v = v.norm() > 0 ? Eigen::Vector3d(v.normalized()) : back;
  return n;
}

// The light at pixel (x, y) of face f: the vertex normals interpolated at the pixel centre.
float pixel_light(const std::vector<ScreenVertex>& sv, const Faces& faces,
                  const std::vector<Eigen::Vector3d>& normals, int32_t f, int x, int y,
                  const Eigen::Vector3d& back) {
  const auto [ia, ib, ic] = sorted_face(faces, f);
  const double px = x + 0.5, py = y + 0.5;
  const double wa = edge(sv, ib, ic, px, py), wb = edge(sv, ic, ia, px, py),
               wc = edge(sv, ia, ib, px, py);
  const double sum = wa + wb + wc;
  const Eigen::Vector3d n =
      std::abs(sum) > 1e-12 ? Eigen::Vector3d(wa * normals[size_t(ia)] + wb * normals[size_t(ib)] +
                                              wc * normals[size_t(ic)])
                            : normals[size_t(ia)];
  const double len = n.norm();
  return kAmbient + kDiffuse * float(len > 0 ? std::abs(n.dot(back)) / len : 1.0);
}

void shade(const Points3f& vertices, const Faces& faces, const std::vector<ScreenVertex>& sv,
           const DepthBuffer& buffer, const Eigen::Vector3d& back, RgbaImage& image) {
  const std::vector<Eigen::Vector3d> normals = vertex_normals(vertices, faces, back);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const int32_t f = buffer.face[buffer.index(x, y)];
      if (f < 0) continue;  // stays transparent
      const float light = pixel_light(sv, faces, normals, f, x, y, back);
      uint8_t* p = image.at(x, y);
      for (int c = 0; c < 3; ++c) p[c] = uint8_t(std::lround(255.0f * kTissueRgb[c] * light));
      p[3] = 255;
    }
}

// --- the marks ----------------------------------------------------------------------------

void put(RgbaImage& image, int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= image.width || y >= image.height) return;
  uint8_t* p = image.at(x, y);
  p[0] = c.r, p[1] = c.g, p[2] = c.b, p[3] = 255;
}

// Pixels whose centres lie within `radius` of (cx, cy), and the pixel containing it.
template <typename Visit>
void for_each_pixel_near(double cx, double cy, double radius, Visit visit) {
  visit(int(std::floor(cx)), int(std::floor(cy)), 0.0);
  for (int y = int(std::floor(cy - radius)); y <= int(std::ceil(cy + radius)); ++y)
    for (int x = int(std::floor(cx - radius)); x <= int(std::ceil(cx + radius)); ++x) {
      const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
      if (d <= radius) visit(x, y, d);
    }
}

// The part [t0, t1] ⊆ [0, 1] of a → b inside the image grown by `pad` pixels; t0 > t1: none.
std::pair<double, double> clip_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                       int width, int height, double pad) {
  double t0 = 0, t1 = 1;
  const double lo[2] = {-pad, -pad}, hi[2] = {width + pad, height + pad};
  for (int k = 0; k < 2; ++k) {
    const double d = b[k] - a[k];
    if (std::abs(d) < 1e-12) {
      if (a[k] < lo[k] || a[k] > hi[k]) return {1, 0};
      continue;
    }
    double s0 = (lo[k] - a[k]) / d, s1 = (hi[k] - a[k]) / d;
    if (s0 > s1) std::swap(s0, s1);
    t0 = std::max(t0, s0), t1 = std::min(t1, s1);
  }
  return {t0, t1};
}

struct LineStyle {
  Rgb colour;
  double half_width_px;
  bool dash_hidden;
};

// What the marks are tested against: the rasterized surface.
struct Surface {
  const std::vector<ScreenVertex>& sv;
  const Faces& faces;
  const DepthBuffer& buffer;
};

// Depth (mm) of a face's plane at a point (pixels).
double plane_depth(const Surface& s, int32_t f, double px, double py) {
  const auto [ia, ib, ic] = sorted_face(s.faces, f);
  const double wa = edge(s.sv, ib, ic, px, py), wb = edge(s.sv, ic, ia, px, py),
               wc = edge(s.sv, ia, ib, px, py);
  return (wa * s.sv[size_t(ia)].z + wb * s.sv[size_t(ib)].z + wc * s.sv[size_t(ic)].z) /
         (wa + wb + wc);
}

// Whether the surface lies in front of a line's point (pixels, depth mm). The nearest face of
// the pixel is taken at the point itself, not at the pixel centre, so that a cut running on a
// steep face (near a silhouette) is not hidden by that face's own slope; the tolerance (a pixel,
// in mm) absorbs the facets' departure from a line on the surface.
bool hidden(const Surface& s, const Eigen::Vector2d& p, double z, double tolerance_mm) {
  const int x = int(std::floor(p.x())), y = int(std::floor(p.y()));
  if (x < 0 || y < 0 || x >= s.buffer.width || y >= s.buffer.height) return false;
  const int32_t f = s.buffer.face[s.buffer.index(x, y)];
  return f >= 0 && plane_depth(s, f, p.x(), p.y()) < z - tolerance_mm;
}

void draw_polyline(const std::vector<Eigen::Vector3d>& points, const ViewTransform& t,
                   const Surface& surface, LineStyle style, RgbaImage& image) {
  const double tolerance_mm = 1.0 / t.scale;
  double arc_px = 0;  // from the polyline's start, for a dash pattern continuous over vertices
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    const Eigen::Vector2d a = t.pixel(points[i]), b = t.pixel(points[i + 1]);
    if (!a.allFinite() || !b.allFinite()) continue;  // beyond double range: never on the image
    const double za = t.depth(points[i]), zb = t.depth(points[i + 1]);
    const double length = (b - a).norm();
    const auto [t0, t1] = clip_segment(a, b, image.width, image.height, style.half_width_px + 1);
    const int steps = t0 <= t1 ? int(std::ceil((t1 - t0) * length / 0.5)) : -1;
    for (int k = 0; k <= steps; ++k) {
      const double u = steps > 0 ? t0 + (t1 - t0) * k / steps : t0;
      const Eigen::Vector2d p = a + u * (b - a);
      if (style.dash_hidden && std::fmod(arc_px + u * length, kDashPeriodPx) >= kDashOnPx &&
          hidden(surface, p, za + u * (zb - za), tolerance_mm))
        continue;
      for_each_pixel_near(p.x(), p.y(), style.half_width_px,
                          [&](int px, int py, double) { put(image, px, py, style.colour); });
    }
    arc_px += length;
  }
}

void draw_location(const Eigen::Vector3d& lps, const ViewTransform& t, RgbaImage& image) {
  const Eigen::Vector2d c = t.pixel(lps);
  if (!(std::abs(c.x()) < 1e6 && std::abs(c.y()) < 1e6)) return;  // far off the image
  for_each_pixel_near(c.x(), c.y(), kRimRadiusPx, [&](int x, int y, double d) {
    put(image, x, y, d <= kLocationRadiusPx ? kLocationRgb : kRimRgb);
  });
}

}  // namespace

RgbaImage render_overview(const Points3f& vertices, const Faces& faces,
                          const OverviewRequest& request) {
  const ViewTransform t = make_transform(vertices, request);
  validate_faces(faces, vertices.rows());
  validate_marks(request);
  const std::vector<ScreenVertex> sv = project_vertices(vertices, t);
  const DepthBuffer buffer = rasterize(faces, sv, request.width, request.height);
  RgbaImage image(request.width, request.height);
  shade(vertices, faces, sv, buffer, t.back, image);
  const Surface surface{sv, faces, buffer};
  draw_polyline(request.centerline_lps, t, surface, {kCenterlineRgb, 0.5, false}, image);
  draw_polyline(request.cut_lps, t, surface, {kCutRgb, 1.0, true}, image);
  if (request.location_lps) draw_location(*request.location_lps, t, image);
  return image;
}

Eigen::Vector2d overview_pixel(const Points3f& vertices, const OverviewRequest& request,
                               const Eigen::Vector3d& lps) {
  const ViewTransform t = make_transform(vertices, request);
  if (!lps.allFinite()) reject("the point is not finite");
  return t.pixel(lps);
}

}  // namespace colonflat::render
