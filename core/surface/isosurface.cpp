#include "core/surface/isosurface.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "core/common/errors.hpp"
#include "core/surface/soup_index.hpp"

namespace colonflat {

ZeroedBytes::ZeroedBytes(size_t n)
    : data_(static_cast<uint8_t*>(std::calloc(std::max<size_t>(n, 1), 1))) {
  if (!data_) throw std::bad_alloc();
}

void ZeroedBytes::Free::operator()(uint8_t* p) const { std::free(p); }

namespace {

using Eigen::Vector3d;

// ---------------------------------------------------------------------------------------------
// The segment's field

// Below this many lattice points a loop runs on one thread: waking a team costs more.
constexpr int64_t kParallelMin = 1 << 16;

// One axis of a Chebyshev dilation: dst = OR of src over ±radius points, as ORs of whole
// shifted rows (x) or of whole rows (y, z), which vectorize. Rows are (·, b, c); only those
// with a nonempty source row in reach are computed, the others stay zero.
void dilate_axis(const ZeroedBytes& src, const std::vector<uint8_t>& src_rows, ZeroedBytes& dst,
                 std::vector<uint8_t>& dst_rows, const std::array<int64_t, 3>& dims, int axis,
                 int radius) {
  const int64_t nx = dims[0], ny = dims[1];
  dst_rows.assign(src_rows.size(), 0);
  const bool parallel = nx * ny * dims[2] >= kParallelMin;
#pragma omp parallel for schedule(dynamic, 4) if (parallel)
  for (int64_t c = 0; c < dims[2]; ++c)
    for (int64_t b = 0; b < ny; ++b) {
      uint8_t* out = dst.data() + (c * ny + b) * nx;
      for (int64_t s = axis == 0 ? 0 : -radius; s <= (axis == 0 ? 0 : radius); ++s) {
        const int64_t t = (axis == 1 ? b : c) + s;
        if (t < 0 || t >= dims[axis == 0 ? 2 : axis]) continue;
        const int64_t row = axis == 1 ? c * ny + t : axis == 2 ? t * ny + b : c * ny + b;
        if (!src_rows[size_t(row)]) continue;
        dst_rows[size_t(c * ny + b)] = 1;
        const uint8_t* in = src.data() + row * nx;
        if (axis != 0) {
          for (int64_t a = 0; a < nx; ++a) out[a] |= in[a];
          continue;
        }
        for (int64_t d = -radius; d <= radius; ++d)
          for (int64_t a = std::max<int64_t>(0, -d); a < std::min(nx, nx - d); ++a)
            out[a] |= in[a + d];
      }
    }
}

// The segment's bounding box in voxel indices; lo > hi when the segment is empty.
struct Box {
  std::array<int64_t, 3> lo{INT64_MAX, INT64_MAX, INT64_MAX}, hi{INT64_MIN, INT64_MIN, INT64_MIN};
  size_t count = 0;
  void merge(const Box& o) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], o.lo[a]);
      hi[a] = std::max(hi[a], o.hi[a]);
    }
    count += o.count;
  }
};

Box segment_box(const LabelVolume& lumen, uint8_t id) {
  const auto& d = lumen.geometry.dims;
  std::vector<Box> slabs(static_cast<size_t>(d[2]));
#pragma omp parallel for schedule(static) if (int64_t(lumen.labels.size()) >= kParallelMin)
  for (int64_t k = 0; k < d[2]; ++k) {
    Box& box = slabs[size_t(k)];
    for (int64_t j = 0; j < d[1]; ++j) {
      const uint8_t* row = lumen.labels.data() + lumen.linear_index(0, j, k);
      for (int64_t i = 0; i < d[0]; ++i) {
        if (row[i] != id) continue;
        box.merge({{i, j, k}, {i, j, k}, 1});
      }
    }
  }
  Box all;
  for (const Box& b : slabs) all.merge(b);
  return all;
}

}  // namespace

