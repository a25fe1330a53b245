#include "flexmap/training/trainer.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>

#include <spdlog/spdlog.h>
#include <torch/cuda.h>

#include "flexmap/core/error.h"
#include "flexmap/core/memory_usage.h"
#include "flexmap/core/stop_signal.h"
#include "flexmap/data/registry/dataset_factory.h"
#include "flexmap/training/checkpoint.h"
#include "flexmap/training/lr_schedule.h"
#include "flexmap/training/optimizer.h"
#include "flexmap/training/step_agreement.h"
#include "flexmap/training/train_hooks.h"
#include "flexmap/training/training_loss.h"

namespace flexmap::training {
namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

Trainer::Trainer(const TrainerOptions& options, std::string work_dir, std::string config_yaml,
                 std::shared_ptr<dist::Communicator> comm)
    : options_(options),
      work_dir_(std::move(work_dir)),
      config_yaml_(std::move(config_yaml)),
      device_(options.device),
      comm_(comm ? std::move(comm) : dist::Communicator::local()) {
  model::vggt::check_pretrained_weights(options_.model.geometry());  // before building anything
  if (options_.train.bf16() && !device_.is_cuda()) {
    throw config_error("", "train.bf16", "bf16 autocast needs a CUDA device (run.device is '" + options.device + "')");
  }
  torch::manual_seed(static_cast<uint64_t>(options_.seed));
  model_ = model::FlexMap(options_.model);
  model_->to(device_);
  model_->set_activation_checkpointing(options_.train.activation_checkpointing());
  model_->set_bf16(options_.train.bf16(), options_.train.bf16_trainable());
  trainable_ = model_->trainable_parameters();
  optimizer_ = make_optimizer(*model_, options_.train.optimizer());
  const double base_lr = scaled_lr(options_.train.optimizer(), options_.train.frames_per_batch());
  dataset_ = data::make_dataset(options_.data, data::Split::kTrain);
  int64_t n_train = 0;
  for (const auto& p : trainable_) n_train += p.numel();
  spdlog::info("model: {} trainable parameters ({} tensors), {} frozen tensors", n_train, trainable_.size(),
               model_->frozen_parameters().size());
  spdlog::info("lr {:.3g} = {:.3g} x {} frames per step / reference batch {}", base_lr, options_.train.optimizer().lr(),
               options_.train.frames_per_batch(), options_.train.optimizer().reference_batch());
  const auto& d = comm_->options();
  buckets_ = std::make_unique<dist::GradientBuckets>(trainable_, d.bucket_mb(), d.overlap(), comm_->world_size());
  if (comm_->world_size() > 1) {
    spdlog::info("distributed: {} ranks, gradients all-reduced in {} buckets ({:.1f} MB per step, {}{})",
                 comm_->world_size(), buckets_->num_buckets(), static_cast<double>(buckets_->bytes()) / 1e6,
                 comm_->backend(), d.overlap() ? ", overlapped with backward" : "");
  }
  hooks_.push_back(std::make_shared<LrScheduleHook>(base_lr));
  if (is_main_process()) hooks_.push_back(std::make_shared<LoggingHook>());
  hooks_.push_back(std::make_shared<CheckpointHook>());  // stays last (register_hook)
}

void Trainer::register_hook(std::shared_ptr<TrainerHook> hook) {
  restore_state(*hook);
  hooks_.insert(hooks_.end() - 1, std::move(hook));  // before the checkpoint hook
}

void Trainer::restore_state(TrainerHook& hook) const {
  const auto it = restored_hooks_.find(hook.state_key());
  if (hook.state_key().empty() || it == restored_hooks_.end()) return;
  try {
    hook.load_state(it->second);
  } catch (const Error& e) {
    throw input_error((std::filesystem::path(last_checkpoint_) / "state.json").string(),
                      "hooks." + hook.state_key() + ": " + e.what());
  }
}

Trainer::~Trainer() = default;

std::string Trainer::checkpoints_dir() const { return (std::filesystem::path(work_dir_) / "checkpoints").string(); }

bool Trainer::resume() {
  const auto folder = latest_checkpoint(checkpoints_dir());
  if (!folder) return false;
  const auto state = resume_checkpoint(*folder, *model_, *optimizer_);
  step_ = state.step;
  checkpoint_step_ = step_;
  last_checkpoint_ = *folder;
  restored_hooks_ = state.hooks;
  for (auto& hook : hooks_) restore_state(*hook);
  spdlog::info("resumed from {} at step {}", *folder, step_);
  return true;
}

void Trainer::load_from(const std::string& path) { load_weights(path, *model_); }

StepRecord Trainer::run_step(const TrainBatch& batch) {
  const auto& to = options_.train;
  const auto start = Clock::now();
  StepRecord r;
  r.step = step_ + 1;
  const int64_t sequences = batch.images.size(0);
  r.frames = batch.step_sequences * batch.images.size(1);
  r.camera_config = batch.plan.camera_config;
  r.num_frames = batch.plan.num_frames;
  r.lr = optimizer_->param_groups().front().options().get_lr();
  // This rank's share of the step's views weights its loss, so that the gradients summed over the
  // ranks are those of the whole step (1 in one process).
  const double share = static_cast<double>(sequences) / static_cast<double>(batch.step_sequences);
  // `batch` normalisation divides by the whole step's GT count.
  const bool batch_norm = to.loss().normalization() == "batch";
  const StepCounts counts = batch_norm ? agree_on_counts(*comm_, batch, r.step) : StepCounts{};

  model_->train();
  // The forward autocasts as train.bf16 says (set_bf16 above); its outputs and the loss are float32.
  const auto out = model_->forward_timed(batch.images.to(device_), batch.stream_ids.to(device_),
                                         batch.time_ids.to(device_), &r.phases.forward);
  optimizer_->zero_grad();
  // Non-finite outputs would make the matcher's costs non-finite (an error there): count them as a
  // non-finite loss instead, so the step is skipped like any other.
  const bool finite_out = out.logits.isfinite().all().item<bool>() && out.points.isfinite().all().item<bool>();
  r.loss = std::numeric_limits<double>::quiet_NaN();
  torch::Tensor total;
  if (finite_out) {
    const auto clock = Clock::now();
    const auto step_loss = training_loss(out, batch, options_, batch_norm ? &counts : nullptr);
    total = step_loss.total;
    r.loss = total.item<double>();
    r.terms = step_loss.terms;
    r.num_gt = step_loss.num_gt;
    r.phases.loss = since(clock);
  }
  agreed_stop_ = agree_on_step(*comm_, r, share, finite_out && std::isfinite(r.loss));
  if (std::isfinite(r.loss)) {
    auto clock = Clock::now();
    buckets_->arm(*comm_);  // dist.overlap: buckets start during backward
    (total * share).backward();
    r.phases.backward = since(clock);
    clock = Clock::now();
    buckets_->all_reduce(*comm_);
    r.phases.all_reduce = since(clock);
    clock = Clock::now();
    r.grad_norm = clip_gradients(trainable_, to.optimizer().grad_clip());  // of the summed gradients
    r.phases.optimizer = since(clock);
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
                                          std::to_string(r.step) +
                                          " (train.max_non_finite): aborting; lower the lr "
                                          "or check the data of sample " +
                                          (batch.tokens.empty() ? "-" : batch.tokens.front()));
    }
    ++step_;
  } else {
    ++step_;
    non_finite_in_row_ = 0;
    const auto clock = Clock::now();
    optimizer_->step();
    r.phases.optimizer += since(clock);
  }
  if (device_.is_cuda()) torch::cuda::synchronize(device_.index());  // the step's kernels, not their launch
  r.step_s = since(start);
  r.peak_rss_gib = peak_resident_gib();
  return r;
}

