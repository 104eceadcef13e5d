#pragma once
// CRC-32 of the drive link: the IEEE 802.3 CRC (as Ethernet, zlib and PNG use it).
//   polynomial 0x04C11DB7, processed bit-reflected (0xEDB88320), init 0xFFFFFFFF,
//   input and output reflected, final xor 0xFFFFFFFF; check value crc32("123456789") = 0xCBF43926.
// Table-driven, one byte per step; the 256-entry table is built at compile time.

#include <cstddef>
#include <cstdint>

namespace pgpc::drive_protocol {

inline constexpr std::uint32_t kCrc32Polynomial = 0xEDB88320u;  ///< 0x04C11DB7 reflected
inline constexpr std::uint32_t kCrc32Init = 0xFFFFFFFFu;
inline constexpr std::uint32_t kCrc32XorOut = 0xFFFFFFFFu;
inline constexpr std::uint32_t kCrc32Check = 0xCBF43926u;  ///< crc32 of the ASCII "123456789"

/// CRC-32 of `size` bytes at `data` (data may be null when size is 0).
std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept;

/// Incremental form: state = kCrc32Init, state = crc32_update(state, ...) per chunk, then
/// crc = state ^ kCrc32XorOut.
std::uint32_t crc32_update(std::uint32_t state, const std::uint8_t* data,
                           std::size_t size) noexcept;

}  // namespace pgpc::drive_protocol
