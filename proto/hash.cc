#include "proto/hash.h"

#include <openssl/evp.h>

#include <bit>
#include <cstring>

#include "engine/common/check.h"

namespace vida::proto {

namespace {
std::string Hex(const unsigned char* d, unsigned n) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s(2 * n, '0');
  for (unsigned i = 0; i < n; ++i) {
    s[2 * i] = kDigits[d[i] >> 4];
    s[2 * i + 1] = kDigits[d[i] & 15];
  }
  return s;
}
}  // namespace

std::string Sha256Hex(const void* data, size_t size) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned n = 0;
  VIDA_CHECK(EVP_Digest(data, size, md, &n, EVP_sha256(), nullptr) == 1, "SHA-256 failed");
  return Hex(md, n);
}

std::string RecordHash(double dt, const std::vector<double>& samples) {
  static_assert(std::endian::native == std::endian::little, "vida assumes a little-endian host");
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  VIDA_CHECK(ctx != nullptr, "EVP_MD_CTX_new");
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  EVP_DigestUpdate(ctx, "vida-record-v1", 14);
  EVP_DigestUpdate(ctx, &dt, sizeof dt);
  EVP_DigestUpdate(ctx, samples.data(), samples.size() * sizeof(double));
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned n = 0;
  EVP_DigestFinal_ex(ctx, md, &n);
  EVP_MD_CTX_free(ctx);
  return Hex(md, n);
}

}  // namespace vida::proto