SegmentField::SegmentField(const Volume& cleansed, const LabelVolume& lumen, int segment_id,
                           int margin_voxels, float tissue_hu)
    : volume_(&cleansed), tissue_(tissue_hu) {
  if (segment_id < 1 || segment_id > 255)
    throw InvalidInputError("surface: segment id " + std::to_string(segment_id) +
                            " is not a lumen label (1..255)");
  if (!lumen.geometry.approx_equal(cleansed.geometry()) ||
      lumen.labels.size() != cleansed.voxels().size())
    throw InvalidInputError("surface: the lumen labels are not on the cleansed volume's grid");
  const auto& vd = cleansed.dims();
  vstride_ = {1, vd[0], vd[0] * vd[1]};
  const Box box = segment_box(lumen, uint8_t(segment_id));
  segment_voxels_ = box.count;
  const Eigen::Matrix3d m =
      cleansed.geometry().direction * cleansed.geometry().spacing.asDiagonal();
  linear_ = m;
  inverse_ = m.inverse();
  if (segment_voxels_ == 0) {
    origin_ = cleansed.geometry().origin;
    return;
  }
  const int margin = std::max(margin_voxels, 0);
  for (int a = 0; a < 3; ++a) {
    lo_[a] = box.lo[a] - margin - 1;
    dims_[a] = box.hi[a] + margin + 1 - lo_[a] + 1;
  }
  n_offset_ = (lo_[2] * vd[1] + lo_[1]) * vd[0] + lo_[0];
  origin_ =
      cleansed.geometry().index_to_lps(Vector3d(double(lo_[0]), double(lo_[1]), double(lo_[2])));
  build_mask(lumen, segment_id, margin);
}

void SegmentField::build_mask(const LabelVolume& lumen, int segment_id, int margin) {
  const size_t n = size_t(dims_[0] * dims_[1] * dims_[2]);
  const auto& vd = lumen.geometry.dims;
  const auto id = uint8_t(segment_id);
  // Lattice point (a, b, c) is voxel lo + (a, b, c); this visits the voxels that exist, by rows.
  auto for_each_row = [&](auto&& fn) {
#pragma omp parallel for schedule(dynamic, 4) if (int64_t(n) >= kParallelMin)
    for (int64_t c = 0; c < dims_[2]; ++c) {
      const int64_t k = lo_[2] + c;
      if (k < 0 || k >= vd[2]) continue;
      for (int64_t b = 0; b < dims_[1]; ++b) {
        const int64_t j = lo_[1] + b;
        if (j < 0 || j >= vd[1]) continue;
        const int64_t a0 = std::max<int64_t>(0, -lo_[0]);
        const int64_t a1 = std::min<int64_t>(dims_[0], vd[0] - lo_[0]);
        fn(size_t(c * dims_[1] + b), a0, a1,
           lumen.labels.data() + lumen.linear_index(lo_[0], j, k));
      }
    }
  };
  ZeroedBytes seed(n);
  std::vector<uint8_t> seed_rows(size_t(dims_[1] * dims_[2]), 0), rows;
  for_each_row([&](size_t row, int64_t a0, int64_t a1, const uint8_t* labels) {
    for (int64_t a = a0; a < a1; ++a)
      if (labels[a] == id) seed[row * size_t(dims_[0]) + size_t(a)] = seed_rows[row] = 1;
  });
  ZeroedBytes grown(n);
  dilate_axis(seed, seed_rows, grown, rows, dims_, 0, margin);
  seed = ZeroedBytes(n);
  dilate_axis(grown, rows, seed, seed_rows, dims_, 1, margin);
  grown = ZeroedBytes(n);
  dilate_axis(seed, seed_rows, grown, rows, dims_, 2, margin);
  seed = ZeroedBytes();
  // Only lattice points that are voxels, and never another segment's, however close it comes.
  // (Rows beyond the volume are cleared whole: the grown margin reaches into them.)
  row_inside_.assign(rows.size(), 0);
#pragma omp parallel for schedule(dynamic, 4) if (int64_t(n) >= kParallelMin)
  for (int64_t c = 0; c < dims_[2]; ++c)
    for (int64_t b = 0; b < dims_[1]; ++b) {
      const size_t row = size_t(c * dims_[1] + b);
      if (!rows[row]) continue;
      uint8_t* in = grown.data() + row * size_t(dims_[0]);
      const int64_t j = lo_[1] + b, k = lo_[2] + c;
      if (j < 0 || j >= vd[1] || k < 0 || k >= vd[2]) {
        std::fill(in, in + dims_[0], uint8_t{0});
        continue;
      }
      const uint8_t* labels = lumen.labels.data() + lumen.linear_index(0, j, k);
      for (int64_t a = 0; a < dims_[0]; ++a) {
        const int64_t i = lo_[0] + a;
        in[a] = in[a] && i >= 0 && i < vd[0] && (labels[i] == 0 || labels[i] == id);
        row_inside_[row] |= in[a];
      }
    }
  inside_ = std::move(grown);
}

