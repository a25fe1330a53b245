#include "flexmap/io/json/json_stream.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "flexmap/core/error.h"

namespace flexmap::io::json {

namespace {

inline bool is_ws(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

// Line and column of `offset` given the number of newlines before it and the offset just after
// the last of them.
std::pair<uint64_t, uint64_t> to_line_column(uint64_t newlines, uint64_t line_start, uint64_t offset) {
  return {newlines + 1, offset - line_start + 1};
}

// The state of the structural scan of one value, kept across blocks.
struct ScanState {
  enum class Kind { kContainer, kString, kScalar } kind = Kind::kContainer;
  int depth = 0;  // open containers
  bool in_string = false;
  bool escape = false;  // the previous byte was a backslash inside a string
};

ScanState start_scan(char c) {
  ScanState s;
  if (c == '{' || c == '[') {
    s.kind = ScanState::Kind::kContainer;
  } else if (c == '"') {
    s.kind = ScanState::Kind::kString;
  } else {
    s.kind = ScanState::Kind::kScalar;
  }
  return s;
}

// Advances `p` over the value; true when it is complete (p just after it), false when [p, end) ran
// out first. `too_deep` is called with the position of a bracket past kMaxDepth.
template <typename TooDeep> bool scan(const char*& p, const char* end, ScanState& s, TooDeep&& too_deep) {
  if (s.kind == ScanState::Kind::kScalar) {
    while (p != end && !is_ws(*p) && *p != ',' && *p != ']' && *p != '}' && *p != ':') ++p;
    return p != end;
  }
  if (s.kind == ScanState::Kind::kString && !s.in_string && s.depth == 0) {
    s.in_string = true;  // the opening quote
    ++p;
  }
  for (;;) {
    if (s.in_string) {
      while (p != end) {
        const char c = *p++;
        if (s.escape) {
          s.escape = false;
        } else if (c == '\\') {
          s.escape = true;
        } else if (c == '"') {
          s.in_string = false;
          break;
        }
      }
      if (s.in_string) return false;
      if (s.depth == 0) return true;
      continue;
    }
#ifdef __SSE2__
    // 16 bytes at a time while the block has no quote and cannot close the value.
    // Counts come from _mm_sad_epu8 over 0/1 bytes (no popcnt in baseline x86-64).
    const __m128i quote = _mm_set1_epi8('"'), lower = _mm_set1_epi8(0x20), one = _mm_set1_epi8(1);
    const __m128i open = _mm_set1_epi8('{'), close = _mm_set1_epi8('}');  // '[' | 0x20 == '{'
    const __m128i zero = _mm_setzero_si128();
    auto count = [&](__m128i eq) {
      const __m128i sums = _mm_sad_epu8(_mm_and_si128(eq, one), zero);
      return _mm_cvtsi128_si32(sums) + _mm_extract_epi16(sums, 4);
    };
    while (end - p >= 16) {
      const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
      const __m128i v20 = _mm_or_si128(v, lower);
      if (_mm_movemask_epi8(_mm_cmpeq_epi8(v, quote)) != 0) break;
      const int c = count(_mm_cmpeq_epi8(v20, close));
      const int o = count(_mm_cmpeq_epi8(v20, open));
      if (s.depth - c <= 0 || s.depth + o > kMaxDepth) break;
      s.depth += o - c;
      p += 16;
    }
#endif
    if (p == end) return false;
    const char* stop = p + std::min<std::ptrdiff_t>(16, end - p);
    while (p != stop) {
      const char c = *p++;
      if (c == '"') {
        s.in_string = true;
        break;
      }
      if ((c | 0x20) == '{') {
        if (++s.depth > kMaxDepth) too_deep(p - 1);
      } else if ((c | 0x20) == '}') {
        if (--s.depth == 0) return true;
      }
    }
  }
}

}  // namespace

struct Stream::Source {
  virtual ~Source() = default;
  virtual size_t read(char* dst, size_t n) = 0;
  virtual void seek(uint64_t offset) = 0;
  virtual std::pair<uint64_t, uint64_t> line_column(uint64_t offset) = 0;
};

namespace {

class FileSource : public Stream::Source {
 public:
  explicit FileSource(std::string path) : path_(std::move(path)), file_(std::fopen(path_.c_str(), "rb")) {
    if (file_ == nullptr) throw input_error(path_, std::string("cannot open file (") + std::strerror(errno) + ")");
  }
  ~FileSource() override { std::fclose(file_); }
  size_t read(char* dst, size_t n) override {
    const size_t got = std::fread(dst, 1, n, file_);
    if (got < n && std::ferror(file_))
      throw input_error(path_, std::string("read error (") + std::strerror(errno) + ")");
    return got;
  }
  void seek(uint64_t offset) override {
    if (fseeko(file_, static_cast<off_t>(offset), SEEK_SET) != 0) throw input_error(path_, "cannot seek");
  }
  std::pair<uint64_t, uint64_t> line_column(uint64_t offset) override {
    FILE* f = std::fopen(path_.c_str(), "rb");
    if (f == nullptr) return {0, offset + 1};
    std::vector<char> block(size_t{1} << 20);
    uint64_t at = 0, newlines = 0, line_start = 0;
    while (at < offset) {
      const size_t want = static_cast<size_t>(std::min<uint64_t>(block.size(), offset - at));
      const size_t got = std::fread(block.data(), 1, want, f);
      if (got == 0) break;
      for (size_t i = 0; i < got; ++i) {
        if (block[i] == '\n') {
          ++newlines;
          line_start = at + i + 1;
        }
      }
      at += got;
    }
    std::fclose(f);
    return to_line_column(newlines, line_start, offset);
  }

