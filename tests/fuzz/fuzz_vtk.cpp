// libFuzzer target for read_mesh on VTK legacy POLYDATA (ASCII or binary).
#include "tests/fuzz/fuzz_mesh_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return colonflat::fuzz::read_mesh_input(data, size, "input.vtk");
}
