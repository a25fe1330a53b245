#include <algorithm>
#include <cmath>
#include <deque>
#include <future>
#include <ostream>

#include "flexmap/core/atomic_file.h"
#include "flexmap/core/error.h"
#include "flexmap/core/threading/parallel_for.h"
#include "flexmap/evaluation/result_file.h"
#include "flexmap/io/json/json_cursor.h"
#include "flexmap/io/json/json_number.h"

namespace flexmap::evaluation {

namespace {

// Appends one JSON number; `where` names the place of a non-finite value.
template <typename Where> void number(std::string& out, double v, Where&& where) {
  if (!std::isfinite(v)) throw input_error(where(), "cannot write a non-finite number (" + std::to_string(v) + ")");
  io::json::append_double(out, v);
}

void string(std::string& out, const std::string& s, const std::string& where) {
  if (!io::json::valid_utf8(s)) throw input_error(where, "string is not valid UTF-8");
  out += '"';
  io::json::append_escaped(out, s);
  out += '"';
}

template <typename Where> void numbers(std::string& out, std::initializer_list<double> values, Where&& where) {
  out += '[';
  bool first = true;
  for (const double v : values) {
    if (!first) out += ", ";
    first = false;
    number(out, v, where);
  }
  out += ']';
}

template <typename Where> void pose(std::string& out, const geometry::Rigid3& pose, Where&& where) {
  const Eigen::Vector4d q = pose.quaternion_wxyz();
  out += "{\"rotation\": ";
  numbers(out, {q[0], q[1], q[2], q[3]}, where);
  out += ", \"translation\": ";
  numbers(out, {pose.translation.x(), pose.translation.y(), pose.translation.z()}, where);
  out += '}';
}

void append_frame(std::string& out, const ResultFrame& f, size_t index, FileKind kind, CoordinateFrame frame,
                  const std::string& source) {
  auto where = [&] { return source + ": frames[" + std::to_string(index) + "] (" + frame_key(f.sample, f.view) + ")"; };
  out += "{\"sample\": ";
  string(out, f.sample, where());
  if (frame == CoordinateFrame::kView) {
    out += ", \"view\": ";
    string(out, f.view, where());
  }
  out += ", \"elements\": [";
  for (size_t j = 0; j < f.elements.size(); ++j) {
    const ResultElement& e = f.elements[j];
    auto element_where = [&] { return where() + ": elements[" + std::to_string(j) + "]"; };
    out += j ? ", {\"class\": " : "{\"class\": ";
    io::json::append_int(out, e.cls);
    if (kind == FileKind::kPredictions) {
      out += ", \"score\": ";
      number(out, e.score, element_where);
    }
    out += ", \"points\": [";
    for (size_t k = 0; k < e.points.size(); ++k) {
      out += k ? ", [" : "[";
      number(out, e.points[k].x(), element_where);
      out += ", ";
      number(out, e.points[k].y(), element_where);
      out += ']';
    }
    out += "]}";
  }
  out += ']';
  if (f.camera) {
    const auto& k = f.camera->intrinsics;
    out += ", \"camera\": {\"intrinsics\": [";
    numbers(out, {k.fx, 0.0, k.cx}, where);
    out += ", ";
    numbers(out, {0.0, k.fy, k.cy}, where);
    out += ", ";
    numbers(out, {0.0, 0.0, 1.0}, where);
    out += "], \"image_size\": ";
    numbers(out, {k.height, k.width}, where);
    out += ", \"sensor2ego\": ";
    pose(out, f.camera->cam_to_ego, where);
    out += '}';
  }
  if (f.ego_pose) {
    out += ", \"ego_pose\": ";
    pose(out, *f.ego_pose, where);
  }
  if (!f.scene.empty()) {
    out += ", \"scene\": ";
    string(out, f.scene, where());
  }
  if (f.timestamp) {
    out += ", \"timestamp\": ";
    io::json::append_int(out, *f.timestamp);
  }
  if (!f.image.empty()) {
    out += ", \"image\": ";
    string(out, f.image, where());
  }
  out += '}';
}

std::string meta_text(const ResultMeta& meta, const std::string& source) {
  std::string out = "{\"bev_range\": [";
  for (size_t i = 0; i < meta.bev_range.size(); ++i) {
    if (i) out += ", ";
    number(out, meta.bev_range[i], [&] { return source + ": meta.bev_range"; });
  }
  out += "], \"classes\": [";
  for (size_t i = 0; i < meta.classes.size(); ++i) {
    if (i) out += ", ";
    string(out, meta.classes[i], source + ": meta.classes");
  }
  out += "], \"frame\": ";
  out += meta.frame == CoordinateFrame::kView ? "\"view\"" : "\"ego\"";
  out += ", \"units\": ";
  string(out, meta.units, source + ": meta.units");
  out += '}';
  return out;
}

// Frames [begin, end) as text, each on its own line ("\n  " before every frame but the first of
// the file, which follows "[\n  ").
std::string frames_text(const ResultFile& file, FileKind kind, size_t begin, size_t end, const std::string& source) {
  std::string out;
  out.reserve((end - begin) * 4096);
  for (size_t i = begin; i < end; ++i) {
    out += i ? ",\n  " : "\n  ";
    append_frame(out, file.frames[i], i, kind, file.meta.frame, source);
  }
  return out;
}

// Calls sink with the document's text in pieces, in order; frames formatted on `threads` threads.
template <typename Sink>
void format(const ResultFile& file, FileKind kind, int threads, const std::string& source, Sink&& sink) {
  sink("{\"meta\": " + meta_text(file.meta, source) + ",\n \"frames\": [");
  constexpr size_t kFramesPerPiece = 64;
  const size_t n = file.frames.size();
  if (threads <= 1) {
    for (size_t b = 0; b < n; b += kFramesPerPiece)
      sink(frames_text(file, kind, b, std::min(n, b + kFramesPerPiece), source));
  } else {
    std::deque<std::future<std::string>> in_flight;
    for (size_t b = 0; b < n; b += kFramesPerPiece) {
      in_flight.push_back(std::async(std::launch::async, frames_text, std::cref(file), kind, b,
                                     std::min(n, b + kFramesPerPiece), std::cref(source)));
      while (in_flight.size() > static_cast<size_t>(threads)) {
        sink(in_flight.front().get());
        in_flight.pop_front();
      }
    }
    while (!in_flight.empty()) {
      sink(in_flight.front().get());
      in_flight.pop_front();
    }
  }
  sink("\n]}\n");
}

}  // namespace

std::string format_result_file(const ResultFile& file, FileKind kind) {
  std::string out;
  format(file, kind, 1, file.source.empty() ? "<memory>" : file.source,
         [&out](const std::string& piece) { out += piece; });
  return out;
}

void write_result_file(const std::string& path, const ResultFile& file, FileKind kind, int num_threads) {
  const int threads = threading::resolve_threads(num_threads);
  write_file_atomic(path, [&](std::ostream& os) {
    format(file, kind, threads, path,
           [&os](const std::string& piece) { os.write(piece.data(), static_cast<std::streamsize>(piece.size())); });
  });
}

}  // namespace flexmap::evaluation
