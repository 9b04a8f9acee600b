#include "core/phantom/phantom.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"
#include "core/io/dicom.hpp"
#include "core/io/nifti.hpp"
#include "core/phantom/anatomy.hpp"
#include "core/phantom/colon_path.hpp"
#include "core/phantom/position_change.hpp"

namespace colonflat::phantom {
namespace fs = std::filesystem;
using Eigen::Vector3d;

namespace {

constexpr double kWallMm = 3.0;         // colon wall thickness
constexpr double kFatMarginMm = 4.0;    // pericolic fat that keeps other organs off the colon
constexpr double kFoldSigmaMm = 1.8;    // haustral fold half-thickness (Gaussian sigma along s)
constexpr double kStalkRadiusMm = 1.4;  // pedunculated polyp stalk
constexpr double kMinHu = -1024, kMaxHu = 3071;
// Phantom-local z = 0 is the bottom of the scan; LPS puts the scan at a typical table position.
const Vector3d kLocalToLps(0.0, 0.0, -380.0);
constexpr double kPi = std::numbers::pi;

double deg(double rad) { return rad * 180.0 / kPi; }
double wrap_angle(double a) { return std::remainder(a, 2 * kPi); }

struct Polyp {
  PolypKind kind;
  double radius;
  Vector3d center, base, normal;  // local mm
  double s, theta;
  bool behind_fold, submerged;
};

struct Strand {
  Vector3d center, direction;
  double radius, half_length, s, wall_to_wall;
  double angle, offset;  // where it crosses the lumen: direction angle, off-axis distance (mm)
};

struct Fold {
  double s, theta, depth;
};

struct Pool {
  double start, end, level_y, hu;
  double down;  // +1: fluid fills where y > level_y (supine: posterior); −1: y < level_y (prone)
  [[nodiscard]] bool under(double y) const { return down * (y - level_y) > 0; }
};

// Splits the phantom's randomness into independent streams so that changing one feature
// (say, the number of strands) does not move every other one.
std::mt19937 stream(uint32_t seed, uint32_t purpose) {
  std::seed_seq seq{seed, purpose, 0x636f6cu};
  return std::mt19937(seq);
}

// Fast per-voxel Gaussian noise: splitmix64 + Box-Muller, seeded per slice so that the result
// does not depend on the number of threads.
class SliceNoise {
 public:
  explicit SliceNoise(uint64_t seed) : state_(seed) {}
  double gaussian() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53;
    const double u2 = static_cast<double>(next() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2 * kPi * u2);
    has_spare_ = true;
    return r * std::cos(2 * kPi * u2);
  }

 private:
  uint64_t next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

class PhantomBuilder {
 public:
  PhantomBuilder(const PhantomOptions& options)
      : options_(options),
        geometry_(phantom_geometry(options.size)),
        path_(anatomical_colon_controls(), 1.0),
        down_(options.position == PatientPosition::kSupine ? 1.0 : -1.0),
        anatomy_(static_cast<double>(geometry_.dims[2]) * geometry_.spacing[2]) {
    if (options.strands < 0 || options.strands > 16)
      throw InvalidInputError("phantom: --strands must be between 0 and 16, got " +
                              std::to_string(options.strands));
    if (!(options.noise_hu >= 0 && options.noise_hu <= 200))
      throw InvalidInputError("phantom: noise must be between 0 and 200 HU");
    // The wall is placed on the supine colon; a prone scan then moves the same wall.
    pools_ = place_pools(1.0);
    if (options.collapsed)
      collapse_s_ = 0.5 * (path_.landmark("rectosigmoid") + path_.landmark("sigmoid_descending"));
    place_strands();
    place_folds();
    place_polyps();
    if (options.position == PatientPosition::kProne) move_to_prone();
    place_small_bowel_gas();
  }

  Phantom build(const ProgressFn& progress);

 private:
  // --- the colon's shape -------------------------------------------------------------
  [[nodiscard]] double fold_depth(double s, double theta) const {
    double depth = 0;
    auto it = std::lower_bound(folds_.begin(), folds_.end(), s - 4 * kFoldSigmaMm,
                               [](const Fold& f, double v) { return f.s < v; });
    for (; it != folds_.end() && it->s < s + 4 * kFoldSigmaMm; ++it) {
      const double dth = wrap_angle(theta - it->theta);
      if (std::abs(dth) >= kPi / 3) continue;
      const double c = std::cos(1.5 * dth);
      const double ds = (s - it->s) / kFoldSigmaMm;
      depth += it->depth * std::exp(-ds * ds) * c * c;
    }
    return depth;
  }

