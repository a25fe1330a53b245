#pragma once
// The training loop (docs/design.md 1.5): dynamic batches from the prefetching loader, FlexMap
// forward, Hungarian-matched losses, AdamW with warm-up + cosine and gradient clipping. Steps with
// a non-finite loss or gradient are skipped; train.max_non_finite of them in a row abort.
//
// Every run has a communicator (distributed/communicator.h): the process group of a multi-process
// run, or the local one of a single process, whose collectives do nothing; so the loop below is
// one path. Multi-process (docs/distributed.md): every rank runs this loop in lock step on its
// share of each step's sequences; each rank's loss is weighted by its share of the step's views
// and the gradients are summed over the ranks (dist::GradientBuckets), so every rank applies the
// update of the whole step. Losses, GT counts, the non-finite check and stop requests are agreed
// in each step (step_agreement.h); rank 0 alone writes the log and the checkpoints (a barrier
// follows each checkpoint).
//
// What happens around the steps is done by hooks (train_hooks.h), called in registration order:
// the trainer registers the learning-rate schedule (before each step), the logging hook (console
// every train.log_interval steps, every step to <work_dir>/train_log.jsonl) and the checkpoint
// hook (every train.checkpoint_interval steps and at the end, checkpoint.h), which stays last; the
// app adds the evaluation hook. So a checkpoint of step k holds every hook's state (HookState)
// after step k, and resume() hands it back.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "flexmap/distributed/communicator.h"
#include "flexmap/distributed/gradient_buckets.h"
#include "flexmap/model/flexmap.h"
#include "flexmap/training/batch_loader.h"
#include "flexmap/training/checkpoint.h"
#include "flexmap/training/train_options.h"
#include "flexmap/training/training_loss.h"

namespace flexmap::training {

// Where one step's time went, s (forward stages from FlexMap::forward_timed).
struct StepPhases {
  model::StageTimes forward;
  double loss = 0, backward = 0, optimizer = 0;  // optimizer: gradient clipping + AdamW
  double all_reduce = 0;                         // the gradients' all-reduce (multi-process)
};

struct StepRecord {
  int64_t step = 0;  // 1-based: the step just completed
  double loss = 0;   // the weighted total (NaN when non-finite); of the whole step over all ranks
  LossDict terms;    // every term by name (training_loss.h), of the whole step
  double lr = 0, grad_norm = 0;
  double data_s = 0, step_s = 0;  // waiting for the batch / forward + backward + update
  double peak_rss_gib = 0;
  int64_t frames = 0, num_gt = 0;  // of the whole step over all ranks
  std::string camera_config;
  int64_t num_frames = 1;  // T
  bool skipped = false;    // non-finite loss or gradient
  StepPhases phases;
};

class Trainer;

// Called by Trainer::run. The default implementations do nothing and have no state.
class TrainerHook {
 public:
  virtual ~TrainerHook() = default;
  virtual void before_train(Trainer& /*trainer*/, int64_t /*last_step*/) {}
  // Before step `step` (1-based: the step about to run) takes its batch.
  virtual void before_step(Trainer& /*trainer*/, int64_t /*step*/) {}
  virtual void after_step(Trainer& /*trainer*/, const StepRecord& /*record*/) {}
  virtual void after_train(Trainer& /*trainer*/) {}
  // A hook with state names it ("" : none, the default); state() is saved with each checkpoint
  // and load_state() gets it back from the checkpoint a run resumes from.
  virtual std::string state_key() const { return ""; }
  virtual HookState state() const { return {}; }
  virtual void load_state(const HookState& /*state*/) {}
};

class Trainer {
 public:
  // Builds the model, optimiser and dataset from the resolved options and registers the logging
  // (rank 0) and checkpoint hooks. work_dir holds the log, train_log.jsonl and checkpoints/.
  // `comm`: the process group of a multi-process run (nullptr: one process, a local communicator).
  Trainer(const TrainerOptions& options, std::string work_dir, std::string config_yaml,
          std::shared_ptr<dist::Communicator> comm = nullptr);
  ~Trainer();

  // Continues from the latest checkpoint of work_dir (returns false when there is none).
  bool resume();
  // Weights only from a checkpoint folder or model file (missing / unexpected keys reported).
  void load_from(const std::string& path);

  // Trains until train.max_iters (or `until_step` when > 0). Returns the last checkpoint folder.
  // A stop request (SIGINT / SIGTERM, core/stop_signal.h) ends it after the current step with a
  // checkpoint of that step; stopped_by() then names the signal and the hooks' final work
  // (evaluation) is skipped.
  std::string run(int64_t until_step = 0);
  int stopped_by() const { return stopped_by_; }
  // One optimisation step on `batch` (forward, loss, backward, clipping, AdamW) at the learning
  // rate the optimiser holds (the schedule hook sets it before each step of run()); advances
  // step(). bench_train times it.
  StepRecord run_step(const TrainBatch& batch);

  // Adds `hook` after the others but before the checkpoint hook. A hook registered after resume()
  // gets its restored state here.
  void register_hook(std::shared_ptr<TrainerHook> hook);
  // Writes a checkpoint of the current step (once per step: a second call returns the same folder).
  // Multi-process: rank 0 writes it, every rank returns its folder after a barrier.
  std::string checkpoint();
  // The folder of the latest checkpoint written or resumed from ("" before the first).
  const std::string& last_checkpoint() const { return last_checkpoint_; }

  int64_t step() const { return step_; }
  const std::vector<StepRecord>& history() const { return history_; }
  const TrainerOptions& options() const { return options_; }
  const std::string& work_dir() const { return work_dir_; }
  model::FlexMap& model() { return model_; }
  torch::optim::Optimizer& optimizer() { return *optimizer_; }
  const data::Dataset& dataset() const { return *dataset_; }
  std::string checkpoints_dir() const;
  // The process group (the local one in one process) and whether this process writes the run's
  // files (rank 0).
  dist::Communicator& communicator() const { return *comm_; }
  bool is_main_process() const { return comm_->rank() == 0; }

 private:
  // Every rank at the same step, rank 0's trainable parameters on all.
  void synchronise_ranks();
  // The hook's state from the checkpoint resumed from, if it has one there.
  void restore_state(TrainerHook& hook) const;

  TrainerOptions options_;
  std::string work_dir_, config_yaml_;
  torch::Device device_;
  model::FlexMap model_{nullptr};
  std::unique_ptr<torch::optim::AdamW> optimizer_;
  std::vector<torch::Tensor> trainable_;
  std::shared_ptr<const data::Dataset> dataset_;
  std::vector<std::shared_ptr<TrainerHook>> hooks_;
  HookStates restored_hooks_;  // by state key, from the checkpoint resumed from
  int64_t step_ = 0;
  int64_t checkpoint_step_ = -1;
  int stopped_by_ = 0;
  std::string last_checkpoint_;
  int64_t non_finite_in_row_ = 0;
  std::vector<StepRecord> history_;
  std::shared_ptr<dist::Communicator> comm_;
  std::unique_ptr<dist::GradientBuckets> buckets_;
  int agreed_stop_ = 0;  // the stop request agreed in the last step (step_agreement.h)
};

}  // namespace flexmap::training
