#include "core/io/volume.hpp"

#include <cmath>
#include <limits>

#include "core/common/errors.hpp"

namespace colonflat {

uint64_t VolumeGeometry::voxel_count() const {
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0) return 0;
  return static_cast<uint64_t>(dims[0]) * static_cast<uint64_t>(dims[1]) *
         static_cast<uint64_t>(dims[2]);
}

Eigen::Matrix4d VolumeGeometry::index_to_lps_matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = direction * spacing.asDiagonal();
  m.topRightCorner<3, 1>() = origin;
  return m;
}

Eigen::Vector3d VolumeGeometry::index_to_lps(const Eigen::Vector3d& ijk) const {
  return origin + direction * spacing.cwiseProduct(ijk);
}

Eigen::Vector3d VolumeGeometry::lps_to_index(const Eigen::Vector3d& lps) const {
  // direction is orthonormal (validated), so its inverse is its transpose.
  return (direction.transpose() * (lps - origin)).cwiseQuotient(spacing);
}

bool VolumeGeometry::approx_equal(const VolumeGeometry& other, double tolerance_mm) const {
  if (dims != other.dims) return false;
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector3d ijk;
    for (int a = 0; a < 3; ++a) ijk[a] = (corner >> a & 1) ? static_cast<double>(dims[a] - 1) : 0.0;
    if ((index_to_lps(ijk) - other.index_to_lps(ijk)).norm() > tolerance_mm) return false;
  }
  return (spacing - other.spacing).cwiseAbs().maxCoeff() <= tolerance_mm;
}

void validate_geometry(const VolumeGeometry& g, const std::string& where,
                       const VolumeLimits& limits) {
  static const char* axis[] = {"i", "j", "k"};
  for (int a = 0; a < 3; ++a) {
    if (g.dims[a] <= 0)
      throw InvalidInputError(where + ": dimension " + axis[a] + " is " +
                              std::to_string(g.dims[a]) + " (must be at least 1)");
    if (g.dims[a] > limits.max_dim)
      throw InvalidInputError(where + ": dimension " + axis[a] + " is " +
                              std::to_string(g.dims[a]) + ", above the limit of " +
                              std::to_string(limits.max_dim));
    const double s = g.spacing[a];
    if (!std::isfinite(s) || s < limits.min_spacing_mm || s > limits.max_spacing_mm)
      throw InvalidInputError(where + ": voxel spacing along " + axis[a] + " is " +
                              std::to_string(s) + " mm (must be between " +
                              std::to_string(limits.min_spacing_mm) + " and " +
                              std::to_string(limits.max_spacing_mm) + " mm)");
  }
  if (g.voxel_count() > limits.max_voxels)
    throw InvalidInputError(where + ": " + std::to_string(g.voxel_count()) +
                            " voxels exceed the limit of " + std::to_string(limits.max_voxels));
  if (!g.origin.allFinite()) throw InvalidInputError(where + ": origin is not finite");
  const Eigen::Matrix3d gram = g.direction.transpose() * g.direction;
  if (!g.direction.allFinite() || !gram.isApprox(Eigen::Matrix3d::Identity(), 1e-3))
    throw InvalidInputError(where + ": direction cosines are not orthonormal");
}

Volume::Volume(VolumeGeometry geometry, int16_t fill, StudyMetadata metadata)
    : geometry_(std::move(geometry)), metadata_(std::move(metadata)) {
  validate_geometry(geometry_, "volume", VolumeLimits::unbounded());
  voxels_.assign(geometry_.voxel_count(), fill);
}

Volume::Volume(VolumeGeometry geometry, std::vector<int16_t> voxels, StudyMetadata metadata)
    : geometry_(std::move(geometry)), voxels_(std::move(voxels)), metadata_(std::move(metadata)) {
  validate_geometry(geometry_, "volume", VolumeLimits::unbounded());
  if (voxels_.size() != geometry_.voxel_count())
    throw InvalidInputError("volume: " + std::to_string(voxels_.size()) + " voxels given for a " +
                            std::to_string(geometry_.dims[0]) + "x" +
                            std::to_string(geometry_.dims[1]) + "x" +
                            std::to_string(geometry_.dims[2]) + " grid");
}

bool Volume::contains(int64_t i, int64_t j, int64_t k) const {
  const auto& d = geometry_.dims;
  return i >= 0 && j >= 0 && k >= 0 && i < d[0] && j < d[1] && k < d[2];
}

double Volume::sample_index(const Eigen::Vector3d& ijk, double outside) const {
  const auto& d = geometry_.dims;
  if (!(ijk.array() >= 0.0).all() || ijk[0] > d[0] - 1 || ijk[1] > d[1] - 1 || ijk[2] > d[2] - 1)
    return outside;
  int64_t base[3];
  double frac[3];
  for (int a = 0; a < 3; ++a) {
    base[a] = std::min<int64_t>(static_cast<int64_t>(ijk[a]), std::max<int64_t>(d[a] - 2, 0));
    frac[a] = d[a] > 1 ? ijk[a] - static_cast<double>(base[a]) : 0.0;
  }
  double value = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    double w = 1.0;
    int64_t idx[3];
    for (int a = 0; a < 3; ++a) {
      const bool hi = corner >> a & 1;
      w *= hi ? frac[a] : 1.0 - frac[a];
      idx[a] = std::min(base[a] + (hi ? 1 : 0), d[a] - 1);
    }
    if (w != 0.0) value += w * at(idx[0], idx[1], idx[2]);
  }
  return value;
}

double Volume::sample_lps(const Eigen::Vector3d& lps, double outside) const {
  return sample_index(geometry_.lps_to_index(lps), outside);
}

int16_t clamp_to_int16(double hu) {
  if (std::isnan(hu)) return 0;
  const double r = std::round(hu);
  if (r <= std::numeric_limits<int16_t>::min()) return std::numeric_limits<int16_t>::min();
  if (r >= std::numeric_limits<int16_t>::max()) return std::numeric_limits<int16_t>::max();
  return static_cast<int16_t>(r);
}

}  // namespace colonflat
