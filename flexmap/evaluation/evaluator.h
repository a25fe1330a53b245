#pragma once
// Per-view Chamfer AP (docs/design.md section 4, MapTR protocol) over result files, per camera stream
// and averaged over the streams of each camera configuration, plus the scene-level mIoU (miou.h).
//
// Per frame (sample, view) and class: elements are resampled to num_points by arc length (kept as
// given when they already have num_points points) and clamped to bev_range; the Chamfer matrix
// predictions x GT is computed (pruned by bounding boxes); predictions in descending score order
// each take the GT with the smallest CD (first on ties, taken or not) and are TP at threshold t
// when CD <= t and that GT is still free at t. Per stream and class, the detections of all its
// frames are sorted by score (stable: ties keep frame order, then file order) and AP is the
// area under the monotone precision envelope (average_precision.h). Matching is per frame, so it
// runs once per frame on several threads and is shared by every configuration that uses the view.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <unordered_set>
#include <utility>
#include <vector>

#include "flexmap/evaluation/eval_options.h"
#include "flexmap/evaluation/miou.h"
#include "flexmap/evaluation/result_file.h"
#include "flexmap/evaluation/scene_map.h"

namespace flexmap::evaluation {

struct MatchSettings {
  int num_classes = 3;
  std::vector<double> thresholds = {0.5, 1.0, 1.5};  // m, at most 32
  int64_t num_points = 100;
  std::vector<double> bev_range = {-30.0, -30.0, 30.0, 30.0};
};

// One prediction after matching: bit t of tp_mask is set when it is a TP at thresholds[t].
struct Detection {
  int cls = 0;
  double score = 0;
  uint32_t tp_mask = 0;
};

struct FrameMatch {
  std::vector<Detection> dets;  // in the frame's element order
  std::vector<int64_t> num_gt;  // [num_classes]
  int64_t clamped_points = 0;   // points of predictions and GT moved onto the bev_range border
};

// Resampling + clamping of one element (see the file comment). A prediction of zero length
// becomes num_points copies of its point; a GT element of zero length is an input error.
geometry::Polyline prepare_points(const geometry::Polyline& points, const MatchSettings& s, bool is_gt,
                                  int64_t* clamped, const std::string& context);

// Matching of one view frame (pure; thread-safe). `context` names the frame in errors.
FrameMatch match_frame(const std::vector<ResultElement>& preds, const std::vector<ResultElement>& gts,
                       const MatchSettings& s, const std::string& context = "");

// AP / recall of one class at each threshold: [num_thresholds] (nullopt when num_gt == 0).
struct ClassMetrics {
  int64_t num_gt = 0;
  int64_t num_dets = 0;
  std::vector<std::optional<double>> ap;
  std::vector<std::optional<double>> recall;
};
using StreamMetrics = std::vector<ClassMetrics>;  // [num_classes]

// One stream: the detections of all its frames.
StreamMetrics stream_metrics(const std::vector<const FrameMatch*>& frames, const MatchSettings& s);

// Average over streams: num_gt / num_dets summed; AP and recall averaged over the streams where
// the class has GT (nullopt when none has).
StreamMetrics average_streams(const std::vector<StreamMetrics>& streams, const MatchSettings& s);

// Mean over classes with defined AP of the mean over thresholds; nullopt when no class has GT.
std::optional<double> mean_ap(const StreamMetrics& m);

struct ConfigMetrics {
  std::string name;
  std::vector<std::string> streams;
  int64_t num_samples = 0;
  std::map<std::string, StreamMetrics> per_view;
  StreamMetrics overall;
  std::optional<double> map;
  std::optional<MiouResult> miou;        // per sample (miou.h)
  std::string miou_note;                 // why mIoU is absent ("" when computed)
  std::optional<MiouResult> scene_miou;  // over scene maps (scene_map.h)
  std::string scene_miou_note;           // why it is absent ("" when computed)
};

struct EvalResult {
  std::vector<std::string> classes;
  std::vector<double> thresholds;
  std::vector<ConfigMetrics> configs;
  std::vector<std::string> warnings;  // also logged
};

using NamedConfig = std::pair<std::string, std::vector<std::string>>;  // name, camera streams

// Checks the files against each other and the options (classes, bev_range, frame pairing; see
// docs/evaluation.md; a prediction frame given twice is an error), matches every frame of the
// evaluated streams on options.num_threads() threads and aggregates each configuration. `predictions` must be in the
// view frame (ego-frame files go through ego_predictions_to_views first).
EvalResult evaluate(const ResultFile& ground_truth, const ResultFile& predictions,
                    const std::vector<NamedConfig>& configs, const EvalOptions& options,
                    const std::vector<double>& bev_range);

// The same with the predictions streamed from a file (stream_result_file): each prediction frame
// is matched as it is parsed and dropped, and the mIoU of a sample is added once its last view has
// arrived, so memory holds the ground truth and the matches, not the predictions (only those of
// samples still incomplete). Metrics equal evaluate()'s exactly. When `kept` is given it receives
// the elements with score >= eval.score_threshold (what the pictures draw) of the evaluated frames
// named in *kept_frames (frame keys; every evaluated frame when null), in ground-truth order. The
// file must be in the view frame (read_result_meta tells). Errors: those of read_result_file and
// of evaluate().
EvalResult evaluate_file(const ResultFile& ground_truth, const std::string& predictions,
                         const std::vector<NamedConfig>& configs, const EvalOptions& options,
                         const std::vector<double>& bev_range, const ReadSettings& read = {},
                         ResultFile* kept = nullptr, const std::unordered_set<std::string>* kept_frames = nullptr);

// The mIoU settings of the options (canvas, miou_range, line_width, score_threshold, classes).
MiouSettings miou_settings(const EvalOptions& options);

// The samples of a configuration in ground-truth file order, each with one GT frame per stream
// (in stream order). Throws when a stream has no frame at all or a sample lacks one of the streams.
std::vector<std::vector<const ResultFrame*>> config_samples(const ResultFile& ground_truth, const NamedConfig& config);

}  // namespace flexmap::evaluation