double SegmentField::sample(const Vector3d& lps, Vector3d* gradient) const {
  const Vector3d x = lps_to_lattice(lps);
  if (gradient) gradient->setZero();
  for (int a = 0; a < 3; ++a)
    if (!(x[a] >= 0.0 && x[a] <= double(dims_[a] - 1))) return tissue_;
  int64_t base[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    base[a] = std::min<int64_t>(int64_t(x[a]), dims_[a] - 2);
    f[a] = x[a] - double(base[a]);
  }
  double v[8];
  for (int u = 0; u < 8; ++u)
    v[u] = at(base[0] + (u & 1), base[1] + (u >> 1 & 1), base[2] + (u >> 2));
  // Interpolate along x, then y, then z, keeping the partial derivatives.
  double vx[4], dx[4];
  for (int q = 0; q < 4; ++q) {
    vx[q] = v[2 * q] + f[0] * (v[2 * q + 1] - v[2 * q]);
    dx[q] = v[2 * q + 1] - v[2 * q];
  }
  const double vy0 = vx[0] + f[1] * (vx[1] - vx[0]), vy1 = vx[2] + f[1] * (vx[3] - vx[2]);
  const double value = vy0 + f[2] * (vy1 - vy0);
  if (gradient) {
    const double gx0 = dx[0] + f[1] * (dx[1] - dx[0]), gx1 = dx[2] + f[1] * (dx[3] - dx[2]);
    const Vector3d g(gx0 + f[2] * (gx1 - gx0),
                     (1 - f[2]) * (vx[1] - vx[0]) + f[2] * (vx[3] - vx[2]), vy1 - vy0);
    *gradient = inverse_.transpose() * g;  // chain rule: lattice = inverse · (lps − origin)
  }
  return value;
}

// ---------------------------------------------------------------------------------------------
// Marching cubes with consistent topology

namespace {

constexpr uint8_t kBelow = 0x80;  // a point's sign bit; bits 0..2 mark crossing edges along x, y, z

// Vertices on a point's crossing edges, below a given axis: a table, since the library's
// portable popcount is a call.
constexpr uint8_t kBits[8] = {0, 1, 1, 2, 1, 2, 2, 3};
inline unsigned crossings(uint8_t code, int below_axis = 3) {
  return kBits[code & ((1u << below_axis) - 1)];
}

Vector3d corner_position(int u) { return Vector3d(u & 1, u >> 1 & 1, u >> 2); }

// A cube edge between adjacent corners, named by its lower corner and its axis.
uint8_t edge_between(int u, int w) {
  return uint8_t(std::min(u, w) << 2 | std::countr_zero(unsigned(u ^ w)));
}

Vector3d edge_midpoint(uint8_t e) {
  Vector3d p = corner_position(e >> 2);
  p[e & 3] += 0.5;
  return p;
}

// Triangles of each of the 256 sign cases (bit u set: corner u below the level), as edges, with
// normals towards the corners below. Generated rather than typed in: on every face the contour
// separates the corners below the level (so the low side is 6-connected and the high side
// 18-connected across faces, the same decision seen from both cubes that share the face), the
// face segments are oriented with the low side on their left seen from outside and chained
// into loops, and each loop is capped by a fan — except that two high corners alone on a body
// diagonal are joined by a tube, which makes the high side 26-connected: the complement of a
// 6-connected lumen. Each cube's surface is thus bounded by the same oriented loops its
// neighbours see, which makes the whole a closed, consistently oriented 2-manifold.
struct CubeCases {
  struct Case {
    uint8_t count = 0;
    std::array<std::array<uint8_t, 3>, 12> triangles{};
  };
  std::array<Case, 256> cases;

  CubeCases() {
    for (int sign = 0; sign < 256; ++sign) build(sign, cases[size_t(sign)]);
    // Low corner 0 alone: its triangle must face it; if not, the loop convention is the mirror.
    const auto& t = cases[1].triangles[0];
    const Vector3d m0 = edge_midpoint(t[0]), m1 = edge_midpoint(t[1]), m2 = edge_midpoint(t[2]);
    if ((m1 - m0).cross(m2 - m0).dot(corner_position(0) - m0) < 0)
      for (Case& c : cases)
        for (int i = 0; i < c.count; ++i)
          std::swap(c.triangles[size_t(i)][1], c.triangles[size_t(i)][2]);
  }

