#include "server/store/content_version.hpp"

#include <openssl/evp.h>

#include "core/common/atomic_file.hpp"
#include "core/common/errors.hpp"

namespace colonflat::server {

std::string sha256_hex(std::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr) != 1)
    throw Error("SHA-256 failed");  // only without memory
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * length);
  for (unsigned int i = 0; i < length; ++i) {
    out.push_back(kHex[digest[i] >> 4]);
    out.push_back(kHex[digest[i] & 15]);
  }
  return out;
}

std::string study_content_version(const std::filesystem::path& study_dir,
                                  std::string_view renderer) {
  std::string text = read_file_bytes(study_dir / "study.json");
  text += '\n';
  text += renderer;
  return sha256_hex(text).substr(0, 16);
}

}  // namespace colonflat::server
