#pragma once
// Camera images from dataset files (nuScenes JPEGs, AV2 JPEGs): decoded and resized to
// data.image_size in the loader's worker threads.
//
// Resize policy (docs/datasets.md): the whole image is resized to [H, W] with x and y scaled
// independently, sx = W / width and sy = H / height, as VGGT's own preprocessing does (nuScenes
// 1600 x 900 -> 518 x 294 stretches y by 0.9 %); nothing is cropped or padded. The intrinsics
// follow with Intrinsics::scaled(sx, sy) (pixel edges scale, so cx' = cx * sx). Downscaling uses
// area averaging (cv::INTER_AREA). With `reduced`, a JPEG is decoded at 1/2, 1/4 or 1/8 of its
// size by libjpeg's DCT scaling (cv::IMREAD_REDUCED_COLOR_*) when that size divides the original
// exactly and still covers [H, W] — about 2x to 4x less decoding work.
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace flexmap::data {

// Files larger than this are rejected before decoding (a 1600 x 900 nuScenes JPEG is ~0.2 MB).
constexpr int64_t kMaxImageFileBytes = int64_t{64} << 20;

// The reduction factor (1, 2, 4 or 8) load_resized_image uses for an image of width x height.
int reduced_decode_factor(int64_t width, int64_t height, int64_t out_h, int64_t out_w);

// Reads `path` (expected width x height; another size is an error), resized to out_h x out_w,
// RGB CV_8UC3. Throws flexmap::Error (kInput) "<context>: <path>: ..." for a missing, oversized or
// undecodable file or an unexpected size.
cv::Mat load_resized_image(const std::string& path, int64_t width, int64_t height, int64_t out_h, int64_t out_w,
                           bool reduced, const std::string& context);

}  // namespace flexmap::data