  static void build(int sign, Case& out) {
    auto below = [&](int u) { return (sign >> u & 1) != 0; };
    std::array<int, 32> next;
    next.fill(-1);
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) add_face_segments(axis, side, below, next);
    std::vector<std::vector<uint8_t>> loops;
    std::array<bool, 32> seen{};
    for (int e = 0; e < 32; ++e) {
      if (next[size_t(e)] < 0 || seen[size_t(e)]) continue;
      loops.emplace_back();
      for (int f = e; !seen[size_t(f)]; f = next[size_t(f)]) {
        seen[size_t(f)] = true;
        loops.back().push_back(uint8_t(f));
      }
    }
    auto emit = [&](uint8_t a, uint8_t b, uint8_t c) {
      if (out.count == out.triangles.size())
        throw std::logic_error("marching cubes: case overflow");
      out.triangles[out.count++] = {a, b, c};
    };
    const int high = ~sign & 0xff;
    if (std::popcount(unsigned(high)) == 2 &&
        std::countr_zero(unsigned(high)) + (31 - std::countl_zero(unsigned(high))) == 7) {
      add_tube(loops.at(0), loops.at(1), emit);
      return;
    }
    std::vector<std::array<uint8_t, 3>> triangles;
    for (const auto& loop : loops)
      if (!triangulate(loop, triangles))
        throw std::logic_error("marching cubes: no valid triangulation");
    for (const auto& t : triangles) emit(t[0], t[1], t[2]);
  }

  // The two cube faces an edge lies on, as 2 · axis + side.
  static std::array<int, 2> faces_of(uint8_t e) {
    const int u = e >> 2, axis = e & 3, b = (axis + 1) % 3, c = (axis + 2) % 3;
    return {2 * b + (u >> b & 1), 2 * c + (u >> c & 1)};
  }

  // A diagonal between two loop vertices on the same cube face would lie in that face, where the
  // neighbouring cube may draw the same diagonal: four triangles on one edge. Only the contour
  // segments themselves may lie in a face.
  static bool may_join(uint8_t x, uint8_t y) {
    const auto fx = faces_of(x), fy = faces_of(y);
    return fx[0] != fy[0] && fx[0] != fy[1] && fx[1] != fy[0] && fx[1] != fy[1];
  }

  // Triangulates the polygon without such diagonals: splits off the triangle on its first side
  // at each apex in turn, recursing on what remains (the polygons have at most 12 corners).
  static bool triangulate(const std::vector<uint8_t>& polygon,
                          std::vector<std::array<uint8_t, 3>>& out) {
    const size_t n = polygon.size(), mark = out.size();
    if (n == 3) {
      out.push_back({polygon[0], polygon[1], polygon[2]});
      return true;
    }
    for (size_t k = 2; k < n; ++k) {
      if ((k != 2 && !may_join(polygon[1], polygon[k])) ||
          (k != n - 1 && !may_join(polygon[k], polygon[0])))
        continue;
      const std::vector<uint8_t> left(polygon.begin() + 1, polygon.begin() + long(k) + 1);
      std::vector<uint8_t> right(polygon.begin() + long(k), polygon.end());
      right.push_back(polygon[0]);
      out.push_back({polygon[0], polygon[1], polygon[k]});
      if ((left.size() < 3 || triangulate(left, out)) &&
          (right.size() < 3 || triangulate(right, out)))
        return true;
      out.resize(mark);
    }
    return false;
  }

  // The contour segments of one face, oriented with the low side on the left seen from outside.
  template <typename Below>
  static void add_face_segments(int axis, int side, Below below, std::array<int, 32>& next) {
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;
    const int base = side << axis;
    // Counter-clockwise about e_axis = e_b × e_c; reversed on the side facing −e_axis.
    std::array<int, 4> square = {base, base | 1 << b, base | 1 << b | 1 << c, base | 1 << c};
    if (side == 0) std::reverse(square.begin(), square.end());
    Vector3d normal = Vector3d::Zero();
    normal[axis] = side ? 1.0 : -1.0;
    std::array<uint8_t, 4> edges;
    std::vector<int> crossing;
    for (int k = 0; k < 4; ++k) {
      edges[size_t(k)] = edge_between(square[size_t(k)], square[size_t((k + 1) % 4)]);
      if (below(square[size_t(k)]) != below(square[size_t((k + 1) % 4)])) crossing.push_back(k);
    }
    std::vector<std::pair<uint8_t, uint8_t>> segments;
    if (crossing.size() == 2) {
      segments.emplace_back(edges[size_t(crossing[0])], edges[size_t(crossing[1])]);
    } else if (crossing.size() == 4) {  // the saddle: cut off each low corner on its own
      for (int k = 0; k < 4; ++k)
        if (below(square[size_t(k)]))
          segments.emplace_back(edges[size_t((k + 3) % 4)], edges[size_t(k)]);
    }
    for (auto [e1, e2] : segments) {
      const Vector3d a = edge_midpoint(e1), d = edge_midpoint(e2) - a;
      const int u = e1 >> 2, w = u | 1 << (e1 & 3);
      const Vector3d low = corner_position(below(u) ? u : w);
      if (normal.cross(d).dot(low - a) < 0) std::swap(e1, e2);
      next[e1] = e2;
    }
  }

