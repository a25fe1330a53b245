#include "flexmap/training/loss_curve.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "flexmap/core/error.h"
#include "flexmap/evaluation/axis_ticks.h"
#include "flexmap/evaluation/drawing.h"

namespace flexmap::training {

void write_loss_curve(const std::string& path, const std::vector<CurvePoint>& points, const std::string& title,
                      int64_t window) {
  std::vector<CurvePoint> pts;
  for (const auto& p : points) {
    if (std::isfinite(p.loss)) pts.push_back(p);
  }
  if (pts.empty()) throw runtime_error(path, "no finite loss to plot");
  const auto moving_average = [&](const auto& value) {
    std::vector<double> avg(pts.size());
    double sum = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      sum += value(pts[i]);
      if (i >= static_cast<size_t>(window)) sum -= value(pts[i - static_cast<size_t>(window)]);
      avg[i] = sum / static_cast<double>(std::min<size_t>(i + 1, static_cast<size_t>(window)));
    }
    return avg;
  };
  const auto avg = moving_average([](const CurvePoint& p) { return p.loss; });
  std::vector<std::string> term_names;  // every name present in the last point
  for (const auto& kv : pts.back().terms) term_names.push_back(kv.first);
  const int w = 900, h = 500, left = 70, right = 20, top = 40, bottom = 50;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const double x0 = static_cast<double>(pts.front().step), x1 = std::max(x0 + 1, static_cast<double>(pts.back().step));
  double y1 = 0;  // the largest value drawn: the total or a term
  for (const auto& p : pts) {
    y1 = std::max(y1, p.loss);
    for (const auto& kv : p.terms) y1 = std::max(y1, kv.second);
  }
  // Round ticks: the value axis from 0 to the first tick at or above the largest value, the step
  // axis over the logged steps with ticks at round steps inside them.
  const evaluation::AxisTicks y_ticks = evaluation::round_ticks(0, std::max(y1, 1e-9), 5);
  const evaluation::AxisTicks x_ticks = evaluation::round_ticks(x0, x1, 6, /*widen=*/false);
  y1 = y_ticks.hi;
  const auto px = [&](double x, double y) {
    return cv::Point(left + static_cast<int>((x - x0) / (x1 - x0) * (w - left - right)),
                     h - bottom - static_cast<int>(y / y1 * (h - top - bottom)));
  };
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  for (size_t i = 0; i < y_ticks.values.size(); ++i) {
    const double y = y_ticks.values[i];
    cv::line(img, px(x0, y), px(x1, y), cv::Scalar(230, 230, 230), 1);
    cv::putText(img, y_ticks.labels[i], cv::Point(5, px(x0, y).y + 4), font, 0.4, cv::Scalar(60, 60, 60), 1);
  }
  for (size_t i = 0; i < x_ticks.values.size(); ++i) {
    const int at = px(x_ticks.values[i], 0).x;
    cv::line(img, cv::Point(at, h - bottom), cv::Point(at, h - bottom + 4), cv::Scalar(60, 60, 60), 1);
    const int width = cv::getTextSize(x_ticks.labels[i], font, 0.4, 1, nullptr).width;
    cv::putText(img, x_ticks.labels[i], cv::Point(at - width / 2, h - bottom + 18), font, 0.4, cv::Scalar(60, 60, 60),
                1);
  }
  cv::rectangle(img, px(x0, y1), px(x1, 0), cv::Scalar(0, 0, 0), 1);
  for (size_t i = 1; i < pts.size(); ++i) {
    cv::line(img, px(static_cast<double>(pts[i - 1].step), pts[i - 1].loss),
             px(static_cast<double>(pts[i].step), pts[i].loss), cv::Scalar(235, 190, 150), 1, cv::LINE_AA);
  }
  for (size_t i = 1; i < pts.size(); ++i) {
    cv::line(img, px(static_cast<double>(pts[i - 1].step), avg[i - 1]), px(static_cast<double>(pts[i].step), avg[i]),
             cv::Scalar(160, 60, 0), 2, cv::LINE_AA);
  }
  // Terms: moving averages in the colours of a small palette (a missing value counts as 0).
  const cv::Scalar palette[] = {{40, 160, 40}, {40, 40, 200}, {160, 40, 160},
                                {0, 140, 200}, {120, 120, 0}, {90, 90, 90}};
  for (size_t k = 0; k < term_names.size(); ++k) {
    const auto& name = term_names[k];
    const auto term_avg = moving_average([&](const CurvePoint& p) {
      const auto it = p.terms.find(name);
      return it == p.terms.end() ? 0.0 : it->second;
    });
    const auto colour = palette[k % (sizeof(palette) / sizeof(palette[0]))];
    for (size_t i = 1; i < pts.size(); ++i) {
      cv::line(img, px(static_cast<double>(pts[i - 1].step), term_avg[i - 1]),
               px(static_cast<double>(pts[i].step), term_avg[i]), colour, 1, cv::LINE_AA);
    }
    const cv::Point at(w - right - 110, top + 16 + 16 * static_cast<int>(k));
    cv::line(img, at + cv::Point(0, -4), at + cv::Point(18, -4), colour, 2, cv::LINE_AA);
    cv::putText(img, name, at + cv::Point(24, 0), font, 0.4, colour, 1, cv::LINE_AA);
  }
  cv::putText(img, title, cv::Point(left, 25), font, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, fmt::format("step (light: per step, dark: mean of {})", window), cv::Point(w / 2 - 150, h - 12),
              font, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  evaluation::write_png(path, img);
}

std::vector<CurvePoint> read_loss_log(const std::string& path, bool (*keep_term)(const std::string&)) {
  std::ifstream in(path);
  if (!in) throw input_error(path, "cannot read the training log");
  std::vector<CurvePoint> out;
  std::string line;
  int64_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    try {
      const auto j = nlohmann::json::parse(line);
      if (j.value("skipped", false) || j.at("loss").is_null()) continue;  // non-finite losses are written as null
      const int64_t step = j.at("step").get<int64_t>();
      // A resumed run logs the steps after its checkpoint again: the later line wins.
      while (!out.empty() && out.back().step >= step) out.pop_back();
      CurvePoint p{step, j.at("loss").get<double>(), {}};
      const auto terms = j.find("terms");
      if (keep_term && terms != j.end() && terms->is_object()) {
        for (const auto& [name, value] : terms->items()) {
          if (keep_term(name) && value.is_number()) p.terms[name] = value.get<double>();
        }
      }
      out.push_back(std::move(p));
    } catch (const nlohmann::json::exception& e) {
      throw input_error(path + ":" + std::to_string(n), std::string("malformed log line: ") + e.what());
    }
  }
  return out;
}

}  // namespace flexmap::training
