#pragma once
// LZ4 frames (liblz4's frame API), the codec of Arrow's LZ4_FRAME body compression.
#include <cstddef>
#include <cstdint>
#include <string>

namespace flexmap::io {

// One LZ4 frame holding `data` (content size recorded, content checksum on).
std::string lz4_frame_compress(const uint8_t* data, size_t size);

// Decodes the one LZ4 frame in [src, src + size) into exactly `expected` bytes at dst. Throws
// flexmap::Error (kInput) when the frame is malformed, fails its checksum, ends early, holds more
// or fewer bytes than `expected`, or is followed by other bytes.
void lz4_frame_decompress(const uint8_t* src, size_t size, uint8_t* dst, size_t expected);

// LZ4 cannot expand data by more than about 255:1; a stated uncompressed length beyond this bound
// for `compressed` bytes is corrupt (checked before anything is allocated).
inline size_t lz4_max_expansion(size_t compressed) { return compressed * 256 + 1024; }

}  // namespace flexmap::io
