// Throughput of the synthetic world on one core (not a unit test):
//   bench_synthetic [--samples 24] [--rig nuscenes6|av2_7] [--texel M (0 = auto)] [--cameras N (first N; 0 = all)]
// For the paper's and the tiny preset's image sizes (294 x 518, 112 x 196: benchmark_presets.h): full samples (world +
// GT + all rig images) per second and camera frames per second, and the share of the time spent without images (world +
// GT only).
#include <time.h>

#include <chrono>
#include <cstdio>
#include <string>

#include <opencv2/core.hpp>

#include "flexmap/data/synthetic/synthetic_dataset.h"
#include "flexmap/data/synthetic/synthetic_factory.h"
#include "flexmap/experiment/app.h"
#include "flexmap/experiment/benchmark_presets.h"

using namespace flexmap::data;
using namespace flexmap::data::synthetic;

namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
double cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int run(flexmap::experiment::AppContext& ctx) {
  const auto& cli = ctx.cli;
  const auto samples = static_cast<int>(cli.positive("samples").value_or(24));
  const std::string rig = cli.value("rig").value_or("nuscenes6");
  const double texel = cli.number("texel").value_or(0.0);                          // 0 = the automatic texel size
  const auto cameras = static_cast<int>(cli.non_negative("cameras").value_or(0));  // the first N of the rig (0 = all)
  cv::setNumThreads(0);                                                            // OpenCV sequential: one core
  std::printf("synthetic world, one thread, rig %s, %d samples per size\n", rig.c_str(), samples);
  for (const std::string preset : {"paper", "tiny"}) {
    const auto size = flexmap::experiment::preset_image_size(preset);
    DataOptions o;
    o.image_size(size);
    o.synthetic().rig(rig).num_train_samples(100000).texel_size(texel);
    const auto dataset = make_synthetic_dataset(o, Split::kTrain);
    const auto& ds = *dataset;
    std::vector<std::string> names = ds.camera_names();
    if (cameras > 0 && cameras < static_cast<int>(names.size())) names.resize(static_cast<size_t>(cameras));
    ds.sample(0);  // warm-up
    // Indices spread over scenes and frames, as a shuffled loader draws them.
    auto index = [&](int i) { return (static_cast<int64_t>(i) * 977) % ds.size(); };
    double t0 = now_s(), c0 = cpu_s();
    size_t frames = 0;
    for (int i = 0; i < samples; ++i) frames += ds.sample(index(i), {names}).views.size();
    const double wall = now_s() - t0, cpu = cpu_s() - c0;
    t0 = now_s();
    for (int i = 0; i < samples; ++i) ds.sample(index(i), {names, 0, false});
    const double no_images = now_s() - t0;
    std::printf(
        "%3lldx%-3lld  %6.1f frames/s  %5.2f samples/s  (%.1f ms/sample wall, %.1f ms cpu; world+GT %.1f ms, "
        "texel %.3f m)\n",
        static_cast<long long>(size[0]), static_cast<long long>(size[1]), frames / wall, samples / wall,
        1e3 * wall / samples, 1e3 * cpu / samples, 1e3 * no_images / samples, ground_texel_size(o));
  }
  return 0;
}

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"bench_synthetic", "Throughput of the synthetic world on one core.", false, {}};
  spec.options = {{"samples", "N", "samples per image size (default 24)", false},
                  {"rig", "NAME", "nuscenes6 or av2_7 (default nuscenes6)", false},
                  {"texel", "M", "texel size in m (default 0: automatic)", false},
                  {"cameras", "N", "render the rig's first N cameras only (default 0: all)", false}};
  return flexmap::experiment::run_app(spec, argc, argv, run);
}
