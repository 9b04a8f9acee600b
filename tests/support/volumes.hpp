#pragma once
// Small procedural volumes for I/O tests.
#include <cmath>

#include "core/io/volume.hpp"

namespace colonflat::testing {

/// A small oblique volume with a distinct value in every voxel (catches axis swaps and flips).
inline Volume make_test_volume(int64_t ni = 7, int64_t nj = 5, int64_t nk = 4) {
  VolumeGeometry g;
  g.dims = {ni, nj, nk};
  g.spacing = {0.7, 0.8, 1.25};
  g.origin = {-120.5, -88.25, 310.0};
  // A rotation about an oblique axis: a direction matrix that is not the identity.
  g.direction = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Volume v(g, int16_t{0});
  for (int64_t k = 0; k < nk; ++k)
    for (int64_t j = 0; j < nj; ++j)
      for (int64_t i = 0; i < ni; ++i)
        v.at(i, j, k) = static_cast<int16_t>(-1000 + 37 * i + 211 * j + 1009 * k);
  v.metadata().patient_id = "TEST0001";
  v.metadata().study_instance_uid = "1.2.826.0.1.3680043.10.1000.1";
  v.metadata().series_instance_uid = "1.2.826.0.1.3680043.10.1000.2";
  v.metadata().frame_of_reference_uid = "1.2.826.0.1.3680043.10.1000.3";
  v.metadata().series_description = "test volume";
  return v;
}

}  // namespace colonflat::testing
