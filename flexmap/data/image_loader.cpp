#include "flexmap/data/image_loader.h"

#include <algorithm>
#include <cmath>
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

geometry::Intrinsics ImageFit::apply(const geometry::Intrinsics& k) const {
  geometry::Intrinsics out = k.scaled(static_cast<double>(scaled_w) / static_cast<double>(width),
                                      static_cast<double>(scaled_h) / static_cast<double>(height));
  out.cx -= static_cast<double>(crop_x);
  out.cy -= static_cast<double>(crop_y);
  out.width = static_cast<double>(out_w);
  out.height = static_cast<double>(out_h);
  return out;
}

ImageFit fit_stretch(int64_t width, int64_t height, int64_t out_h, int64_t out_w) {
  return ImageFit{width, height, out_w, out_h, 0, 0, out_w, out_h};
}

ImageFit fit_crop(int64_t width, int64_t height, int64_t out_h, int64_t out_w, double anchor_y) {
  const double s = std::max(static_cast<double>(out_w) / static_cast<double>(width),
                            static_cast<double>(out_h) / static_cast<double>(height));
  ImageFit f{width, height, 0, 0, 0, 0, out_w, out_h};
  f.scaled_w = std::max(out_w, static_cast<int64_t>(std::llround(static_cast<double>(width) * s)));
  f.scaled_h = std::max(out_h, static_cast<int64_t>(std::llround(static_cast<double>(height) * s)));
  f.crop_x = (f.scaled_w - out_w) / 2;
  f.crop_y = static_cast<int64_t>(std::llround(anchor_y * static_cast<double>(f.scaled_h - out_h)));
  return f;
}

cv::Mat load_fitted_image(const std::string& path, const ImageFit& fit, bool reduced, const std::string& context) {
  const std::string where = context.empty() ? path : context + ": " + path;
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec) throw input_error(where, "missing image file");
  if (bytes > static_cast<uintmax_t>(kMaxImageFileBytes)) {
    throw input_error(where, "image file of " + std::to_string(bytes) + " bytes is over the limit of " +
                                 std::to_string(kMaxImageFileBytes) + " bytes");
  }
  const int factor = reduced ? reduced_decode_factor(fit.width, fit.height, fit.scaled_h, fit.scaled_w) : 1;
  const int flag = factor == 8   ? cv::IMREAD_REDUCED_COLOR_8
                   : factor == 4 ? cv::IMREAD_REDUCED_COLOR_4
                   : factor == 2 ? cv::IMREAD_REDUCED_COLOR_2
                                 : cv::IMREAD_COLOR;
  cv::Mat bgr = cv::imread(path, flag);
  if (bgr.empty()) throw input_error(where, "cannot decode the image");
  if (bgr.cols != fit.width / factor || bgr.rows != fit.height / factor) {
    throw input_error(where, "image is " + std::to_string(bgr.cols * factor) + " x " +
                                 std::to_string(bgr.rows * factor) + ", expected " + std::to_string(fit.width) + " x " +
                                 std::to_string(fit.height));
  }
  cv::Mat resized;
  const bool down = bgr.cols >= fit.scaled_w && bgr.rows >= fit.scaled_h;
  cv::resize(bgr, resized, cv::Size(static_cast<int>(fit.scaled_w), static_cast<int>(fit.scaled_h)), 0, 0,
             down ? cv::INTER_AREA : cv::INTER_LINEAR);
  const cv::Rect window(static_cast<int>(fit.crop_x), static_cast<int>(fit.crop_y), static_cast<int>(fit.out_w),
                        static_cast<int>(fit.out_h));
  cv::Mat rgb;
  cv::cvtColor(resized(window), rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

cv::Mat load_resized_image(const std::string& path, int64_t width, int64_t height, int64_t out_h, int64_t out_w,
                           bool reduced, const std::string& context) {
  return load_fitted_image(path, fit_stretch(width, height, out_h, out_w), reduced, context);
}

}  // namespace flexmap::data
