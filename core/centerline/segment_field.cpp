#include "core/centerline/segment_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/common/errors.hpp"

namespace colonflat::centerline_detail {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Scratch space of the 1-D transform, one per thread.
struct LineBuffers {
  std::vector<float> f, d;
  std::vector<int64_t> v;
  std::vector<double> z;
  explicit LineBuffers(int64_t n) : f(size_t(n)), d(size_t(n)), v(size_t(n)), z(size_t(n) + 1) {}
};

// 1-D squared distance transform of b.f (sites spaced h mm apart) into b.d: the lower envelope
// of the parabolas rooted at the finite samples. A line without finite sample stays +inf.
void transform_line(LineBuffers& b, int64_t n, double h) {
  int64_t k = -1;
  auto root = [&](int64_t q) { return double(b.f[size_t(q)]) + double(q * q) * h * h; };
  for (int64_t q = 0; q < n; ++q) {
    if (b.f[size_t(q)] == kInf) continue;
    if (k < 0) {
      k = 0, b.v[0] = q, b.z[0] = -std::numeric_limits<double>::infinity();
      continue;
    }
    double s = 0;
    while (true) {  // z[0] = -inf, so k never drops below 0
      const int64_t p = b.v[size_t(k)];
      s = (root(q) - root(p)) / (2.0 * h * h * double(q - p));
      if (s > b.z[size_t(k)]) break;
      --k;
    }
    ++k, b.v[size_t(k)] = q, b.z[size_t(k)] = s;
  }
  if (k < 0) {
    std::fill(b.d.begin(), b.d.begin() + n, kInf);
    return;
  }
  int64_t j = 0;
  for (int64_t q = 0; q < n; ++q) {
    while (j < k && b.z[size_t(j + 1)] < double(q)) ++j;
    const double dq = double(q - b.v[size_t(j)]) * h;
    b.d[size_t(q)] = float(dq * dq + double(b.f[size_t(b.v[size_t(j)])]));
  }
}

// One separable pass along `axis`: every line of the grid is gathered, transformed, scattered.
// Values above max_d2 become +inf (none of them can lead to a final value below it).
void transform_axis(BigVector<float>& d2, const std::array<int64_t, 3>& dims, int axis, double h,
                    float max_d2) {
  const int64_t n = dims[size_t(axis)];
  const int64_t stride = axis == 0 ? 1 : axis == 1 ? dims[0] : dims[0] * dims[1];
  const int64_t lines = int64_t(d2.size()) / n;
  // Line l starts at: axis 0 → l·n; axis 1 → (l / ni)·ni·nj + l % ni; axis 2 → l.
  auto line_start = [&](int64_t l) {
    if (axis == 0) return l * n;
    if (axis == 1) return (l / dims[0]) * dims[0] * dims[1] + l % dims[0];
    return l;
  };
#pragma omp parallel
  {
    LineBuffers b(n);
#pragma omp for schedule(static)
    for (int64_t l = 0; l < lines; ++l) {
      float* line = d2.data() + line_start(l);
      bool any_nonzero = false, any_finite = false;
      for (int64_t q = 0; q < n; ++q) {
        const float v = b.f[size_t(q)] = line[q * stride];
        any_nonzero = any_nonzero || v != 0.0f, any_finite = any_finite || v != kInf;
      }
      // All background, or nothing within reach: the line is already the answer. This skips
      // most of a bounding box, which is mostly far from the segment.
      if (!any_nonzero || !any_finite) continue;
      transform_line(b, n, h);
      for (int64_t q = 0; q < n; ++q) {
        const float v = b.d[size_t(q)];
        line[q * stride] = v > max_d2 ? kInf : v;
      }
    }
  }
}

}  // namespace

void squared_distance_transform(BigVector<float>& d2, const std::array<int64_t, 3>& dims,
                                const Eigen::Vector3d& spacing, float max_d2) {
  for (int axis = 0; axis < 3; ++axis) transform_axis(d2, dims, axis, spacing[axis], max_d2);
}

SegmentField::SegmentField(const LabelVolume& labels, int id) : geometry_(labels.geometry) {
  if (id < 1 || id > 255)
    throw InvalidInputError("centerline: segment id " + std::to_string(id) +
                            " is not a label value (1..255)");
  find_box(labels, uint8_t(id));
  init_steps();
  compute_fields(labels, uint8_t(id));
}

