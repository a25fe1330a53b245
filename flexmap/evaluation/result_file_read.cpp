#include <algorithm>
#include <deque>
#include <exception>
#include <future>
#include <optional>
#include <set>
#include <unordered_set>

#include "flexmap/core/error.h"
#include "flexmap/core/threading/parallel_for.h"
#include "flexmap/evaluation/result_file.h"
#include "flexmap/evaluation/result_file_parse.h"
#include "flexmap/io/json/json_stream.h"

namespace flexmap::evaluation {

static_assert(ReadSettings{}.max_frame_bytes == io::json::kMaxValueBytes);

namespace {

// The frames of one chunk parsed up to the first problem (if any): kept, or handed to a consumer
// (then only their keys are kept, for the duplicate check in file order).
struct ChunkFrames {
  std::vector<ResultFrame> frames;
  std::vector<std::string> keys;  // with a consumer: the keys of the frames it was given
  size_t first_index = 0;
  std::exception_ptr error;     // the problem of frame first_index + frames.size()
  std::string failed_identity;  // that frame's "<sample>/<view>" when it got that far
};

ChunkFrames parse_chunk(const io::json::ArrayChunk& chunk, const ResultMeta& meta, FileKind kind,
                        const std::string& source, FrameConsumer* consumer) {
  ChunkFrames out;
  out.first_index = chunk.first_index;
  for (size_t i = 0; i < chunk.spans.size(); ++i) {
    std::string identity;
    try {
      if (i == 0 && consumer) out.keys.reserve(chunk.spans.size());
      if (i == 0 && !consumer) out.frames.reserve(chunk.spans.size());
      io::json::Cursor c(chunk.element(i), chunk.offset(i));
      ResultFrame f = detail::parse_frame(c, meta, kind, source, chunk.first_index + i, &identity);
      if (consumer) {
        consumer->frame(f, chunk.first_index + i);
        out.keys.push_back(std::move(identity));
      } else {
        out.frames.push_back(std::move(f));
      }
    } catch (...) {
      out.error = std::current_exception();
      out.failed_identity = identity;
      break;
    }
  }
  return out;
}

// Walks the document, streams the frames through worker threads, keeps them in file order (or
// hands them to a consumer). With meta_only it stops once "meta" is read.
class DocumentReader {
 public:
  DocumentReader(io::json::Stream stream, FileKind kind, std::string source, int num_threads,
                 FrameConsumer* consumer = nullptr, bool meta_only = false)
      : stream_(std::move(stream)), kind_(kind), num_threads_(num_threads), consumer_(consumer), meta_only_(meta_only) {
    file_.source = std::move(source);
  }

  ResultFile read() {
    try {
      walk();
    } catch (const io::json::SyntaxError& e) {
      const auto [line, column] = stream_.line_column(e.offset);
      throw input_error(file_.source, "malformed JSON at line " + std::to_string(line) + ", column " +
                                          std::to_string(column) + ": " + e.message);
    }
    return std::move(file_);
  }

 private:
  const std::string& source() const { return file_.source; }

  // A captured value, syntax-checked, as a cursor over `text` (which must outlive it).
  io::json::Cursor captured(std::string& text) {
    stream_.peek();
    const uint64_t at = stream_.offset();
    text = stream_.capture_value();
    io::json::Cursor c(text, at);
    io::json::Cursor check = c;
    check.skip_value();
    if (!check.at_end()) check.fail("expected ',' or '}' after an object member");
    return c;
  }

  void walk() {
    if (stream_.peek() != '{') {
      std::string text;
      captured(text);  // malformed text reads as malformed
      if (!stream_.at_end()) throw io::json::SyntaxError(stream_.offset(), "unexpected text after the document");
      throw input_error(source(), "expected a JSON object with \"meta\" and \"frames\"");
    }
    stream_.expect('{', "expected '{'");
    bool have_meta = false, have_frames = false;
    std::optional<uint64_t> frames_at;  // "frames" before "meta": read after it
    std::set<std::string> keys;
    for (bool first = true;;) {
      const char c = stream_.peek();
      if (c == '}') {
        stream_.expect('}', "expected '}'");
        break;
      }
      if (!first) stream_.expect(',', c == '\0' ? "expected ',' or '}'" : "expected ',' or '}' after an object member");
      first = false;
      std::string text;
      io::json::Cursor k = captured(text);
      if (k.peek_type() != io::json::Type::kString) k.fail("expected a key (a string)");
      const std::string key = k.read_string();
      stream_.expect(':', "expected ':' after an object key");
      if (!keys.insert(key).second) throw input_error(source(), "duplicate key \"" + key + "\"");
      if (key == "meta") {
        std::string meta_text;
        io::json::Cursor m = captured(meta_text);
        file_.meta = detail::parse_meta(m, source() + ": meta");
        if (kind_ == FileKind::kGroundTruth && file_.meta.frame != CoordinateFrame::kView) {
          throw input_error(source() + ": meta.frame", "ground truth must be in the view frame");
        }
        have_meta = true;
        if (meta_only_) return;
      } else if (key == "frames") {
        have_frames = true;
        if (have_meta) {
          read_frames();
        } else {
          // Skipped by the structural scan only (no copy); read and checked after "meta".
          stream_.peek();
          frames_at = stream_.offset();
          stream_.skip_value();
        }
      } else {
        std::string skipped;
        captured(skipped);
      }
    }
    if (!stream_.at_end()) throw io::json::SyntaxError(stream_.offset(), "unexpected text after the document");
    if (!have_meta) throw input_error(source(), "missing \"meta\"");
    if (!have_frames) throw input_error(source(), "missing \"frames\"");
    if (frames_at) {
      stream_.seek(*frames_at);
      read_frames();
    }
  }

