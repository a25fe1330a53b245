#include "flexmap/train/trainer.h"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "flexmap/core/error.h"
#include "flexmap/core/progress.h"
#include "flexmap/train/autocast.h"
#include "flexmap/train/checkpoint.h"
#include "flexmap/train/lr_schedule.h"
#include "flexmap/train/optimizer.h"
#include "flexmap/train/training_loss.h"

namespace flexmap::train {
namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double peak_rss_gib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / (1024.0 * 1024.0);  // ru_maxrss is in KiB on Linux
}

std::shared_ptr<const data::synthetic::SyntheticDataset> make_train_dataset(const data::DataOptions& d) {
  if (d.dataset() != "synthetic") {
    throw config_error("", "data.dataset", "training reads only the synthetic world so far; no '" + d.dataset() +
                                               "' reader is built yet");
  }
  return std::make_shared<const data::synthetic::SyntheticDataset>(d, data::synthetic::Split::kTrain);
}

std::string format_terms(const std::vector<double>& v) {
  return v.empty() ? "-" : fmt::format("{:.3f}", v.back());
}

}  // namespace

Trainer::Trainer(const ExperimentOptions& options, std::string work_dir, std::string config_yaml)
    : options_(options), work_dir_(std::move(work_dir)), config_yaml_(std::move(config_yaml)),
      device_(options.run().device()) {
  if (options_.train().bf16() && !device_.is_cuda()) {
    throw config_error("", "train.bf16", "bf16 autocast needs a CUDA device (run.device is '" + options.run().device() + "')");
  }
  torch::manual_seed(static_cast<uint64_t>(options_.run().seed()));
  model_ = model::FlexMap(options_.model());
  model_->to(device_);
  trainable_ = model_->trainable_parameters();
  optimizer_ = make_optimizer(*model_, options_.train().optimizer());
  base_lr_ = scaled_lr(options_.train().optimizer(), options_.train().frames_per_batch());
  dataset_ = make_train_dataset(options_.data());
  int64_t n_train = 0;
  for (const auto& p : trainable_) n_train += p.numel();
  spdlog::info("model: {} trainable parameters ({} tensors), {} frozen tensors", n_train, trainable_.size(),
               model_->frozen_parameters().size());
  spdlog::info("lr {:.3g} = {:.3g} x {} frames per step / reference batch {}", base_lr_,
               options_.train().optimizer().lr(), options_.train().frames_per_batch(),
               options_.train().optimizer().reference_batch());
}

Trainer::~Trainer() = default;

std::string Trainer::checkpoints_dir() const { return (std::filesystem::path(work_dir_) / "checkpoints").string(); }

bool Trainer::resume() {
  const auto folder = latest_checkpoint(checkpoints_dir());
  if (!folder) return false;
  const auto state = resume_checkpoint(*folder, *model_, *optimizer_);
  step_ = state.step;
  base_lr_ = state.base_lr;
  spdlog::info("resumed from {} at step {}", *folder, step_);
  return true;
}

void Trainer::load_from(const std::string& path) { load_weights(path, *model_); }

StepRecord Trainer::train_step(const TrainBatch& batch) {
  const auto& to = options_.train();
  StepRecord r;
  r.step = step_ + 1;
  r.frames = batch.images.size(0) * batch.images.size(1);
  r.camera_config = batch.plan.camera_config;
  r.num_frames = batch.plan.num_frames;
  r.lr = learning_rate(to.optimizer(), step_, to.max_iters(), base_lr_);
  set_learning_rate(*optimizer_, r.lr);

  model_->train();
  model::FlexMapOutput out;
  {
    const CudaBf16Autocast autocast(to.bf16());  // forward only; the loss runs in fp32
    out = model_(batch.images.to(device_), batch.stream_ids.to(device_), batch.time_ids.to(device_));
  }
  if (to.bf16()) {
    out.logits = out.logits.to(torch::kFloat32);
    out.points = out.points.to(torch::kFloat32);
    if (out.pv_seg.defined()) out.pv_seg = out.pv_seg.to(torch::kFloat32);
  }
  optimizer_->zero_grad();
  // Non-finite outputs would make the matcher's costs non-finite (an error there): count them as a
  // non-finite loss instead, so the step is skipped like any other.
  const bool finite_out = out.logits.isfinite().all().item<bool>() && out.points.isfinite().all().item<bool>();
  r.loss = std::numeric_limits<double>::quiet_NaN();
  if (finite_out) {
    const auto step_loss = training_loss(out, batch, options_);
    const auto& terms = step_loss.terms;
    r.pv_seg = step_loss.pv_seg;
    r.class_ce = step_loss.class_ce;
    r.loss = terms.total.item<double>();
    r.cls = terms.cls;
    r.pts = terms.pts;
    r.dir = terms.dir;
    r.num_gt = terms.num_gt;
    if (std::isfinite(r.loss)) {
      terms.total.backward();
      r.grad_norm = clip_gradients(trainable_, to.optimizer().grad_clip());
    }
  }
  if (!std::isfinite(r.loss) || !std::isfinite(r.grad_norm)) {
    r.skipped = true;
    ++non_finite_in_row_;
    spdlog::warn("step {}: non-finite {} ({} / T={}, first sample {}): step skipped ({} in a row)", r.step,
                 std::isfinite(r.loss) ? "gradient" : "loss", r.camera_config, r.num_frames,
                 batch.tokens.empty() ? "-" : batch.tokens.front(), non_finite_in_row_);
    optimizer_->zero_grad();
    if (non_finite_in_row_ >= to.max_non_finite()) {
      throw runtime_error("training", std::to_string(non_finite_in_row_) + " non-finite losses in a row at step " +
                                          std::to_string(r.step) + " (train.max_non_finite): aborting; lower the lr "
                                          "or check the data of sample " + (batch.tokens.empty() ? "-" : batch.tokens.front()));
    }
    return r;
  }
  non_finite_in_row_ = 0;
  optimizer_->step();
  return r;
}

