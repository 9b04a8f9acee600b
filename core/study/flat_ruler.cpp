#include "core/study/flat_ruler.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/common/errors.hpp"

namespace colonflat {
namespace {

struct BandSums {
  double area3d = 0, area2d = 0, s_weighted = 0;
};

void check_mesh(const render::FlatMesh& mesh, int bands) {
  if (bands < 1 || bands > 100000)
    throw InvalidInputError("ruler bands must be in [1, 100000], not " + std::to_string(bands));
  const auto n = mesh.positions.rows();
  if (mesh.uv.rows() != n || mesh.camera_s.size() != n)
    throw InvalidInputError("flat mesh arrays disagree: " + std::to_string(n) + " positions, " +
                            std::to_string(mesh.uv.rows()) + " uv, " +
                            std::to_string(mesh.camera_s.size()) + " camera_s");
  if (!(mesh.height_mm > 0)) throw InvalidInputError("flat mesh rectangle height is not positive");
  if (mesh.faces.size() > 0 && (mesh.faces.minCoeff() < 0 || mesh.faces.maxCoeff() >= n))
    throw InvalidInputError("flat mesh face index out of range");
}

std::vector<BandSums> band_sums(const render::FlatMesh& mesh, int bands) {
  auto sums = std::vector<BandSums>(size_t(bands));
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const int a = mesh.faces(f, 0), b = mesh.faces(f, 1), c = mesh.faces(f, 2);
    const Eigen::Vector3d pa = mesh.positions.row(a).cast<double>().transpose(),
                          pb = mesh.positions.row(b).cast<double>().transpose(),
                          pc = mesh.positions.row(c).cast<double>().transpose();
    const Eigen::Vector2d ua = mesh.uv.row(a).cast<double>().transpose(),
                          ub = mesh.uv.row(b).cast<double>().transpose(),
                          uc = mesh.uv.row(c).cast<double>().transpose();
    const double area3d = 0.5 * (pb - pa).cross(pc - pa).norm();
    const Eigen::Vector2d e1 = ub - ua, e2 = uc - ua;
    const double area2d = 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
    const double v = (ua.y() + ub.y() + uc.y()) / 3;
    const int band = std::clamp(int(std::floor(v / mesh.height_mm * bands)), 0, bands - 1);
    const double s = (mesh.camera_s[a] + mesh.camera_s[b] + mesh.camera_s[c]) / 3.0;
    sums[size_t(band)].area3d += area3d;
    sums[size_t(band)].area2d += area2d;
    sums[size_t(band)].s_weighted += s * area2d;
  }
  return sums;
}

// Bands without faces: linear between the nearest filled bands (constant past the ends).
void fill_gaps(std::vector<RulerBand>& out, const std::vector<bool>& filled) {
  const int n = int(out.size());
  int previous = -1;
  for (int i = 0; i <= n; ++i) {
    if (i < n && !filled[size_t(i)]) continue;
    for (int j = previous + 1; j < i; ++j) {
      const RulerBand& lo = out[size_t(previous < 0 ? i : previous)];
      const RulerBand& hi = out[size_t(i == n ? previous : i)];
      const double t = (previous < 0 || i == n) ? 0 : double(j - previous) / double(i - previous);
      out[size_t(j)].arclength_mm = lo.arclength_mm + t * (hi.arclength_mm - lo.arclength_mm);
      out[size_t(j)].wall_mm_per_flat_mm =
          lo.wall_mm_per_flat_mm + t * (hi.wall_mm_per_flat_mm - lo.wall_mm_per_flat_mm);
    }
    previous = i;
  }
}

}  // namespace

std::vector<RulerBand> flat_ruler(const render::FlatMesh& mesh, int bands) {
  check_mesh(mesh, bands);
  const std::vector<BandSums> sums = band_sums(mesh, bands);
  auto out = std::vector<RulerBand>(size_t(bands));
  std::vector<bool> filled(size_t(bands), false);
  bool any = false;
  for (int i = 0; i < bands; ++i) {
    RulerBand& r = out[size_t(i)];
    r.v0_mm = mesh.height_mm * i / bands;
    r.v1_mm = mesh.height_mm * (i + 1) / bands;
    const BandSums& s = sums[size_t(i)];
    if (s.area2d > 0 && s.area3d > 0) {
      r.arclength_mm = s.s_weighted / s.area2d;
      r.wall_mm_per_flat_mm = std::sqrt(s.area3d / s.area2d);
      filled[size_t(i)] = any = true;
    }
  }
  if (!any)
    throw InvalidInputError("flat mesh has no face with an area in 3D and in the rectangle");
  fill_gaps(out, filled);
  for (int i = 1; i < bands; ++i)
    out[size_t(i)].arclength_mm =
        std::max(out[size_t(i)].arclength_mm, out[size_t(i - 1)].arclength_mm);
  return out;
}

}  // namespace colonflat
