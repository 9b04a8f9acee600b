#pragma once
// Guarded extrinsic edge flips: the output mesh's own faces are what the map is measured on,
// and a cap (an angle near 180°) is so thin that the O(h²) error of any discrete harmonic map
// can turn its image over. Flipping the edge opposite the wide angle removes the cap while
// moving the surface by less than the cap's height; flips that would fold the surface, bend it
// by more than a small tolerance, duplicate an edge or make a boundary chord are refused.
#include <vector>

#include "core/conformal/annulus.hpp"

namespace colonflat::conformal {

/// Whether flipping the edge of interior halfedge h — faces (a, b, c), (b, a, d) become
/// (d, c, a), (c, d, b) — is safe, and the smallest angle of the two new faces.
struct FlipCheck {
  bool safe = false;
  double new_min_angle = 0, old_min_angle = 0;
};
FlipCheck check_flip(const Annulus& annulus, int h);

/// Performs the flip (stale halfedges: call Annulus::rebuild before the next topological query).
void flip_edge(TriMesh& mesh, const Halfedges& he, int h);

/// Flips the edge opposite every angle above 160° where that is safe and improves the smallest
/// angle; returns the number of flips.
int flip_caps(Annulus& annulus);

}  // namespace colonflat::conformal
