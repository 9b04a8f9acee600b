#pragma once
// The flattened image's overlap band. The cut that opens the tube runs through whatever lies on
// it, so the image repeats the wall across the cut: a band of width b above u = 0 and below
// u = W (u runs around the colon, W the rectangle's width, the circumference), the wall there
// being periodic in u (u and u ± W are the same wall point). Every object up to kFlatBandMinMm
// across then appears whole at least once. This file is the one place of the band's size rule;
// the full image (flat_tiles), the ray casters, the wall locator, the service, the prerendered
// pyramids and the DICOM export all use it.
#include <optional>
#include <vector>

namespace colonflat::render {

/// The band is at least this wide, mm: the largest finding that must appear whole.
inline constexpr double kFlatBandMinMm = 15;
/// ... and at least this fraction of the circumference W.
inline constexpr double kFlatBandFraction = 0.1;

/// The band's width b = max(kFlatBandMinMm, kFlatBandFraction · width_mm), mm, on each side of
/// the rectangle: the full image spans u ∈ [−b, W + b]. Precondition: width_mm is positive and
/// finite, else throws InvalidInputError naming it.
[[nodiscard]] double flat_band_mm(double width_mm);

/// u wrapped into the rectangle [0, W]: u itself when 0 ≤ u ≤ W (so the rectangle's own u,
/// W included, is never moved), else u − k·W for the integer k that lands in [0, W). The wall
/// point shown at u is the one at flat_wrap_u(u, W). Precondition: u finite, width_mm positive
/// and finite, else throws InvalidInputError.
[[nodiscard]] double flat_wrap_u(double u, double width_mm);

/// The other place of a canonical u ∈ [0, W] in the flattened image [−b, W + b] (b =
/// flat_band_mm(width_mm)): u + W when u ≤ b, else u − W when u ≥ W − b, else nullopt (u shows
/// once). A rectangle narrower than 2b shows some u three times; the copy below is returned.
/// Throws InvalidInputError if u is outside [0, W] or width_mm is not positive and finite.
[[nodiscard]] std::optional<double> flat_twin_u(double u, double width_mm);

/// A part of a u range that one copy of the mesh covers: the rectangle's [u0, u1] ⊆ [0, W]
/// shown at image u + period · W.
struct FlatPeriodicPiece {
  double u0 = 0, u1 = 0;  ///< mm of the rectangle, 0 ≤ u0 < u1 ≤ W
  int period = 0;         ///< the copy: its image is the rectangle shifted by period · W
};

/// The range [u0, u1] of the periodic image cut at the multiples of W into the pieces that one
/// copy of the rectangle covers, in increasing u; pieces of zero length are left out (so
/// [−b, 0] is one piece, of period −1). Precondition: u0 < u1, both finite, u1 − u0 ≤ 3 W (the
/// renderers accept [−W, 2W]), width_mm positive and finite; else throws InvalidInputError.
[[nodiscard]] std::vector<FlatPeriodicPiece> flat_periodic_pieces(double u0, double u1,
                                                                  double width_mm);

}  // namespace colonflat::render
