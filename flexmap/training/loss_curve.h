#pragma once
// The training loss curve as a PNG: every step's total loss (light) and its moving average (dark)
// against the step, the moving average of each named term given (thin, coloured, with a legend),
// axes, ticks and a title.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace flexmap::training {

struct CurvePoint {
  int64_t step = 0;
  double loss = 0;
  std::map<std::string, double> terms;  // named terms to draw (a log line's "terms", filtered)
};

// Writes `path` (PNG, atomically). `window`: moving-average width in steps. Non-finite losses are
// left out. Throws flexmap::Error when there is no finite point or the file cannot be written.
void write_loss_curve(const std::string& path, const std::vector<CurvePoint>& points, const std::string& title,
                      int64_t window = 50);

// The points of a train_log.jsonl (one JSON object per step with "step", "loss", "skipped" and
// optionally "terms"). Only the terms for which keep_term(name) holds are kept (none when empty).
std::vector<CurvePoint> read_loss_log(const std::string& path, bool (*keep_term)(const std::string&) = nullptr);

}  // namespace flexmap::training