std::string Trainer::checkpoint() {
  if (checkpoint_step_ == step_) return last_checkpoint_;
  if (is_main_process()) {
    TrainerState state;
    state.step = step_;
    state.config_yaml = config_yaml_;
    for (const auto& hook : hooks_) {
      if (!hook->state_key().empty()) state.hooks[hook->state_key()] = hook->state();
    }
    last_checkpoint_ = save_checkpoint(checkpoints_dir(), *model_, *optimizer_, state);
    spdlog::info("checkpoint {}", last_checkpoint_);
  } else {
    last_checkpoint_ = checkpoint_folder(checkpoints_dir(), step_);
  }
  // The other ranks go on once it is complete (a failed write ends rank 0, and so this barrier).
  comm_->barrier("the barrier after the checkpoint of step " + std::to_string(step_));
  checkpoint_step_ = step_;
  return last_checkpoint_;
}

void Trainer::synchronise_ranks() {
  const int w = comm_->world_size();
  // host: read here; the communicator stages it on its device
  std::vector<torch::Tensor> steps = {torch::zeros({w}, torch::kFloat64)};
  steps[0][comm_->rank()] = static_cast<double>(step_);
  comm_->all_reduce_sum(steps, "the all-reduce of the ranks' first steps");
  for (int r = 0; r < w; ++r) {
    const auto other = static_cast<int64_t>(steps[0][r].item<double>());
    if (other != step_) {
      throw runtime_error(comm_->env().describe(), "starts at step " + std::to_string(step_) + " but rank " +
                                                       std::to_string(r) + " at step " + std::to_string(other) +
                                                       ": the ranks must share one work dir (--resume reads " +
                                                       checkpoints_dir() + ")");
    }
  }
  torch::NoGradGuard no_grad;
  comm_->broadcast(trainable_, 0, "the broadcast of rank 0's parameters");
}

