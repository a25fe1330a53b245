#pragma once
// The trainer's hooks (trainer.h): what runs around the steps, one concern each.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "flexmap/core/progress.h"
#include "flexmap/training/trainer.h"

namespace flexmap::training {

// The learning-rate schedule (lr_schedule.h): before each step, the optimiser's learning rate is
// the schedule's at that step, from `base_lr` (after batch scaling). State: {"base_lr"}, so that a
// resumed run keeps the schedule it started with.
class LrScheduleHook : public TrainerHook {
 public:
  explicit LrScheduleHook(double base_lr) : base_lr_(base_lr) {}
  void before_step(Trainer& trainer, int64_t step) override;
  std::string state_key() const override { return "lr_schedule"; }
  HookState state() const override { return {{"base_lr", base_lr_}}; }
  void load_state(const HookState& state) override;
  double base_lr() const { return base_lr_; }

 private:
  double base_lr_;
};

// The progress bar (rate and ETA on a terminal), one console line every train.log_interval steps
// (mean loss of the window, the headline terms of the last step, lr, gradient norm, data and step
// time, peak memory, the step's configuration) and every step as one JSON object appended to
// <work_dir>/train_log.jsonl: {"step", "loss", "terms": {name: value}, "lr", "grad_norm",
// "data_s", "step_s", "peak_rss_gib", "frames", "num_gt", "camera_config", "T", "skipped"}.
class LoggingHook : public TrainerHook {
 public:
  void before_train(Trainer& trainer, int64_t last_step) override;
  void after_step(Trainer& trainer, const StepRecord& record) override;
  void after_train(Trainer& trainer) override;

 private:
  std::unique_ptr<Progress> progress_;
  int64_t last_step_ = 0;
  double window_loss_ = 0, window_data_ = 0, window_step_ = 0;
  int64_t window_n_ = 0, window_steps_ = 0;
};

// A checkpoint every train.checkpoint_interval steps and at the last step.
class CheckpointHook : public TrainerHook {
 public:
  void before_train(Trainer& trainer, int64_t last_step) override;
  void after_step(Trainer& trainer, const StepRecord& record) override;

 private:
  int64_t last_step_ = 0;
};

// Runs `evaluate(step, checkpoint folder)` every train.eval_interval steps (with a checkpoint of
// that step) and once at the end of the run.
class EvalHook : public TrainerHook {
 public:
  explicit EvalHook(std::function<void(int64_t, const std::string&)> evaluate) : evaluate_(std::move(evaluate)) {}
  void before_train(Trainer& trainer, int64_t last_step) override;
  void after_step(Trainer& trainer, const StepRecord& record) override;
  void after_train(Trainer& trainer) override;

 private:
  std::function<void(int64_t, const std::string&)> evaluate_;
  int64_t last_step_ = 0;
};

}  // namespace flexmap::training
