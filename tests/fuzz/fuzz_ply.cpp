// libFuzzer target for read_mesh on PLY (ASCII or binary of either byte order): the input is a
// .ply file. Throwing colonflat::Error is a correct answer; any other exception or crash is not.
#include <cmath>
#include <cstdlib>

#include "core/common/errors.hpp"
#include "core/surface/mesh_io.hpp"
#include "tests/fuzz/fuzz_common.hpp"

namespace {

// A returned mesh must be a non-empty triangle mesh with finite points; anything else is a bug.
void check(const colonflat::SurfaceMesh& mesh) {
  if (mesh.n_faces() == 0) std::abort();
  for (auto f : mesh.faces())
    if (mesh.valence(f) != 3) std::abort();
  for (auto v : mesh.vertices())
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(mesh.point(v)[c])) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = colonflat::fuzz::write_input("input.ply", data, size);
  try {
    check(colonflat::read_mesh(path));
  } catch (const colonflat::Error&) {
  }
  return 0;
}
