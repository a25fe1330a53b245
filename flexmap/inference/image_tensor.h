#pragma once
// Camera images into the model's input tensor (the loader, prediction and the deployment runner).
#include <string>

#include <torch/torch.h>
#include <opencv2/core.hpp>

namespace flexmap::inference {

// CV_8UC3 RGB [H, W] -> out [3, H, W] float in [0, 1]; a size mismatch is an input error naming
// `context`.
void copy_image(const cv::Mat& image, torch::Tensor out, const std::string& context);

// An image file of any size as CV_8UC3 RGB [height, width]: decoded (JPEG, PNG, ...) and resized
// to the model input size as the dataset readers do (area averaging when shrinking, bilinear when
// enlarging; the aspect ratio is not kept, as camera images are resized in training). A file that
// cannot be read or decoded is an input error naming it.
cv::Mat read_image(const std::string& path, int64_t height, int64_t width);

}  // namespace flexmap::inference
