#pragma once
// The training loss curve as a PNG: every step's total loss (light) and its moving average (dark)
// against the step, with axes, ticks and a title.
#include <cstdint>
#include <string>
#include <vector>

namespace flexmap::train {

struct CurvePoint {
  int64_t step = 0;
  double loss = 0;
};

// Writes `path` (PNG, atomically). `window`: moving-average width in steps. Non-finite losses are
// left out. Throws flexmap::Error when there is no finite point or the file cannot be written.
void write_loss_curve(const std::string& path, const std::vector<CurvePoint>& points, const std::string& title,
                      int64_t window = 50);

// The points of a train_log.jsonl (one JSON object per step with "step", "loss", "skipped").
std::vector<CurvePoint> read_loss_log(const std::string& path);

}  // namespace flexmap::train
