#pragma once
// The same patient scanned prone after supine: how the colon moves between the two scans of one
// CT colonography exam. The mobile parts on their mesenteries — the sigmoid and the transverse
// colon — move by centimetres, stretch or shorten along their length and roll about their axis;
// the retroperitoneal parts (rectum, descending, ascending colon) stay. The wall is the same
// wall: every fold and polyp keeps its place on it. That place is the wall's *material*
// coordinate — the supine arclength σ and the angle around the supine path's frame — and
// WallCorrespondence carries it to the prone path, which gives a registration exact truth.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/phantom/colon_path.hpp"

namespace colonflat::phantom {

enum class PatientPosition { kSupine, kProne };

/// "supine" or "prone"; InvalidInputError naming both otherwise.
PatientPosition parse_patient_position(const std::string& name);
std::string to_string(PatientPosition position);
/// DICOM Patient Position (0018,5100) of the phantom's scan: "HFS" or "HFP" (head first).
std::string dicom_patient_position(PatientPosition position);

/// How the colon moves from supine to prone (phantom-local mm and radians).
struct PositionChange {
  Eigen::Vector3d transverse_shift_mm = Eigen::Vector3d::Zero();  ///< at the transverse's middle
  Eigen::Vector3d sigmoid_shift_mm = Eigen::Vector3d::Zero();     ///< at the sigmoid's middle
  double transverse_roll_rad = 0;  ///< the wall's roll about the path at the transverse's middle
  double sigmoid_roll_rad = 0;     ///< and at the sigmoid's
  /// How far the sigmoid loop's middle draws towards the chord between its ends (0: not, 1: onto
  /// it)
  double sigmoid_contraction = 0;
};

/// The change for a seed: the transverse colon sags anteriorly and caudally (≈ 4 cm) and
/// lengthens by 14–19 %, the sigmoid loop falls back, draws together and shortens by 15–18 %,
/// both roll by 20–40° (signs and amplitudes drawn from the seed, ±20 %; the lengths as measured
/// for seeds 1–3 in tests/core/phantom/test_phantom_position.cpp).
PositionChange prone_position_change(uint32_t seed);

/// `supine` with the mobile parts moved: each control strictly between the flexures by the
/// transverse shift, and strictly between the rectosigmoid and sigmoid_descending landmarks by
/// the sigmoid shift, each times sin²(π t) (t: the control's place between the two landmarks),
/// so the fixed parts and the landmarks at the ends do not move; the sigmoid's controls then draw
/// towards the chord between its end landmarks by sigmoid_contraction times the same bump.
/// Radii and names are kept.
/// Throws InvalidInputError if a landmark is missing.
std::vector<PathControlPoint> moved_controls(const std::vector<PathControlPoint>& supine,
                                             const PositionChange& change);

/// Where each piece of the supine wall lies on the moved path: along it, piecewise linear in
/// arclength between the control points (the wall between two controls stretches evenly);
/// around it, the supine frame carried to the moved tangent by the smallest rotation, then
/// rolled by a sin² bump over each mobile part.
class WallCorrespondence {
 public:
  /// `supine` and `moved` are built from controls and moved_controls(controls, change) (the
  /// same count); InvalidInputError if their control arclengths are not increasing.
  WallCorrespondence(const ColonPath& supine, const ColonPath& moved, const PositionChange& change);

  /// The moved path's arclength of the wall at supine arclength `supine_s` (monotone).
  [[nodiscard]] double moved_arclength(double supine_s) const;
  /// Its inverse.
  [[nodiscard]] double supine_arclength(double moved_s) const;
  /// The wall's roll about the path at supine arclength `supine_s` (radians).
  [[nodiscard]] double roll_rad(double supine_s) const;
  /// Replaces `moved`'s frame so that an angle around it names the same wall as on `supine`.
  void reframe(ColonPath& moved) const;

 private:
  const ColonPath& supine_;
  std::vector<double> supine_s_, moved_s_;  // the controls' arclengths, increasing
  double sigmoid_[2], transverse_[2];       // the mobile parts, supine arclength
  PositionChange change_;
};

}  // namespace colonflat::phantom
