// Checksums of bytes (zlib's CRC-32): to detect corrupt weights files and to tell whether an
// output folder was made from the same spec.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace glamr {

// CRC-32 of `size` bytes, continuing from `crc` (0 to start).
uint32_t Crc32(const void* data, size_t size, uint32_t crc = 0);
// Eight lower-case hex digits.
std::string Crc32Hex(uint32_t crc);

}  // namespace glamr