void SegmentField::find_box(const LabelVolume& labels, uint8_t id) {
  const auto& d = labels.geometry.dims;
  std::array<int64_t, 3> lo{d[0], d[1], d[2]}, hi{-1, -1, -1};
  for (int64_t k = 0; k < d[2]; ++k)
    for (int64_t j = 0; j < d[1]; ++j) {
      const uint8_t* row = labels.labels.data() + labels.linear_index(0, j, k);
      const uint8_t* end = row + d[0];
      const uint8_t* first = std::find(row, end, id);
      if (first == end) continue;
      const auto last =
          std::find(std::make_reverse_iterator(end), std::make_reverse_iterator(row), id);
      lo = {std::min(lo[0], int64_t(first - row)), std::min(lo[1], j), std::min(lo[2], k)};
      hi = {std::max(hi[0], int64_t(last.base() - 1 - row)), std::max(hi[1], j),
            std::max(hi[2], k)};
    }
  if (hi[0] < 0)
    throw InvalidInputError("centerline: segment " + std::to_string(int(id)) +
                            " has no voxel in the lumen label volume");
  // Room for the closing's dilation, plus one voxel of background beyond it.
  for (size_t a = 0; a < 3; ++a) {
    const int64_t margin = int64_t(std::ceil(kClosingRadiusMm / geometry_.spacing[int(a)])) + 2;
    lo_[a] = lo[a] - margin, dims_[a] = hi[a] - lo[a] + 1 + 2 * margin;
  }
}

void SegmentField::init_steps() {
  size_t s = 0;
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        if (di == 0 && dj == 0 && dk == 0) continue;
        const Eigen::Vector3d mm = geometry_.spacing.cwiseProduct(Eigen::Vector3d(di, dj, dk));
        steps_[s++] = {(dk * dims_[1] + dj) * dims_[0] + di, mm.norm()};
      }
}

BigVector<uint8_t> SegmentField::segment_mask(const LabelVolume& labels, uint8_t id) const {
  BigVector<uint8_t> mask(size_t(dims_[0] * dims_[1] * dims_[2]), 0);
  // Row by row; the margin may reach beyond the volume, where nothing is segment.
  const int64_t i0 = std::max<int64_t>(0, -lo_[0]);
  const int64_t i1 = std::min(dims_[0], labels.geometry.dims[0] - lo_[0]);
  for (int64_t k = 0; k < dims_[2]; ++k)
    for (int64_t j = 0; j < dims_[1]; ++j) {
      const int64_t vj = lo_[1] + j, vk = lo_[2] + k;
      if (!labels.contains(0, vj, vk)) continue;
      const uint8_t* row = labels.labels.data() + labels.linear_index(0, vj, vk);
      uint8_t* out = mask.data() + (k * dims_[1] + j) * dims_[0];
      for (int64_t i = i0; i < i1; ++i) out[i] = row[lo_[0] + i] == id;
    }
  return mask;
}

void SegmentField::compute_fields(const LabelVolume& labels, uint8_t id) {
  const BigVector<uint8_t> in_segment = segment_mask(labels, id);
  const size_t box = in_segment.size();
  BigVector<float> d2(box);
  close_segment(in_segment, d2);
  for (size_t b = 0; b < box; ++b) d2[b] = in_segment[b] ? kInf : 0.0f;
  squared_distance_transform(d2, dims_, geometry_.spacing);
  open_.resize(box_of_node_.size());
  for (size_t n = 0; n < box_of_node_.size(); ++n) {
    const size_t b = size_t(box_of_node_[n]);
    open_[n] = in_segment[b] ? std::sqrt(d2[b]) : 0.0f;
    // Quantisation can put the closed estimate a fraction of a voxel below the open DFB; the
    // closed lumen contains the lumen, so its DFB is never smaller.
    closed_[n] = std::max(closed_[n], open_[n]);
  }
}

