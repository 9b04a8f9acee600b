// libFuzzer target for the multipart/related parser (WADO-RS bodies come from a remote PACS).
// The input's first line is the Content-Type, the rest the body. InvalidInputError is a correct
// answer; any other exception, a crash, or a part outside the body is not.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/common/errors.hpp"
#include "server/dicomweb/multipart.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const size_t eol = input.find('\n');
  if (eol == std::string_view::npos) return 0;
  const std::string_view body = input.substr(eol + 1);
  try {
    const std::string boundary = colonflat::server::multipart_boundary(input.substr(0, eol));
    for (const auto& part : colonflat::server::parse_multipart(body, boundary))
      if (part.body.data() < body.data() ||
          part.body.data() + part.body.size() > body.data() + body.size())
        std::abort();
  } catch (const colonflat::InvalidInputError&) {
  }
  return 0;
}
