#include "flexmap/data/image_loader.h"

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexmap/core/error.h"

namespace flexmap::data {

int reduced_decode_factor(int64_t width, int64_t height, int64_t out_h, int64_t out_w) {
  int best = 1;
  for (int f : {2, 4, 8}) {
    if (width % f == 0 && height % f == 0 && width / f >= out_w && height / f >= out_h) best = f;
  }
  return best;
}

cv::Mat load_resized_image(const std::string& path, int64_t width, int64_t height, int64_t out_h, int64_t out_w,
                           bool reduced, const std::string& context) {
  const std::string where = context.empty() ? path : context + ": " + path;
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec) throw input_error(where, "missing image file");
  if (bytes > static_cast<uintmax_t>(kMaxImageFileBytes)) {
    throw input_error(where, "image file of " + std::to_string(bytes) + " bytes is over the limit of " +
                                 std::to_string(kMaxImageFileBytes) + " bytes");
  }
  const int factor = reduced ? reduced_decode_factor(width, height, out_h, out_w) : 1;
  const int flag = factor == 8   ? cv::IMREAD_REDUCED_COLOR_8
                   : factor == 4 ? cv::IMREAD_REDUCED_COLOR_4
                   : factor == 2 ? cv::IMREAD_REDUCED_COLOR_2
                                 : cv::IMREAD_COLOR;
  cv::Mat bgr = cv::imread(path, flag);
  if (bgr.empty()) throw input_error(where, "cannot decode the image");
  if (bgr.cols != width / factor || bgr.rows != height / factor) {
    throw input_error(where, "image is " + std::to_string(bgr.cols * factor) + " x " +
                                 std::to_string(bgr.rows * factor) + ", the tables say " + std::to_string(width) +
                                 " x " + std::to_string(height));
  }
  cv::Mat resized;
  const bool down = bgr.cols >= out_w && bgr.rows >= out_h;
  cv::resize(bgr, resized, cv::Size(static_cast<int>(out_w), static_cast<int>(out_h)), 0, 0,
             down ? cv::INTER_AREA : cv::INTER_LINEAR);
  cv::Mat rgb;
  cv::cvtColor(resized, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

}  // namespace flexmap::data
