// evaluate() and evaluate_file(): the pairing of prediction frames with ground-truth frames, the
// matching of each pair as the prediction frame arrives (from memory or streamed from a file) and
// the aggregation per configuration (evaluator.h).
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/core/progress.h"
#include "flexmap/core/text.h"
#include "flexmap/core/threading/parallel_for.h"
#include "flexmap/evaluation/evaluator.h"

namespace flexmap::evaluation {

namespace {

// Classes and bev_range of one file against the options.
void check_meta(const ResultMeta& meta, const std::string& source, const EvalOptions& options,
                const std::vector<double>& bev_range) {
  if (meta.classes != options.classes()) {
    throw input_error(source + ": meta.classes", "[" + join(meta.classes, ",") + "] differ from eval.classes [" +
                                                     join(options.classes(), ",") + "]");
  }
  for (size_t i = 0; i < 4; ++i) {
    if (std::abs(meta.bev_range[i] - bev_range[i]) > 1e-9) {
      throw input_error(source + ": meta.bev_range", "differs from data.gt.bev_range of the config");
    }
  }
}

// The matching settings of the options.
MatchSettings match_settings(const EvalOptions& options, const std::vector<double>& bev_range) {
  MatchSettings s;
  s.num_classes = static_cast<int>(options.classes().size());
  s.thresholds = options.thresholds();
  s.num_points = options.num_points();
  s.bev_range = bev_range;
  return s;
}

// Why a configuration's mIoU is not computed ("" when it is; eval.miou = on with frames lacking
// "camera" is computed and fails there with an error naming the frame).
std::string miou_note(const EvalOptions& options, const std::vector<std::vector<const ResultFrame*>>& samples) {
  if (options.miou() == "off") return "mIoU not computed (eval.miou = off)";
  if (options.miou() != "auto") return "";
  for (const auto& views : samples) {
    for (const ResultFrame* f : views) {
      if (!f->camera) {
        return "mIoU not computed: ground-truth frame " + frame_key(f->sample, f->view) +
               " has no \"camera\" metadata (docs/evaluation.md)";
      }
    }
  }
  return "";
}

// What the matcher keeps of each prediction frame for the mIoU and the pictures.
enum class Keep {
  kNone,       // nothing: no configuration computes mIoU
  kReference,  // a pointer (the frames outlive the matcher: evaluate())
  kCopy,       // a copy of the elements with score >= eval.score_threshold (streaming)
};

// Pairs each prediction frame with its ground-truth frame and matches the pair at once, on the
// caller's threads (frame() is thread-safe); finish() checks the pairing and aggregates. Every GT
// frame of an evaluated stream needs a prediction frame and every prediction frame a GT frame.
// The mIoU of a sample is accumulated as soon as its last view has arrived, and a copied
// prediction frame is dropped after its last sample (unless the caller keeps it), so streaming
// holds the predictions of the samples still incomplete, not of the file.
class PredictionMatcher final : public FrameConsumer {
 public:
  PredictionMatcher(const ResultFile& gt, const std::vector<NamedConfig>& configs, const EvalOptions& options,
                    const std::vector<double>& bev_range)
      : gt_(gt),
        configs_(configs),
        options_(options),
        bev_range_(bev_range),
        s_(match_settings(options, bev_range)),
        miou_settings_(miou_settings(options)) {
    check_meta(gt.meta, gt.source, options, bev_range);
    std::set<std::string> streams;
    const size_t n = gt.frames.size();
    frames_ = std::make_unique<FrameState[]>(n);
    for (size_t ci = 0; ci < configs.size(); ++ci) {
      const NamedConfig& c = configs[ci];
      ConfigState& cs = config_states_.emplace_back();
      cs.samples = config_samples(gt, c);
      cs.note = miou_note(options, cs.samples);
      streams.insert(c.second.begin(), c.second.end());
      if (!cs.note.empty()) continue;
      needs_predictions_ = true;
      cs.views_left = std::make_unique<std::atomic<int>[]>(cs.samples.size());
      // Computed when the GT frames carry "scene" and "ego_pose" too (else a note and a warning).
      cs.scene_map = std::make_unique<SceneMapMiou>(cs.samples, bev_range, miou_settings_);
      cs.miou_counts.assign(2, std::vector<int64_t>(static_cast<size_t>(s_.num_classes), 0));
      for (size_t si = 0; si < cs.samples.size(); ++si) {
        cs.views_left[si] = static_cast<int>(cs.samples[si].size());
        for (const ResultFrame* f : cs.samples[si]) frames_[gt_position(f)].uses.emplace_back(ci, si);
      }
    }
    gt_index_.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      const ResultFrame& f = gt.frames[i];
      FrameState& fs = frames_[i];
      gt_index_.emplace(frame_key(f.sample, f.view), i);
      fs.evaluated = streams.count(f.view) > 0;
      fs.uses_left = static_cast<int>(fs.uses.size());
      num_evaluated_ += fs.evaluated ? 1 : 0;
    }
    // Progress only for runs long enough to need it (a few thousand frames take about a second).
    if (num_evaluated_ >= 4096) {
      progress_.emplace("eval", static_cast<int64_t>(num_evaluated_),
                        ProgressSettings{ProgressSettings::Mode::kAuto, 10.0, 0.1, 30, "frames"});
    }
  }