void SegmentField::close_segment(const BigVector<uint8_t>& in_segment, BigVector<float>& d2) {
  // Closing by a ball of radius ρ through distance transforms: the dilation D is where the
  // distance to the segment is at most ρ; the closing is where the distance to the outside of
  // D exceeds ρ, and that distance less ρ is (at least) the closed lumen's DFB.
  const float rho2 = float(kClosingRadiusMm * kClosingRadiusMm);
  for (size_t b = 0; b < d2.size(); ++b) d2[b] = in_segment[b] ? 0.0f : kInf;
  squared_distance_transform(d2, dims_, geometry_.spacing, rho2);
  for (float& v : d2) v = v <= rho2 ? kInf : 0.0f;
  squared_distance_transform(d2, dims_, geometry_.spacing);
  code_of_box_.assign(d2.size(), -1);
  for (size_t b = 0; b < d2.size(); ++b)
    if (in_segment[b] || d2[b] > rho2)
      add_node(b, float(std::max(0.0, std::sqrt(double(d2[b])) - kClosingRadiusMm)),
               in_segment[b] != 0);
}

void SegmentField::add_node(size_t box_index, float closed_dfb, bool lumen) {
  if (box_of_node_.size() >= size_t(std::numeric_limits<int32_t>::max() / 2))
    throw InvalidInputError("centerline: a segment has more than 2^30 voxels");
  const auto n = int32_t(box_of_node_.size());
  code_of_box_[box_index] = lumen ? n : -2 - n;
  lumen_size_ += lumen;
  box_of_node_.push_back(int64_t(box_index));
  closed_.push_back(closed_dfb);
}

Eigen::Vector3d SegmentField::box_coordinates(const Eigen::Vector3d& lps) const {
  return geometry_.lps_to_index(lps) -
         Eigen::Vector3d(double(lo_[0]), double(lo_[1]), double(lo_[2]));
}

double SegmentField::sample(const std::vector<float>& field, const Eigen::Vector3d& lps) const {
  const Eigen::Vector3d b = box_coordinates(lps);
  for (int a = 0; a < 3; ++a)  // also keeps the integer conversion below in range
    if (!(b[a] > -1.0 && b[a] < double(dims_[size_t(a)]))) return 0.0;
  const Eigen::Vector3d f = b.array().floor();
  const Eigen::Vector3d t = b - f;
  const int64_t i = int64_t(f.x()), j = int64_t(f.y()), k = int64_t(f.z());
  double value = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const int64_t ci = i + (corner & 1), cj = j + (corner >> 1 & 1), ck = k + (corner >> 2 & 1);
    const double w = ((corner & 1) ? t.x() : 1 - t.x()) * ((corner >> 1 & 1) ? t.y() : 1 - t.y()) *
                     ((corner >> 2 & 1) ? t.z() : 1 - t.z());
    if (w <= 0 || ci < 0 || cj < 0 || ck < 0 || ci >= dims_[0] || cj >= dims_[1] || ck >= dims_[2])
      continue;
    const int32_t node = node_at_box((ck * dims_[1] + cj) * dims_[0] + ci);
    if (node >= 0) value += w * field[size_t(node)];
  }
  return value;
}

double SegmentField::clearance(const Eigen::Vector3d& lps) const {
  const Eigen::Vector3d b = box_coordinates(lps).array().round();
  for (int a = 0; a < 3; ++a)
    if (!(b[a] >= 0 && b[a] < double(dims_[size_t(a)]))) return 0.0;
  const int64_t nearest = (int64_t(b.z()) * dims_[1] + int64_t(b.y())) * dims_[0] + int64_t(b.x());
  return lumen_node_at_box(nearest) < 0 ? 0.0 : sample(open_, lps);
}
double SegmentField::sample_closed_dfb(const Eigen::Vector3d& lps) const {
  return sample(closed_, lps);
}

Eigen::Vector3d SegmentField::lps(int32_t node) const {
  const int64_t b = box_of_node_[size_t(node)];
  const int64_t i = b % dims_[0], j = (b / dims_[0]) % dims_[1], k = b / (dims_[0] * dims_[1]);
  return geometry_.index_to_lps(
      Eigen::Vector3d(double(lo_[0] + i), double(lo_[1] + j), double(lo_[2] + k)));
}

}  // namespace colonflat::centerline_detail
