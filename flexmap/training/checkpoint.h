#pragma once
// Training checkpoints. One checkpoint is a folder <work_dir>/checkpoints/iter_<step>/ holding
//   model.pt      the model's parameters and buffers (torch.save zip, official-style keys)
//   optimizer.pt  the optimiser state (libtorch archive)
//   state.json    step, the sampler position (= step: plans are a function of (seed, step)), the
//                 resolved config, the hooks' state ({"hooks": {key: {name: value}}}, trainer.h)
//   rng.pt        the torch CPU generator state
// It is written into "iter_<step>.tmp" and renamed into place, then <work_dir>/checkpoints/latest
// (a one-line file naming it) is replaced atomically: a crash never leaves a half checkpoint
// behind the `latest` pointer.
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include <torch/torch.h>

#include "flexmap/io/state_dict.h"

namespace flexmap::training {

// What a trainer hook carries over a resume (trainer.h TrainerHook::state): named numbers.
using HookState = std::map<std::string, double>;
using HookStates = std::map<std::string, HookState>;  // by the hook's state key

struct TrainerState {
  int64_t step = 0;         // steps completed
  std::string config_yaml;  // resolved config of the run that wrote it
  HookStates hooks;         // e.g. {"lr_schedule": {"base_lr": 2e-4}}
};

// The folder of step `step`'s checkpoint: <checkpoints_dir>/iter_<step>.
std::string checkpoint_folder(const std::string& checkpoints_dir, int64_t step);

// Writes the checkpoint of `state.step` under `checkpoints_dir`; returns its folder.
std::string save_checkpoint(const std::string& checkpoints_dir, const torch::nn::Module& model,
                            torch::optim::Optimizer& optimizer, const TrainerState& state);

// The folder `latest` names, or nullopt when `checkpoints_dir` holds no checkpoint. Throws
// flexmap::Error when `latest` names a missing folder.
std::optional<std::string> latest_checkpoint(const std::string& checkpoints_dir);

// Restores model weights (strict), optimiser state and the RNG from a checkpoint folder and returns
// its state. Throws flexmap::Error naming the file for missing or truncated parts.
TrainerState resume_checkpoint(const std::string& folder, torch::nn::Module& model, torch::optim::Optimizer& optimizer);

// Weights only, from a checkpoint folder or a model.pt / .safetensors file; missing and unexpected
// keys are reported (logged and returned), shape mismatches throw.
io::LoadReport load_weights(const std::string& path, torch::nn::Module& model);

// The model file of a checkpoint folder, or `path` itself when it is a file.
std::string model_file(const std::string& path);

}  // namespace flexmap::training