  [[nodiscard]] double collapse_factor(double s) const {
    if (collapse_s_ < 0) return 1.0;
    const double t = std::clamp((std::abs(s - collapse_s_) - 6.0) / 10.0, 0.0, 1.0);
    return t * t * (3 - 2 * t);
  }

  [[nodiscard]] double lumen_radius(double s, double theta) const {
    return path_.at(s).radius_mm * (1.0 - fold_depth(s, theta)) * collapse_factor(s);
  }

  [[nodiscard]] static Vector3d radial(const PathSample& f, double theta) {
    return std::cos(theta) * f.normal + std::sin(theta) * f.binormal;
  }

  [[nodiscard]] double angle_towards(double s, const Vector3d& dir) const {
    const PathSample f = path_.at(s);
    return std::atan2(dir.dot(f.binormal), dir.dot(f.normal));
  }

  [[nodiscard]] const Pool* pool_at(double s) const {
    for (const Pool& p : pools_)
      if (s >= p.start && s <= p.end) return &p;
    return nullptr;
  }

  // --- placement ---------------------------------------------------------------------
  [[nodiscard]] std::vector<Pool> place_pools(double down) const;
  void place_strands();
  void place_strand(Strand& st) const;
  void move_to_prone();
  void place_folds();
  void place_polyps();
  void place_small_bowel_gas();
  /// Where on the wall a polyp goes: anywhere between folds, behind a fold, under the supine
  /// fluid, or on the anterior wall (under the prone fluid where a pool is).
  enum class Site { kBetweenFolds, kBehindFold, kUnderFluid, kAnterior };
  void add_polyp(PolypKind kind, double diameter, double s_target, std::mt19937& rng, Site site);
  [[nodiscard]] bool polyp_fits(const Polyp& p) const;
  [[nodiscard]] Polyp make_polyp(PolypKind kind, double radius, double s, double theta) const;
  [[nodiscard]] bool near_strand(double s, double clearance) const {
    for (const Strand& st : strands_)
      if (std::abs(st.s - s) < clearance) return true;
    return false;
  }

  // --- rasterisation -----------------------------------------------------------------
  struct Voxel {
    Label label;
    float hu;
  };
  [[nodiscard]] Vector3d local_point(int64_t i, int64_t j, int64_t k) const {
    return geometry_.index_to_lps(Vector3d(double(i), double(j), double(k))) - kLocalToLps;
  }
  [[nodiscard]] Voxel colon_voxel(const Vector3d& p, size_t nearest, Label background) const;
  /// Fraction of the voxel centred at `p` that the strand covers.
  [[nodiscard]] double strand_coverage(const Strand& st, const Vector3d& p) const;
  void rasterize_slice(int64_t k, Label* labels, float* hu) const;
  void blur(std::vector<float>& hu, const ProgressFn& progress) const;
  [[nodiscard]] PhantomTruth truth(const std::vector<uint8_t>& labels) const;

