// The model, the targets, the matcher, the losses, AdamW and the prediction path on the device named
// by $FLEXMAP_TEST_DEVICE (default cpu; `cuda` on a GPU host: scripts/gpu_check.sh runs the
// [device] cases so). Off the CPU, each figure is compared with the same run on the CPU.
#include <algorithm>
#include <cstdlib>
#include <string>

#include "flexmap/data/registry/dataset_factory.h"
#include "flexmap/inference/predict.h"
#include "flexmap/training/trainer.h"
#include "support/catch.h"
#include "support/fixtures.h"
#include "support/train_test_support.h"

using namespace flexmap;

namespace {

// The device of the [device] cases, said in the test's output: on the CPU, whether this libtorch
// is a CUDA build (FLEXMAP_WITH_CUDA: TorchConfig found libc10_cuda) without a GPU; a GPU asked for
// where there is none fails here with that message rather than deep inside libtorch.
std::string test_device() {
  const char* env = std::getenv("FLEXMAP_TEST_DEVICE");
  const std::string device = env && *env ? env : "cpu";
  const bool gpu = torch::cuda::is_available();
  if (device == "cpu") {
#if defined(FLEXMAP_WITH_CUDA)
    WARN((gpu ? "a CUDA build of libtorch with " + std::to_string(torch::cuda::device_count()) +
                    " GPU(s): the [device] cases run on the CPU (FLEXMAP_TEST_DEVICE=cuda runs them on the GPU)"
              : std::string("a CUDA build of libtorch and no GPU is present (torch::cuda::is_available() is "
                            "false): the [device] cases run on the CPU")));
#else
    WARN("a CPU build of libtorch: the [device] cases run on the CPU");
#endif
  } else if (torch::Device(device).is_cuda() && !gpu) {
    FAIL("FLEXMAP_TEST_DEVICE=" << device << " but no GPU is present (torch::cuda::is_available() is false)");
  }
  return device;
}

// The small experiment without dropout (so that devices draw no different masks), on `device`.
training::TrainerOptions device_options(const std::string& device, int64_t steps) {
  auto o = testing::small_experiment(steps);
  o.model().decoder().dropout(0.0);
  auto t = trainer_options(o);
  t.device = device;
  return t;
}

struct OneStep {
  training::StepRecord record;
  std::vector<torch::Tensor> before, after;  // trainable parameters, on the CPU
  torch::Device device = torch::kCPU;
};

OneStep one_step(const std::string& device, const std::string& name) {
  training::Trainer trainer(device_options(device, 1), testing::temp_dir(name), "");
  OneStep out;
  for (const auto& p : trainer.model()->trainable_parameters())
    out.before.push_back(p.detach().to(torch::kCPU).clone());
  trainer.run();
  out.record = trainer.history().at(0);
  const auto params = trainer.model()->trainable_parameters();
  out.device = params.front().device();
  for (const auto& p : params) out.after.push_back(p.detach().to(torch::kCPU));
  return out;
}

}  // namespace

TEST_CASE("one training step (forward, loss, backward, AdamW) on the test device", "[training][device]") {
  const std::string device = test_device();
  INFO("FLEXMAP_TEST_DEVICE=" << device);
  const auto run = one_step(device, "device_step");
  CHECK(run.device.type() == torch::Device(device).type());  // "cuda" has no index, its tensors say cuda:0
  CHECK_FALSE(run.record.skipped);
  CHECK(std::isfinite(run.record.loss));
  CHECK(run.record.grad_norm > 0);
  double moved = 0;
  for (size_t i = 0; i < run.before.size(); ++i) moved += (run.after[i] - run.before[i]).abs().sum().item<double>();
  CHECK(moved > 0);
  if (device != "cpu") {
    // The same step on the CPU: same weights (seeded on the CPU), same batch. Tolerance 1e-3
    // relative: cuDNN convolutions may use TF32 and other summation orders.
    const auto cpu = one_step("cpu", "device_step_cpu");
    CHECK(run.record.loss == Approx(cpu.record.loss).epsilon(1e-3));
    CHECK(run.record.grad_norm == Approx(cpu.record.grad_norm).epsilon(1e-2));
    for (size_t i = 0; i < run.after.size(); ++i) {
      INFO("parameter " << i);
      CHECK((run.after[i] - cpu.after[i]).abs().max().item<double>() <= 1e-3);
    }
  }
}

TEST_CASE("prediction on the test device gives the CPU's elements", "[training][device]") {
  const std::string device = test_device();
  INFO("FLEXMAP_TEST_DEVICE=" << device);
  const auto o = testing::small_experiment();
  const auto ds = data::make_dataset(o.data(), data::Split::kVal);
  torch::manual_seed(0);
  model::FlexMap net(o.model());
  net->eval();
  inference::PredictSettings po;
  po.top_k = 5;
  po.num_frames = 2;
  po.num_samples = 2;
  const auto cpu = inference::predict_dataset(net, *ds, {"CAM_FRONT", "CAM_BACK"}, po);
  net->to(torch::Device(device));
  const auto dev = inference::predict_dataset(net, *ds, {"CAM_FRONT", "CAM_BACK"}, po);
  REQUIRE(dev.predictions.frames.size() == cpu.predictions.frames.size());
  // Near-equal scores of an untrained model may swap places between devices: compare each frame's
  // scores as sorted lists, and the raw outputs below.
  for (size_t f = 0; f < cpu.predictions.frames.size(); ++f) {
    std::vector<double> a, b;
    for (const auto& e : dev.predictions.frames[f].elements) a.push_back(e.score);
    for (const auto& e : cpu.predictions.frames[f].elements) b.push_back(e.score);
    REQUIRE(a.size() == b.size());
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    for (size_t e = 0; e < a.size(); ++e) CHECK(a[e] == Approx(b[e]).margin(1e-4));
  }
  torch::NoGradGuard no_grad;
  const auto images = torch::rand({1, 4, 3, 56, 98});
  const auto ids = model::time_major_ids(2, 2);
  const auto on_dev = net->forward(images.to(torch::Device(device)), ids.stream_ids.to(torch::Device(device)),
                                   ids.time_ids.to(torch::Device(device)));
  CHECK(on_dev.points.device().type() == torch::Device(device).type());
  net->to(torch::kCPU);
  const auto on_cpu = net->forward(images, ids.stream_ids, ids.time_ids);
  CHECK((on_dev.logits.to(torch::kCPU) - on_cpu.logits).abs().max().item<double>() <= 1e-3);
  CHECK((on_dev.points.to(torch::kCPU) - on_cpu.points).abs().max().item<double>() <= 1e-4);
}