  void read_frames() {
    if (stream_.peek() != '[') {
      std::string text;
      captured(text);
      throw input_error(source() + ": frames", "expected a list");
    }
    if (consumer_) consumer_->begin(file_.meta, source());
    // Declared after what the workers read (meta, source), destroyed (joined) first.
    std::deque<std::future<ChunkFrames>> in_flight;
    const size_t max_in_flight = static_cast<size_t>(num_threads_) + 1;
    auto on_chunk = [&](io::json::ArrayChunk&& chunk) {
      if (num_threads_ <= 1) {
        merge(parse_chunk(chunk, file_.meta, kind_, source(), consumer_));
        return;
      }
      in_flight.push_back(std::async(std::launch::async, [this, c = std::move(chunk)] {
        return parse_chunk(c, file_.meta, kind_, source(), consumer_);
      }));
      while (in_flight.size() > max_in_flight) collect(in_flight);
    };
    try {
      stream_.stream_array(on_chunk);
    } catch (...) {
      if (chunk_failed_) throw;  // the first problem in file order; later chunks are only joined
      // A problem found by the scan comes after those of the chunks already cut.
      while (!in_flight.empty()) collect(in_flight);
      throw;
    }
    while (!in_flight.empty()) collect(in_flight);
  }

  void collect(std::deque<std::future<ChunkFrames>>& in_flight) {
    std::future<ChunkFrames> next = std::move(in_flight.front());
    in_flight.pop_front();
    merge(next.get());
  }

  // Appends a chunk's frames in order; throws its first problem (chunk_failed_ says so).
  void merge(ChunkFrames&& r) {
    chunk_failed_ = true;
    for (size_t i = 0; i < r.frames.size(); ++i) {
      ResultFrame& f = r.frames[i];
      check_unique(frame_key(f.sample, f.view), r.first_index + i);
      file_.frames.push_back(std::move(f));
    }
    for (size_t i = 0; i < r.keys.size(); ++i) check_unique(r.keys[i], r.first_index + i);
    if (r.error) {
      if (!r.failed_identity.empty()) check_unique(r.failed_identity, r.first_index + r.frames.size());
      std::rethrow_exception(r.error);
    }
    chunk_failed_ = false;
  }

  void check_unique(const std::string& key, size_t index) {
    if (!seen_.insert(key).second) {
      throw input_error(source() + ": frames[" + std::to_string(index) + "] (" + key + ")", "duplicate frame");
    }
  }

  io::json::Stream stream_;
  FileKind kind_;
  int num_threads_;
  FrameConsumer* consumer_;
  bool meta_only_;
  ResultFile file_;
  std::unordered_set<std::string> seen_;
  bool chunk_failed_ = false;
};

}  // namespace

std::string frame_key(const std::string& sample, const std::string& view) {
  return view.empty() ? sample : sample + "/" + view;
}

ResultFile read_result_file(const std::string& path, FileKind kind, const ReadSettings& options) {
  return DocumentReader(io::json::Stream::open_file(path, options.block_bytes, options.max_frame_bytes), kind, path,
                        threading::resolve_threads(options.num_threads))
      .read();
}

ResultMeta read_result_meta(const std::string& path, FileKind kind, const ReadSettings& options) {
  return DocumentReader(io::json::Stream::open_file(path, options.block_bytes, options.max_frame_bytes), kind, path, 1,
                        nullptr, true)
      .read()
      .meta;
}

ResultMeta stream_result_file(const std::string& path, FileKind kind, FrameConsumer& consumer,
                              const ReadSettings& options) {
  return DocumentReader(io::json::Stream::open_file(path, options.block_bytes, options.max_frame_bytes), kind, path,
                        threading::resolve_threads(options.num_threads), &consumer)
      .read()
      .meta;
}

ResultFile parse_result_text(std::string_view text, FileKind kind, const std::string& source,
                             const ReadSettings& options) {
  return DocumentReader(io::json::Stream::from_text(text, options.block_bytes, options.max_frame_bytes), kind, source,
                        threading::resolve_threads(options.num_threads))
      .read();
}

ResultFile parse_result_file(const nlohmann::json& json, FileKind kind, const std::string& source) {
  const std::string text = json.dump();
  ReadSettings options;
  options.num_threads = 1;
  return parse_result_text(text, kind, source, options);
}

}  // namespace flexmap::evaluation
