#pragma once
// The CT volume: int16 Hounsfield units on a regular grid placed in DICOM
// patient coordinates (LPS, mm), the one world frame of the whole product.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace colonflat {

/// Where the grid sits in the patient. Voxel (i, j, k) has its centre at
/// origin + direction * diag(spacing) * (i, j, k)ᵀ, in LPS millimetres.
/// i runs along an image row (DICOM column index), j down the rows, k across slices.
struct VolumeGeometry {
  std::array<int64_t, 3> dims{0, 0, 0};                     ///< voxels along i, j, k
  Eigen::Vector3d spacing{1.0, 1.0, 1.0};                   ///< mm between voxel centres
  Eigen::Vector3d origin{0.0, 0.0, 0.0};                    ///< LPS mm of voxel (0,0,0)
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();  ///< columns: unit LPS axes of i, j, k

  [[nodiscard]] uint64_t voxel_count() const;
  /// 4×4 homogeneous matrix mapping (i, j, k, 1) to (x, y, z, 1) in LPS mm.
  [[nodiscard]] Eigen::Matrix4d index_to_lps_matrix() const;
  [[nodiscard]] Eigen::Vector3d index_to_lps(const Eigen::Vector3d& ijk) const;
  [[nodiscard]] Eigen::Vector3d lps_to_index(const Eigen::Vector3d& lps) const;
  /// True if the two geometries agree to `tolerance_mm` at every corner of the grid.
  [[nodiscard]] bool approx_equal(const VolumeGeometry& other, double tolerance_mm = 1e-3) const;
};

/// Guards applied before any voxel buffer is allocated.
struct VolumeLimits {
  int64_t max_dim = 4096;            ///< per axis
  uint64_t max_voxels = 1ull << 31;  ///< 2^31 voxels = 4 GiB of int16
  double min_spacing_mm = 1e-3;
  double max_spacing_mm = 100.0;
  /// Only structural checks (positive sizes, finite values); size limits are the readers' job.
  static VolumeLimits unbounded() {
    return {std::numeric_limits<int64_t>::max(), std::numeric_limits<uint64_t>::max(),
            std::numeric_limits<double>::min(), std::numeric_limits<double>::max()};
  }
};

/// Throws InvalidInputError naming `where` if the dims or spacing are zero, negative,
/// non-finite or exceed `limits`, or if `direction` is not orthonormal.
void validate_geometry(const VolumeGeometry& geometry, const std::string& where,
                       const VolumeLimits& limits = {});

/// Study identity carried along for PACS linkage. Never logged.
struct StudyMetadata {
  std::string patient_id;
  std::string patient_name;
  std::string study_instance_uid;
  std::string series_instance_uid;
  std::string frame_of_reference_uid;
  std::string modality = "CT";
  std::string study_description;
  std::string series_description;
  /// DICOM Patient Position (0018,5100): "HFS", "HFP", "FFS", "FFP", "HFDL", "HFDR", … ("" if
  /// unknown): which scan of an exam this is.
  std::string patient_position;
};

/// A CT volume in Hounsfield units. Voxels are stored i fastest, then j, then k.
class Volume {
 public:
  Volume() = default;
  /// Allocates a volume filled with `fill`. Throws InvalidInputError on bad geometry.
  explicit Volume(VolumeGeometry geometry, int16_t fill = -1024, StudyMetadata metadata = {});
  /// Takes `voxels` (size must equal geometry.voxel_count()).
  Volume(VolumeGeometry geometry, std::vector<int16_t> voxels, StudyMetadata metadata = {});

  [[nodiscard]] const VolumeGeometry& geometry() const { return geometry_; }
  [[nodiscard]] const StudyMetadata& metadata() const { return metadata_; }
  StudyMetadata& metadata() { return metadata_; }
  [[nodiscard]] const std::array<int64_t, 3>& dims() const { return geometry_.dims; }

  [[nodiscard]] std::span<const int16_t> voxels() const { return voxels_; }
  std::span<int16_t> voxels() { return voxels_; }

  [[nodiscard]] size_t linear_index(int64_t i, int64_t j, int64_t k) const {
    return static_cast<size_t>((k * geometry_.dims[1] + j) * geometry_.dims[0] + i);
  }
  [[nodiscard]] int16_t at(int64_t i, int64_t j, int64_t k) const {
    return voxels_[linear_index(i, j, k)];
  }
  int16_t& at(int64_t i, int64_t j, int64_t k) { return voxels_[linear_index(i, j, k)]; }
  [[nodiscard]] bool contains(int64_t i, int64_t j, int64_t k) const;

  /// Trilinear HU at a continuous voxel index; outside the grid returns `outside`.
  [[nodiscard]] double sample_index(const Eigen::Vector3d& ijk, double outside = -1024.0) const;
  /// Trilinear HU at an LPS point (mm).
  [[nodiscard]] double sample_lps(const Eigen::Vector3d& lps, double outside = -1024.0) const;

  /// Warnings collected while reading (e.g. "3 series found, chose ..."); free of patient data.
  std::vector<std::string> warnings;

 private:
  VolumeGeometry geometry_;
  std::vector<int16_t> voxels_;
  StudyMetadata metadata_;
};

/// Converts a real HU value (after rescale) to int16: rounded, clamped to [-32768, 32767].
int16_t clamp_to_int16(double hu);

}  // namespace colonflat