  // A band between the loops around two high corners on a body diagonal. Its triangles run
  // along each loop in the loop's own sense, as a cap would, so the neighbours still match.
  template <typename Emit>
  static void add_tube(const std::vector<uint8_t>& first, const std::vector<uint8_t>& second,
                       Emit emit) {
    if (first.size() != 3 || second.size() != 3) throw std::logic_error("marching cubes: bad tube");
    std::array<uint8_t, 3> other = {second[2], second[1], second[0]};
    // Pair each edge with its parallel one, so that the band does not twist.
    for (int r = 0; r < 3; ++r) {
      bool parallel = true;
      for (int i = 0; i < 3; ++i)
        parallel = parallel && (first[size_t(i)] & 3) == (other[size_t((i + r) % 3)] & 3);
      if (!parallel) continue;
      for (int i = 0; i < 3; ++i) {
        const uint8_t a0 = first[size_t(i)], a1 = first[size_t((i + 1) % 3)];
        const uint8_t c0 = other[size_t((i + r) % 3)], c1 = other[size_t((i + 1 + r) % 3)];
        emit(a0, a1, c1);
        emit(a0, c1, c0);
      }
      return;
    }
    throw std::logic_error("marching cubes: tube loops do not match");
  }
};

const CubeCases& cube_cases() {
  static const CubeCases table;
  return table;
}

float nudged_level(double iso) {
  // Samples are integral HU: a level off the integers by 1/32 can never equal one of them.
  return float(iso == std::floor(iso) ? iso + 1.0 / 32.0 : iso);
}

struct Lattice {
  std::array<int64_t, 3> d;
  [[nodiscard]] size_t index(int64_t a, int64_t b, int64_t c) const {
    return size_t((c * d[1] + b) * d[0] + a);
  }
  [[nodiscard]] size_t row(int64_t b, int64_t c) const { return size_t(c * d[1] + b); }
};

// Sign bit of every lattice point, then the axis edges whose two ends differ in sign. Returns
// the number of surface vertices on each lattice row (b, c). Rows all tissue are skipped: they
// are above the level, and cut only where a neighbouring row (+y, +z) is not.
std::vector<uint32_t> classify(const SegmentField& field, float level, ZeroedBytes& code) {
  const Lattice L{field.dims()};
  const bool parallel = L.d[0] * L.d[1] * L.d[2] >= kParallelMin;
  code = ZeroedBytes(size_t(L.d[0] * L.d[1] * L.d[2]));
#pragma omp parallel for schedule(dynamic, 4) if (parallel)
  for (int64_t c = 0; c < L.d[2]; ++c)
    for (int64_t b = 0; b < L.d[1]; ++b) {
      if (!field.row_inside(b, c)) continue;
      for (int64_t a = 0; a < L.d[0]; ++a)
        if (field.at(a, b, c) < level) code[L.index(a, b, c)] = kBelow;
    }
  const int64_t delta[3] = {1, L.d[0], L.d[0] * L.d[1]};
  std::vector<uint32_t> row_count(size_t(L.d[1] * L.d[2]), 0);
  // A slab reads its own points and the next slab's sign bits and writes only its own codes:
  // even slabs first, then odd ones, so no thread reads a byte another one writes.
  for (int parity = 0; parity < 2; ++parity) {
#pragma omp parallel for schedule(dynamic, 2) if (parallel)
    for (int64_t c = parity; c < L.d[2]; c += 2)
      for (int64_t b = 0; b < L.d[1]; ++b) {
        const bool cut = field.row_inside(b, c) || (b + 1 < L.d[1] && field.row_inside(b + 1, c)) ||
                         (c + 1 < L.d[2] && field.row_inside(b, c + 1));
        if (!cut) continue;
        uint32_t count = 0;
        const int64_t p[3] = {0, b, c};
        for (int64_t a = 0; a < L.d[0]; ++a) {
          const size_t n = L.index(a, b, c);
          uint8_t crossing = 0;
          for (int axis = 0; axis < 3; ++axis) {
            if ((axis == 0 ? a : p[axis]) + 1 >= L.d[axis]) continue;
            if ((code[n] ^ code[size_t(int64_t(n) + delta[axis])]) & kBelow)
              crossing |= uint8_t(1 << axis);
          }
          code[n] |= crossing;
          count += crossings(crossing);
        }
        row_count[L.row(b, c)] = count;
      }
  }
  return row_count;
}