 private:
  std::string path_;
  FILE* file_;
};

class TextSource : public Stream::Source {
 public:
  explicit TextSource(std::string_view text) : text_(text) {}
  size_t read(char* dst, size_t n) override {
    const size_t got = std::min(n, text_.size() - at_);
    std::memcpy(dst, text_.data() + at_, got);
    at_ += got;
    return got;
  }
  void seek(uint64_t offset) override { at_ = static_cast<size_t>(std::min<uint64_t>(offset, text_.size())); }
  std::pair<uint64_t, uint64_t> line_column(uint64_t offset) override {
    const size_t end = static_cast<size_t>(std::min<uint64_t>(offset, text_.size()));
    uint64_t newlines = 0, line_start = 0;
    for (size_t i = 0; i < end; ++i) {
      if (text_[i] == '\n') {
        ++newlines;
        line_start = i + 1;
      }
    }
    return to_line_column(newlines, line_start, offset);
  }

 private:
  std::string_view text_;
  size_t at_ = 0;
};

}  // namespace

std::unique_ptr<char[]> BlockPool::take() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!free_.empty()) {
      auto block = std::move(free_.back());
      free_.pop_back();
      return block;
    }
  }
  return std::unique_ptr<char[]>(new char[block_]);
}

void BlockPool::give(std::unique_ptr<char[]> block) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (free_.size() < 8) free_.push_back(std::move(block));
}

Stream::Stream(std::unique_ptr<Source> source, size_t block_bytes, size_t max_value_bytes)
    : source_(std::move(source)),
      block_(std::max<size_t>(block_bytes, 64)),
      max_value_(max_value_bytes),
      pool_(std::make_shared<BlockPool>(block_)) {}
Stream::Stream(Stream&&) noexcept = default;
Stream& Stream::operator=(Stream&&) noexcept = default;
Stream::~Stream() = default;

Stream Stream::open_file(const std::string& path, size_t block_bytes, size_t max_value_bytes) {
  return Stream(std::make_unique<FileSource>(path), block_bytes, max_value_bytes);
}

Stream Stream::from_text(std::string_view text, size_t block_bytes, size_t max_value_bytes) {
  return Stream(std::make_unique<TextSource>(text), block_bytes, max_value_bytes);
}

