// libFuzzer target for read_nifti: the input is a .nii file, or a .nii.gz when it starts with the
// gzip magic. Throwing colonflat::Error is a correct answer; any other exception or crash is not.
#include "core/common/errors.hpp"
#include "core/io/nifti.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool gz = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
  const auto path = colonflat::fuzz::write_input(gz ? "input.nii.gz" : "input.nii", data, size);
  try {
    colonflat::fuzz::check(colonflat::read_nifti(path, colonflat::fuzz::limits()));
  } catch (const colonflat::Error&) {
  }
  return 0;
}
