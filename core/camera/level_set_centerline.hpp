#pragma once
// A centerline for meshes that come without a CT (a surface file flattened on its own): the
// conformal map's v is harmonic, so its level sets are single loops around the colon, close to
// its cross-sections, and their centroids trace the central path.
#include "core/centerline/centerline.hpp"
#include "core/conformal/conformal_map.hpp"

namespace colonflat {

/// The central path of a flattened tube from the map alone (for meshes without a CT): the
/// centroids of the level sets v = const of the map (loops around the colon), lightly smoothed
/// (a Gaussian of σ a quarter of the median loop radius, which damps the wobble of the loops at
/// haustral folds and moves the path by well under a millimetre at a colon's flexures).
/// Shapes: map.uv.size() == map.mesh.n_vertices(); the map's height may be in any unit (only
/// v / H matters). Returns a Centerline from v = 0 (rectum) to v = H, uniformly resampled every
/// `sample_spacing_mm` (3D arc length; the actual spacing is length / round(length / spacing),
/// so that the last sample lies on the cecum end's loop), with radius = mean distance from the
/// centroid to its level loop (length-weighted). A map whose loops all share one centroid (a
/// planar ring) gives a single sample. Cost: O(faces + level crossings), a few sweeps.
/// Throws InvalidInputError if the map is empty/inconsistent (no faces, uv.size() differs from
/// the vertex count, a non-finite uv, v constant over the faces, height not finite and
/// positive) or the spacing is not finite and positive (or so small that the path would need
/// more than 10^7 samples).
Centerline centerline_from_flat_map(const FlatMap& map, double sample_spacing_mm = 1.0);

}  // namespace colonflat