std::string Trainer::run(int64_t until_step) {
  const auto& to = options_.train;
  const int64_t last = until_step > 0 ? std::min(until_step, to.max_iters()) : to.max_iters();
  if (step_ >= last) return latest_checkpoint(checkpoints_dir()).value_or("");
  data::SamplerSettings so;
  so.camera_configs = to.camera_configs();
  so.config_weights = to.camera_config_weights();
  so.num_frames = to.num_frames();
  so.min_frames_per_sequence = to.min_frames();
  so.frames_per_batch = to.frames_per_batch();
  so.seed = static_cast<uint64_t>(options_.seed);
  so.num_ranks = comm_->world_size();
  data::DynamicBatchSampler sampler(options_.data.camera_configs(), so, dataset_->scenes());
  std::string draws;
  for (const auto& [s, p] : sampler.frames_per_sequence_distribution()) draws += fmt::format(" {}:{:.1f}%", s, 100 * p);
  spdlog::info("frames per sequence S (probability per step, {} (configuration, T) pairs):{}", sampler.choices().size(),
               draws);
  auto lo = loader_options(options_, *model_);
  lo.num_workers = to.num_workers();
  lo.rank = comm_->rank();
  lo.world_size = comm_->world_size();
  synchronise_ranks();
  BatchLoader loader(dataset_, sampler, lo, step_);

  for (auto& hook : hooks_) hook->before_train(*this, last);
  while (step_ < last) {
    for (auto& hook : hooks_) hook->before_step(*this, step_ + 1);
    const auto t0 = Clock::now();
    const auto batch = loader.next();
    const double data_s = since(t0);
    auto r = run_step(batch);
    r.data_s = data_s;
    history_.push_back(r);
    for (auto& hook : hooks_) hook->after_step(*this, r);
    if (const int signal = agreed_stop_) {
      stopped_by_ = signal;
      checkpoint();
      spdlog::warn("{} at step {}: checkpoint {} written; --resume continues from it", stop_signal_name(signal), step_,
                   last_checkpoint_);
      break;
    }
  }
  for (auto& hook : hooks_) hook->after_train(*this);
  return last_checkpoint_;
}

}  // namespace flexmap::training