  // Whether some configuration computes mIoU (then predictions must be kept).
  bool needs_predictions() const { return needs_predictions_; }

  // kCopy: `for_caller` (or every evaluated frame when null) names the frames kept_predictions() returns.
  void set_keep(Keep keep, const std::unordered_set<std::string>* for_caller = nullptr) {
    keep_ = keep;
    if (keep_ != Keep::kCopy) return;
    for (size_t i = 0; i < gt_.frames.size(); ++i) {
      frames_[i].for_caller =
          frames_[i].evaluated &&
          (for_caller == nullptr || for_caller->count(frame_key(gt_.frames[i].sample, gt_.frames[i].view)) > 0);
    }
  }

  void begin(const ResultMeta& meta, const std::string& source) override {
    if (meta.frame != CoordinateFrame::kView) {
      throw runtime_error(source, "ego-frame predictions must be moved to the view frames first");
    }
    check_meta(meta, source, options_, bev_range_);
    pred_meta_ = meta;
    pred_source_ = source;
  }

  void frame(const ResultFrame& f, size_t index) override {
    std::string key = frame_key(f.sample, f.view);
    const auto it = gt_index_.find(key);
    if (it == gt_index_.end()) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (orphans_++ == 0 || index < first_orphan_index_) {
        first_orphan_index_ = index;
        first_orphan_ = std::move(key);
      }
      return;
    }
    FrameState& fs = frames_[it->second];
    // A duplicate frame (reported by the reader or evaluate()) is matched once.
    if (!fs.evaluated || fs.claimed.exchange(true)) return;
    fs.match = match_frame(f.elements, gt_.frames[it->second].elements, s_, key);
    if (keep_ == Keep::kReference) {
      fs.pred = &f;
    } else if (keep_ == Keep::kCopy && (fs.for_caller || !fs.uses.empty())) {
      fs.kept.sample = f.sample;
      fs.kept.view = f.view;
      for (const ResultElement& e : f.elements) {
        if (e.score >= options_.score_threshold()) fs.kept.elements.push_back(e);
      }
      fs.pred = &fs.kept;
    }
    // The release of this fetch_sub publishes fs.pred to the thread that completes the sample.
    for (const auto& [ci, si] : fs.uses) {
      if (config_states_[ci].views_left[si].fetch_sub(1) == 1) add_sample_miou(ci, si);
    }
    if (progress_ && (matched_.fetch_add(1) + 1) % 256 == 0) {
      std::lock_guard<std::mutex> lock(mutex_);
      progress_->advance(256);
    }
  }

  EvalResult finish() {
    if (progress_) {
      progress_->set_done(static_cast<int64_t>(num_evaluated_));
      progress_->finish();
    }
    check_pairing();
    EvalResult result;
    result.classes = options_.classes();
    result.thresholds = options_.thresholds();
    warn_clamped(result);
    for (size_t ci = 0; ci < configs_.size(); ++ci) {
      const ConfigState& cs = config_states_[ci];
      ConfigMetrics cm;
      cm.name = configs_[ci].first;
      cm.streams = configs_[ci].second;
      cm.num_samples = static_cast<int64_t>(cs.samples.size());
      add_ap_metrics(cm, cs.samples);
      cm.miou_note = cs.note;
      if (cm.miou_note.empty()) {
        cm.miou = miou_from_counts(cs.miou_counts[0], cs.miou_counts[1]);
        cm.scene_miou_note = cs.scene_map->note();
        if (cm.scene_miou_note.empty()) {
          cm.scene_miou = cs.scene_map->result();
        } else {
          result.warnings.push_back(cm.name + ": " + cm.scene_miou_note);
        }
      } else {
        cm.scene_miou_note = "scene-level mIoU not computed (as the per-sample mIoU)";
        if (options_.miou() == "auto") result.warnings.push_back(cm.name + ": " + cm.miou_note);
      }
      result.configs.push_back(std::move(cm));
    }
    for (const std::string& w : result.warnings) spdlog::warn("{}", w);
    return result;
  }

