#include "flexmap/data/batch_sampler.h"

#include <algorithm>
#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/core/random.h"

namespace flexmap::data {

DynamicBatchSampler::DynamicBatchSampler(const CameraConfigMap& configs, const SamplerSettings& o, SceneLayout scenes)
    : options_(o), scenes_(std::move(scenes)) {
  if (scenes_.size() < 1) throw config_error("", "data", "the training set is empty");
  for (const auto& kv : o.config_weights) {
    if (std::find(o.camera_configs.begin(), o.camera_configs.end(), kv.first) == o.camera_configs.end()) {
      throw config_error("", "train.camera_config_weights", "'" + kv.first + "' is not in train.camera_configs");
    }
  }
  for (const auto& name : o.camera_configs) {
    const auto w = o.config_weights.find(name);
    const double weight = w == o.config_weights.end() ? 1.0 : w->second;
    if (!(weight >= 0) || !std::isfinite(weight)) {
      throw config_error("", "train.camera_config_weights", "weight of '" + name + "' must be finite and >= 0");
    }
    const auto it = configs.find(name);
    if (it == configs.end()) {
      std::string known;
      for (const auto& kv : configs) known += (known.empty() ? "" : ", ") + kv.first;
      throw config_error("", "train.camera_configs",
                         "unknown camera configuration '" + name + "' (known: " + known + ")");
    }
    for (const auto t : o.num_frames) {
      const int64_t s = static_cast<int64_t>(it->second.size()) * t;
      if (t > scenes_.max_scene_length()) continue;
      const bool fits = s <= o.frames_per_batch && s <= o.max_frames_per_sequence && s >= o.min_frames_per_sequence;
      if (fits && weight > 0) choices_.push_back({name, it->second, t, weight});
    }
  }
  if (choices_.empty()) {
    throw config_error("", "train.frames_per_batch",
                       "no (camera configuration, T) pair of weight > 0 has between train.min_frames = " +
                           std::to_string(o.min_frames_per_sequence) + " and " +
                           std::to_string(std::min(o.frames_per_batch, o.max_frames_per_sequence)) +
                           " frames (train.frames_per_batch " + std::to_string(o.frames_per_batch) + ")");
  }
  // Equal weights keep the plain uniform draw (the plans of runs made before weights existed).
  bool equal = true;
  for (const auto& c : choices_) equal = equal && c.weight == choices_.front().weight;
  if (!equal) {
    double sum = 0;
    for (const auto& c : choices_) cumulative_.push_back(sum += c.weight);
  }
}

std::map<int64_t, double> DynamicBatchSampler::frames_per_sequence_distribution() const {
  double total = 0;
  for (const auto& c : choices_) total += c.weight;
  std::map<int64_t, double> out;
  for (const auto& c : choices_) out[static_cast<int64_t>(c.cameras.size()) * c.num_frames] += c.weight / total;
  return out;
}

BatchPlan DynamicBatchSampler::plan(int64_t step) const {
  Rng rng(mix_seed({options_.seed, 0x5A4D504Cull, static_cast<uint64_t>(step)}));
  size_t pick = 0;
  if (cumulative_.empty()) {
    pick = static_cast<size_t>(rng.integer(0, static_cast<int64_t>(choices_.size()) - 1));
  } else {
    const double u = rng.uniform(0.0, cumulative_.back());
    pick = static_cast<size_t>(std::upper_bound(cumulative_.begin(), cumulative_.end(), u) - cumulative_.begin());
    pick = std::min(pick, choices_.size() - 1);
  }
  const auto& c = choices_[pick];
  BatchPlan p;
  p.step = step;
  p.camera_config = c.name;
  p.cameras = c.cameras;
  p.num_frames = c.num_frames;
  // Multi-process: the sequences of every rank's frames_per_batch, split among the ranks later.
  const int64_t b = options_.num_ranks * options_.frames_per_batch / p.frames_per_sequence();
  // Latest frames with T-1 predecessors in their scene, by rejection. This ends: a T is kept only
  // when it fits the longest scene, so some sample has a full sequence (expected draws <= size).
  for (int64_t i = 0; i < b; ++i) {
    int64_t index = 0;
    do {
      index = rng.integer(0, scenes_.size() - 1);
    } while (!scenes_.has_context(index, c.num_frames));
    p.samples.push_back(index);
  }
  return p;
}

}  // namespace flexmap::data
