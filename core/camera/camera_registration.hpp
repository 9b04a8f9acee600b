#pragma once
// Camera registration (the paper, section 4.1): every point of the flattened colon is seen by
// the camera on the centerline nearest to it. Nearest in 3D alone goes wrong where two loops of
// the colon lie side by side (a wide loop's wall can be nearer to the axis of a narrow
// neighbour than to its own), so the search is confined to the stretch of centerline that the
// point's band of the rectangle matches.
#include <vector>

#include "core/centerline/centerline.hpp"
#include "core/conformal/conformal_map.hpp"

namespace colonflat {

struct CameraRegistrationOptions {
  /// Bands of the rectangle along v, in the map's v units scaled so that H = centerline length
  /// (i.e. v is mm). The band count is round(length / band_height_mm), at least 1 and at most
  /// one band per centerline sample.
  double band_height_mm = 10.0;
};

struct CameraRegistration {
  std::vector<float> arclength_mm;  ///< per vertex of map.mesh: arc length s of its camera
  /// Per band (band b holds v / H ∈ [b / N, (b + 1) / N)): the centerline arc length matched to
  /// it (nondecreasing).
  std::vector<double> band_arclength_mm;
};

/// Registers every vertex of the flat mesh to its nearest camera (a centerline sample).
/// The rectangle is divided into N bands along v; each band's 3D centroid (area-weighted over
/// the faces whose mean v falls in it) is matched to a centerline sample, the matched samples
/// nondecreasing along the bands and the sum of squared distances minimal (dynamic programming;
/// bands with no faces follow their neighbours). Band b's stretch is the samples half-way to
/// its neighbours' matches; a vertex of band b searches only the stretches of bands b − 1, b
/// and b + 1, so it never snaps to a camera in a neighbouring loop of the colon that happens
/// to be closer in 3D. Cost: O(faces + vertices · samples in three stretches + bands · samples).
///
/// Preconditions: `map` as conformal_flatten makes it (uv.size() == mesh.n_vertices(),
/// v ∈ [0, H], rectum at v = 0) and `centerline` its colon's, ordered rectum → cecum.
/// Throws InvalidInputError if the map has no faces, uv.size() differs from the vertex count,
/// a uv is not finite, the height is not finite and positive, the centerline is empty, or
/// band_height_mm is not finite and positive.
CameraRegistration register_cameras(const FlatMap& map, const Centerline& centerline,
                                    const CameraRegistrationOptions& options = {});

}  // namespace colonflat
