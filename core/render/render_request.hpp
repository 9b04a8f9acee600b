#pragma once
// Requests the render stage answers and the images it returns: a region of the flattened colon
// at an output size (a zoom tile), or an endoluminal perspective view. Both ray cast the CT per
// output pixel, so a zoomed tile shows CT detail, never magnified pixels.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace colonflat::render {

/// What colour a wall point gets.
enum class RenderMode {
  kEndoluminal,  ///< the wall as an endoscope sees it: tissue colour, Phong headlight (default)
  kTranslucent,  ///< "electronic biopsy": colour by the mean HU a few mm beneath the wall
  kCurvature,    ///< mean curvature of the wall (convex towards the lumen, e.g. a polyp: red)
  kDistortion,   ///< a per-vertex scalar of the flat mesh as a colour map (flattened view only)
};

/// "endoluminal", "translucent", "curvature", "distortion".
std::string to_string(RenderMode mode);
/// Inverse of to_string. Throws InvalidInputError for any other name.
RenderMode parse_render_mode(std::string_view name);

/// How the CT is reconstructed between its voxels where the wall is found and shaded.
enum class Reconstruction {
  /// Trilinear, with a central-difference gradient: only C0, so a wall oblique to the voxel
  /// grid shows the grid as rings ("terraces"). Kept to measure against (and for comparison).
  kTrilinear,
  /// Tricubic B-spline (C2): the hit is refined and the normal and curvature taken in it, so a
  /// smooth wall renders smooth. It approximates rather than interpolates (a blur of about
  /// half a voxel), which leaves a 6 mm polyp's shading contrast intact (tests/core/study).
  kCubicBSpline,
};

/// An 8-bit RGBA image, not premultiplied.
struct RgbaImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  ///< width · height · 4 bytes, row 0 at the top, RGBA per pixel

  RgbaImage() = default;
  RgbaImage(int w, int h) : width(w), height(h), pixels(size_t(w) * size_t(h) * 4, 0) {}
  [[nodiscard]] uint8_t* at(int x, int y) { return pixels.data() + (size_t(y) * width + x) * 4; }
  [[nodiscard]] const uint8_t* at(int x, int y) const {
    return pixels.data() + (size_t(y) * width + x) * 4;
  }
};

/// How the wall is found and coloured. The defaults suit CT colonography (0.5–1 mm voxels).
struct ShadingOptions {
  float wall_threshold_hu = -500;  ///< HU of the air → wall crossing (the first hit)
  /// The field the hit is refined in and the normal and curvature come from (the march that
  /// brackets the hit samples trilinearly: it only has to find the crossing).
  Reconstruction reconstruction = Reconstruction::kCubicBSpline;

  // First-hit search of the flattened view along the ray from the camera c(s) through the mesh
  // point p. It never marches from the camera: a fold in front of p must not hide the wall at p.
  // The mesh point lies within about a voxel of the wall, and every 0.5 mm of search costs each
  // pixel a CT sample: starting 1 mm in front (not 2) and 2 bisections (not 4) made the full
  // image on llvmpipe 1.3× faster with the same picture (57.9 dB against the old; see
  // docs/BENCHMARKS.md). 256² tiles did not get faster: their time is llvmpipe's serial setup.
  float search_back_mm = 1;      ///< start this far in front of p (towards the camera)
  float search_forward_mm = 4;   ///< and give up this far beyond p
  float search_back_max_mm = 8;  ///< a start inside tissue backs up at most this far to find air
  float search_step_mm = 0.5f;   ///< march step; the crossing is then refined by bisection
  int bisection_steps = 2;       ///< to 0.125 mm, then a final linear interpolation of HU

  /// Central-difference step of the trilinear reconstruction's gradient (the normal), mm; 0: the
  /// smallest voxel spacing. The B-spline's gradient is exact and needs none.
  float gradient_step_mm = 0;

  // Phong headlight, the light at the camera:
  //   colour = base · (ambient + diffuse · n·l) + specular · (n·l)^shininess
  float ambient = 0.25f;
  float diffuse = 0.75f;
  float specular = 0.2f;
  float shininess = 24;

