#pragma once
// Shared by the mesh-reader fuzz targets: read the input as a mesh file named `name` (its
// extension picks the reader). Throwing colonflat::Error is a correct answer; a returned mesh
// must be a non-empty triangle mesh with finite points; anything else is a bug.
#include <cmath>
#include <cstdlib>

#include "core/common/errors.hpp"
#include "core/surface/mesh_io.hpp"
#include "tests/fuzz/fuzz_common.hpp"

namespace colonflat::fuzz {

inline void check(const SurfaceMesh& mesh) {
  if (mesh.n_faces() == 0) std::abort();
  for (auto f : mesh.faces())
    if (mesh.valence(f) != 3) std::abort();
  for (auto v : mesh.vertices())
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(mesh.point(v)[c])) std::abort();
}

inline int read_mesh_input(const uint8_t* data, size_t size, const char* name) {
  const auto path = write_input(name, data, size);
  try {
    check(read_mesh(path));
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace colonflat::fuzz
