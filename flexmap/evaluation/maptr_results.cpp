#include "flexmap/evaluation/maptr_results.h"

#include <cmath>
#include <set>
#include <unordered_set>

#include "flexmap/core/error.h"
#include "flexmap/core/text.h"
#include "flexmap/io/json/json_stream.h"

namespace flexmap::evaluation {
namespace {

using io::json::Cursor;
using io::json::Type;

// Fails with an input error at `where` unless the next value has type `t`.
void expect_type(Cursor& c, Type t, const std::string& where, const char* what) {
  const Type got = c.peek_type();
  if (got != t) throw input_error(where, std::string("expected ") + what + ", got " + io::json::type_name(got));
}

// One key of an object, refusing a key given twice.
void check_once(std::set<std::string>& seen, const std::string& key, const std::string& where) {
  if (!seen.insert(key).second) throw input_error(where, "duplicate key \"" + key + "\"");
}

// One entry of "vectors": its element in the project's ego frame.
ResultElement parse_vector(Cursor& c, const std::vector<std::string>& classes, const std::string& where) {
  expect_type(c, Type::kObject, where, "an object");
  ResultElement e;
  std::set<std::string> seen;
  bool have_pts = false, have_num = false, have_cls = false, have_score = false;
  int64_t pts_num = 0;
  c.begin_object();
  std::string key;
  for (bool first = true; c.next_key(first, key);) {
    check_once(seen, key, where);
    const std::string at = where + "." + key;
    if (key == "pts") {
      expect_type(c, Type::kArray, at, "a list of [x, y] points");
      c.begin_array();
      for (bool f = true; c.next_element(f);) {
        double x = 0, y = 0;
        if (!c.try_read_pair(x, y)) {
          throw input_error(at + "[" + std::to_string(e.points.size()) + "]", "expected a point [x, y] of two numbers");
        }
        if (!std::isfinite(x) || !std::isfinite(y)) {
          throw input_error(at + "[" + std::to_string(e.points.size()) + "]", "non-finite coordinate");
        }
        e.points.emplace_back(y, -x);  // MapTR's LiDAR axes (x right, y forward) -> x forward, y left
      }
      have_pts = true;
    } else if (key == "pts_num" || key == "type") {
      expect_type(c, Type::kNumber, at, "an integer");
      const io::json::Number n = c.read_number();
      if (!n.fits_int64) throw input_error(at, "expected an integer");
      if (key == "pts_num") {
        pts_num = n.integer;
        have_num = true;
      }
    } else if (key == "cls_name") {
      expect_type(c, Type::kString, at, "a class name");
      const std::string name = c.read_string();
      e.cls = -1;
      for (size_t k = 0; k < classes.size(); ++k) {
        if (classes[k] == name) e.cls = static_cast<int>(k);
      }
      if (e.cls < 0) throw input_error(at, "unknown class \"" + name + "\" (the evaluation's: " + join(classes) + ")");
      have_cls = true;
    } else if (key == "confidence_level") {
      expect_type(c, Type::kNumber, at, "a number");
      e.score = c.read_number().value;
      if (!std::isfinite(e.score)) throw input_error(at, "non-finite score");
      have_score = true;
    } else {
      c.skip_value();
    }
  }
  for (const auto& [have, name] : {std::pair{have_pts, "pts"}, std::pair{have_num, "pts_num"},
                                   std::pair{have_cls, "cls_name"}, std::pair{have_score, "confidence_level"}}) {
    if (!have) throw input_error(where, std::string("missing \"") + name + "\"");
  }
  if (e.points.size() < 2) throw input_error(where + ".pts", "needs at least 2 points");
  if (pts_num != static_cast<int64_t>(e.points.size())) {
    throw input_error(where + ".pts_num",
                      std::to_string(pts_num) + " but \"pts\" has " + std::to_string(e.points.size()) + " points");
  }
  return e;
}

// One entry of "results".
ResultFrame parse_result(Cursor& c, const std::vector<std::string>& classes, const std::string& where) {
  expect_type(c, Type::kObject, where, "an object with \"sample_token\" and \"vectors\"");
  ResultFrame f;
  std::set<std::string> seen;
  bool have_token = false, have_vectors = false;
  c.begin_object();
  std::string key;
  for (bool first = true; c.next_key(first, key);) {
    check_once(seen, key, where);
    const std::string named = have_token ? where + " (" + f.sample + ")" : where;
    if (key == "sample_token") {
      expect_type(c, Type::kString, named + ".sample_token", "a string");
      f.sample = c.read_string();
      if (f.sample.empty()) throw input_error(named + ".sample_token", "empty");
      have_token = true;
    } else if (key == "vectors") {
      expect_type(c, Type::kArray, named + ".vectors", "a list");
      c.begin_array();
      for (bool e = true; c.next_element(e);) {
        f.elements.push_back(parse_vector(c, classes, named + ": vectors[" + std::to_string(f.elements.size()) + "]"));
      }
      have_vectors = true;
    } else {
      c.skip_value();
    }
  }
  if (!have_token) throw input_error(where, "missing \"sample_token\"");
  if (!have_vectors) throw input_error(where + " (" + f.sample + ")", "missing \"vectors\"");
  return f;
}

// The next key of the top-level object (after its '{'): false at its closing '}' (consumed).
bool next_top_level_key(io::json::Stream& stream, bool& first, std::string& key) {
  if (stream.peek() == '}') {
    stream.expect('}', "expected '}'");
    return false;
  }
  if (!first) stream.expect(',', "expected ',' or '}' after an object member");
  first = false;
  stream.peek();
  const uint64_t at = stream.offset();
  const std::string text = stream.capture_value();
  Cursor k(text, at);
  if (k.peek_type() != Type::kString) k.fail("expected a key (a string)");
  key = k.read_string();
  stream.expect(':', "expected ':' after an object key");
  return true;
}

// A syntax error of `stream` as an input error naming `source`, the line and the column.
Error malformed(io::json::Stream& stream, const io::json::SyntaxError& e, const std::string& source) {
  const auto [line, column] = stream.line_column(e.offset);
  return input_error(source, "malformed JSON at line " + std::to_string(line) + ", column " + std::to_string(column) +
                                 ": " + e.message);
}

ResultFile read(io::json::Stream& stream, const std::vector<std::string>& classes, const std::string& source) {
  ResultFile out;
  out.source = source;
  out.meta.classes = classes;
  out.meta.frame = CoordinateFrame::kEgo;
  try {
    if (stream.peek() != '{') throw input_error(source, "expected a JSON object with \"results\" (MapTR)");
    stream.expect('{', "expected '{'");
    bool have_results = false;
    std::set<std::string> keys;
    std::unordered_set<std::string> tokens;
    std::string key;
    for (bool first = true; next_top_level_key(stream, first, key);) {
      check_once(keys, key, source);
      if (key != "results") {
        stream.skip_value();
        continue;
      }
      if (stream.peek() != '[') throw input_error(source + ": results", "expected a list");
      stream.stream_array([&](io::json::ArrayChunk&& chunk) {
        for (size_t i = 0; i < chunk.spans.size(); ++i) {
          Cursor c(chunk.element(i), chunk.offset(i));
          const std::string where = source + ": results[" + std::to_string(chunk.first_index + i) + "]";
          ResultFrame f = parse_result(c, classes, where);
          if (!tokens.insert(f.sample).second) {
            throw input_error(where, "sample_token " + f.sample + " given twice");
          }
          out.frames.push_back(std::move(f));
        }
      });
      have_results = true;
    }
    if (!stream.at_end()) throw io::json::SyntaxError(stream.offset(), "unexpected text after the document");
    if (!have_results) throw input_error(source, "missing \"results\"");
  } catch (const io::json::SyntaxError& e) {
    throw malformed(stream, e, source);
  }
  return out;
}

}  // namespace

const char* format_name(PredictionFormat format) {
  return format == PredictionFormat::kMapTR ? "MapTR nuscmap_results.json" : "FlexMap result file";
}

PredictionFormat prediction_format(const std::string& path) {
  io::json::Stream stream = io::json::Stream::open_file(path);
  bool frames = false, results = false;
  try {
    if (stream.peek() == '{') {
      stream.expect('{', "expected '{'");
      std::string key;
      for (bool first = true; next_top_level_key(stream, first, key);) {
        frames = frames || key == "frames";
        results = results || key == "results";
        stream.skip_value();
      }
    }
  } catch (const io::json::SyntaxError& e) {
    throw malformed(stream, e, path);
  }
  if (frames && !results) return PredictionFormat::kFlexMap;
  if (results && !frames) return PredictionFormat::kMapTR;
  throw input_error(
      path, std::string(frames ? "has both \"frames\" and \"results\"" : "has neither \"frames\" nor \"results\"") +
                ": not a FlexMap result file ({\"meta\", \"frames\"}, docs/design.md 4.1) nor MapTR's "
                "nuscmap_results.json ({\"meta\", \"results\"})");
}

ResultFile read_maptr_results(const std::string& path, const std::vector<std::string>& classes) {
  io::json::Stream stream = io::json::Stream::open_file(path);
  return read(stream, classes, path);
}

ResultFile parse_maptr_results(const std::string& text, const std::vector<std::string>& classes,
                               const std::string& source) {
  io::json::Stream stream = io::json::Stream::from_text(text);
  return read(stream, classes, source);
}

}  // namespace flexmap::evaluation
