#pragma once
// SHA-256 (FIPS 180-4) for the dataset manifest: every file's digest, so a reader can tell a
// complete dataset from a truncated or altered one.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace fge::datasets {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t size);
  void update(std::string_view bytes) { update(bytes.data(), bytes.size()); }
  std::string hex_digest();  // finishes the hash; 64 lowercase hex digits

 private:
  void compress(const std::uint8_t* block);
  std::uint32_t state_[8];
  std::uint8_t buffer_[64];
  std::size_t buffered_ = 0;
  std::uint64_t total_bytes_ = 0;
};

std::string sha256_hex(std::string_view bytes);
// Throws fge::Error naming `path` when the file cannot be read.
std::string sha256_file(const std::string& path);

}  // namespace fge::datasets
