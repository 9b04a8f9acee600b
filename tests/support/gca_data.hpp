#pragma once
// The real colon surfaces in tests/data/gca (README.md there; CC BY 4.0, Gut Cell Atlas): each
// is a piece of a colon, cut between landmarks, in the source image's voxel units.
#include <array>

namespace colonflat::testing {

/// Every surface, in the README's order: four clean tubes, one genus-3 piece with a closed end,
/// one small tube.
inline constexpr std::array<const char*, 6> kGcaSurfaces = {
    "edin00020-descending-tube.vtk",
    "edin00020-rectum-sigmoid-genus3.vtk",
    "edin00020-hepatic-flexure-small-tube.vtk",
    "edin00060-descending-sigmoid-tube.vtk",
    "edin00060-ascending-tube.vtk",
    "edin00060-transverse-tube.vtk"};

}  // namespace colonflat::testing
