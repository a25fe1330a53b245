#include "flexmap/training/batch_loader.h"

#include <algorithm>
#include <chrono>

#include "flexmap/core/error.h"
#include "flexmap/distributed/shard.h"
#include "flexmap/inference/image_tensor.h"
#include "flexmap/model/flexmap.h"
#include "flexmap/training/pv_seg_targets.h"

namespace flexmap::training {

data::BatchPlan rank_share(const data::BatchPlan& plan, int rank, int world_size) {
  if (world_size <= 1) return plan;
  const auto [begin, end] = dist::shard_range(static_cast<int64_t>(plan.samples.size()), rank, world_size);
  data::BatchPlan share = plan;
  share.samples.assign(plan.samples.begin() + begin, plan.samples.begin() + end);
  return share;
}

namespace {

// The batch of `step` for this rank.
TrainBatch rank_batch(const data::Dataset& dataset, const data::DynamicBatchSampler& sampler, int64_t step,
                      const LoaderSettings& options) {
  const auto plan = sampler.plan(step);
  auto batch = build_batch(dataset, rank_share(plan, options.rank, options.world_size), options);
  batch.step_sequences = static_cast<int64_t>(plan.samples.size());
  return batch;
}

}  // namespace

TrainBatch build_batch(const data::Dataset& dataset, const data::BatchPlan& plan, const LoaderSettings& options) {
  const auto start = std::chrono::steady_clock::now();
  const int64_t b = static_cast<int64_t>(plan.samples.size()), v = plan.num_views(), t = plan.num_frames;
  const int64_t s = v * t;
  const auto& size = dataset.image_size();
  TrainBatch batch;
  batch.plan = plan;
  batch.step_sequences = b;
  // host: the batch is built by the loader's workers; the trainer moves it to its device
  batch.images = torch::empty({b, s, 3, size[0], size[1]}, torch::kFloat32);
  const auto ids = model::time_major_ids(v, t);
  batch.stream_ids = ids.stream_ids;
  batch.time_ids = ids.time_ids;
  const bool pv_seg = !options.pv_seg_size.empty();
  if (pv_seg) {
    // host: as the images
    batch.pv_seg = torch::empty({b, s, options.pv_seg_classes, options.pv_seg_size.at(0), options.pv_seg_size.at(1)},
                                torch::kFloat32);
  }
  batch.targets.resize(static_cast<size_t>(b * s));
  batch.contexts.resize(batch.targets.size());
  batch.tokens.resize(batch.targets.size());
  const data::SampleRequest request{plan.cameras, options.num_points};
  for (int64_t i = 0; i < b; ++i) {
    const int64_t latest = plan.samples[static_cast<size_t>(i)];
    const auto sequence = dataset.sequence(latest, t);
    if (static_cast<int64_t>(sequence.size()) != t) {
      throw input_error(dataset.options().dataset() + " sample " + std::to_string(latest),
                        "has " + std::to_string(sequence.size() - 1) +
                            " predecessors in its scene, T = " + std::to_string(t) + " needs " + std::to_string(t - 1));
    }
    for (int64_t ti = 0; ti < t; ++ti) {
      const auto sample = dataset.sample(sequence[static_cast<size_t>(ti)], request);
      for (int64_t vi = 0; vi < v; ++vi) {
        const auto& view = sample.views[static_cast<size_t>(vi)];
        const auto k = static_cast<size_t>(i * s + ti * v + vi);
        batch.contexts[k] = sample.token + "/" + view.name;
        batch.tokens[k] = sample.token;
        inference::copy_image(view.image, batch.images[i][ti * v + vi], batch.contexts[k]);
        batch.targets[k] = build_view_targets(view.gt, options.bev_range, options.num_points, batch.contexts[k]);
        if (pv_seg) {
          batch.pv_seg[i][ti * v + vi].copy_(pv_seg_mask(view.gt, view.camera, options.pv_seg_size[0],
                                                         options.pv_seg_size[1], options.pv_seg_classes,
                                                         options.pv_seg_thickness, batch.contexts[k]));
        }
      }
    }
  }
  batch.load_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return batch;
}

BatchLoader::BatchLoader(std::shared_ptr<const data::Dataset> dataset, data::DynamicBatchSampler sampler,
                         const LoaderSettings& options, int64_t first_step)
    : dataset_(std::move(dataset)),
      sampler_(std::move(sampler)),
      options_(options),
      next_assign_(first_step),
      next_return_(first_step) {
  for (int64_t i = 0; i < options_.num_workers; ++i) workers_.emplace_back([this] { work(); });
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  space_cv_.notify_all();
  for (auto& w : workers_) w.join();
}

void BatchLoader::work() {
  for (;;) {
    int64_t step = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      const int64_t ahead = options_.prefetch * std::max<int64_t>(1, options_.num_workers);
      space_cv_.wait(lock, [&] { return stop_ || next_assign_ - next_return_ < ahead; });
      if (stop_) return;
      step = next_assign_++;
    }
    Result r;
    try {
      r.batch = rank_batch(*dataset_, sampler_, step, options_);
    } catch (...) {
      r.error = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ready_[step] = std::move(r);
    }
    ready_cv_.notify_all();
  }
}

TrainBatch BatchLoader::next() {
  if (workers_.empty()) return rank_batch(*dataset_, sampler_, next_return_++, options_);
  Result r;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_cv_.wait(lock, [&] { return ready_.count(next_return_) > 0; });
    auto it = ready_.find(next_return_);
    r = std::move(it->second);
    ready_.erase(it);
    ++next_return_;
  }
  space_cv_.notify_all();
  if (r.error) std::rethrow_exception(r.error);
  return std::move(r.batch);
}

}  // namespace flexmap::training
