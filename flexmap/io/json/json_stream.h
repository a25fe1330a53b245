#pragma once
// Sequential reading of a large JSON document (a file or text in memory) in blocks, for documents
// whose bulk is one long array (result files: {"meta": {...}, "frames": [...]}, docs/evaluation.md).
// The top level is walked here with small captured values; the long array's elements are cut into
// chunks of whole elements by a structural scan (brackets and strings only, SSE2 where available)
// and handed out as text to be parsed elsewhere, in parallel, with json::Cursor. Memory: one block
// plus the chunks in flight, not the document. When a syntax error stops the array, the elements
// cut before it are handed out first, so that the caller can report problems in file order.
//
// Syntax errors are json::SyntaxError with the absolute byte offset; line_column() turns an offset
// into a 1-based line and column (by re-reading the source: only on the error path).
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "flexmap/io/json/json_cursor.h"

namespace flexmap::io::json {

// The longest single value the stream holds (an array element being cut, a captured value): far
// beyond any real one (a result frame of 50 predictions x 100 points is ~0.2 MB, a nuScenes record
// under 1 KB, a map-expansion layer element a few KB). Past it the stream stops with a SyntaxError
// at the value's start, before its buffer grows further: a file far larger than expected (or with
// a missing closing bracket or quote) cannot exhaust memory one value at a time.
constexpr size_t kMaxValueBytes = size_t{256} << 20;

// Read blocks, reused once a chunk is done with them: a fresh block for every 8 MiB of input
// would be page-faulted (and zeroed by the kernel) again each time.
class BlockPool {
 public:
  explicit BlockPool(size_t block_bytes) : block_(block_bytes) {}
  size_t block_bytes() const { return block_; }
  std::unique_ptr<char[]> take();
  void give(std::unique_ptr<char[]> block);

 private:
  size_t block_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<char[]>> free_;
};

// Whole elements of an array, cut from the document: element i of the chunk is
// text.substr(spans[i].first, spans[i].second - spans[i].first), at absolute offset
// base_offset + spans[i].first; it is element first_index + i of the array.
struct ArrayChunk {
  ArrayChunk() = default;
  ArrayChunk(ArrayChunk&&) = default;
  ArrayChunk& operator=(ArrayChunk&&) = default;
  ~ArrayChunk() {
    if (pool && text && capacity == pool->block_bytes()) pool->give(std::move(text));
  }

  std::unique_ptr<char[]> text;
  size_t capacity = 0;              // of text
  std::shared_ptr<BlockPool> pool;  // where text goes back to
  uint64_t base_offset = 0;
  size_t first_index = 0;
  std::vector<std::pair<size_t, size_t>> spans;

  std::string_view element(size_t i) const { return {text.get() + spans[i].first, spans[i].second - spans[i].first}; }
  uint64_t offset(size_t i) const { return base_offset + spans[i].first; }
};

class Stream {
 public:
  // Throws flexmap::Error (kInput) "<path>: cannot open file".
  static Stream open_file(const std::string& path, size_t block_bytes = size_t{8} << 20,
                          size_t max_value_bytes = kMaxValueBytes);
  // `text` must outlive the stream.
  static Stream from_text(std::string_view text, size_t block_bytes = size_t{8} << 20,
                          size_t max_value_bytes = kMaxValueBytes);

  Stream(Stream&&) noexcept;
  Stream& operator=(Stream&&) noexcept;
  ~Stream();

  // The next non-whitespace character, 0 at the end of the input (or a NUL byte: see at_end).
  char peek();
  // True when only whitespace is left.
  bool at_end();
  // Consumes `c` (after whitespace) or throws SyntaxError with `message`.
  void expect(char c, const char* message);
  // The text of the next value, delimited structurally: its syntax is checked by parsing the
  // returned text with Cursor(text, offset) where offset is offset() after peek().
  std::string capture_value();
  // Skips the next value the same way (nothing kept).
  void skip_value();
  // At '[' (after whitespace): cuts the array's elements into chunks of about the block size and
  // calls on_chunk for each, in order; consumes the closing ']'. Returns the number of elements.
  size_t stream_array(const std::function<void(ArrayChunk&&)>& on_chunk);
  // The absolute offset of the next unread byte.
  uint64_t offset() const;
  // Continues reading at an absolute offset (a file: seeks; text: jumps).
  void seek(uint64_t offset);
  // 1-based line and column (in bytes) of an absolute offset.
  std::pair<uint64_t, uint64_t> line_column(uint64_t offset);

  // Where the bytes come from (a file or text; json_stream.cpp).
  struct Source;

 private:
  Stream(std::unique_ptr<Source> source, size_t block_bytes, size_t max_value_bytes);
  // Reads more input after buf_[keep, len_), which is moved to the front of the buffer (keep <=
  // pos_; `keep` is updated to its new place). Returns false at the end of the input.
  bool fill(size_t& keep);
  // Skips whitespace; false at the end of the input.
  bool skip_ws();
  // Scans one value from pos_ structurally; with `out`, appends its bytes.
  void scan_value(std::string* out);
  [[noreturn]] void fail(const std::string& message) const;
  // A bracket at `at` (inside the buffer) opens a level past kMaxDepth.
  [[noreturn]] void fail_too_deep(const char* at) const;
  // The value starting at `value_offset` is longer than max_value_.
  [[noreturn]] void fail_too_long(uint64_t value_offset) const;

  std::unique_ptr<Source> source_;
  size_t block_;
  size_t max_value_;
  std::shared_ptr<BlockPool> pool_;
  std::unique_ptr<char[]> buf_;
  size_t cap_ = 0, len_ = 0, pos_ = 0;
  uint64_t buf_base_ = 0;  // absolute offset of buf_[0]
};

}  // namespace flexmap::io::json
