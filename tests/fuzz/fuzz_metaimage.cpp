// libFuzzer target for read_metaimage: the input is a MetaImage header, with its data inline
// (LOCAL) or in "data.raw" beside it (a fixed file of 64 KiB, so .mhd-style inputs read data).
// Throwing colonflat::Error is a correct answer; any other exception or crash is not.
#include <string>

#include "core/common/errors.hpp"
#include "core/io/metaimage.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::string raw(64 * 1024, '\0');
  for (size_t n = 0; n < raw.size(); ++n) raw[n] = static_cast<char>(n * 7 + n / 256);
  colonflat::fuzz::write_input("data.raw", reinterpret_cast<const uint8_t*>(raw.data()),
                               raw.size());
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = colonflat::fuzz::write_input("input.mhd", data, size);
  try {
    colonflat::fuzz::check(colonflat::read_metaimage(path, colonflat::fuzz::limits()));
  } catch (const colonflat::Error&) {
  }
  return 0;
}
