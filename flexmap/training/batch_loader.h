#pragma once
// The training loader: turns each step's BatchPlan (dynamic batch sampling) into tensors — images
// [B, S, 3, H, W] in [0, 1] (time-major s = t*V + v, t = T-1 the sequence's latest frame), stream
// and time ids, and the targets of every view — rendering / decoding in worker threads ahead of
// the trainer. Batches come out in step order whatever the number of workers; a worker's error
// is rethrown by next() for the step it happened in.
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <torch/torch.h>

#include "flexmap/data/batch_sampler.h"
#include "flexmap/data/dataset.h"
#include "flexmap/training/targets.h"

namespace flexmap::training {

struct TrainBatch {
  data::BatchPlan plan;                // this rank's share of the step (all of it in one process)
  int64_t step_sequences = 0;          // B of the whole step, over all ranks
  torch::Tensor images;                // [B, S, 3, H, W] float in [0, 1]
  torch::Tensor stream_ids, time_ids;  // [S] int64
  std::vector<ViewTargets> targets;    // B*S, index b*S + s
  torch::Tensor pv_seg;                // [B, S, K, H', W'] {0, 1}; undefined unless LoaderSettings.pv_seg_size
  std::vector<std::string> contexts;   // B*S "<sample token>/<camera>"
  std::vector<std::string> tokens;     // B*S sample tokens
  double load_seconds = 0;             // worker time spent on this batch
};

struct LoaderSettings {
  int64_t num_workers = 1;  // 0 = build batches in next() on the calling thread
  int64_t prefetch = 2;     // batches built ahead per worker
  int64_t num_points = 20;  // P
  std::vector<double> bev_range = {-30, -30, 30, 30};
  // Targets of the auxiliary pv_seg loss (pv_seg_targets.h): grid {H', W'} (empty = none), K, width.
  std::vector<int64_t> pv_seg_size;
  int64_t pv_seg_classes = 3;
  int pv_seg_thickness = 1;
  // Multi-process training: each rank builds its contiguous share of every step's sequences
  // (dist::shard_range); the plans stay those of (seed, step), whatever the number of ranks.
  int rank = 0, world_size = 1;
};

// This rank's share of a step's plan (the plan itself for one rank).
data::BatchPlan rank_share(const data::BatchPlan& plan, int rank, int world_size);

// One batch of `plan` (used by the loader and by tests). Throws flexmap::Error when a planned
// sample has fewer than T-1 predecessors in its scene.
TrainBatch build_batch(const data::Dataset& dataset, const data::BatchPlan& plan, const LoaderSettings& options);

class BatchLoader {
 public:
  BatchLoader(std::shared_ptr<const data::Dataset> dataset, data::DynamicBatchSampler sampler,
              const LoaderSettings& options, int64_t first_step);
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  // The batch of the next step (first_step, first_step + 1, ...).
  TrainBatch next();

 private:
  struct Result {
    TrainBatch batch;
    std::exception_ptr error;
  };
  void work();

  std::shared_ptr<const data::Dataset> dataset_;
  data::DynamicBatchSampler sampler_;
  LoaderSettings options_;
  std::mutex mutex_;
  std::condition_variable ready_cv_, space_cv_;
  std::map<int64_t, Result> ready_;
  int64_t next_assign_, next_return_;
  bool stop_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace flexmap::training
