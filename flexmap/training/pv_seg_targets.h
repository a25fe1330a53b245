#pragma once
// Targets of the auxiliary perspective-view segmentation loss (MapTRv2's `pv_seg`, a training-only
// option: docs/training.md). Each ground-truth element of a view (view frame, m, on the ground
// z = 0) is projected into that view's image with the dataset's camera and drawn as a polyline
// `thickness` cells wide on a grid the size of the decoder's feature map. Camera parameters are
// used here only, for the loss; the model never sees them.
#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "flexmap/geometry/camera.h"
#include "flexmap/geometry/gt_pipeline.h"

namespace flexmap::training {

// [num_classes, height, width] float {0, 1}. num_classes 1 = one class-agnostic channel; otherwise
// element class c goes to channel c (a class >= num_classes is an input error naming `context`).
// The grid covers the whole image (intrinsics.width x intrinsics.height); parts of an element
// closer than 0.5 m in front of the camera, or behind it, are not drawn.
torch::Tensor pv_seg_mask(const std::vector<geometry::ViewElement>& elements, const geometry::CameraModel& camera,
                          int64_t height, int64_t width, int64_t num_classes, int thickness,
                          const std::string& context);

}  // namespace flexmap::training