// Vertex positions: where the field, linear along an axis edge (as is its trilinear
// interpolant), equals the level.
void place_vertices(const SegmentField& field, float level, const ZeroedBytes& code,
                    const std::vector<uint64_t>& row_offset, std::vector<Vector3d>& points) {
  const Lattice L{field.dims()};
#pragma omp parallel for schedule(dynamic, 4) if (L.d[0] * L.d[1] * L.d[2] >= kParallelMin)
  for (int64_t c = 0; c < L.d[2]; ++c)
    for (int64_t b = 0; b < L.d[1]; ++b) {
      uint64_t id = row_offset[L.row(b, c)];
      if (id == row_offset[L.row(b, c) + 1]) continue;
      for (int64_t a = 0; a < L.d[0]; ++a) {
        const uint8_t crossing = code[L.index(a, b, c)] & 7;
        if (!crossing) continue;
        const double fp = field.at(a, b, c);
        for (int axis = 0; axis < 3; ++axis) {
          if (!(crossing >> axis & 1)) continue;
          Vector3d q{double(a), double(b), double(c)};
          const double fq = field.at(a + (axis == 0), b + (axis == 1), c + (axis == 2));
          q[axis] += (double(level) - fp) / (fq - fp);
          points[id++] = field.lattice_to_lps(q);
        }
      }
    }
}

// Triangles of the cubes of slab c. A vertex's id is its row's offset, plus the vertices of the
// points before it in that row, plus the lower-numbered crossing edges of its own point.
void triangulate_slab(const Lattice& L, int64_t c, const ZeroedBytes& code,
                      const std::vector<uint64_t>& row_offset, bool flip,
                      std::vector<std::array<uint32_t, 3>>& out) {
  const CubeCases& table = cube_cases();
  for (int64_t b = 0; b + 1 < L.d[1]; ++b) {
    // Rows of the four cube edges along x: r = uy + 2 uz.
    const uint8_t* rows[4];
    uint64_t prefix[4];
    bool any = false;
    for (int r = 0; r < 4; ++r) {
      const size_t row = L.row(b + (r & 1), c + (r >> 1));
      rows[r] = code.data() + L.index(0, b + (r & 1), c + (r >> 1));
      prefix[r] = row_offset[row];
      any = any || row_offset[row + 1] != row_offset[row];
    }
    if (!any) continue;  // no crossing edge starts in any of the four rows: no cube is cut
    for (int64_t a = 0; a + 1 < L.d[0]; ++a) {
      uint8_t corner[8];
      unsigned sign = 0;
      for (int u = 0; u < 8; ++u) {
        corner[u] = rows[u >> 1][a + (u & 1)];
        sign |= unsigned(corner[u] >> 7) << u;
      }
      const auto& cs = table.cases[sign];
      for (int t = 0; t < cs.count; ++t) {
        std::array<uint32_t, 3> tri;
        for (int v = 0; v < 3; ++v) {
          const uint8_t e = cs.triangles[size_t(t)][size_t(v)];
          const int u = e >> 2, axis = e & 3;
          uint64_t id = prefix[u >> 1];
          if (u & 1) id += crossings(corner[u & ~1]);
          id += crossings(corner[u], axis);
          tri[size_t(v)] = uint32_t(id);
        }
        if (flip) std::swap(tri[1], tri[2]);
        out.push_back(tri);
      }
      for (int r = 0; r < 4; ++r) prefix[r] += crossings(rows[r][a]);
    }
  }
}

}  // namespace

