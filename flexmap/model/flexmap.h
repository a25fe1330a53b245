#pragma once
// FlexMap end to end (docs/design.md 1): images of any camera configuration -> frozen VGGT aggregator
// -> DPT pyramid fusion -> spatial-temporal enhancer -> camera-aware decoder. No camera
// intrinsics or extrinsics anywhere: the only per-frame side information is the stream id nu and
// the time id tau of each frame, used to form the enhancer's groups.
#include <cstdint>
#include <vector>

#include <torch/torch.h>

#include "flexmap/model/decoder/decoder.h"
#include "flexmap/model/enhancer/enhancer.h"
#include "flexmap/model/fusion/pyramid_fusion.h"
#include "flexmap/model/model_options.h"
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
  // (int64; (nu, tau) must form a full V x T grid) -> per-layer logits and points. The geometry
  // transformer's reference frame is reference_frame(time_ids): the current frame of the
  // configuration's first camera (docs/design.md).
  FlexMapOutput forward(const torch::Tensor& images, const torch::Tensor& stream_ids, const torch::Tensor& time_ids);
  // The same, adding each stage's wall time to `times` (stages are timed back to back; on CUDA the
  // device is synchronised at each stage boundary, which costs a little overlap).
  FlexMapOutput forward_timed(const torch::Tensor& images, const torch::Tensor& stream_ids,
                              const torch::Tensor& time_ids, StageTimes* times);

  // train.activation_checkpointing: the fusion, each enhancer layer and each decoder layer keep no
  // activations for backward and recompute them there (the paper enables it). A frozen geometry
  // transformer keeps none anyway; an unfrozen one follows model.geometry.activation_checkpointing.
  void set_activation_checkpointing(bool on);
  // bf16 autocast on CUDA (train.bf16, eval.bf16): `geometry` for the geometry transformer (its
  // tokens go on in float32 unless `trainable`), `trainable` for the fusion, enhancer, decoder and
  // heads too (train.bf16_trainable). The outputs are float32 either way. No effect on the CPU.
  void set_bf16(bool geometry, bool trainable);
  bool bf16_geometry() const { return bf16_geometry_; }
  bool bf16_trainable() const { return bf16_trainable_; }

  // Parameter groups: the frozen backbone (requires_grad false) and everything trained.
  std::vector<torch::Tensor> trainable_parameters() const;
  std::vector<torch::Tensor> frozen_parameters() const;

  ModelOptions options;
  vggt::Aggregator aggregator{nullptr};
  PyramidFusion fusion{nullptr};
  SpatialTemporalEnhancer enhancer{nullptr};  // null when options.enhancer.enabled is false
  CameraAwareDecoder decoder{nullptr};
  torch::nn::Sequential aux_pv_seg{nullptr};  // null unless options.aux_seg.pv_seg

 private:
  bool bf16_geometry_ = false, bf16_trainable_ = false;
};
TORCH_MODULE(FlexMap);

// VGGT's reference frame of a sequence (its token slot 0): the first frame, in input order, of the
// latest time id. In the time-major order s = t*V + v it is s = (T-1)*V, the current frame of the
// configuration's first camera. time_ids [S] int64 (any device).
int64_t reference_frame(const torch::Tensor& time_ids);

// Stream and time ids of S = V x T frames in the time-major order s = t*V + v.
struct FrameIds {
  torch::Tensor stream_ids, time_ids;  // [S] int64 each
};
FrameIds time_major_ids(int64_t num_views, int64_t num_frames);

}  // namespace flexmap::model
