#pragma once
// Dynamic batch sampling (docs/design.md 1.5): every step holds a fixed number of frames; the camera
// configuration and the number of timesteps T are drawn per step, and the step holds
// B = floor(frames_per_batch / S) sequences of S = V x T frames, all with the same
// (configuration, T), drawn with probability proportional to the configuration's weight (uniform
// over the fitting pairs by default). Each step's plan is a pure function of (seed, step), so
// resuming at step k continues exactly where an uninterrupted run would be, with no sampler state
// to save.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "flexmap/data/data_options.h"
#include "flexmap/data/scene_layout.h"

namespace flexmap::data {

struct BatchPlan {
  int64_t step = 0;
  std::string camera_config;         // name, e.g. "front_back"
  std::vector<std::string> cameras;  // its V streams, in configuration order
  int64_t num_frames = 1;            // T
  std::vector<int64_t> samples;      // B dataset indices: each sequence's latest frame
  int64_t num_views() const { return static_cast<int64_t>(cameras.size()); }
  int64_t frames_per_sequence() const { return num_views() * num_frames; }  // S
};

struct SamplerSettings {
  std::vector<std::string> camera_configs;       // names in `configs`
  std::map<std::string, double> config_weights;  // by configuration name; one not listed weighs 1
  std::vector<int64_t> num_frames;               // choices of T
  int64_t frames_per_batch = 48;                 // per rank (device)
  int64_t min_frames_per_sequence = 1;           // S is never below this (train.min_frames; the paper: 2)
  int64_t max_frames_per_sequence = 24;          // S never exceeds this (docs/design.md: S in 2..24)
  uint64_t seed = 0;
  // Multi-process training: a step holds B = floor(num_ranks x frames_per_batch / S) sequences,
  // which the ranks split (at least one each, since S <= frames_per_batch); the pairs that fit
  // stay those of one rank's frames_per_batch.
  int64_t num_ranks = 1;
};

class DynamicBatchSampler {
 public:
  // Draws from the samples of `scenes` that have a full T-frame sequence (SceneLayout::has_context);
  // a T longer than every scene is never drawn. Throws flexmap::Error (config) for an unknown
  // configuration name or when no (configuration, T) pair fits frames_per_batch.
  DynamicBatchSampler(const CameraConfigMap& configs, const SamplerSettings& options, SceneLayout scenes);

  BatchPlan plan(int64_t step) const;

  struct Choice {
    std::string name;
    std::vector<std::string> cameras;
    int64_t num_frames = 1;
    double weight = 1.0;  // the configuration's weight: P(pair) = weight / sum of the weights
  };
  // The (configuration, T) pairs drawn from (configurations of weight 0 have none).
  const std::vector<Choice>& choices() const { return choices_; }
  // The probability of each S = V x T a step can have (the sum over its pairs), by S.
  std::map<int64_t, double> frames_per_sequence_distribution() const;

 private:
  std::vector<Choice> choices_;
  std::vector<double> cumulative_;  // running sums of the choices' weights; empty when all are equal
  SamplerSettings options_;
  SceneLayout scenes_;
};

}  // namespace flexmap::data
