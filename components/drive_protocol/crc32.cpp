#include "drive_protocol/crc32.hpp"

#include <array>

namespace pgpc::drive_protocol {
namespace {

/// table[b] = the CRC register after shifting the byte b through it eight times (reflected).
constexpr std::array<std::uint32_t, 256> make_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t b = 0; b < 256; ++b) {
    std::uint32_t r = b;
    for (int bit = 0; bit < 8; ++bit) r = (r & 1u) != 0 ? (r >> 1) ^ kCrc32Polynomial : r >> 1;
    table[b] = r;
  }
  return table;
}

constexpr std::array<std::uint32_t, 256> kTable = make_table();
static_assert(kTable[1] == 0x77073096u, "CRC-32 table: entry 1 of the reflected IEEE table");
static_assert(kTable[255] == 0x2D02EF8Du, "CRC-32 table: entry 255 of the reflected IEEE table");

}  // namespace

std::uint32_t crc32_update(std::uint32_t state, const std::uint8_t* data,
                           std::size_t size) noexcept {
  for (std::size_t i = 0; i < size; ++i) {
    state = kTable[(state ^ data[i]) & 0xFFu] ^ (state >> 8);
  }
  return state;
}

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept {
  return crc32_update(kCrc32Init, data, size) ^ kCrc32XorOut;
}

}  // namespace pgpc::drive_protocol
