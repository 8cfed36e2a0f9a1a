// CRC-32 as used by MCAP (the zlib / IEEE 802.3 polynomial, reflected, 0xEDB88320).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace helmtune::mcap {

// Incremental CRC-32: update() any number of times, then value().
class Crc32 {
 public:
  void update(std::span<const std::uint8_t> bytes);
  void update(std::string_view bytes);
  std::uint32_t value() const { return ~state_; }

 private:
  std::uint32_t state_ = 0xFFFFFFFFu;
};

std::uint32_t crc32(std::span<const std::uint8_t> bytes);
std::uint32_t crc32(std::string_view bytes);

}  // namespace helmtune::mcap
