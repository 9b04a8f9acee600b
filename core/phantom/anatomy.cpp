#include "core/phantom/anatomy.hpp"

#include <cmath>

namespace colonflat::phantom {
namespace {

// Body cross-section: an ellipse, constant along z.
constexpr double kBodyA = 166.0, kBodyB = 124.0, kBodyCy = 6.0;
constexpr double kSubcutaneous = 16.0, kMuscleWall = 11.0;

double ellipse_level(double x, double y, double a, double b, double cy) {
  return (x * x) / (a * a) + ((y - cy) * (y - cy)) / (b * b);
}

bool in_ellipsoid(const Eigen::Vector3d& p, const Eigen::Vector3d& c, const Eigen::Vector3d& semi) {
  return ((p - c).cwiseQuotient(semi)).squaredNorm() < 1.0;
}

}  // namespace

const char* label_name(Label label) {
  static const char* names[kLabelCount] = {"outside_air",
                                           "subcutaneous_fat",
                                           "muscle",
                                           "visceral_fat",
                                           "cortical_bone",
                                           "cancellous_bone",
                                           "cerebrospinal_fluid",
                                           "intervertebral_disc",
                                           "liver",
                                           "spleen",
                                           "kidney",
                                           "lung",
                                           "stomach_content",
                                           "stomach_gas",
                                           "small_bowel_wall",
                                           "small_bowel_gas",
                                           "bladder",
                                           "colon_wall",
                                           "colon_air",
                                           "tagged_fluid",
                                           "polyp",
                                           "strand"};
  return label < kLabelCount ? names[label] : "unknown";
}

double tissue_hu(Label label) {
  static const double hu[kLabelCount] = {-1000, -105, 52,    -92,  950, 260,   12, 88,
                                         62,    48,   36,    -855, 28,  -1000, 42, -1000,
                                         8,     42,   -1000, 700,  46,  40};
  return label < kLabelCount ? hu[label] : 0.0;
}

bool is_body_wall(Label label) {
  return label == kOutsideAir || label == kSubcutaneousFat || label == kMuscle ||
         label == kCorticalBone || label == kCancellousBone || label == kCerebrospinalFluid ||
         label == kIntervertebralDisc;
}

Anatomy::Anatomy(double height_mm) : height_(height_mm) {}

double Anatomy::diaphragm_z(double x, double y) const {
  // Two domes, highest under the centre of each hemithorax, lowest in the lateral recesses.
  const double dome =
      std::exp(-((std::abs(x) - 78) * (std::abs(x) - 78) / 2500.0 + (y - 10) * (y - 10) / 3600.0));
  return height_ - 62.0 + 36.0 * dome;
}

bool Anatomy::in_abdominal_cavity(const Eigen::Vector3d& p) const {
  const double inner_a = kBodyA - kSubcutaneous - kMuscleWall,
               inner_b = kBodyB - kSubcutaneous - kMuscleWall;
  return ellipse_level(p.x(), p.y(), inner_a, inner_b, kBodyCy) < 1.0 &&
         p.z() < diaphragm_z(p.x(), p.y());
}

Label Anatomy::spine_label(const Eigen::Vector3d& p) const {
  // The lumbar spine is straight; below it the sacrum curves posteriorly behind the rectum.
  const double spine_y = 84.0 + std::max(0.0, 160.0 - p.z()) * 0.22;
  const double dx = p.x(), dy = p.y() - spine_y;
  const double body_r = std::hypot(dx / 1.15, dy);
  if (body_r < 21.0) {
    // Vertebrae 30 mm tall separated by 7 mm discs.
    const double phase = std::fmod(p.z() + 1000.0, 37.0);
    if (phase < 7.0) return kIntervertebralDisc;
    return body_r > 18.5 ? kCorticalBone : kCancellousBone;
  }
  const double canal = std::hypot(dx, p.y() - spine_y - 30.0);
  if (canal < 8.0) return kCerebrospinalFluid;
  if (canal < 13.0 && p.y() > spine_y + 20.0) return kCorticalBone;  // posterior arch
  if (std::abs(dx) < 4.0 && p.y() > spine_y + 40.0 && p.y() < spine_y + 56.0)
    return kCorticalBone;  // spinous process
  return kOutsideAir;      // not spine
}

Label Anatomy::organ_label(const Eigen::Vector3d& p) const {
  const double top = height_;
  if (in_ellipsoid(p, {-74, 2, top - 78}, {78, 88, 62})) return kLiver;
  if (in_ellipsoid(p, {92, 58, top - 100}, {32, 28, 48})) return kSpleen;
  for (double side : {-1.0, 1.0})
    if (in_ellipsoid(p, {side * 72, 66, top - 170}, {26, 22, 52})) return kKidney;
  for (double side : {-1.0, 1.0})
    if (in_ellipsoid(p, {side * 44, 72, 150}, {20, 18, 150})) return kMuscle;  // psoas
  const Eigen::Vector3d stomach_c(22, -22, top - 80), stomach_semi(42, 32, 34);
  if (in_ellipsoid(p, stomach_c, stomach_semi)) {
    const bool wall = !in_ellipsoid(p, stomach_c, stomach_semi - Eigen::Vector3d::Constant(3.0));
    if (wall) return kStomachContent;
    return p.y() < stomach_c.y() - 8.0 ? kStomachGas : kStomachContent;  // gas rises anteriorly
  }
  if (in_ellipsoid(p, {0, -38, 26}, {44, 32, 30})) return kBladder;
  for (const Sphere& g : bowel_gas_) {
    const double d = (p - g.center).norm();
    if (d < g.radius) return kSmallBowelGas;
    if (d < g.radius + 2.5) return kSmallBowelWall;
  }
  return kVisceralFat;
}

Label Anatomy::label_at(const Eigen::Vector3d& p) const {
  const double outer = ellipse_level(p.x(), p.y(), kBodyA, kBodyB, kBodyCy);
  if (outer >= 1.0) return kOutsideAir;
  if (ellipse_level(p.x(), p.y(), kBodyA - kSubcutaneous, kBodyB - kSubcutaneous, kBodyCy) >= 1.0)
    return kSubcutaneousFat;
  if (Label s = spine_label(p); s != kOutsideAir) return s;
  for (double side : {-1.0, 1.0})  // paraspinal muscles
    if (ellipse_level(p.x() - side * 44, p.y() - 118, 26, 20, 0) < 1.0) return kMuscle;
  const double inner_a = kBodyA - kSubcutaneous - kMuscleWall,
               inner_b = kBodyB - kSubcutaneous - kMuscleWall;
  if (ellipse_level(p.x(), p.y(), inner_a, inner_b, kBodyCy) >= 1.0) return kMuscle;
  const double dz = p.z() - diaphragm_z(p.x(), p.y());
  if (dz > 6.0) return std::abs(p.x()) > 16.0 ? kLung : kMuscle;  // mediastinum between the lungs
  if (dz > 0.0) return kMuscle;                                   // diaphragm
  return organ_label(p);
}

void Anatomy::place_small_bowel_gas(std::mt19937& rng, int count,
                                    const std::function<bool(const Sphere&)>& is_free) {
  std::uniform_real_distribution<double> ux(-50, 50), uy(-50, 20), uz(80, 250), ur(5, 10);
  for (int attempt = 0; attempt < 4000 && static_cast<int>(bowel_gas_.size()) < count; ++attempt) {
    const Sphere s{{ux(rng), uy(rng), uz(rng)}, ur(rng)};
    bool clear = is_free(s) && in_abdominal_cavity(s.center);
    for (const Sphere& o : bowel_gas_)
      clear = clear && (o.center - s.center).norm() > o.radius + s.radius + 8;
    if (clear) bowel_gas_.push_back(s);
  }
}

Sphere Anatomy::stomach_gas() const {
  // The part of the stomach anterior to its gas level, approximated for the truth file.
  return {{22, -40, height_ - 80}, 14};
}

}  // namespace colonflat::phantom
