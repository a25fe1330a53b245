#pragma once
// Camera images from dataset files (nuScenes JPEGs, AV2 JPEGs): decoded and resized to
// data.image_size in the loader's worker threads.
//
// Resize policies (docs/datasets.md), as an ImageFit:
//   - stretch (nuScenes): the whole image is resized to [H, W] with x and y scaled independently,
//     sx = W / width and sy = H / height, as VGGT's own preprocessing does (nuScenes 1600 x 900 ->
//     518 x 294 stretches y by 0.9 %); nothing is cropped or padded;
//   - crop (AV2): one scale s = max(W / width, H / height) so the image covers [H, W], then the
//     overflow is cut: horizontally centred, vertically at anchor_y (0 top, 0.5 centre, 1 bottom).
//     A landscape target keeps every camera's horizontal FOV (the portrait ring_front_center
//     loses rows, not columns), so the horizontal-FOV clip of the GT stays right.
// The intrinsics follow with ImageFit::apply (pixel edges scale, so cx' = cx * sx - crop_x).
// Downscaling uses area averaging (cv::INTER_AREA). With `reduced`, a JPEG is decoded at 1/2,
// 1/4 or 1/8 of its size by libjpeg's DCT scaling (cv::IMREAD_REDUCED_COLOR_*) when that size
// divides the original exactly and still covers the scaled size — about 2x to 4x less decoding work.
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "flexmap/geometry/camera.h"

namespace flexmap::data {

// How an image of width x height reaches out_w x out_h: resized to scaled_w x scaled_h, then the
// window at (crop_x, crop_y) of size out_w x out_h kept.
struct ImageFit {
  int64_t width = 0, height = 0;       // the original
  int64_t scaled_w = 0, scaled_h = 0;  // after the resize
  int64_t crop_x = 0, crop_y = 0;      // top-left of the kept window in the resized image
  int64_t out_w = 0, out_h = 0;
  // The intrinsics of the fitted image.
  geometry::Intrinsics apply(const geometry::Intrinsics& k) const;
};
ImageFit fit_stretch(int64_t width, int64_t height, int64_t out_h, int64_t out_w);
ImageFit fit_crop(int64_t width, int64_t height, int64_t out_h, int64_t out_w, double anchor_y);

// Files larger than this are rejected before decoding (a 1600 x 900 nuScenes JPEG is ~0.2 MB).
constexpr int64_t kMaxImageFileBytes = int64_t{64} << 20;

// The reduction factor (1, 2, 4 or 8) load_resized_image uses for an image of width x height.
int reduced_decode_factor(int64_t width, int64_t height, int64_t out_h, int64_t out_w);

// Reads `path` (expected fit.width x fit.height; another size is an error), fitted to out_h x out_w,
// RGB CV_8UC3. Throws flexmap::Error (kInput) "<context>: <path>: ..." for a missing, oversized or
// undecodable file or an unexpected size.
cv::Mat load_fitted_image(const std::string& path, const ImageFit& fit, bool reduced, const std::string& context);
// load_fitted_image with fit_stretch.
cv::Mat load_resized_image(const std::string& path, int64_t width, int64_t height, int64_t out_h, int64_t out_w,
                           bool reduced, const std::string& context);

}  // namespace flexmap::data
