#include "flexmap/inference/predict.h"

#include <algorithm>

#include "flexmap/core/error.h"
#include "flexmap/core/progress.h"
#include "flexmap/distributed/shard.h"
#include "flexmap/inference/image_tensor.h"

namespace flexmap::inference {

TopK decode_top_k(const torch::Tensor& logits, const torch::Tensor& points, int64_t top_k,
                  const std::vector<double>& bev_range) {
  const int64_t v = logits.size(0), n = logits.size(1), c = logits.size(2), p = points.size(2);
  const auto scores = logits.to(torch::kFloat32).sigmoid().reshape({v, n * c});  // [V, N*C]
  const int64_t k = std::min<int64_t>(top_k, n * c);
  const auto top = scores.topk(k, /*dim=*/1);
  const auto indices = std::get<1>(top);                                                // [V, K] into N*C
  const auto query = indices.div(c, /*rounding_mode=*/"floor");                         // [V, K]
  const auto picked = points.gather(1, query.view({v, k, 1, 1}).expand({v, k, p, 2}));  // [V, K, P, 2]
  const auto origin = torch::tensor({bev_range[0], bev_range[1]}, picked.options());
  const auto extent = torch::tensor({bev_range[2] - bev_range[0], bev_range[3] - bev_range[1]}, picked.options());
  return {std::get<0>(top), indices.remainder(c), picked * extent + origin};
}

std::vector<evaluation::ResultElement> view_elements(const TopK& decoded, int64_t view) {
  const auto scores = decoded.scores[view].to(torch::kCPU, torch::kFloat64).contiguous();
  const auto labels = decoded.labels[view].to(torch::kCPU, torch::kInt64).contiguous();
  const auto points = decoded.points[view].to(torch::kCPU, torch::kFloat64).contiguous();  // [K, P, 2]
  const auto s = scores.accessor<double, 1>();
  const auto l = labels.accessor<int64_t, 1>();
  const auto p = points.accessor<double, 3>();
  std::vector<evaluation::ResultElement> out;
  for (int64_t i = 0; i < scores.size(0); ++i) {
    evaluation::ResultElement e;
    e.cls = static_cast<int>(l[i]);
    e.score = s[i];
    for (int64_t j = 0; j < points.size(1); ++j) e.points.emplace_back(p[i][j][0], p[i][j][1]);
    out.push_back(std::move(e));
  }
  return out;
}

evaluation::ResultFrame ground_truth_frame(const data::Sample& sample, const data::CameraView& view) {
  evaluation::ResultFrame gt;
  gt.sample = sample.token;
  gt.view = view.name;
  gt.camera = view.camera;
  gt.ego_pose = sample.ego_to_global;
  gt.scene = sample.scene_name;
  gt.timestamp = sample.timestamp;
  for (const auto& e : view.gt) gt.elements.push_back({e.cls, 1.0, e.points});
  return gt;
}

std::vector<evaluation::ResultElement> decode_view(const torch::Tensor& logits, const torch::Tensor& points,
                                                   int64_t top_k, const std::vector<double>& bev_range) {
  return view_elements(decode_top_k(logits.detach().to(torch::kCPU).unsqueeze(0),
                                    points.detach().to(torch::kCPU, torch::kFloat64).unsqueeze(0), top_k, bev_range),
                       0);
}

std::vector<int64_t> predicted_indices(int64_t dataset_size, const PredictSettings& options) {
  if (options.sample_stride < 1) {
    throw config_error("", "eval.sample_stride", "must be >= 1, got " + std::to_string(options.sample_stride));
  }
  std::vector<int64_t> out;
  for (int64_t i = 0; i < dataset_size; i += options.sample_stride) {
    if (options.num_samples > 0 && static_cast<int64_t>(out.size()) == options.num_samples) break;
    out.push_back(i);
  }
  return out;
}

PredictionSet predict_dataset(model::FlexMap& model, const data::Dataset& dataset,
                              const std::vector<std::string>& cameras, const PredictSettings& options) {
  if (cameras.empty()) throw config_error("", "eval.camera_configs", "a camera configuration lists no camera");
  const auto& gt_options = dataset.options().gt();
  const auto& bev = gt_options.bev_range();
  PredictionSet set;
  for (auto* file : {&set.predictions, &set.ground_truth}) {
    file->meta.bev_range = bev;
    file->meta.classes = options.classes;
    file->source = "<model>";
  }
  auto indices = predicted_indices(dataset.size(), options);
  if (options.shard_count > 1) {
    const auto [begin, end] =
        dist::shard_range(static_cast<int64_t>(indices.size()), options.shard_rank, options.shard_count);
    indices = std::vector<int64_t>(indices.begin() + begin, indices.begin() + end);
  }
  const int64_t v = static_cast<int64_t>(cameras.size());
  const auto device = model->parameters().front().device();
  const auto& size = dataset.image_size();
  model->eval();
  torch::NoGradGuard no_grad;
  Progress progress("predict", static_cast<int64_t>(indices.size()), ProgressSettings{});
  for (const int64_t index : indices) {
    const auto sequence = dataset.sequence(index, options.num_frames);  // shorter at a scene's start
    const int64_t t = static_cast<int64_t>(sequence.size());
    auto images = torch::empty({1, t * v, 3, size[0], size[1]}, torch::kFloat32);  // host: decoded here, moved below
    data::Sample latest;
    for (int64_t ti = 0; ti < t; ++ti) {
      const bool last = ti == t - 1;
      auto sample =
          dataset.sample(sequence[static_cast<size_t>(ti)], {cameras, last ? gt_options.eval_num_points() : 0});
      for (int64_t vi = 0; vi < v; ++vi) {
        const auto& view = sample.views[static_cast<size_t>(vi)];
        copy_image(view.image, images[0][ti * v + vi], sample.token + "/" + view.name);
      }
      if (last) latest = std::move(sample);
    }
    const auto ids = model::time_major_ids(v, t);
    const auto out = model(images.to(device), ids.stream_ids.to(device), ids.time_ids.to(device));
    const int64_t layer = out.logits.size(0) - 1;
    for (int64_t vi = 0; vi < v; ++vi) {
      const int64_t s = (t - 1) * v + vi;
      const auto& view = latest.views[static_cast<size_t>(vi)];
      evaluation::ResultFrame pred;
      pred.sample = latest.token;
      pred.view = view.name;
      pred.elements = decode_view(out.logits[layer][0][s], out.points[layer][0][s], options.top_k, bev);
      set.predictions.frames.push_back(std::move(pred));
      set.ground_truth.frames.push_back(ground_truth_frame(latest, view));
    }
    progress.advance();
  }
  progress.finish();
  return set;
}

}  // namespace flexmap::inference
