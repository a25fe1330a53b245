#include "flexmap/io/lz4_frame.h"

#include <memory>

#include <lz4frame.h>

#include "flexmap/core/error.h"

namespace flexmap::io {
namespace {

[[noreturn]] void fail(const std::string& message) { throw Error(ErrorKind::kInput, "LZ4 frame: " + message); }

}  // namespace

std::string lz4_frame_compress(const uint8_t* data, size_t size) {
  LZ4F_preferences_t prefs{};
  prefs.frameInfo.contentSize = size;
  prefs.frameInfo.contentChecksumFlag = LZ4F_contentChecksumEnabled;
  std::string out(LZ4F_compressFrameBound(size, &prefs), '\0');
  const size_t n = LZ4F_compressFrame(out.data(), out.size(), data, size, &prefs);
  if (LZ4F_isError(n)) throw runtime_error("LZ4 frame", LZ4F_getErrorName(n));
  out.resize(n);
  return out;
}

void lz4_frame_decompress(const uint8_t* src, size_t size, uint8_t* dst, size_t expected) {
  LZ4F_dctx* raw = nullptr;
  const size_t made = LZ4F_createDecompressionContext(&raw, LZ4F_VERSION);
  if (LZ4F_isError(made)) throw runtime_error("LZ4 frame", LZ4F_getErrorName(made));
  const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> ctx(raw, LZ4F_freeDecompressionContext);
  size_t in = 0, out = 0;
  for (;;) {
    size_t src_left = size - in, dst_left = expected - out;
    const size_t hint = LZ4F_decompress(ctx.get(), dst + out, &dst_left, src + in, &src_left, nullptr);
    if (LZ4F_isError(hint)) fail(LZ4F_getErrorName(hint));
    in += src_left;
    out += dst_left;
    if (hint == 0) break;  // the frame is complete
    if (src_left == 0 && dst_left == 0) {
      fail(in == size ? "the frame ends early (" + std::to_string(out) + " of " + std::to_string(expected) + " bytes)"
                      : "the frame holds more than the stated " + std::to_string(expected) + " bytes");
    }
  }
  if (out != expected) {
    fail("the frame holds " + std::to_string(out) + " bytes, the buffer states " + std::to_string(expected));
  }
  if (in != size) fail(std::to_string(size - in) + " bytes follow the frame");
}

}  // namespace flexmap::io
