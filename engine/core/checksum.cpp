#include "checksum.hpp"

#include <array>

namespace oddsweep {

// Reflected, polynomial 0xEDB88320; crc32("123456789") = 0xCBF43926. Eight bytes a step
// ("slicing by 8"): table k holds the CRC of a byte followed by k zero bytes, so the eight
// lookups of a step are independent and a row's checksum is not a chain of one lookup a byte
// (a merge checks and writes one per job).
std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc) {
  using Table = std::array<std::uint32_t, 256>;
  static const auto tables = [] {
    std::array<Table, 8> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (std::size_t k = 1; k < t.size(); ++k) {
      for (std::uint32_t i = 0; i < 256; ++i) {
        t[k][i] = (t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xFFu];
      }
    }
    return t;
  }();
  const auto* bytes = static_cast<const unsigned char*>(data);
  const auto word = [](const unsigned char* p) {  // little-endian, whatever the machine's order
    return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
           static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
  };
  const Table* t = tables.data();
  std::uint32_t c = crc ^ 0xFFFFFFFFu;
  for (; n >= 8; n -= 8, bytes += 8) {
    const std::uint32_t lo = word(bytes) ^ c;
    const std::uint32_t hi = word(bytes + 4);
    c = t[7][lo & 0xFFu] ^ t[6][(lo >> 8) & 0xFFu] ^ t[5][(lo >> 16) & 0xFFu] ^ t[4][lo >> 24] ^
        t[3][hi & 0xFFu] ^ t[2][(hi >> 8) & 0xFFu] ^ t[1][(hi >> 16) & 0xFFu] ^ t[0][hi >> 24];
  }
  for (; n > 0; --n, ++bytes) c = t[0][(c ^ *bytes) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

}  // namespace oddsweep
