#include "flexmap/evaluation/average_precision.h"

#include <algorithm>
#include <numeric>

#include "flexmap/core/error.h"

namespace flexmap::evaluation {

double area_under_envelope(const std::vector<double>& recall, const std::vector<double>& precision) {
  if (recall.size() != precision.size())
    throw runtime_error("average precision", "recall and precision differ in length");
  const size_t n = recall.size();
  std::vector<double> r(n + 2), p(n + 2);
  r[0] = 0.0;
  p[0] = 0.0;
  for (size_t i = 0; i < n; ++i) {
    r[i + 1] = recall[i];
    p[i + 1] = precision[i];
  }
  r[n + 1] = 1.0;
  p[n + 1] = 0.0;
  for (size_t i = n + 1; i > 0; --i) p[i - 1] = std::max(p[i - 1], p[i]);
  double ap = 0;
  for (size_t i = 0; i + 1 < r.size(); ++i) {
    if (r[i + 1] != r[i]) ap += (r[i + 1] - r[i]) * p[i + 1];
  }
  return ap;
}

ApResult average_precision(const std::vector<char>& tp, int64_t num_gt) {
  ApResult out;
  out.num_dets = static_cast<int64_t>(tp.size());
  std::vector<double> recall(tp.size()), precision(tp.size());
  int64_t tps = 0;
  for (size_t i = 0; i < tp.size(); ++i) {
    tps += tp[i] ? 1 : 0;
    recall[i] = num_gt > 0 ? static_cast<double>(tps) / static_cast<double>(num_gt) : 0.0;
    precision[i] = static_cast<double>(tps) / static_cast<double>(i + 1);
  }
  out.num_tp = tps;
  if (num_gt > 0) {
    out.ap = area_under_envelope(recall, precision);
    out.recall = static_cast<double>(tps) / static_cast<double>(num_gt);
  }
  return out;
}

std::vector<size_t> order_by_score(const std::vector<double>& scores) {
  std::vector<size_t> idx(scores.size());
  std::iota(idx.begin(), idx.end(), size_t{0});
  std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return scores[a] > scores[b]; });
  return idx;
}

}  // namespace flexmap::evaluation