  // The kept prediction frames (Keep::kCopy) of the evaluated streams, in ground-truth order.
  ResultFile kept_predictions() {
    ResultFile out;
    out.meta = pred_meta_;
    out.source = pred_source_;
    for (size_t i = 0; i < gt_.frames.size(); ++i) {
      if (frames_[i].for_caller) out.frames.push_back(std::move(frames_[i].kept));
    }
    return out;
  }

 private:
  size_t gt_position(const ResultFrame* f) const { return static_cast<size_t>(f - gt_.frames.data()); }

  // Throws when a prediction frame has no GT frame, or a GT frame of an evaluated stream no prediction frame.
  void check_pairing() const {
    if (orphans_ > 0) {
      throw input_error(
          pred_source_,
          std::to_string(orphans_) + " prediction frame(s) have no ground-truth frame (first: " + first_orphan_ + ")");
    }
    int64_t missing = 0;
    std::string first_missing;
    for (size_t i = 0; i < gt_.frames.size(); ++i) {
      if (frames_[i].evaluated && !frames_[i].claimed && missing++ == 0) {
        first_missing = frame_key(gt_.frames[i].sample, gt_.frames[i].view);
      }
    }
    if (missing > 0) {
      throw input_error(pred_source_, std::to_string(missing) +
                                          " ground-truth frame(s) of the evaluated streams have no "
                                          "prediction frame (first: " +
                                          first_missing + "); write a frame without predictions as \"elements\": []");
    }
  }

  // The warning about points clamped onto the bev_range border, if any.
  void warn_clamped(EvalResult& result) const {
    int64_t clamped = 0;
    for (size_t i = 0; i < gt_.frames.size(); ++i)
      clamped += frames_[i].evaluated ? frames_[i].match.clamped_points : 0;
    if (clamped > 0) {
      result.warnings.push_back(std::to_string(clamped) +
                                " point(s) of predictions / ground truth lay outside bev_range "
                                "and were clamped onto its border");
    }
  }

  // AP of one configuration: per stream (its frames' matches), averaged over the streams, and the mAP.
  void add_ap_metrics(ConfigMetrics& cm, const std::vector<std::vector<const ResultFrame*>>& samples) const {
    std::vector<StreamMetrics> per_stream;
    for (size_t v = 0; v < cm.streams.size(); ++v) {
      std::vector<const FrameMatch*> frames;
      frames.reserve(samples.size());
      for (const auto& views : samples) frames.push_back(&frames_[gt_position(views[v])].match);
      per_stream.push_back(stream_metrics(frames, s_));
      cm.per_view[cm.streams[v]] = per_stream.back();
    }
    cm.overall = average_streams(per_stream, s_);
    cm.map = mean_ap(cm.overall);
  }

