// libFuzzer target for read_flat_mesh: the input is a flat-<id>.ply file. Throwing
// colonflat::Error is a correct answer; any other exception or crash is not.
#include <cmath>
#include <cstdlib>

#include "core/common/errors.hpp"
#include "core/study/flat_mesh_file.hpp"
#include "tests/fuzz/fuzz_common.hpp"

namespace {

// A returned flat mesh must be consistent; anything else is a reader bug.
void check(const colonflat::FlatMeshFile& m) {
  const size_t n = m.position_lps.size();
  if (m.uv.size() != n || m.arclength_mm.size() != n || m.qc.size() != n || m.log_area.size() != n)
    std::abort();
  if (!(std::isfinite(m.width_mm) && std::isfinite(m.height_mm) && m.width_mm > 0 &&
        m.height_mm > 0))
    std::abort();
  for (size_t v = 0; v < n; ++v)
    if (!m.position_lps[v].allFinite() || !m.uv[v].allFinite() ||
        !std::isfinite(m.arclength_mm[v]) || !std::isfinite(m.qc[v]) ||
        !std::isfinite(m.log_area[v]))
      std::abort();
  for (const auto& t : m.triangles)
    for (int32_t i : t)
      if (i < 0 || static_cast<size_t>(i) >= n) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = colonflat::fuzz::write_input("flat.ply", data, size);
  try {
    check(colonflat::read_flat_mesh(path));
  } catch (const colonflat::Error&) {
  }
  return 0;
}
