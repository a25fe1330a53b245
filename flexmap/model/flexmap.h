#pragma once
// FlexMap end to end (docs/design.md 1): images of any camera configuration -> frozen VGGT aggregator
// -> DPT pyramid fusion -> spatial-temporal enhancer -> camera-aware decoder. No camera
// intrinsics or extrinsics anywhere: the only per-frame side information is the stream id nu and
// the time id tau of each frame, used to form the enhancer's groups.
#include <cstdint>
#include <vector>

#include <torch/torch.h>

#include "flexmap/model/decoder.h"
#include "flexmap/model/enhancer.h"
#include "flexmap/model/model_options.h"
#include "flexmap/model/pyramid_fusion.h"
#include "flexmap/model/vggt/aggregator.h"

namespace flexmap::model {

struct FlexMapOutput {
  torch::Tensor logits;  // [L, B, S, N, num_classes] raw classification logits per decoder layer
  torch::Tensor points;  // [L, B, S, N, P, 2] normalised camera-centric BEV coordinates in [0, 1]
  torch::Tensor pv_seg;  // [B, S, aux_seg.num_classes, H', W'] logits; undefined unless the head is
                         // built (aux_seg.pv_seg) and the module is in training mode
};

// Wall time per stage of one forward (seconds), for the benchmark.
struct StageTimes {
  double geometry = 0, fusion = 0, enhancer = 0, decoder = 0;
  double total() const { return geometry + fusion + enhancer + decoder; }
};

class FlexMapImpl : public torch::nn::Module {
 public:
  explicit FlexMapImpl(const ModelOptions& options);

  // images [B, S, 3, H, W] in [0, 1] (H, W multiples of 14), stream_ids [S] and time_ids [S]
  // (int64; (nu, tau) must form a full V x T grid) -> per-layer logits and points.
  FlexMapOutput forward(const torch::Tensor& images, const torch::Tensor& stream_ids, const torch::Tensor& time_ids);
  // The same, adding each stage's wall time to `times` (stages are timed back to back; on CUDA the
  // device is synchronised at each stage boundary, which costs a little overlap).
  FlexMapOutput forward_timed(const torch::Tensor& images, const torch::Tensor& stream_ids,
                              const torch::Tensor& time_ids, StageTimes* times);

  // Parameter groups: the frozen backbone (requires_grad false) and everything trained.
  std::vector<torch::Tensor> trainable_parameters() const;
  std::vector<torch::Tensor> frozen_parameters() const;

  ModelOptions options;
  vggt::Aggregator aggregator{nullptr};
  PyramidFusion fusion{nullptr};
  SpatialTemporalEnhancer enhancer{nullptr};  // null when options.enhancer.enabled is false
  CameraAwareDecoder decoder{nullptr};
  torch::nn::Sequential aux_pv_seg{nullptr};  // null unless options.aux_seg.pv_seg
};
TORCH_MODULE(FlexMap);

// Stream and time ids of S = V x T frames in the time-major order s = t*V + v.
struct FrameIds {
  torch::Tensor stream_ids, time_ids;  // [S] int64 each
};
FrameIds time_major_ids(int64_t num_views, int64_t num_frames);

}  // namespace flexmap::model
