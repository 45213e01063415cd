#ifndef DEMOPLAN_COMMON_HASH_H_
#define DEMOPLAN_COMMON_HASH_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace demoplan {

// Incremental SHA-256 (OpenSSL). Hex digests are what the store uses for
// content hashes and cache keys.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void Update(const void* data, std::size_t size);
  void Update(std::string_view text) { Update(text.data(), text.size()); }
  // Length-prefixed, so that ("ab","c") and ("a","bc") hash differently.
  void UpdateField(std::string_view text);
  void UpdateU64(std::uint64_t value);
  std::string HexDigest();  // finishes the hash

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string Sha256Hex(std::string_view data);
// Hex SHA-256 of a whole file; throws InputError when it cannot be read.
std::string Sha256File(const std::string& path);

// Canonical JSON: object keys sorted, no white space, numbers in their
// shortest round-trip form. The same values always give the same text.
std::string CanonicalJson(const nlohmann::json& value);

}  // namespace demoplan

#endif  // DEMOPLAN_COMMON_HASH_H_