void Stream::fail_too_long(uint64_t value_offset) const {
  const std::string limit = max_value_ % (size_t{1} << 20) == 0 ? std::to_string(max_value_ >> 20) + " MiB"
                                                                : std::to_string(max_value_) + " bytes";
  throw SyntaxError(value_offset, "a single value longer than " + limit +
                                      " (json::kMaxValueBytes): far larger than expected, or unterminated");
}

uint64_t Stream::offset() const { return buf_base_ + pos_; }

void Stream::fail(const std::string& message) const { throw SyntaxError(offset(), message); }

void Stream::fail_too_deep(const char* at) const {
  throw SyntaxError(buf_base_ + static_cast<uint64_t>(at - buf_.get()),
                    "nesting deeper than " + std::to_string(kMaxDepth) + " levels");
}

bool Stream::fill(size_t& keep) {
  const size_t kept = len_ - keep;
  if (kept > max_value_) fail_too_long(buf_base_ + keep);
  if (cap_ == 0 || cap_ < kept + block_ / 2) {
    // Too little room left to read into: a bigger buffer (geometric, for one huge value, but not
    // much past the longest value allowed).
    const size_t cap = std::max(std::min(std::max(2 * cap_, kept + block_), max_value_ + block_), kept + block_ / 2);
    std::unique_ptr<char[]> bigger(cap == block_ ? pool_->take() : std::unique_ptr<char[]>(new char[cap]));
    if (kept > 0) std::memcpy(bigger.get(), buf_.get() + keep, kept);
    buf_ = std::move(bigger);
    cap_ = cap;
  } else if (keep > 0 && kept > 0) {
    std::memmove(buf_.get(), buf_.get() + keep, kept);
  }
  buf_base_ += keep;
  pos_ -= keep;
  len_ = kept;
  keep = 0;
  const size_t got = source_->read(buf_.get() + len_, cap_ - len_);
  len_ += got;
  return got > 0;
}

bool Stream::skip_ws() {
  for (;;) {
    while (pos_ != len_ && is_ws(buf_[pos_])) ++pos_;
    if (pos_ != len_) return true;
    size_t keep = pos_;
    if (!fill(keep)) return false;
  }
}

char Stream::peek() { return skip_ws() ? buf_[pos_] : '\0'; }

bool Stream::at_end() { return !skip_ws(); }

void Stream::expect(char c, const char* message) {
  if (!skip_ws()) fail(std::string("unexpected end of input; ") + message);
  if (buf_[pos_] != c) fail(message);
  ++pos_;
}

void Stream::scan_value(std::string* out) {
  if (!skip_ws()) fail("unexpected end of input; expected a value");
  const char first = buf_[pos_];
  if (first == ',' || first == ']' || first == '}' || first == ':') fail("expected a value");
  ScanState s = start_scan(first);
  auto too_deep = [this](const char* at) { fail_too_deep(at); };
  for (;;) {
    const char* start = buf_.get() + pos_;
    const char* p = start;
    const bool done = scan(p, buf_.get() + len_, s, too_deep);
    if (out != nullptr) out->append(start, p);
    pos_ = static_cast<size_t>(p - buf_.get());
    if (out != nullptr && out->size() > max_value_) fail_too_long(offset() - out->size());
    if (done) return;
    size_t keep = pos_;
    if (!fill(keep)) {
      if (s.kind == ScanState::Kind::kScalar) return;  // a literal at the very end
      fail("unexpected end of input inside a value");
    }
  }
}

std::string Stream::capture_value() {
  std::string out;
  scan_value(&out);
  return out;
}

void Stream::skip_value() { scan_value(nullptr); }

