#pragma once
// Streaming reader of one nuScenes table (<root>/<version>/<table>.json: a JSON list of records):
// the list is cut into chunks of whole records (io::json::Stream), parsed on `threads` threads with
// io::json::Cursor, and each record handed to a row parser that keeps what it needs. No DOM is built,
// so the 2.63 M sample_data and ego_pose rows of v1.0-trainval (about 1.4 GB of JSON) pass through
// a few blocks of memory.
//
// Errors are flexmap::Error (kInput) "<file>: line L, column C: <problem>", where the problem is a
// syntax error (a truncated file: "unexpected end of input") or a field error
// ("record 12: field \"timestamp\": expected an integer").
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <future>
#include <string>
#include <vector>

#include "flexmap/data/nuscenes/token.h"
#include "flexmap/io/json/json_cursor.h"
#include "flexmap/io/json/json_stream.h"

namespace flexmap::data::nuscenes {

// Typed access to the members of one record. A value of the wrong type, a malformed token or a
// missing required member throws io::json::SyntaxError at the value (or the record) with the field named.
class RecordReader {
 public:
  RecordReader(io::json::Cursor& cursor, size_t index) : c_(cursor), index_(index), start_(cursor.offset()) {}

  // Calls on_key(key) for every member; on_key reads the value through the typed readers below
  // and returns true, or returns false to have the value skipped.
  template <class F> void members(F&& on_key) {
    if (c_.peek_type() != io::json::Type::kObject) fail_here("expected a record (an object)");
    c_.begin_object();
    for (bool first = true; c_.next_key(first, key_);) {
      if (!on_key(key_)) c_.skip_value();
    }
  }

  Token token();
  std::vector<Token> tokens();  // a list of tokens
  std::string string();
  int64_t integer();
  bool boolean();
  double number();
  std::vector<double> numbers(size_t expected);    // a list of `expected` numbers (0 = any)
  std::vector<std::vector<double>> number_rows();  // a list of lists of numbers (possibly empty)
  // Throws unless `seen`: "record N: missing field \"name\"".
  void require(bool seen, const char* name) const;
  size_t index() const { return index_; }
  uint64_t record_offset() const { return start_; }
  io::json::Cursor& cursor() { return c_; }
  [[noreturn]] void fail_here(const std::string& message) const;

 private:
  // "record N: field \"<key>\": <message>" at the absolute offset `at`.
  [[noreturn]] void fail_field(uint64_t at, const std::string& message) const;
  void expect(io::json::Type type, const char* what);
  io::json::Cursor& c_;
  size_t index_;
  uint64_t start_;
  std::string key_;
};

// Walks the members of the object at the stream's position (a map expansion file's top level):
// on_key(key) must consume the member's value from the stream; it returns false to stop early.
// A key given twice is a SyntaxError. `what` names the object in "expected <what>".
void walk_object(io::json::Stream& stream, const char* what, const std::function<bool(const std::string& key)>& on_key);
// Reads a string value at the stream's position (`name` words the error).
std::string read_string_value(io::json::Stream& stream, const char* name);

// Throws flexmap::Error "<path>: missing table ..." when the file does not exist.
void check_table_exists(const std::string& path);
// Turns a io::json::SyntaxError of `stream` into the flexmap::Error described above.
[[noreturn]] void throw_table_error(io::json::Stream& stream, const std::string& path, const io::json::SyntaxError& e);

// Reads the list at the stream's position (after whitespace; anything else is a SyntaxError):
// parse(reader, row) fills `row` and returns true to keep it. Kept rows come back in file order.
template <class Row, class Parse>
std::vector<Row> read_records(io::json::Stream& stream, const Parse& parse, int threads = 2) {
  std::vector<Row> rows;
  auto parse_chunk = [&parse](const io::json::ArrayChunk& chunk) {
    std::vector<Row> out;
    for (size_t i = 0; i < chunk.spans.size(); ++i) {
      io::json::Cursor c(chunk.element(i), chunk.offset(i));
      RecordReader r(c, chunk.first_index + i);
      Row row{};
      if (parse(r, row)) out.push_back(std::move(row));
    }
    return out;
  };
  auto append = [&rows](std::vector<Row>&& part) {
    rows.insert(rows.end(), std::make_move_iterator(part.begin()), std::make_move_iterator(part.end()));
  };
  if (stream.peek() != '[') {
    if (stream.at_end()) throw io::json::SyntaxError(stream.offset(), "unexpected end of input, expected a list");
    throw io::json::SyntaxError(stream.offset(), "expected a list of records");
  }
  std::deque<std::future<std::vector<Row>>> in_flight;
  std::exception_ptr parse_error;  // the first in file order (chunks are collected in order)
  auto collect = [&] {
    auto next = std::move(in_flight.front());
    in_flight.pop_front();
    try {
      auto part = next.get();
      if (!parse_error) append(std::move(part));
    } catch (...) {
      if (!parse_error) parse_error = std::current_exception();
    }
  };
  struct Stop {};  // ends the scan after a parse error
  try {
    stream.stream_array([&](io::json::ArrayChunk&& chunk) {
      if (threads <= 1) return append(parse_chunk(chunk));
      in_flight.push_back(
          std::async(std::launch::async, [&parse_chunk, c = std::move(chunk)] { return parse_chunk(c); }));
      while (in_flight.size() > static_cast<size_t>(threads)) collect();
      if (parse_error) throw Stop{};
    });
  } catch (const Stop&) {
  } catch (...) {
    // A scan error comes after the records cut before it: their problems come first.
    while (!in_flight.empty()) collect();
    if (parse_error) std::rethrow_exception(parse_error);
    throw;
  }
  while (!in_flight.empty()) collect();
  if (parse_error) std::rethrow_exception(parse_error);
  return rows;
}

// A whole table file: its one list of records (read_records).
template <class Row, class Parse>
std::vector<Row> read_table(const std::string& path, const Parse& parse, int threads = 2) {
  check_table_exists(path);
  io::json::Stream stream = io::json::Stream::open_file(path);
  try {
    std::vector<Row> rows = read_records<Row>(stream, parse, threads);
    if (!stream.at_end()) throw io::json::SyntaxError(stream.offset(), "unexpected text after the list");
    return rows;
  } catch (const io::json::SyntaxError& e) {
    throw_table_error(stream, path, e);
  }
}

}  // namespace flexmap::data::nuscenes
