#pragma once
// Prediction / ground-truth files (docs/design.md 4.1) and the optional per-frame metadata of
// docs/evaluation.md ("camera", "ego_pose", "scene", "timestamp", "image"): parsing with strict
// checks (every problem is a flexmap::Error kInput naming the file, frame and element) and writing.
//
//   {"meta": {"bev_range": [...], "classes": [...], "frame": "view" | "ego", "units": "m"},
//    "frames": [{"sample": s, "view": v, "elements": [{"class": c, "score": p, "points": [[x, y], ...]}]}]}
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexmap/geometry/camera.h"
#include "flexmap/geometry/polyline.h"
#include "flexmap/geometry/transform.h"

namespace flexmap::evaluation {

enum class FileKind { kPredictions, kGroundTruth };
enum class CoordinateFrame { kView, kEgo };

struct ResultElement {
  int cls = 0;
  double score = 1.0;         // predictions only (ground truth: 1)
  geometry::Polyline points;  // [K] (x, y) m, K >= 2
};

struct ResultFrame {
  std::string sample;
  std::string view;  // camera stream; "" in an ego-frame prediction file
  std::vector<ResultElement> elements;
  // Optional metadata (docs/evaluation.md); absent fields stay nullopt / empty.
  std::optional<geometry::CameraModel> camera;  // "camera": intrinsics, image_size, sensor2ego
  std::optional<geometry::Rigid3> ego_pose;     // "ego_pose": ego -> global
  std::string scene;                            // "scene"
  std::optional<int64_t> timestamp;             // "timestamp" (any unit; used for ordering)
  std::string image;                            // "image": camera image path (relative to the file)
};

struct ResultMeta {
  std::vector<double> bev_range = {-30.0, -30.0, 30.0, 30.0};
  std::vector<std::string> classes = {"divider", "ped_crossing", "boundary"};
  CoordinateFrame frame = CoordinateFrame::kView;
  std::string units = "m";
};

struct ResultFile {
  ResultMeta meta;
  std::vector<ResultFrame> frames;
  std::string source;  // file path (or "<memory>") used in error messages
};

// Reading (result_file_read.cpp). Checks: meta fields present and typed (units must be "m", frame
// "view" or "ego", bev_range [x_min < x_max, y_min < y_max]); every frame has "sample" (and "view"
// unless frame == "ego", where "view" must be absent) and "elements"; class ids in
// [0, classes.size()); >= 2 finite points per element; predictions need a finite "score", ground
// truth must not carry one; (sample, view) unique; a key given twice in an object is an error.
// Every problem is an input error naming the source and the place (frames[i] (sample/view):
// elements[j].points[k][1]); malformed JSON names the line and column. The text is streamed in
// blocks: the frames are cut into chunks and parsed on ReadSettings::num_threads threads,
// straight into the ResultFile, without a DOM; problems are reported in file order.
struct ReadSettings {
  int num_threads = 0;                   // frame-parsing threads; 0: one per core
  size_t block_bytes = size_t{8} << 20;  // read block = chunk of frames handed to a thread
  // One frame's text at most (io::json::kMaxValueBytes): a longer one is refused at its offset.
  size_t max_frame_bytes = size_t{256} << 20;
};
ResultFile read_result_file(const std::string& path, FileKind kind, const ReadSettings& options = {});
// Only the meta object (the frames are not parsed; with "frames" before "meta" they are skipped by
// the structural scan): what kind of file it is before streaming it.
ResultMeta read_result_meta(const std::string& path, FileKind kind, const ReadSettings& options = {});

// Streaming: the frames are handed to a consumer as they are parsed and not kept, so memory is a
// few blocks. begin() runs once on the calling thread before the first frame; frame() runs on the
// parsing threads, concurrently for frames of different chunks. The reader's checks and their
// order are those of read_result_file, and an exception thrown by frame() is the problem of that
// frame. A frame given twice reaches the consumer twice before the duplicate is reported, and
// frames after a problem may still reach it: the consumer's state is void once this throws.
class FrameConsumer {
 public:
  virtual ~FrameConsumer() = default;
  virtual void begin(const ResultMeta& meta, const std::string& source) = 0;
  virtual void frame(const ResultFrame& frame, size_t index) = 0;  // index: position in "frames"
};
// Returns the meta object.
ResultMeta stream_result_file(const std::string& path, FileKind kind, FrameConsumer& consumer,
                              const ReadSettings& options = {});

// The same from text in memory; `source` prefixes errors.
ResultFile parse_result_text(std::string_view text, FileKind kind, const std::string& source,
                             const ReadSettings& options = {});
// The same from a JSON value (its dump() is parsed; for tests and small files).
ResultFile parse_result_file(const nlohmann::json& json, FileKind kind, const std::string& source);

// Writing (result_file_write.cpp): metadata where present, scores only for predictions, numbers
// in their shortest round-trip form (reading gives the same doubles bit for bit), one frame per
// line, keys in the order sample, view, elements (class, score, points), then the metadata.
// Non-finite numbers and strings that are not UTF-8 are an error naming the frame (nothing is
// left on disk then). `num_threads` formats frames in parallel (0: one per core).
std::string format_result_file(const ResultFile& file, FileKind kind);
// Writes the text atomically (temp file + rename), streamed: memory is a few blocks, not the file.
void write_result_file(const std::string& path, const ResultFile& file, FileKind kind, int num_threads = 0);

// "<sample>/<view>" (or "<sample>" for ego frames): the key used in messages and lookups.
std::string frame_key(const std::string& sample, const std::string& view);

}  // namespace flexmap::evaluation
