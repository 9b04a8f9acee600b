#include "core/phantom/position_change.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "core/common/errors.hpp"

namespace colonflat::phantom {
namespace {

constexpr double kPi = std::numbers::pi;

// sin²(π t) on [0, 1], 0 outside: a bump that leaves the ends and everything beyond still.
double bump(double t) {
  if (t <= 0 || t >= 1) return 0;
  const double s = std::sin(kPi * t);
  return s * s;
}

size_t landmark_index(const std::vector<PathControlPoint>& controls, const std::string& name) {
  for (size_t i = 0; i < controls.size(); ++i)
    if (controls[i].landmark == name) return i;
  throw InvalidInputError("moved_controls: no control marks the landmark '" + name + "'");
}

// Piecewise-linear y(x) through increasing xs, extended linearly beyond the ends.
double piecewise(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  const size_t hi = std::clamp<size_t>(
      size_t(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin()), 1, xs.size() - 1);
  const size_t lo = hi - 1;
  return ys[lo] + (x - xs[lo]) * (ys[hi] - ys[lo]) / (xs[hi] - xs[lo]);
}

// The control arclengths with the path's ends added, checked increasing.
std::vector<double> knots(const ColonPath& path, const char* which) {
  std::vector<double> s = path.control_arclengths();
  s.front() = 0;
  s.back() = path.length();
  for (size_t i = 1; i < s.size(); ++i)
    if (!(s[i] > s[i - 1]))
      throw InvalidInputError(std::string("WallCorrespondence: the ") + which +
                              " path's control points are not in order along it (control " +
                              std::to_string(i) + ")");
  return s;
}

}  // namespace

PatientPosition parse_patient_position(const std::string& name) {
  if (name == "supine") return PatientPosition::kSupine;
  if (name == "prone") return PatientPosition::kProne;
  throw InvalidInputError("patient position must be 'supine' or 'prone', got '" + name + "'");
}

std::string to_string(PatientPosition position) {
  return position == PatientPosition::kSupine ? "supine" : "prone";
}

std::string dicom_patient_position(PatientPosition position) {
  return position == PatientPosition::kSupine ? "HFS" : "HFP";
}

PositionChange prone_position_change(uint32_t seed) {
  std::seed_seq seq{seed, 0x70726f6eu};  // "pron": a stream of its own
  std::mt19937 rng(seq);
  std::uniform_real_distribution<double> amplitude(0.8, 1.2), roll(20.0, 40.0), sign(-1.0, 1.0);
  const auto signed_roll = [&] { return (sign(rng) < 0 ? -1 : 1) * roll(rng) * kPi / 180; };
  PositionChange c;
  // Local mm: x left, y posterior, z superior. Prone, the transverse colon falls towards the
  // table (anterior, −y) and caudally; the sigmoid loop folds back on itself.
  c.transverse_shift_mm = amplitude(rng) * Eigen::Vector3d(0, -14, -36);
  c.sigmoid_shift_mm = amplitude(rng) * Eigen::Vector3d(0, 10, -16);
  c.sigmoid_contraction = 0.3 * amplitude(rng);
  c.transverse_roll_rad = signed_roll();
  c.sigmoid_roll_rad = signed_roll();
  return c;
}

std::vector<PathControlPoint> moved_controls(const std::vector<PathControlPoint>& supine,
                                             const PositionChange& change) {
  std::vector<PathControlPoint> moved = supine;
  const auto shift = [&](const char* from, const char* to, const Eigen::Vector3d& by) {
    const size_t a = landmark_index(supine, from), b = landmark_index(supine, to);
    for (size_t i = a + 1; i < b; ++i)
      moved[i].position += bump(double(i - a) / double(b - a)) * by;
  };
  shift("rectosigmoid", "sigmoid_descending", change.sigmoid_shift_mm);
  // The sigmoid loop also draws together towards the chord between its ends: it shortens.
  const size_t a = landmark_index(supine, "rectosigmoid"),
               b = landmark_index(supine, "sigmoid_descending");
  const Eigen::Vector3d from = supine[a].position, chord = supine[b].position - from;
  for (size_t i = a + 1; i < b; ++i) {
    const Eigen::Vector3d p = supine[i].position;
    const Eigen::Vector3d on_chord = from + chord * (p - from).dot(chord) / chord.squaredNorm();
    moved[i].position +=
        change.sigmoid_contraction * bump(double(i - a) / double(b - a)) * (on_chord - p);
  }
  shift("splenic_flexure", "hepatic_flexure", change.transverse_shift_mm);
  return moved;
}

WallCorrespondence::WallCorrespondence(const ColonPath& supine, const ColonPath& moved,
                                       const PositionChange& change)
    : supine_(supine),
      supine_s_(knots(supine, "supine")),
      moved_s_(knots(moved, "moved")),
      sigmoid_{supine.landmark("rectosigmoid"), supine.landmark("sigmoid_descending")},
      transverse_{supine.landmark("splenic_flexure"), supine.landmark("hepatic_flexure")},
      change_(change) {
  if (supine_s_.size() != moved_s_.size())
    throw InvalidInputError("WallCorrespondence: the paths have different control points");
}

double WallCorrespondence::moved_arclength(double supine_s) const {
  return piecewise(supine_s_, moved_s_, supine_s);
}

double WallCorrespondence::supine_arclength(double moved_s) const {
  return piecewise(moved_s_, supine_s_, moved_s);
}

double WallCorrespondence::roll_rad(double supine_s) const {
  const auto part = [&](const double(&range)[2], double amplitude) {
    return amplitude * bump((supine_s - range[0]) / (range[1] - range[0]));
  };
  return part(sigmoid_, change_.sigmoid_roll_rad) + part(transverse_, change_.transverse_roll_rad);
}

void WallCorrespondence::reframe(ColonPath& moved) const {
  moved.reframe([&](const PathSample& m) {
    const double sigma = supine_arclength(m.s);
    const PathSample f = supine_.at(sigma);
    const Eigen::Vector3d carried =
        Eigen::Quaterniond::FromTwoVectors(f.tangent, m.tangent) * f.normal;
    return Eigen::Vector3d(Eigen::AngleAxisd(roll_rad(sigma), m.tangent) * carried);
  });
}

}  // namespace colonflat::phantom
