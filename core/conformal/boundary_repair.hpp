#pragma once
// Mesh fixes, mostly at the boundary, made before solving so that no face of the map can
// collapse or fold. Every split is at an edge midpoint, so the surface is unchanged and only gets
// more vertices; flips are only made where they move the surface by a tiny fraction of an edge.
//  - Chords: an interior edge with both ends on the boundary would map onto the rectangle's edge
//    (both ends have v = 0 or v = H), collapsing or folding its faces; faces with all three
//    corners on one loop are the common case. Each chord is flipped away where that is safe, or
//    split, which gives every such face an interior vertex.
//  - Boundary slivers are removed (the only fix that drops input faces): fins, flaps of faces
//    with every corner on one loop, which the conformal map squeezes to nothing; and caps on the
//    boundary, whose apex lies almost on it.
//  - Caps (an angle above 160°) are flipped away (extrinsic_flips.hpp).
//  - Obtuse boundary corners: the angle opposite a boundary edge must be ≤ 90° in the intrinsic
//    Delaunay triangulation, or the edge's weight ½ cot α is negative and the Neumann problems
//    (the double covering, where the edge becomes interior) lose the maximum principle along the
//    boundary. Splitting the edge shrinks its diametral circle until the corner is acute.
#include "core/conformal/annulus.hpp"
#include "core/conformal/intrinsic_delaunay.hpp"

namespace colonflat::conformal {

struct RepairStats {
  int chords_split = 0, chords_flipped = 0;
  int caps_flipped = 0;
  int sliver_faces_trimmed = 0;
  int boundary_edges_split = 0;
  long flips = 0;
  int negative_weights_before = 0;  ///< interior edges with k < 0 in the input triangulation
};

/// Splits the longest edge of every face marked in `faces` at its midpoint (as many as are
/// independent in one round). Returns the number of splits.
int split_longest_edges(Annulus& annulus, const std::vector<char>& faces);

/// Repairs `annulus` in place and returns its intrinsic Delaunay triangulation (same vertices).
IntrinsicTriangulation repair_and_triangulate(Annulus& annulus, RepairStats& stats);

}  // namespace colonflat::conformal