size_t Stream::stream_array(const std::function<void(ArrayChunk&&)>& on_chunk) {
  expect('[', "expected '['");
  ArrayChunk chunk;
  size_t count = 0;
  // Hands out the pending elements; `chunk` is fresh before on_chunk runs (if it throws, nothing
  // is handed out twice), and the handed-out chunk gives its block back to the pool when done.
  auto hand_out = [&](ArrayChunk& pending) {
    ArrayChunk out = std::move(pending);
    pending = ArrayChunk();
    pending.first_index = count;
    on_chunk(std::move(out));
  };
  // Reads more input keeping buf_[keep, len_) (`keep` is updated to its new place). Complete
  // elements are handed out first: the buffer goes with them, the kept bytes start a new one.
  auto more = [&](size_t& keep) {
    if (!chunk.spans.empty()) {
      const size_t kept = len_ - keep;
      const size_t cap = std::max(block_, kept + block_ / 2);
      std::unique_ptr<char[]> next(cap == block_ ? pool_->take() : std::unique_ptr<char[]>(new char[cap]));
      std::memcpy(next.get(), buf_.get() + keep, kept);
      chunk.text = std::move(buf_);
      chunk.capacity = cap_;
      chunk.pool = pool_;
      chunk.base_offset = buf_base_;
      buf_ = std::move(next);
      cap_ = cap;
      buf_base_ += keep;
      pos_ -= keep;
      len_ = kept;
      keep = 0;
      hand_out(chunk);
    }
    return fill(keep);
  };
  // The pending elements copied out (the buffer still holds what follows them), handed out.
  auto flush = [&] {
    if (chunk.spans.empty()) return;
    const size_t begin = chunk.spans.front().first, end = chunk.spans.back().second;
    chunk.text.reset(new char[end - begin]);
    chunk.capacity = end - begin;
    std::memcpy(chunk.text.get(), buf_.get() + begin, end - begin);
    for (auto& span : chunk.spans) {
      span.first -= begin;
      span.second -= begin;
    }
    chunk.base_offset = buf_base_ + begin;
    hand_out(chunk);
  };
  auto ws = [&]() {
    for (;;) {
      while (pos_ != len_ && is_ws(buf_[pos_])) ++pos_;
      if (pos_ != len_) return true;
      size_t keep = pos_;
      if (!more(keep)) return false;
    }
  };
  auto too_deep = [this](const char* at) { fail_too_deep(at); };
  if (!ws()) fail("unexpected end of input; expected a value or ']'");
  if (buf_[pos_] == ']') {
    ++pos_;
    return 0;
  }
  try {
    for (;;) {
      // One element.
      if (!ws()) fail("unexpected end of input; expected a value");
      if (buf_[pos_] == ',' || buf_[pos_] == ']') fail("expected a value");
      size_t element_start = pos_;
      ScanState s = start_scan(buf_[pos_]);
      for (;;) {
        const char* p = buf_.get() + pos_;
        const bool done = scan(p, buf_.get() + len_, s, too_deep);
        pos_ = static_cast<size_t>(p - buf_.get());
        if (pos_ - element_start > max_value_) fail_too_long(buf_base_ + element_start);
        if (done) break;
        if (!more(element_start)) {
          if (s.kind == ScanState::Kind::kScalar) break;
          fail("unexpected end of input inside an array element");
        }
      }
      chunk.spans.emplace_back(element_start, pos_);
      ++count;
      // The separator.
      if (!ws()) fail("unexpected end of input; expected ',' or ']'");
      const char c = buf_[pos_];
      if (c == ']') {
        ++pos_;
        break;
      }
      if (c != ',') fail("expected ',' or ']' after an array element");
      ++pos_;
      if (!ws()) fail("unexpected end of input; expected a value");
      if (buf_[pos_] == ']') fail("expected a value after ','");
    }
  } catch (const SyntaxError&) {
    // The elements cut before the problem go out first: one of them may hold an earlier one.
    const auto problem = std::current_exception();
    flush();
    std::rethrow_exception(problem);
  }
  flush();
  return count;
}

void Stream::seek(uint64_t offset) {
  source_->seek(offset);
  buf_base_ = offset;
  pos_ = len_ = 0;
}

std::pair<uint64_t, uint64_t> Stream::line_column(uint64_t offset) { return source_->line_column(offset); }

}  // namespace flexmap::io::json