TriangleSoup extract_isosurface(const SegmentField& field, double iso) {
  TriangleSoup soup;
  if (field.segment_voxels() == 0) return soup;
  const float level = nudged_level(iso);
  const Lattice L{field.dims()};
  if (!(level < field.tissue_hu()))
    throw InvalidInputError("surface: the iso level " + std::to_string(iso) +
                            " HU must be below the tissue value " +
                            std::to_string(field.tissue_hu()));
  ZeroedBytes code;
  const std::vector<uint32_t> row_count = classify(field, level, code);
  std::vector<uint64_t> row_offset(row_count.size() + 1, 0);
  std::partial_sum(row_count.begin(), row_count.end(), row_offset.begin() + 1);
  if (row_offset.back() >= UINT32_MAX)
    throw InvalidInputError("surface: the iso-surface has more than 2^32 vertices");
  soup.points.resize(size_t(row_offset.back()));
  place_vertices(field, level, code, row_offset, soup.points);
  // A mirroring grid (det < 0) reverses every triangle's sense in LPS.
  const bool flip = field.linear().determinant() < 0;
  std::vector<std::vector<std::array<uint32_t, 3>>> slabs(size_t(std::max<int64_t>(L.d[2] - 1, 0)));
#pragma omp parallel for schedule(dynamic, 2) if (L.d[0] * L.d[1] * L.d[2] >= kParallelMin)
  for (int64_t c = 0; c < L.d[2] - 1; ++c)
    triangulate_slab(L, c, code, row_offset, flip, slabs[size_t(c)]);
  size_t total = 0;
  for (const auto& s : slabs) total += s.size();
  soup.triangles.reserve(total);
  for (auto& s : slabs) {
    soup.triangles.insert(soup.triangles.end(), s.begin(), s.end());
    std::vector<std::array<uint32_t, 3>>().swap(s);
  }
  return soup;
}

// ---------------------------------------------------------------------------------------------
// Components and the OpenMesh mesh

ComponentSelection keep_largest_component(TriangleSoup& soup) {
  ComponentSelection result;
  if (soup.triangles.empty()) return result;
  surface_detail::UnionFind uf(soup.points.size());
  for (const auto& t : soup.triangles) {
    uf.unite(t[0], t[1]);
    uf.unite(t[0], t[2]);
  }
  // Signed volume per component by the divergence theorem, about one point to limit round-off.
  const Vector3d ref = soup.points[soup.triangles[0][0]];
  std::vector<double> volume(soup.points.size(), 0.0);
  std::vector<uint8_t> is_root(soup.points.size(), 0);
  for (const auto& t : soup.triangles) {
    const Vector3d p0 = soup.points[t[0]] - ref, p1 = soup.points[t[1]] - ref,
                   p2 = soup.points[t[2]] - ref;
    const uint32_t root = uf.find(t[0]);
    volume[root] += p0.dot(p1.cross(p2)) / 6.0;
    is_root[root] = 1;
  }
  uint32_t best = 0;
  for (uint32_t v = 0; v < soup.points.size(); ++v) {
    if (!is_root[v]) continue;
    ++result.components;
    if (std::abs(volume[v]) > std::abs(volume[best]) || !is_root[best]) best = v;
  }
  result.kept_volume_mm3 = std::abs(volume[best]);
  if (result.components == 1) return result;
  // Renumber the kept vertices in their original order.
  std::vector<uint32_t> new_index(soup.points.size(), UINT32_MAX);
  std::vector<Vector3d> points;
  for (uint32_t v = 0; v < soup.points.size(); ++v)
    if (uf.find(v) == best) {
      new_index[v] = uint32_t(points.size());
      points.push_back(soup.points[v]);
    }
  std::vector<std::array<uint32_t, 3>> triangles;
  triangles.reserve(soup.triangles.size());
  for (const auto& t : soup.triangles) {
    if (new_index[t[0]] == UINT32_MAX) continue;
    triangles.push_back({new_index[t[0]], new_index[t[1]], new_index[t[2]]});
  }
  result.dropped_triangles = soup.triangles.size() - triangles.size();
  soup.points = std::move(points);
  soup.triangles = std::move(triangles);
  return result;
}

