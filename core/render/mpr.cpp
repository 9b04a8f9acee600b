#include "core/render/mpr.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/common/errors.hpp"

namespace colonflat::render {
namespace {

constexpr int kMaxMprSide = 4096;

[[noreturn]] void reject(const std::string& what) {
  throw InvalidInputError("MPR request: " + what);
}

std::string str(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

struct PlaneAxes {
  Eigen::Vector3d right;  // LPS direction of image +x
  Eigen::Vector3d down;   // LPS direction of image +y
  [[nodiscard]] Eigen::Vector3d normal() const { return right.cross(down); }
};

PlaneAxes plane_axes(MprPlane plane) {
  switch (plane) {
    case MprPlane::kAxial:
      return {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()};
    case MprPlane::kCoronal:
      return {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ()};
    case MprPlane::kSagittal:
      return {Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ()};
  }
  reject("unknown plane");
}

void validate_request(const MprRequest& r) {
  if (r.size_px < 1 || r.size_px > kMaxMprSide)
    reject("size_px = " + std::to_string(r.size_px) + " is outside [1, " +
           std::to_string(kMaxMprSide) + "]");
  if (!std::isfinite(r.field_mm) || r.field_mm <= 0)
    reject("field_mm = " + str(r.field_mm) + " must be finite and positive");
  if (!std::isfinite(r.window.width) || r.window.width <= 0)
    reject("window width = " + str(r.window.width) + " must be finite and positive");
  if (!std::isfinite(r.window.level)) reject("window level is not finite");
  if (!r.center_lps.allFinite()) reject("center_lps is not finite");
  plane_axes(r.plane);  // rejects an enum value cast from an unchecked integer
}

// The pixel whose centre is the target.
int center_pixel(const MprRequest& r) { return r.size_px / 2; }

double pixel_mm(const MprRequest& r) { return r.field_mm / r.size_px; }

uint8_t window_grey(double hu, const WindowLevel& w) {
  const double g = std::clamp((hu - (w.level - 0.5 * w.width)) / w.width, 0.0, 1.0);
  return uint8_t(std::lround(255.0 * g));
}

void set_rgba(uint8_t* p, uint8_t r, uint8_t g, uint8_t b) {
  p[0] = r, p[1] = g, p[2] = b, p[3] = 255;
}

double lerp(double a, double b, double t) { return a + (b - a) * t; }

// Trilinear HU at a continuous voxel index, NaN beyond the outermost voxel centres. Nested
// lerps rather than Volume::sample_index's weighted sum: a constant region then samples to its
// value exactly, so the window maps it without rounding noise.
class Trilinear {
 public:
  explicit Trilinear(const Volume& ct) : data_(ct.voxels().data()) {
    for (int a = 0; a < 3; ++a) n_[a] = ct.dims()[a];
    stride_[0] = 1, stride_[1] = n_[0], stride_[2] = n_[0] * n_[1];
  }

  [[nodiscard]] double operator()(const Eigen::Vector3d& ijk) const {
    int64_t base = 0, step[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
      if (!(ijk[a] >= 0 && ijk[a] <= double(n_[a] - 1)))  // also NaN
        return std::numeric_limits<double>::quiet_NaN();
      const int64_t i = std::min(int64_t(ijk[a]), std::max<int64_t>(n_[a] - 2, 0));
      base += i * stride_[a];
      step[a] = n_[a] > 1 ? stride_[a] : 0;
      f[a] = ijk[a] - double(i);
    }
    const int16_t* p = data_ + base;
    auto row = [&](int64_t o) { return lerp(p[o], p[o + step[0]], f[0]); };
    auto plane = [&](int64_t o) { return lerp(row(o), row(o + step[1]), f[1]); };
    return lerp(plane(0), plane(step[2]), f[2]);
  }

 private:
  const int16_t* data_;
  int64_t n_[3], stride_[3];
};

void resample(const Volume& ct, const MprRequest& r, RgbaImage& image) {
  const PlaneAxes axes = plane_axes(r.plane);
  const VolumeGeometry& g = ct.geometry();
  const double p = pixel_mm(r);
  const int c = center_pixel(r);
  // The index is affine in (x, y): evaluate it per pixel from the row start, never by summing
  // steps, so that rounding does not drift across a 4096-pixel row.
  const Eigen::Vector3d origin_ijk = g.lps_to_index(r.center_lps);
  const Eigen::Vector3d dx = (g.direction.transpose() * (p * axes.right)).cwiseQuotient(g.spacing);
  const Eigen::Vector3d dy = (g.direction.transpose() * (p * axes.down)).cwiseQuotient(g.spacing);
  const Trilinear sample(ct);
#pragma omp parallel for schedule(static)
  for (int y = 0; y < r.size_px; ++y) {
    const Eigen::Vector3d row = origin_ijk + double(y - c) * dy;
    for (int x = 0; x < r.size_px; ++x) {
      const double hu = sample(row + double(x - c) * dx);
      const uint8_t grey = std::isnan(hu) ? 0 : window_grey(hu, r.window);
      set_rgba(image.at(x, y), grey, grey, grey);
    }
  }
}

void draw_crosshair(const MprRequest& r, RgbaImage& image) {
  const int c = center_pixel(r);
  const int gap = std::max(2, r.size_px / 64);
  for (int t = 0; t < r.size_px; ++t) {
    if (std::abs(t - c) <= gap) continue;
    set_rgba(image.at(t, c), 255, 255, 0);
    set_rgba(image.at(c, t), 255, 255, 0);
  }
}

}  // namespace

std::string to_string(MprPlane plane) {
  switch (plane) {
    case MprPlane::kAxial:
      return "axial";
    case MprPlane::kCoronal:
      return "coronal";
    case MprPlane::kSagittal:
      return "sagittal";
  }
  return "unknown";
}

MprPlane parse_mpr_plane(std::string_view name) {
  for (const MprPlane p : {MprPlane::kAxial, MprPlane::kCoronal, MprPlane::kSagittal})
    if (name == to_string(p)) return p;
  throw InvalidInputError("unknown MPR plane \"" + std::string(name) +
                          "\" (expected axial, coronal or sagittal)");
}

WindowLevel window_preset(std::string_view name) {
  if (name == "lung") return {1500, -200};
  if (name == "soft-tissue") return {400, 40};
  if (name == "bone") return {1800, 400};
  if (name == "colon") return {2000, -200};
  throw InvalidInputError("unknown window preset \"" + std::string(name) +
                          "\" (expected lung, soft-tissue, bone or colon)");
}

RgbaImage render_mpr(const Volume& ct, const MprRequest& request) {
  validate_request(request);
  if (ct.geometry().voxel_count() == 0) reject("the volume is empty");
  RgbaImage image(request.size_px, request.size_px);
  resample(ct, request, image);
  if (request.crosshair) draw_crosshair(request, image);
  return image;
}

Eigen::Vector2d mpr_pixel(const MprRequest& request, const Eigen::Vector3d& lps,
                          double* distance_mm) {
  validate_request(request);
  const PlaneAxes axes = plane_axes(request.plane);
  const Eigen::Vector3d d = lps - request.center_lps;
  if (distance_mm) *distance_mm = d.dot(axes.normal());
  const double centre = center_pixel(request) + 0.5, p = pixel_mm(request);
  return {centre + d.dot(axes.right) / p, centre + d.dot(axes.down) / p};
}

}  // namespace colonflat::render