  // Sample si of configuration ci has all its views: its mIoU pixel counts are added, and the
  // copies no other sample needs are dropped.
  void add_sample_miou(size_t ci, size_t si) {
    ConfigState& cs = config_states_[ci];
    const std::vector<const ResultFrame*>& views = cs.samples[si];
    std::vector<const ResultFrame*> preds;
    for (const ResultFrame* f : views) preds.push_back(frames_[gt_position(f)].pred);
    const size_t nc = static_cast<size_t>(s_.num_classes);
    std::vector<int64_t> inter(nc, 0), uni(nc, 0);
    accumulate_sample(views, preds, miou_settings_, inter, uni);
    cs.scene_map->add_sample(si, preds);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (size_t c = 0; c < nc; ++c) {
        cs.miou_counts[0][c] += inter[c];
        cs.miou_counts[1][c] += uni[c];
      }
    }
    if (keep_ != Keep::kCopy) return;
    for (const ResultFrame* f : views) {
      FrameState& fs = frames_[gt_position(f)];
      if (fs.uses_left.fetch_sub(1) == 1 && !fs.for_caller) {
        ResultFrame().elements.swap(fs.kept.elements);  // frees them
        fs.pred = nullptr;
      }
    }
  }

  const ResultFile& gt_;
  const std::vector<NamedConfig>& configs_;
  const EvalOptions& options_;
  const std::vector<double>& bev_range_;
  const MatchSettings s_;
  const MiouSettings miou_settings_;
  // One configuration: its samples (config_samples), why its mIoU is not computed ("" when it is)
  // and, when it is, the views each sample still waits for, the [intersection, union] pixel counts
  // per class and the scene-level mIoU.
  struct ConfigState {
    std::vector<std::vector<const ResultFrame*>> samples;
    std::string note;
    std::unique_ptr<std::atomic<int>[]> views_left;  // [sample]
    std::vector<std::vector<int64_t>> miou_counts;   // [2][class]
    std::unique_ptr<SceneMapMiou> scene_map;         // null when the mIoU is not computed
  };
  // One GT frame. evaluated, uses and for_caller are set before the frames arrive (read-only
  // after); match, pred and kept are written once, by the thread that claimed the frame.
  struct FrameState {
    bool evaluated = false;                       // its stream is evaluated
    bool for_caller = false;                      // kept for kept_predictions()
    std::vector<std::pair<size_t, size_t>> uses;  // the (configuration, sample) pairs that draw it
    std::atomic<bool> claimed{false};
    std::atomic<int> uses_left{0};  // samples that have not drawn it yet
    FrameMatch match;
    const ResultFrame* pred = nullptr;  // its prediction frame for the mIoU (kReference, kCopy)
    ResultFrame kept;                   // kCopy: the copy pred points to
  };

  std::vector<ConfigState> config_states_;            // [config]
  std::unique_ptr<FrameState[]> frames_;              // [GT frame]
  std::unordered_map<std::string, size_t> gt_index_;  // frame key -> GT frame
  bool needs_predictions_ = false;
  size_t num_evaluated_ = 0;
  Keep keep_ = Keep::kNone;
  ResultMeta pred_meta_;
  std::string pred_source_;
  std::mutex mutex_;  // guards the orphans, the progress and the mIoU counts
  int64_t orphans_ = 0;
  size_t first_orphan_index_ = 0;
  std::string first_orphan_;
  std::atomic<size_t> matched_{0};
  std::optional<Progress> progress_;
};

}  // namespace

MiouSettings miou_settings(const EvalOptions& options) {
  MiouSettings ms;
  ms.height = options.canvas()[0];
  ms.width = options.canvas()[1];
  ms.range = options.miou_range();
  ms.line_width = options.line_width();
  ms.score_threshold = options.score_threshold();
  ms.num_classes = static_cast<int>(options.classes().size());
  return ms;
}

EvalResult evaluate(const ResultFile& gt, const ResultFile& pred, const std::vector<NamedConfig>& configs,
                    const EvalOptions& options, const std::vector<double>& bev_range) {
  PredictionMatcher matcher(gt, configs, options, bev_range);
  matcher.set_keep(matcher.needs_predictions() ? Keep::kReference : Keep::kNone);
  matcher.begin(pred.meta, pred.source);
  std::unordered_set<std::string> seen;
  for (size_t i = 0; i < pred.frames.size(); ++i) {
    const std::string key = frame_key(pred.frames[i].sample, pred.frames[i].view);
    if (!seen.insert(key).second) {
      throw input_error(pred.source + ": frames[" + std::to_string(i) + "] (" + key + ")", "duplicate frame");
    }
  }
  threading::parallel_for(
      pred.frames.size(), options.num_threads(), [&](size_t i) { matcher.frame(pred.frames[i], i); }, 64);
  return matcher.finish();
}

EvalResult evaluate_file(const ResultFile& gt, const std::string& predictions, const std::vector<NamedConfig>& configs,
                         const EvalOptions& options, const std::vector<double>& bev_range, const ReadSettings& read,
                         ResultFile* kept, const std::unordered_set<std::string>* kept_frames) {
  PredictionMatcher matcher(gt, configs, options, bev_range);
  static const std::unordered_set<std::string> kNoFrames;
  if (matcher.needs_predictions() || kept != nullptr)
    matcher.set_keep(Keep::kCopy, kept == nullptr ? &kNoFrames : kept_frames);
  stream_result_file(predictions, FileKind::kPredictions, matcher, read);
  EvalResult result = matcher.finish();
  if (kept != nullptr) *kept = matcher.kept_predictions();
  return result;
}

}  // namespace flexmap::evaluation
