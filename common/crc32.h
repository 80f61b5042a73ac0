#pragma once
// CRC-32 (IEEE 802.3, the polynomial zlib uses), so that Python readers can check a model file
// with zlib.crc32 from the standard library.
#include <cstddef>
#include <cstdint>

namespace aam25d {

uint32_t crc32Update(uint32_t crc, const void* data, size_t size);
inline uint32_t crc32(const void* data, size_t size) { return crc32Update(0, data, size); }

}  // namespace aam25d