void Trainer::log_record(const StepRecord& r) {
  nlohmann::json j = {{"step", r.step},     {"loss", r.loss},         {"cls", r.cls},
                      {"pts", r.pts},       {"dir", r.dir},           {"lr", r.lr},
                      {"grad_norm", r.grad_norm}, {"data_s", r.data_s}, {"step_s", r.step_s},
                      {"peak_rss_gib", r.peak_rss_gib}, {"frames", r.frames}, {"num_gt", r.num_gt},
                      {"camera_config", r.camera_config}, {"T", r.num_frames}, {"skipped", r.skipped}};
  if (options_.train().loss().pv_seg_weight() > 0) j["pv_seg"] = r.pv_seg;
  if (options_.train().loss().class_ce_weight() > 0) j["class_ce"] = r.class_ce;
  std::ofstream out((std::filesystem::path(work_dir_) / "train_log.jsonl").string(), std::ios::app);
  out << j.dump() << "\n";
}

std::string Trainer::checkpoint() {
  TrainerState state;
  state.step = step_;
  state.base_lr = base_lr_;
  state.config_yaml = config_yaml_;
  const auto folder = save_checkpoint(checkpoints_dir(), *model_, *optimizer_, state);
  spdlog::info("checkpoint {}", folder);
  return folder;
}

std::string Trainer::run(int64_t until_step) {
  const auto& to = options_.train();
  const int64_t last = until_step > 0 ? std::min(until_step, to.max_iters()) : to.max_iters();
  std::string folder;
  if (step_ >= last) return latest_checkpoint(checkpoints_dir()).value_or("");
  data::SamplerOptions so;
  so.camera_configs = to.camera_configs();
  so.config_weights = to.camera_config_weights();
  so.num_frames = to.num_frames();
  so.frames_per_batch = to.frames_per_batch();
  so.seed = static_cast<uint64_t>(options_.run().seed());
  data::DynamicBatchSampler sampler(options_.data().camera_configs(), so, dataset_->size(), dataset_->frames_per_scene());
  auto lo = loader_options(options_, *model_);
  lo.num_workers = to.num_workers();
  BatchLoader loader(dataset_, sampler, lo, step_);

  ProgressOptions po;
  po.unit = "step";
  Progress progress("train", last, po);
  progress.set_done(step_);
  double window_loss = 0, window_data = 0, window_step = 0;
  int64_t window_n = 0, window_steps = 0;
  while (step_ < last) {
    auto t0 = Clock::now();
    const auto batch = loader.next();
    const double data_s = since(t0);
    t0 = Clock::now();
    auto r = train_step(batch);
    r.data_s = data_s;
    r.step_s = since(t0);
    r.peak_rss_gib = peak_rss_gib();
    ++step_;
    log_record(r);
    history_.push_back(r);
    if (!r.skipped) {
      window_loss += r.loss;
      ++window_n;
    }
    window_data += r.data_s;
    window_step += r.step_s;
    ++window_steps;
    progress.set_postfix(fmt::format("loss {:.3f} lr {:.2e}", r.loss, r.lr));
    progress.advance();
    if (step_ % to.log_interval() == 0 || step_ == last) {
      const double n = static_cast<double>(window_steps);
      const std::string aux = (to.loss().pv_seg_weight() > 0 ? fmt::format(" pv_seg {:.4f}", r.pv_seg) : "") +
                              (to.loss().class_ce_weight() > 0 ? fmt::format(" class_ce {:.4f}", r.class_ce) : "");
      spdlog::info("step {}/{} loss {:.4f} (last layer: cls {} pts {} dir {}{}) lr {:.3e} grad_norm {:.2f} data {:.3f}s "
                   "step {:.3f}s peak_rss {:.2f} GiB [{} T={}, {} frames]",
                   step_, last, window_n ? window_loss / static_cast<double>(window_n) : NAN, format_terms(r.cls),
                   format_terms(r.pts), format_terms(r.dir), aux, r.lr, r.grad_norm, window_data / n, window_step / n,
                   r.peak_rss_gib, r.camera_config, r.num_frames, r.frames);
      window_loss = window_data = window_step = 0;
      window_n = window_steps = 0;
    }
    const bool periodic = to.checkpoint_interval() > 0 && step_ % to.checkpoint_interval() == 0;
    if (periodic || step_ == last) folder = checkpoint();
    const bool eval_now = to.eval_interval() > 0 && step_ % to.eval_interval() == 0 && step_ != last;
    if (eval_now && eval_hook) {
      if (!periodic) folder = checkpoint();
      eval_hook(step_, folder);
    }
  }
  progress.finish();
  if (eval_hook) eval_hook(step_, folder);
  return folder;
}

}  // namespace flexmap::train