  PhantomOptions options_;
  VolumeGeometry geometry_;
  ColonPath path_;
  ColonPath supine_path_ = path_;  // the wall's material frame: where every feature was placed
  double down_;                    // the scan's gravity along y: +1 supine, −1 prone
  // The supine arclength of the wall at an arclength of path_ (identity for a supine scan).
  std::function<double(double)> supine_arclength_ = [](double s) { return s; };
  Anatomy anatomy_;
  std::vector<Fold> folds_;
  std::vector<Polyp> polyps_;
  std::vector<Strand> strands_;
  std::vector<Pool> pools_;
  double collapse_s_ = -1;
};

// Fluid collects on the dependent side (`down`: +1 posterior, supine; −1 anterior, prone) of
// three stretches of the colon, each with a horizontal level (constant y).
std::vector<Pool> PhantomBuilder::place_pools(double down) const {
  struct Spec {
    double from, to, hu;
  };
  const double L = path_.length();
  const Spec specs[] = {
      {15, path_.landmark("rectosigmoid") - 15, 640},
      {path_.landmark("sigmoid_descending") + 20, path_.landmark("splenic_flexure") - 40, 780},
      {path_.landmark("hepatic_flexure") + 40, L - 20, 870}};
  std::vector<Pool> pools;
  for (const Spec& spec : specs) {
    // The lowest wall of the stretch, and a level 0.42 radii above it.
    const auto depth = [&](double s) {
      const PathSample f = path_.at(s);
      return down * f.point.y() + f.radius_mm;
    };
    double best_s = spec.from;
    for (double s = spec.from; s <= spec.to; s += 1.0)
      if (depth(s) > depth(best_s)) best_s = s;
    const double level = down * (depth(best_s) - 0.42 * path_.at(best_s).radius_mm);
    const auto submerged = [&](double s) { return depth(s) > down * level + 0.5; };
    double start = best_s, end = best_s;
    while (start > 5 && submerged(start - 1)) start -= 1;
    while (end < L - 5 && submerged(end + 1)) end += 1;
    pools.push_back({start, end, level, spec.hu, down});
  }
  return pools;
}

void PhantomBuilder::place_strands() {
  std::mt19937 rng = stream(options_.seed, 1);
  const double L = path_.length();
  std::uniform_real_distribution<double> us(40, L - 40), uangle(0, 2 * kPi), uradius(1.5, 2.5),
      uoffset(0, 0.3);
  for (int attempt = 0; attempt < 20000 && static_cast<int>(strands_.size()) < options_.strands;
       ++attempt) {
    const double s = us(rng);
    bool clear = !near_strand(s, 45) && (collapse_s_ < 0 || std::abs(s - collapse_s_) > 35);
    for (const Pool& p : pools_) clear = clear && (s < p.start - 12 || s > p.end + 12);
    if (!clear) continue;
    Strand st;
    st.s = s;
    st.angle = uangle(rng);
    st.offset = uoffset(rng) * path_.at(s).radius_mm;
    st.radius = uradius(rng);
    place_strand(st);
    strands_.push_back(st);
  }
  if (static_cast<int>(strands_.size()) < options_.strands)
    throw InvalidInputError("phantom: cannot place " + std::to_string(options_.strands) +
                            " strands");
}

// A strand's axis across the lumen at its s, angle and offset on the current path.
void PhantomBuilder::place_strand(Strand& st) const {
  const PathSample f = path_.at(st.s);
  const Vector3d dir = radial(f, st.angle);
  const double r = f.radius_mm;
  st.direction = dir;
  st.center = f.point + st.offset * f.tangent.cross(dir);
  st.half_length = std::sqrt((r + kWallMm) * (r + kWallMm) - st.offset * st.offset) - 0.5;
  st.wall_to_wall = 2 * std::sqrt(r * r - st.offset * st.offset);
}

// The same patient turned prone: the colon's mobile parts move (position_change.hpp) and every
// feature of the wall goes with its piece of wall; fluid settles on the new dependent side, so
// what it covers changes.
void PhantomBuilder::move_to_prone() {
  const PositionChange change = prone_position_change(options_.seed);
  ColonPath moved(moved_controls(anatomical_colon_controls(), change), 1.0);
  const WallCorrespondence wall(supine_path_, moved, change);
  wall.reframe(moved);
  path_ = moved;
  for (Fold& f : folds_) f.s = wall.moved_arclength(f.s);
  for (Strand& st : strands_) {
    st.s = wall.moved_arclength(st.s);
    place_strand(st);
  }
  if (collapse_s_ >= 0) collapse_s_ = wall.moved_arclength(collapse_s_);
  pools_ = place_pools(down_);
  for (Polyp& p : polyps_) {
    const bool behind_fold = p.behind_fold;
    p = make_polyp(p.kind, p.radius, wall.moved_arclength(p.s), p.theta);
    p.behind_fold = behind_fold;
    const Pool* pool = pool_at(p.s);
    p.submerged = pool && pool->under((p.center + down_ * p.radius * Vector3d::UnitY()).y());
  }
  supine_arclength_ = [wall](double s) { return wall.supine_arclength(s); };
}

void PhantomBuilder::place_folds() {
  // Semilunar haustral folds between three taeniae (at 0°, 120°, 240°), staggered: each
  // sector has a fold every ~25 mm, offset by a third of that from its neighbours.
  std::mt19937 rng = stream(options_.seed, 2);
  std::uniform_real_distribution<double> jitter(-1.2, 1.2), ujitter_angle(-0.12, 0.12),
      udepth(0.20, 0.35);
  const double start = path_.landmark("rectosigmoid") + 6, end = path_.length() - 14;
  int k = 0;
  for (double s = start; s < end; s += 8.5, ++k) {
    const double fs = s + jitter(rng);
    const double theta = (60.0 + 120.0 * (k % 3)) * kPi / 180.0 + ujitter_angle(rng);
    const double depth = udepth(rng);
    if (near_strand(fs, 7.0) || (collapse_s_ >= 0 && std::abs(fs - collapse_s_) < 20)) continue;
    folds_.push_back({fs, theta, depth});
  }
}

Polyp PhantomBuilder::make_polyp(PolypKind kind, double radius, double s, double theta) const {
  const PathSample f = path_.at(s);
  Polyp p{kind, radius, {}, {}, {}, s, theta, false, false};
  const Vector3d out = radial(f, theta);
  p.base = f.point + lumen_radius(s, theta) * out;
  p.normal = -out;
  switch (kind) {
    case PolypKind::kSessile:
      p.center = p.base + 0.35 * radius * p.normal;
      break;
    case PolypKind::kFlat:
      p.center = p.base + 0.15 * radius * p.normal;
      break;
    case PolypKind::kPedunculated:
      p.center = p.base + (3.0 + 0.5 * radius + 0.8 * radius) * p.normal;
      break;
  }
  return p;
}

bool PhantomBuilder::polyp_fits(const Polyp& p) const {
  if (near_strand(p.s, p.radius + 14)) return false;
  for (const Polyp& o : polyps_)
    if ((o.center - p.center).norm() < o.radius + p.radius + 10) return false;
  if (collapse_s_ >= 0 && std::abs(p.s - collapse_s_) < 30) return false;
  const Vector3d top = p.center + p.radius * p.normal;
  const Pool* pool = pool_at(p.s);
  if (p.submerged) return pool && top.y() > pool->level_y + 1.0;
  // A visible polyp must stay clear of the fluid: its lowest point above the level.
  return !pool || p.base.y() < pool->level_y - 1.0;
}

void PhantomBuilder::add_polyp(PolypKind kind, double diameter, double s_target, std::mt19937& rng,
                               Site site) {
  const bool behind_fold = site == Site::kBehindFold, submerged = site == Site::kUnderFluid;
  const double radius = diameter / 2;
  std::uniform_real_distribution<double> uangle(-kPi, kPi);
  for (int attempt = 0; attempt < 400; ++attempt) {
    const double s0 = s_target + (attempt / 2) * ((attempt % 2) ? 1.0 : -1.0);
    Polyp p;
    if (behind_fold) {
      // On the proximal (cecum) side of the nearest fold, so a camera travelling from the
      // rectum cannot see it past the fold.
      auto it = std::min_element(folds_.begin(), folds_.end(), [&](const Fold& a, const Fold& b) {
        return std::abs(a.s - s0) < std::abs(b.s - s0);
      });
      if (it == folds_.end()) break;
      Fold& fold = *it;
      const double saved = fold.depth;
      fold.depth = 0.35;
      p = make_polyp(kind, radius, fold.s + 2.4 * kFoldSigmaMm + radius, fold.theta);
      p.behind_fold = true;
      if (polyp_fits(p) && fold_depth(p.s + radius + 2.5, fold.theta) < 0.01) {
        polyps_.push_back(p);
        return;
      }
      fold.depth = saved;
      continue;
    }
    const double theta = submerged                 ? angle_towards(s0, Vector3d::UnitY())
                         : site == Site::kAnterior ? angle_towards(s0, -Vector3d::UnitY())
                                                   : uangle(rng);
    double worst = 0;  // keep off folds: the polyp sits on flat wall between them
    for (double ds = -(radius + 3.5); ds <= radius + 3.5; ds += 0.5)
      worst = std::max(worst, fold_depth(s0 + ds, theta));
    if (worst > 0.01) continue;
    p = make_polyp(kind, radius, s0, theta);
    p.submerged = submerged;
    if (polyp_fits(p)) {
      polyps_.push_back(p);
      return;
    }
  }
  throw InvalidInputError("phantom: cannot place a " + to_string(kind) +
                          " polyp near s=" + std::to_string(s_target));
}

void PhantomBuilder::place_polyps() {
  std::mt19937 rng = stream(options_.seed, 3);
  std::uniform_real_distribution<double> jitter(-0.08, 0.08);
  const double L = path_.length();
  const double rectum = path_.landmark("rectosigmoid"),
               sigmoid = path_.landmark("sigmoid_descending"),
               splenic = path_.landmark("splenic_flexure"),
               hepatic = path_.landmark("hepatic_flexure");
  auto within = [&](double a, double b, double f) {
    return a + (b - a) * std::clamp(f + jitter(rng), 0.05, 0.95);
  };
  auto deepest = [&](int pool) {  // where the pool is deepest: its centre in s
    return 0.5 * (pools_[pool].start + pools_[pool].end);
  };
  // The stretch of the ascending colon where the prone scan's fluid pools: the colon is the
  // same there in both positions, so a polyp on its anterior wall is seen supine and submerged
  // prone — the reverse of the two under the supine fluid.
  const std::vector<Pool> prone_pools = place_pools(-1.0);
  const double prone_pool = 0.5 * (prone_pools[2].start + prone_pools[2].end);
  using K = PolypKind;
  using S = Site;
  add_polyp(K::kSessile, 6, within(0, rectum, 0.30), rng, S::kBetweenFolds);
  add_polyp(K::kSessile, 5, within(rectum, sigmoid, 0.30), rng, S::kBetweenFolds);
  add_polyp(K::kFlat, 8, within(rectum, sigmoid, 0.75), rng, S::kBetweenFolds);
  add_polyp(K::kPedunculated, 8, within(sigmoid, splenic, 0.75), rng, S::kBetweenFolds);
  add_polyp(K::kSessile, 5, within(sigmoid, splenic, 0.40), rng, S::kBehindFold);
  add_polyp(K::kSessile, 4, within(splenic, hepatic, 0.20), rng, S::kBetweenFolds);
  add_polyp(K::kPedunculated, 10, within(splenic, hepatic, 0.45), rng, S::kBetweenFolds);
  add_polyp(K::kSessile, 6, within(splenic, hepatic, 0.70), rng, S::kBehindFold);
  add_polyp(K::kFlat, 7, within(hepatic, L, 0.25), rng, S::kBetweenFolds);
  add_polyp(K::kSessile, 12, prone_pool, rng, S::kAnterior);
  add_polyp(K::kSessile, 7, deepest(0), rng, S::kUnderFluid);
  add_polyp(K::kFlat, 9, deepest(2), rng, S::kUnderFluid);
}

void PhantomBuilder::place_small_bowel_gas() {
  std::mt19937 rng = stream(options_.seed, 4);
  const auto& samples = path_.samples();
  anatomy_.place_small_bowel_gas(rng, 8, [&](const Sphere& sphere) {
    for (const PathSample& f : samples)
      if ((f.point - sphere.center).norm() <
          f.radius_mm + kWallMm + kFatMarginMm + sphere.radius + 6)
        return false;
    return true;
  });
}

PhantomBuilder::Voxel PhantomBuilder::colon_voxel(const Vector3d& p, size_t nearest,
                                                  Label background) const {
  // Refine the nearest sample to the nearest point on the polyline through the samples.
  const auto& smp = path_.samples();
  double best_d2 = std::numeric_limits<double>::max(), s = smp[nearest].s;
  for (size_t a : {nearest == 0 ? nearest : nearest - 1, nearest}) {
    if (a + 1 >= smp.size()) continue;
    const Vector3d seg = smp[a + 1].point - smp[a].point;
    const double t = std::clamp((p - smp[a].point).dot(seg) / seg.squaredNorm(), 0.0, 1.0);
    const double d2 = (p - smp[a].point - t * seg).squaredNorm();
    if (d2 < best_d2) best_d2 = d2, s = smp[a].s + t * path_.step();
  }
  const PathSample f = path_.at(s);
  const Vector3d d = p - f.point;  // perpendicular to the path, except beyond the closed ends
  const double rho = d.norm();
  const double outer = f.radius_mm + kWallMm;
  if (rho > outer + kFatMarginMm) return {background, float(tissue_hu(background))};
  if (rho > outer) {
    const Label l = is_body_wall(background) ? background : kVisceralFat;
    return {l, float(tissue_hu(l))};
  }
  const double theta = std::atan2(d.dot(f.binormal), d.dot(f.normal));
  if (rho >= lumen_radius(s, theta)) return {kColonWall, float(tissue_hu(kColonWall))};
  for (const Polyp& pl : polyps_) {
    if (std::abs(pl.s - s) > 25) continue;
    const Vector3d q = p - pl.center;
    bool inside = false;
    switch (pl.kind) {
      case PolypKind::kSessile:
        inside = q.squaredNorm() < pl.radius * pl.radius;
        break;
      case PolypKind::kFlat: {
        const double h = q.dot(pl.normal), height = 0.5 * pl.radius;
        inside = (q - h * pl.normal).squaredNorm() / (pl.radius * pl.radius) +
                     h * h / (height * height) <
                 1.0;
        break;
      }
      case PolypKind::kPedunculated: {
        if (q.squaredNorm() < pl.radius * pl.radius) inside = true;
        const Vector3d a = pl.base - pl.normal, b = pl.center;
        const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
        inside = inside || (p - a - t * (b - a)).squaredNorm() < kStalkRadiusMm * kStalkRadiusMm;
        break;
      }
    }
    if (inside) return {kPolyp, float(tissue_hu(kPolyp))};
  }
  const Voxel lumen = (pool_at(s) && pool_at(s)->under(p.y()))
                          ? Voxel{kTaggedFluid, float(pool_at(s)->hu)}
                          : Voxel{kColonAir, float(tissue_hu(kColonAir))};
  for (const Strand& st : strands_) {
    if (std::abs(st.s - s) > 40) continue;
    // Strands are thin (2-3 voxels across in the small phantom): point sampling would lose
    // their cross-section, so they get their true partial volume from their coverage.
    const double coverage = strand_coverage(st, p);
    if (coverage <= 0.0) continue;
    const float hu = float(coverage * tissue_hu(kStrand) + (1.0 - coverage) * lumen.hu);
    return {coverage >= 0.5 ? kStrand : lumen.label, hu};
  }
  return lumen;
}

double PhantomBuilder::strand_coverage(const Strand& st, const Vector3d& p) const {
  const Vector3d& h = geometry_.spacing;
  const Vector3d q = p - st.center;
  const double t = q.dot(st.direction);
  const double reach = st.radius + 0.5 * h.norm();
  if (std::abs(t) > st.half_length + reach || (q - t * st.direction).squaredNorm() > reach * reach)
    return 0.0;
  constexpr int kSub = 4;  // 4x4x4 sub-samples per voxel
  int inside = 0;
  for (int a = 0; a < kSub; ++a)
    for (int b = 0; b < kSub; ++b)
      for (int c = 0; c < kSub; ++c) {
        const Vector3d offset((a + 0.5) / kSub - 0.5, (b + 0.5) / kSub - 0.5,
                              (c + 0.5) / kSub - 0.5);
        const Vector3d r = q + geometry_.direction * h.cwiseProduct(offset);
        const double tr = r.dot(st.direction);
        inside += std::abs(tr) < st.half_length &&
                  (r - tr * st.direction).squaredNorm() < st.radius * st.radius;
      }
  return double(inside) / (kSub * kSub * kSub);
}

void PhantomBuilder::rasterize_slice(int64_t k, Label* labels, float* hu) const {
  const int64_t ni = geometry_.dims[0], nj = geometry_.dims[1];
  const double dx = geometry_.spacing[0], dy = geometry_.spacing[1];
  const Vector3d corner = local_point(0, 0, k);
  const double z = corner.z();
  std::vector<float> best(ni * nj, std::numeric_limits<float>::max());
  std::vector<int32_t> nearest(ni * nj, -1);
  const auto& smp = path_.samples();
  for (size_t n = 0; n < smp.size(); ++n) {
    const double reach = smp[n].radius_mm + kWallMm + kFatMarginMm + 1.5, dz = z - smp[n].point.z();
    if (std::abs(dz) >= reach) continue;
    const double in_plane = std::sqrt(reach * reach - dz * dz);
    const int64_t i0 =
        std::max<int64_t>(0, int64_t(std::floor((smp[n].point.x() - in_plane - corner.x()) / dx)));
    const int64_t i1 = std::min<int64_t>(
        ni - 1, int64_t(std::ceil((smp[n].point.x() + in_plane - corner.x()) / dx)));
    const int64_t j0 =
        std::max<int64_t>(0, int64_t(std::floor((smp[n].point.y() - in_plane - corner.y()) / dy)));
    const int64_t j1 = std::min<int64_t>(
        nj - 1, int64_t(std::ceil((smp[n].point.y() + in_plane - corner.y()) / dy)));
    const double reach2 = reach * reach;
    for (int64_t j = j0; j <= j1; ++j) {
      const double ey = corner.y() + j * dy - smp[n].point.y();
      for (int64_t i = i0; i <= i1; ++i) {
        const double ex = corner.x() + i * dx - smp[n].point.x();
        const double d2 = ex * ex + ey * ey + dz * dz;
        const int64_t idx = j * ni + i;
        if (d2 < reach2 && d2 < best[idx]) best[idx] = float(d2), nearest[idx] = int32_t(n);
      }
    }
  }
  for (int64_t j = 0; j < nj; ++j)
    for (int64_t i = 0; i < ni; ++i) {
      const int64_t idx = j * ni + i;
      const Vector3d p(corner.x() + i * dx, corner.y() + j * dy, z);
      const Label background = anatomy_.label_at(p);
      const Voxel v = nearest[idx] >= 0 ? colon_voxel(p, size_t(nearest[idx]), background)
                                        : Voxel{background, float(tissue_hu(background))};
      labels[idx] = v.label;
      hu[idx] = v.hu;
    }
}

void PhantomBuilder::blur(std::vector<float>& hu, const ProgressFn& progress) const {
  // Partial volume: a Gaussian point-spread function, at least as wide as the voxel.
  const auto& dims = geometry_.dims;
  for (int axis = 0; axis < 3; ++axis) {
    const double sigma_mm = std::max(0.6, 0.42 * geometry_.spacing[axis]);
    const double sigma = sigma_mm / geometry_.spacing[axis];
    const int radius = std::max(1, int(std::ceil(3 * sigma)));
    std::vector<float> kernel(2 * radius + 1);
    double sum = 0;
    for (int t = -radius; t <= radius; ++t)
      sum += kernel[t + radius] = float(std::exp(-0.5 * t * t / (sigma * sigma)));
    for (float& w : kernel) w = float(w / sum);
    const int64_t stride = axis == 0 ? 1 : axis == 1 ? dims[0] : dims[0] * dims[1];
    const int64_t n = dims[axis];
    const int64_t lines = int64_t(geometry_.voxel_count()) / n;
#pragma omp parallel
    {
      std::vector<float> line(n);
#pragma omp for schedule(static)
      for (int64_t l = 0; l < lines; ++l) {
        // Line l: all voxels with the other two indices fixed.
        int64_t start;
        if (axis == 0)
          start = l * n;
        else if (axis == 1)
          start = (l / dims[0]) * dims[0] * dims[1] + l % dims[0];
        else
          start = l;
        for (int64_t t = 0; t < n; ++t) line[t] = hu[start + t * stride];
        for (int64_t t = 0; t < n; ++t) {
          float acc = 0;
          for (int q = -radius; q <= radius; ++q)
            acc += kernel[q + radius] * line[std::clamp<int64_t>(t + q, 0, n - 1)];
          hu[start + t * stride] = acc;
        }
      }
    }
    report_progress(progress, "phantom: partial volume", (axis + 1) / 3.0);
  }
}

PhantomTruth PhantomBuilder::truth(const std::vector<uint8_t>& labels) const {
  PhantomTruth t;
  t.size = to_string(options_.size);
  t.seed = options_.seed;
  t.geometry = geometry_;
  t.colon_length_mm = path_.length();
  t.wall_thickness_mm = kWallMm;
  const double voxel_mm3 = geometry_.spacing.prod();
  size_t lumen = 0, fluid = 0;
  for (uint8_t l : labels) {
    lumen += (l == kColonAir || l == kTaggedFluid);
    fluid += (l == kTaggedFluid);
  }
  t.lumen_volume_mm3 = double(lumen) * voxel_mm3;
  t.fluid_volume_mm3 = double(fluid) * voxel_mm3;
  t.position = to_string(options_.position);
  for (const PathSample& f : path_.samples())
    t.centerline.push_back({f.point + kLocalToLps, f.radius_mm, f.s, supine_arclength_(f.s)});
  for (const char* name :
       {"anorectal", "rectal_ampulla", "rectosigmoid", "sigmoid_apex", "sigmoid_descending",
        "descending", "splenic_flexure", "transverse", "hepatic_flexure", "ascending", "cecum"})
    t.landmarks_mm.emplace_back(name, path_.landmark(name));
  t.anatomy = anatomical_regions(path_);
  if (collapse_s_ < 0) {
    t.segments.push_back({0, path_.length()});
  } else {
    t.segments.push_back({0, collapse_s_ - 6});
    t.segments.push_back({collapse_s_ + 6, path_.length()});
  }
  int id = 1;
  for (const Polyp& p : polyps_)
    t.polyps.push_back({id++, p.kind, p.radius, p.center + kLocalToLps, p.base + kLocalToLps,
                        p.normal, p.s, deg(p.theta), p.behind_fold, p.submerged});
  id = 1;
  for (const Strand& s : strands_)
    t.strands.push_back({id++, s.center + kLocalToLps, s.direction, s.radius, s.wall_to_wall,
                         2 * kPi * s.radius, s.s});
  id = 1;
  for (const Fold& f : folds_)
    t.folds.push_back({id++, f.s, supine_arclength_(f.s), deg(f.theta), f.depth});
  for (const Pool& p : pools_)
    t.fluid_pools.push_back(
        {p.start, p.end, p.level_y + kLocalToLps.y(), p.hu, p.down > 0 ? "posterior" : "anterior"});
  const Sphere stomach = anatomy_.stomach_gas();
  t.gas_pockets.push_back({"stomach", stomach.center + kLocalToLps, stomach.radius});
  for (const Sphere& g : anatomy_.small_bowel_gas())
    t.gas_pockets.push_back({"small_bowel", g.center + kLocalToLps, g.radius});
  return t;
}

Phantom PhantomBuilder::build(const ProgressFn& progress) {
  const int64_t ni = geometry_.dims[0], nj = geometry_.dims[1], nk = geometry_.dims[2];
  const size_t slice = size_t(ni * nj);
  std::vector<uint8_t> labels(geometry_.voxel_count());
  std::vector<float> hu(geometry_.voxel_count());
  std::atomic<int64_t> done{0};
#pragma omp parallel for schedule(dynamic, 2)
  for (int64_t k = 0; k < nk; ++k) {
    rasterize_slice(k, reinterpret_cast<Label*>(labels.data() + k * slice), hu.data() + k * slice);
    const int64_t n = ++done;
    if (omp_get_thread_num() == 0)
      report_progress(progress, "phantom: anatomy", double(n) / double(nk));
  }
  report_progress(progress, "phantom: anatomy", 1.0);
  blur(hu, progress);

  std::vector<int16_t> ct(hu.size());
#pragma omp parallel for schedule(static)
  for (int64_t k = 0; k < nk; ++k) {
    SliceNoise noise((uint64_t(options_.seed) << 32) ^ uint64_t(k) * 0x9e3779b97f4a7c15ull);
    for (size_t n = k * slice; n < (k + 1) * slice; ++n)
      ct[n] =
          clamp_to_int16(std::clamp(hu[n] + options_.noise_hu * noise.gaussian(), kMinHu, kMaxHu));
  }
  report_progress(progress, "phantom: noise", 1.0);

  StudyMetadata meta;
  meta.patient_id = "PHANTOM-" + std::to_string(options_.seed);
  meta.patient_name = "PHANTOM^COLON";
  // 2.25 + a decimal integer: the UUID-derived UID form, which needs no registered root.
  const uint64_t h = std::hash<std::string>{}("colonflat phantom " + std::to_string(options_.seed) +
                                              (options_.collapsed ? " collapsed " : " ") +
                                              std::to_string(options_.strands));
  const std::string root =
      "2.25." + std::to_string(h % 9000000000000000000ull + 1000000000000000000ull);
  // The supine and the prone scan of one seed are two series of one study (one exam), each with
  // its own frame of reference (the patient moved between them).
  const bool prone = options_.position == PatientPosition::kProne;
  meta.study_instance_uid = root + ".1";
  meta.series_instance_uid = root + "." + std::to_string(int(options_.size) + (prone ? 4 : 2));
  meta.frame_of_reference_uid = root + (prone ? ".10" : ".9");
  meta.patient_position = dicom_patient_position(options_.position);
  meta.study_description = "CT colonography phantom";
  meta.series_description = "colonflat phantom (" + to_string(options_.size) + ", " +
                            to_string(options_.position) + ", seed " +
                            std::to_string(options_.seed) + ")";

  Phantom phantom;
  phantom.truth = truth(labels);
  phantom.ct = Volume(geometry_, std::move(ct), meta);
  std::vector<int16_t> label_voxels(labels.begin(), labels.end());
  phantom.labels = Volume(geometry_, std::move(label_voxels), meta);
  return phantom;
}

}  // namespace

PhantomSize parse_phantom_size(const std::string& name) {
  if (name == "small") return PhantomSize::kSmall;
  if (name == "clinical") return PhantomSize::kClinical;
  throw InvalidInputError("phantom size must be 'small' or 'clinical', got '" + name + "'");
}

std::string to_string(PhantomSize size) {
  return size == PhantomSize::kSmall ? "small" : "clinical";
}

VolumeGeometry phantom_geometry(PhantomSize size) {
  VolumeGeometry g;
  if (size == PhantomSize::kSmall) {
    g.dims = {256, 256, 230};
    g.spacing = {1.4, 1.4, 2.0};
  } else {
    g.dims = {512, 512, 460};
    g.spacing = {0.7, 0.7, 1.0};
  }
  // Centre the grid on the body in x and y; slice k covers local z in [k dz, (k+1) dz].
  g.origin = Vector3d(-0.5 * double(g.dims[0] - 1) * g.spacing[0],
                      -0.5 * double(g.dims[1] - 1) * g.spacing[1], 0.5 * g.spacing[2]) +
             kLocalToLps;
  return g;
}

Phantom generate_phantom(const PhantomOptions& options, const ProgressFn& progress) {
  PhantomBuilder builder(options);
  return builder.build(progress);
}

void write_phantom(const Phantom& phantom, const fs::path& dir, const ProgressFn& progress) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot create directory: " + ec.message());
  write_nifti(phantom.ct, dir / "ct.nii.gz");
  report_progress(progress, "phantom: writing", 0.35);
  write_nifti(phantom.labels, dir / "labels.nii.gz");
  report_progress(progress, "phantom: writing", 0.5);
  DicomWriteOptions dicom;
  dicom.unsigned_pixels = true;
  dicom.unsigned_intercept = -1024.0;
  dicom.shuffle_seed = (phantom.truth.seed * 2654435761u) | 1u;
  write_dicom_series(phantom.ct, dir / "dicom", dicom);
  report_progress(progress, "phantom: writing", 0.95);
  write_file_atomically(dir / "truth.json", to_json(phantom.truth).dump(1) + "\n");
  report_progress(progress, "phantom: writing", 1.0);
}

}  // namespace colonflat::phantom
