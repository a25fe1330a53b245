#pragma once
// Average precision as MapTR computes it (mmdet's average_precision, mode 'area'):
//   recall r_i = TP_i / num_gt, precision p_i = TP_i / (TP_i + FP_i) after the i-th detection in
//   descending score order; r = [0, r_1..r_n, 1], p = [0, p_1..p_n, 0]; p_i <- max(p_i, p_{i+1})
//   from the right (the monotone precision envelope); AP = sum_i (r_{i+1} - r_i) * p_{i+1}.
// The appended recall 1 has precision 0, so recall that is never reached adds nothing.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace flexmap::evaluation {

// Area under the monotone envelope of a PR curve given as its points in detection order
// (recall non-decreasing). Both lists have the same length (may be empty: AP 0).
double area_under_envelope(const std::vector<double>& recall, const std::vector<double>& precision);

struct ApResult {
  std::optional<double> ap;      // nullopt when num_gt == 0 (undefined)
  std::optional<double> recall;  // TP / num_gt over all detections; nullopt when num_gt == 0
  int64_t num_tp = 0;
  int64_t num_dets = 0;
};

// `tp[i]` is 1 when the i-th detection (already in descending score order) is a true positive.
ApResult average_precision(const std::vector<char>& tp, int64_t num_gt);

// Indices of `scores` in descending order; ties keep their input order (stable).
std::vector<size_t> order_by_score(const std::vector<double>& scores);

}  // namespace flexmap::evaluation