  // Opaque transfer function: tissue colour, blending to tagged_rgb where the HU 1 mm beneath
  // the wall exceeds tagged_hu (residual tagged stool or fluid), over 200 HU.
  std::array<float, 3> tissue_rgb{0.87f, 0.58f, 0.50f};
  std::array<float, 3> tagged_rgb{0.95f, 0.95f, 0.92f};
  float tagged_hu = 200;

  // Translucent: the mean HU of biopsy_samples samples over biopsy_depth_mm beneath the wall,
  // mapped blue (biopsy_low_hu) → green → red (biopsy_high_hu).
  float biopsy_depth_mm = 6;
  int biopsy_samples = 12;
  float biopsy_low_hu = -300;
  float biopsy_high_hu = 100;

  // Curvature: mean curvature (1/mm) from the CT's gradient and Hessian, mapped blue (−range)
  // → grey (0) → red (+range). A sphere of radius r has 1/r.
  float curvature_range_per_mm = 0.15f;
  float curvature_step_mm = 0;  ///< finite-difference step; 0: twice the smallest voxel spacing

  // Distortion: the scene's per-vertex scalar `overlay`, mapped blue (overlay_low) → grey → red
  // (overlay_high) over the shaded wall. overlay_low == overlay_high: the scalar's range over
  // the whole mesh (so that every tile of a study uses the same map).
  std::string overlay;
  float overlay_low = 0;
  float overlay_high = 0;

  /// Pixels where no wall is found (outside the mesh, or rays leaving the CT), RGBA in [0, 1].
  std::array<float, 4> background{0.0f, 0.0f, 0.0f, 1.0f};
};

/// A region of the flat rectangle rendered at width × height pixels. Pixel (x, y) (y = 0 the top
/// row) samples u = u0 + (x + ½)(u1 − u0)/width, v = v0 + (y + ½)(v1 − v0)/height: the image's
/// columns run around the colon, its rows along it. u may leave [0, W] (the overlap band across
/// the cut, flat_band.hpp): the wall is periodic in u, u ± W showing the same wall point.
struct FlatRequest {
  double u0 = 0, u1 = 0;  ///< mm, −W ≤ u0 < u1 ≤ 2W
  double v0 = 0, v1 = 0;  ///< mm, 0 ≤ v0 < v1 ≤ H
  int width = 0;          ///< output pixels
  int height = 0;
  RenderMode mode = RenderMode::kEndoluminal;
  ShadingOptions shading;
};

/// A perspective view from a camera inside the lumen, marching through the air to the first
/// wall hit (with empty-space skipping).
struct EndoluminalRequest {
  Eigen::Vector3d camera_lps{0, 0, 0};  ///< eye, LPS mm
  Eigen::Vector3d target_lps{0, 0, 0};  ///< looked-at point, at the image centre, LPS mm
  /// Image up hint, LPS; zero: anterior (−y), or superior (+z) when looking along y.
  Eigen::Vector3d up_lps{0, 0, 0};
  double fov_deg = 90;  ///< vertical field of view, (0, 170)
  int width = 512;
  int height = 512;
  RenderMode mode = RenderMode::kEndoluminal;  ///< kDistortion is not defined for this view
  ShadingOptions shading;
  float step_mm = 0.5f;         ///< march step near the wall (the lumen's air is skipped)
  float max_distance_mm = 500;  ///< rays stop here (background)
  bool mark_target = true;      ///< draw a ring and crosshair at the target's projection
};

/// An endoluminal view and its depth.
struct EndoluminalImage {
  RgbaImage image;
  /// width · height, row 0 at the top: distance (mm) from the camera along the pixel's ray to
  /// the first wall hit; +infinity where none is found within max_distance_mm.
  std::vector<float> depth_mm;
};

/// Guards on output sizes, checked before any memory is allocated.
struct ImageLimits {
  int max_side = 16384;                   ///< per axis, pixels
  int64_t max_pixels = int64_t(1) << 26;  ///< 64 Mpixel (256 MiB of RGBA)
};

}  // namespace colonflat::render
