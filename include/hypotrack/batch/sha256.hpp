#pragma once
// SHA-256 (FIPS 180-4), for input fingerprints (and reading checksums written before XXH3-128).
// Small and self-contained: the project has no crypto dependency and needs none beyond this.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace hypotrack::batch {

class Sha256 {
public:
  // The CPU's SHA instructions where it has them (x86 SHA-NI), else portable code; the same digest.
  explicit Sha256(bool use_hardware = true);
  static bool hardware_available();
  void update(const void* data, std::size_t size);
  void update(std::string_view text) { update(text.data(), text.size()); }
  std::string hex();   // finishes the hash; the object is spent afterwards

private:
  void blocks(const std::uint8_t* p, std::size_t count);
  void block(const std::uint8_t* p);   // portable
  std::array<std::uint32_t, 8> h_;
  bool hardware_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t total_ = 0;
};

std::string sha256_hex(std::string_view data);

}  // namespace hypotrack::batch
