// CRC-32 (IEEE 802.3): the checksum of journal frames and of each job's row in a results file.
#pragma once

#include <cstddef>
#include <cstdint>

namespace oddsweep {

/// CRC-32 of `n` bytes, continuing from `crc` (the CRC of the bytes before; 0 to start).
std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc = 0);

}  // namespace oddsweep
