// PNG / JPEG round trips through the gpu_check prefix's OpenCV (docs/gpu_check.md): built and run
// by scripts/gpu_check/prefix.sh with the GDAL / GDCM / OpenEXR stand-ins in place, none of which may
// abort. Usage: codec_check DIR (writes check.png and check.jpg there).
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: codec_check DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  cv::Mat img(64, 96, CV_8UC3, cv::Scalar(10, 200, 30));
  cv::line(img, {0, 0}, {95, 63}, cv::Scalar(255, 255, 255), 2);
  std::vector<uchar> png;
  const bool written =
      cv::imwrite(dir + "/check.png", img) && cv::imwrite(dir + "/check.jpg", img) && cv::imencode(".png", img, png);
  const cv::Mat a = cv::imread(dir + "/check.png", cv::IMREAD_COLOR), b = cv::imread(dir + "/check.jpg");
  const bool ok = written && !a.empty() && cv::norm(a, img, cv::NORM_INF) == 0 && b.size() == img.size();
  std::printf("codec check: %s\n", ok ? "PNG and JPEG round trips ok" : "FAILED");
  return ok ? 0 : 1;
}
