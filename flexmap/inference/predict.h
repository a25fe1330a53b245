#pragma once
// Running a trained model over a dataset split for one camera configuration (the evaluation
// issue's mode (a) and the trainer's end-of-run evaluation): per sample, the views of its latest
// timestamp with its T-1 preceding frames as context (fewer at the start of a scene); per view the
// top-k (query, class) pairs of the last decoder layer by sigmoid score (no threshold, as MapTR's
// decoder), points moved from normalised to metric view coordinates. The ground truth of the same
// views comes from the GT pipeline at data.gt.eval_num_points, with camera, ego pose, scene and
// timestamp metadata for the pictures and the scene-level mIoU.
#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "flexmap/data/dataset.h"
#include "flexmap/evaluation/result_file.h"
#include "flexmap/model/flexmap.h"

namespace flexmap::inference {

struct PredictSettings {
  int64_t top_k = 50;         // predictions per view
  int64_t num_frames = 1;     // T: the latest frame plus T-1 preceding ones
  int64_t sample_stride = 1;  // samples 0, k, 2k, ... of the split
  int64_t num_samples = 0;    // at most N of them; 0 = all
  std::vector<std::string> classes = {"divider", "ped_crossing", "boundary"};
  // Multi-process evaluation: this rank predicts its contiguous share of the scored samples
  // (dist::shard_range over predicted_indices).
  int shard_rank = 0, shard_count = 1;
};

struct PredictionSet {
  evaluation::ResultFile predictions, ground_truth;
};

// The top_k (query, class) pairs of each view by sigmoid score (MapTR's decoding), in ATen ops only
// (the exported model runs the same code, flexmap/deploy):
// logits [V, N, C], points [V, N, P, 2] in [0, 1] -> scores [V, K] (float32), labels [V, K] (int64),
// points [V, K, P, 2] in metres of the view frame (the dtype of `points`), K = min(top_k, N * C).
struct TopK {
  torch::Tensor scores, labels, points;
};
TopK decode_top_k(const torch::Tensor& logits, const torch::Tensor& points, int64_t top_k,
                  const std::vector<double>& bev_range);

// View `view` of a decoding as result-file elements (scores, labels, points of that view).
std::vector<evaluation::ResultElement> view_elements(const TopK& decoded, int64_t view);

// The ground-truth frame of one view of a sample, with camera, ego pose, scene and timestamp.
evaluation::ResultFrame ground_truth_frame(const data::Sample& sample, const data::CameraView& view);

// logits [N, C], points [N, P, 2] in [0, 1] of one view -> top_k elements (metres, view frame).
std::vector<evaluation::ResultElement> decode_view(const torch::Tensor& logits, const torch::Tensor& points,
                                                   int64_t top_k, const std::vector<double>& bev_range);

// The split indices scored: 0, k, 2k, ... below dataset_size, at most num_samples (> 0) of them.
std::vector<int64_t> predicted_indices(int64_t dataset_size, const PredictSettings& options);

PredictionSet predict_dataset(model::FlexMap& model, const data::Dataset& dataset,
                              const std::vector<std::string>& cameras, const PredictSettings& options);

}  // namespace flexmap::inference
