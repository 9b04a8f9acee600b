// Bands of the rectangle matched monotonically to the centerline, then a nearest-sample search
// per vertex confined to its band's neighbourhood of the centerline.
#include "core/camera/camera_registration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/camera/flat_map_checks.hpp"
#include "core/common/errors.hpp"

namespace colonflat {
namespace {
using Eigen::Vector3d;

// The matching's table holds bands × candidate samples; beyond this many cells the candidates
// are thinned (only pathological band heights or spacings get there).
constexpr size_t kMaxMatchCells = size_t(1) << 23;

struct BandCentroid {
  Vector3d sum = Vector3d::Zero();
  double area = 0;
};

void validate(const FlatMap& map, const Centerline& centerline,
              const CameraRegistrationOptions& options) {
  camera_detail::validate_flat_map(map, "camera registration");
  if (centerline.size() == 0) throw InvalidInputError("camera registration: empty centerline");
  if (!(std::isfinite(options.band_height_mm) && options.band_height_mm > 0))
    throw InvalidInputError("camera registration: band height must be a positive number of mm");
}

int band_count(const Centerline& centerline, double band_height_mm) {
  const double n = std::round(centerline.length_mm() / band_height_mm);
  return int(std::clamp(n, 1.0, double(centerline.size())));
}

int band_of(double v, double height, int bands) {
  return int(std::clamp(std::floor(v / height * bands), 0.0, double(bands - 1)));
}

Vector3d point(const SurfaceMesh& mesh, SurfaceMesh::VertexHandle v) {
  const auto& p = mesh.point(v);
  return {p[0], p[1], p[2]};
}

// Area-weighted 3D centroid of the faces whose mean v falls in each band.
std::vector<BandCentroid> band_centroids(const FlatMap& map, int bands) {
  std::vector<BandCentroid> out(static_cast<size_t>(bands));
  const SurfaceMesh& mesh = map.mesh;
  for (const auto f : mesh.faces()) {
    const auto h = mesh.halfedge_handle(f);
    const SurfaceMesh::VertexHandle c[3] = {mesh.from_vertex_handle(h), mesh.to_vertex_handle(h),
                                            mesh.opposite_vh(h)};
    const Vector3d p0 = point(mesh, c[0]), p1 = point(mesh, c[1]), p2 = point(mesh, c[2]);
    const double v = (map.uv[size_t(c[0].idx())].y() + map.uv[size_t(c[1].idx())].y() +
                      map.uv[size_t(c[2].idx())].y()) /
                     3;
    const double area = 0.5 * (p1 - p0).cross(p2 - p0).norm();
    BandCentroid& band = out[size_t(band_of(v, map.height, bands))];
    band.sum += area * (p0 + p1 + p2) / 3;
    band.area += area;
  }
  return out;
}

// The nondecreasing sample per band minimising the sum of squared distances to the band
// centroids: D_b(j) = cost_b(j) + min_{j' ≤ j} D_{b−1}(j'), kept with the argmin for the way
// back. Bands without faces cost nothing anywhere and so take whatever their neighbours allow.
std::vector<size_t> match_bands(const std::vector<BandCentroid>& bands,
                                const std::vector<Vector3d>& samples) {
  const size_t n = bands.size();
  const size_t stride =
      std::max<size_t>(1, (n * samples.size() + kMaxMatchCells - 1) / kMaxMatchCells);
  const size_t m = (samples.size() + stride - 1) / stride;
  std::vector<double> best(m, 0.0), prefix(m);
  std::vector<unsigned> from(n * m);  // from[b·m + j]: the argmin over j' ≤ j of D_{b−1}
  for (size_t b = 0; b < n; ++b) {
    if (b > 0) {
      unsigned arg = 0;
      for (size_t j = 0; j < m; ++j) {
        if (best[j] < best[arg]) arg = unsigned(j);
        prefix[j] = best[arg];
        from[b * m + j] = arg;
      }
    }
    const Vector3d centroid =
        bands[b].area > 0 ? Vector3d(bands[b].sum / bands[b].area) : Vector3d::Zero();
    for (size_t j = 0; j < m; ++j) {
      const double cost = bands[b].area > 0 ? (samples[j * stride] - centroid).squaredNorm() : 0.0;
      best[j] = cost + (b > 0 ? prefix[j] : 0.0);
    }
  }
  std::vector<size_t> matched(n);
  size_t j = size_t(std::min_element(best.begin(), best.end()) - best.begin());
  for (size_t b = n; b-- > 0;) {
    matched[b] = j * stride;
    if (b > 0) j = from[b * m + j];
  }
  return matched;
}

// Per band, the samples [first, last] that its vertices search: from half-way between the
// matches of bands b − 2 and b − 1 to half-way between those of b + 1 and b + 2 (the stretches
// of b − 1, b and b + 1), the centerline's ends at the first and last bands.
struct SearchRange {
  size_t first = 0, last = 0;
};

std::vector<SearchRange> search_ranges(const std::vector<size_t>& matched, size_t samples) {
  const size_t n = matched.size();
  std::vector<SearchRange> ranges(n);
  for (size_t b = 0; b < n; ++b) {
    ranges[b].first = b >= 2 ? (matched[b - 2] + matched[b - 1]) / 2 : 0;
    ranges[b].last = b + 2 < n ? (matched[b + 1] + matched[b + 2] + 1) / 2 : samples - 1;
  }
  return ranges;
}

float nearest_arclength(const Vector3d& p, const Centerline& centerline, SearchRange range) {
  const std::vector<Vector3d>& samples = centerline.points();
  size_t best = range.first;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (size_t j = range.first; j <= range.last; ++j)
    if (const double d2 = (samples[j] - p).squaredNorm(); d2 < best_d2) best_d2 = d2, best = j;
  return float(centerline.arclengths()[best]);
}

}  // namespace

CameraRegistration register_cameras(const FlatMap& map, const Centerline& centerline,
                                    const CameraRegistrationOptions& options) {
  validate(map, centerline, options);
  const int bands = band_count(centerline, options.band_height_mm);
  const std::vector<size_t> matched = match_bands(band_centroids(map, bands), centerline.points());
  const std::vector<SearchRange> ranges = search_ranges(matched, centerline.size());

  CameraRegistration out;
  out.band_arclength_mm.reserve(matched.size());
  for (const size_t j : matched) out.band_arclength_mm.push_back(centerline.arclengths()[j]);
  out.arclength_mm.resize(map.mesh.n_vertices());
  for (const auto v : map.mesh.vertices()) {
    const size_t i = size_t(v.idx());
    const int band = band_of(map.uv[i].y(), map.height, bands);
    out.arclength_mm[i] = nearest_arclength(point(map.mesh, v), centerline, ranges[size_t(band)]);
  }
  return out;
}

}  // namespace colonflat
