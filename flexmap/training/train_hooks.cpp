#include "flexmap/training/train_hooks.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "flexmap/core/error.h"
#include "flexmap/training/lr_schedule.h"

namespace flexmap::training {

void LrScheduleHook::before_step(Trainer& trainer, int64_t step) {
  const auto& o = trainer.options().train;
  set_learning_rate(trainer.optimizer(), learning_rate(o.optimizer(), step - 1, o.max_iters(), base_lr_));
}

void LrScheduleHook::load_state(const HookState& state) {
  const auto it = state.find("base_lr");
  if (it == state.end() || !(it->second > 0)) {
    throw runtime_error("lr schedule", "no positive base_lr");
  }
  base_lr_ = it->second;
}

void LoggingHook::before_train(Trainer& trainer, int64_t last_step) {
  last_step_ = last_step;
  ProgressSettings po;
  po.unit = "step";
  progress_ = std::make_unique<Progress>("train", last_step, po);
  progress_->set_done(trainer.step());
}

void LoggingHook::after_step(Trainer& trainer, const StepRecord& r) {
  const nlohmann::json j = {{"step", r.step},
                            {"loss", r.loss},
                            {"terms", r.terms},
                            {"lr", r.lr},
                            {"grad_norm", r.grad_norm},
                            {"data_s", r.data_s},
                            {"step_s", r.step_s},
                            {"peak_rss_gib", r.peak_rss_gib},
                            {"frames", r.frames},
                            {"num_gt", r.num_gt},
                            {"camera_config", r.camera_config},
                            {"T", r.num_frames},
                            {"skipped", r.skipped}};
  std::ofstream((std::filesystem::path(trainer.work_dir()) / "train_log.jsonl").string(), std::ios::app)
      << j.dump() << "\n";
  if (!r.skipped) {
    window_loss_ += r.loss;
    ++window_n_;
  }
  window_data_ += r.data_s;
  window_step_ += r.step_s;
  ++window_steps_;
  progress_->set_postfix(fmt::format("loss {:.3f} lr {:.2e}", r.loss, r.lr));
  progress_->advance();
  if (r.step % trainer.options().train.log_interval() != 0 && r.step != last_step_) return;
  std::string terms;
  for (const auto& [name, value] : r.terms) {
    if (is_headline_term(name)) terms += fmt::format("{}{} {:.4f}", terms.empty() ? "" : " ", name, value);
  }
  const double n = static_cast<double>(window_steps_);
  spdlog::info(
      "step {}/{} loss {:.4f} ({}) lr {:.3e} grad_norm {:.2f} data {:.3f}s step {:.3f}s peak_rss {:.2f} GiB "
      "[{} T={}, {} frames]",
      r.step, last_step_, window_n_ ? window_loss_ / static_cast<double>(window_n_) : NAN, terms.empty() ? "-" : terms,
      r.lr, r.grad_norm, window_data_ / n, window_step_ / n, r.peak_rss_gib, r.camera_config, r.num_frames, r.frames);
  window_loss_ = window_data_ = window_step_ = 0;
  window_n_ = window_steps_ = 0;
}

void LoggingHook::after_train(Trainer&) {
  if (progress_) progress_->finish();
}

void CheckpointHook::before_train(Trainer&, int64_t last_step) { last_step_ = last_step; }

void CheckpointHook::after_step(Trainer& trainer, const StepRecord& r) {
  const int64_t interval = trainer.options().train.checkpoint_interval();
  if ((interval > 0 && r.step % interval == 0) || r.step == last_step_) trainer.checkpoint();
}

void EvalHook::before_train(Trainer&, int64_t last_step) { last_step_ = last_step; }

void EvalHook::after_step(Trainer& trainer, const StepRecord& r) {
  const int64_t interval = trainer.options().train.eval_interval();
  if (interval > 0 && r.step % interval == 0 && r.step != last_step_) evaluate_(r.step, trainer.checkpoint());
}

void EvalHook::after_train(Trainer& trainer) {
  if (trainer.stopped_by() == 0) evaluate_(trainer.step(), trainer.last_checkpoint());  // not when stopped early
}

}  // namespace flexmap::training
