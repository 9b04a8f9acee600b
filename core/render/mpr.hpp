#pragma once
// Multiplanar reformation (MPR): an axial, coronal or sagittal slice of the CT through a target
// point, windowed to grey, resampled on the CPU. It sits next to the flattened image so that a
// radiologist can check a finding against the original CT, hence the fixed display conventions.
//
// Display conventions (radiological, the patient supine; image x right, y down):
//   axial     seen from the feet:          patient's right on the image left, anterior up
//   coronal   seen from the front:         patient's right on the image left, superior up
//   sagittal  seen from the patient's left: anterior on the image left,        superior up
// In LPS terms, the image's (right, down) axes are: axial (+x, +y), coronal (+x, −z),
// sagittal (+y, −z). The plane's normal n = right × down points away from the viewer:
// axial +z (superior), coronal +y (posterior), sagittal −x (the patient's right).
#include <Eigen/Core>
#include <string>
#include <string_view>

#include "core/io/volume.hpp"
#include "core/render/render_request.hpp"

namespace colonflat::render {

enum class MprPlane { kAxial, kCoronal, kSagittal };

/// "axial", "coronal", "sagittal".
std::string to_string(MprPlane plane);
/// Inverse of to_string. Throws InvalidInputError for any other name.
MprPlane parse_mpr_plane(std::string_view name);

/// HU window: grey = clamp((HU − (level − width/2)) / width, 0, 1).
struct WindowLevel {
  double width = 400;  ///< HU, > 0
  double level = 40;   ///< HU, the window's centre
};

/// Named presets (W/L in HU): "lung" 1500/−200 (the wide window CT colonography reads 2D in),
/// "soft-tissue" 400/40, "bone" 1800/400, "colon" 2000/−200: air (−1000 HU) stays a dark grey
/// (25), distinct from the black outside the CT, and the wall and tagged fluid up to +800 HU keep
/// their contrast. Throws InvalidInputError for any other name.
WindowLevel window_preset(std::string_view name);

struct MprRequest {
  MprPlane plane = MprPlane::kAxial;
  Eigen::Vector3d center_lps{0, 0, 0};  ///< the target point: image centre and crosshair, LPS mm
  double field_mm = 200;                ///< side of the square field of view, mm
  int size_px = 512;                    ///< the image is size_px × size_px
  WindowLevel window;
  bool crosshair = true;
};

/// A size_px² slice through request.center_lps in request.plane's orientation (above), pixel
/// spacing p = field_mm / size_px. The target lies at the centre of pixel (c, c),
/// c = ⌊size_px / 2⌋ (the image centre for odd sizes, half a pixel up-left of it for even ones),
/// so that the crosshair's pixel shows the target's own HU; pixel (x, y) samples
/// center + p·(x − c)·right + p·(y − c)·down.
///
/// Sampling is trilinear in the voxel index that `ct`'s geometry gives the LPS point (origin,
/// spacing, direction), so an oblique or axis-permuted acquisition is resampled in the patient's
/// frame. Points beyond the outermost voxel centres are black (0, 0, 0, 255); inside, grey =
/// round(255 · clamp((HU − (L − W/2)) / W, 0, 1)) in R = G = B, alpha 255.
/// Crosshair (request.crosshair): opaque yellow (255, 255, 0) over row c and column c across
/// the whole image, except within max(2, size_px / 64) pixels (Chebyshev) of the target's pixel,
/// which stays clear so that the target itself is visible.
///
/// Throws InvalidInputError for an empty volume, size_px ∉ [1, 4096], field_mm not finite and
/// positive, a window width not finite and positive, a non-finite level or centre.
RgbaImage render_mpr(const Volume& ct, const MprRequest& request);

/// Where an LPS point falls in render_mpr(·, request)'s image: continuous pixel coordinates
/// (x right, y down; pixel (i, j) covers [i, i + 1) × [j, j + 1)), the point projected onto the
/// plane along its normal n. If distance_mm is given, it receives the signed distance (mm) of
/// the point from the plane along n (positive: beyond the plane, away from the viewer). For marks
/// and picking. The centre maps to (c + ½, c + ½). Throws InvalidInputError like render_mpr
/// (the volume aside).
Eigen::Vector2d mpr_pixel(const MprRequest& request, const Eigen::Vector3d& lps,
                          double* distance_mm = nullptr);

}  // namespace colonflat::render