SurfaceMesh to_surface_mesh(const TriangleSoup& soup) {
  // Extracted triangles form a closed, consistently oriented manifold, so the halfedges can be
  // laid down directly, one edge per vertex pair used once in each sense; OpenMesh's add_face
  // would find the same, at many times the cost.
  const size_t nv = soup.points.size(), nf = soup.triangles.size();
  SurfaceMesh mesh;
  mesh.reserve(nv, nf * 3 / 2, nf);
  for (const Vector3d& p : soup.points) mesh.add_vertex(SurfaceMesh::Point(p.x(), p.y(), p.z()));
  // Corner 3f + c is the directed edge t[c] → t[c + 1] of triangle f, filed under its lower end.
  auto end = [&](size_t corner, int step) {
    return soup.triangles[corner / 3][(corner + size_t(step)) % 3];
  };
  auto uses = surface_detail::build_lists<uint32_t>(
      nv, 3 * nf, [&](size_t i) { return std::min(end(i, 0), end(i, 1)); },
      [](size_t i) { return uint32_t(i); });
  std::vector<SurfaceMesh::HalfedgeHandle> halfedge(3 * nf);
  for (uint32_t u = 0; u < nv; ++u) {
    auto list = uses.of(u);
    auto upper = [&](uint32_t corner) { return std::max(end(corner, 0), end(corner, 1)); };
    std::sort(list.begin(), list.end(),
              [&](uint32_t a, uint32_t b) { return upper(a) < upper(b); });
    for (size_t i = 0; i < list.size(); i += 2) {
      const uint32_t w = upper(list[i]);
      const bool pair = i + 1 < list.size() && upper(list[i + 1]) == w &&
                        (end(list[i], 0) == u) != (end(list[i + 1], 0) == u) &&
                        (i + 2 >= list.size() || upper(list[i + 2]) != w);
      if (!pair)
        throw TopologyError("surface: edge (" + std::to_string(u) + ", " + std::to_string(w) +
                            ") is not shared by exactly two oppositely oriented triangles");
      const auto h =
          mesh.new_edge(SurfaceMesh::VertexHandle(int(u)), SurfaceMesh::VertexHandle(int(w)));
      for (size_t k = i; k < i + 2; ++k)
        halfedge[list[k]] = end(list[k], 0) == u ? h : mesh.opposite_halfedge_handle(h);
    }
  }
  for (size_t f = 0; f < nf; ++f) {
    const auto face = mesh.new_face();
    mesh.set_halfedge_handle(face, halfedge[3 * f]);
    for (size_t c = 0; c < 3; ++c) {
      mesh.set_face_handle(halfedge[3 * f + c], face);
      mesh.set_next_halfedge_handle(halfedge[3 * f + c], halfedge[3 * f + (c + 1) % 3]);
      mesh.set_halfedge_handle(SurfaceMesh::VertexHandle(int(soup.triangles[f][c])),
                               halfedge[3 * f + c]);
    }
  }
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// Projection onto the trilinear iso-surface

std::optional<Vector3d> IsoProjector::project(const Vector3d& p, double max_move_mm) const {
  // Steps are capped at half the smallest voxel side: the gradient of a trilinear cell says
  // little about the next cell.
  const double cap = 0.5 * field_->linear().colwise().norm().minCoeff();
  Vector3d x = p;
  for (int iteration = 0; iteration < 12; ++iteration) {
    Vector3d g;
    const double r = field_->sample(x, &g) - iso_;
    const double g2 = g.squaredNorm();
    if (!(g2 > 1e-12)) return std::nullopt;
    if (std::abs(r) < 1e-4 * std::sqrt(g2)) return x;  // within 0.1 µm
    Vector3d step = (r / g2) * g;
    if (step.norm() > cap) step *= cap / step.norm();
    x -= step;
    if ((x - p).norm() > max_move_mm) return std::nullopt;
  }
  return distance(x) < 1e-3 ? std::optional<Vector3d>(x) : std::nullopt;
}

std::optional<Vector3d> IsoProjector::project_along(const Vector3d& p, const Vector3d& direction,
                                                    double max_move_mm) const {
  const double n = direction.norm();
  if (!(n > 0)) return std::nullopt;
  const Vector3d u = direction / n;
  const double step = 0.1 * field_->linear().colwise().norm().minCoeff();
  const double r0 = field_->sample(p) - iso_;
  if (r0 == 0) return p;
  // Walk out on both sides at once, so that the nearer crossing wins.
  for (double s = step; s <= max_move_mm + 1e-12; s += step)
    for (double sign : {1.0, -1.0}) {
      if ((field_->sample(p + sign * s * u) - iso_ < 0) == (r0 < 0)) continue;
      double lo = sign * (s - step), hi = sign * s;
      for (int i = 0; i < 40; ++i) {
        const double mid = 0.5 * (lo + hi);
        ((field_->sample(p + mid * u) - iso_ < 0) == (r0 < 0) ? lo : hi) = mid;
      }
      return Vector3d(p + 0.5 * (lo + hi) * u);
    }
  return std::nullopt;
}

double IsoProjector::distance(const Vector3d& p) const {
  Vector3d g;
  const double r = std::abs(field_->sample(p, &g) - iso_);
  const double gn = g.norm();
  return gn > 1e-9 ? r / gn : (r == 0 ? 0.0 : std::numeric_limits<double>::infinity());
}

}  // namespace colonflat
