#include "flexmap/training/step_agreement.h"

#include <cmath>
#include <csignal>
#include <limits>
#include <string>
#include <vector>

#include "flexmap/core/stop_signal.h"

namespace flexmap::training {

StepCounts agree_on_counts(dist::Communicator& comm, const TrainBatch& batch, int64_t step) {
  int64_t num_gt = 0;
  for (const auto& t : batch.targets) num_gt += t.num_gt();
  std::vector<torch::Tensor> c = {
      // host: read here; the communicator stages it on its device
      torch::tensor({static_cast<double>(batch.targets.size()), static_cast<double>(num_gt)}, torch::kFloat64)};
  comm.all_reduce_sum(c, "the all-reduce of step " + std::to_string(step) + "'s GT count");
  const auto h = c[0].accessor<double, 1>();
  StepCounts counts;
  counts.views = static_cast<int64_t>(std::llround(h[0]));
  counts.num_gt = static_cast<int64_t>(std::llround(h[1]));
  return counts;
}

int agree_on_step(dist::Communicator& comm, StepRecord& r, double share, bool finite) {
  const int local_stop = stop_requested();
  // [share-weighted loss, ranks with a non-finite loss, GT count, ranks asked to stop]
  // host: read here; the communicator stages it on its device
  std::vector<torch::Tensor> head = {torch::tensor(
      {finite ? share * r.loss : 0.0, finite ? 0.0 : 1.0, static_cast<double>(r.num_gt), local_stop ? 1.0 : 0.0},
      torch::kFloat64)};
  comm.all_reduce_sum(head, "the all-reduce of step " + std::to_string(r.step) + "'s loss");
  const auto h = head[0].accessor<double, 1>();
  r.num_gt = static_cast<int64_t>(std::llround(h[2]));
  // Another rank's request: stop as if this one had been asked (SIGTERM).
  const int stop = h[3] > 0 ? (local_stop ? local_stop : SIGTERM) : 0;
  if (h[1] > 0) {
    r.loss = std::numeric_limits<double>::quiet_NaN();
    return stop;
  }
  r.loss = h[0];
  // The terms (the same names on every rank: one config), share-weighted like the loss.
  std::vector<double> values;
  for (const auto& kv : r.terms) values.push_back(share * kv.second);
  // host: as above
  std::vector<torch::Tensor> terms = {torch::tensor(values, torch::kFloat64)};
  comm.all_reduce_sum(terms, "the all-reduce of step " + std::to_string(r.step) + "'s loss terms");
  const auto t = terms[0].accessor<double, 1>();
  int64_t i = 0;
  for (auto& kv : r.terms) kv.second = t[i++];
  return stop;
}

}  // namespace flexmap::training
