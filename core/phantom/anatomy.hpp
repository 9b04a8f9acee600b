#pragma once
// The phantom's abdomen around the colon: body outline, fat, muscle, spine, organs, lung
// bases, stomach gas and small-bowel gas pockets. Closed-form shapes in phantom-local mm
// (x towards the patient's left, y posterior, z superior; z = 0 at the bottom of the scan).
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

namespace colonflat::phantom {

/// Tissue classes of the phantom; their HU are in tissue_hu().
enum Label : uint8_t {
  kOutsideAir = 0,
  kSubcutaneousFat,
  kMuscle,
  kVisceralFat,
  kCorticalBone,
  kCancellousBone,
  kCerebrospinalFluid,
  kIntervertebralDisc,
  kLiver,
  kSpleen,
  kKidney,
  kLung,
  kStomachContent,
  kStomachGas,
  kSmallBowelWall,
  kSmallBowelGas,
  kBladder,
  kColonWall,
  kColonAir,
  kTaggedFluid,
  kPolyp,
  kStrand,
  kLabelCount
};

const char* label_name(Label label);
/// Mean HU of a tissue class (tagged fluid varies per pool and is set separately).
double tissue_hu(Label label);
/// True for classes that belong to the body wall or skeleton, which the colon never displaces.
bool is_body_wall(Label label);

struct Sphere {
  Eigen::Vector3d center;
  double radius;
};

/// The abdomen. `height_mm` is the scanned length; the lung bases sit at its top.
class Anatomy {
 public:
  explicit Anatomy(double height_mm);
  /// Label of a point outside the colon.
  [[nodiscard]] Label label_at(const Eigen::Vector3d& p) const;
  /// Adds small-bowel gas pockets (spheres) that `is_free` accepts; deterministic in `rng`.
  void place_small_bowel_gas(std::mt19937& rng, int count,
                             const std::function<bool(const Sphere&)>& is_free);
  [[nodiscard]] const std::vector<Sphere>& small_bowel_gas() const { return bowel_gas_; }
  /// The gas cap of the stomach (non-dependent, anterior part): centre and radius of its sphere.
  [[nodiscard]] Sphere stomach_gas() const;
  /// Whether `p` lies inside the abdominal cavity (inside the muscle wall, below the diaphragm).
  [[nodiscard]] bool in_abdominal_cavity(const Eigen::Vector3d& p) const;

 private:
  [[nodiscard]] double diaphragm_z(double x, double y) const;
  [[nodiscard]] Label spine_label(const Eigen::Vector3d& p) const;
  [[nodiscard]] Label organ_label(const Eigen::Vector3d& p) const;
  double height_;
  std::vector<Sphere> bowel_gas_;
};

}  // namespace colonflat::phantom
