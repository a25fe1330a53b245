// The nuScenes reader's figures (docs/datasets.md):
//   bench_nuscenes tables --dir D [--threads 2]          read a table set (bench_nuscenes_gen writes one
//                                                        of v1.0-trainval's size): time, rows, peak RSS
//   bench_nuscenes images [--count 120] [--threads 2]    decode + resize 1600 x 900 JPEGs (generated,
//                         [--from DIR]                   or those of DIR) to the paper's 518 x 294 and
//                                                        the smoke size 84 x 294, reduced decode on
//                                                        and off: frames / s
// Peak memory is the process's maximum resident set (getrusage), read right after the step.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexmap/core/error.h"
#include "flexmap/core/memory_usage.h"
#include "flexmap/data/image_loader.h"
#include "flexmap/data/nuscenes/nuscenes_dataset.h"
#include "flexmap/data/nuscenes/nuscenes_index.h"
#include "flexmap/data/nuscenes/tables.h"
#include "flexmap/experiment/app.h"
#include "flexmap/experiment/benchmark_presets.h"

namespace {

using namespace flexmap;
using Clock = std::chrono::steady_clock;

int bench_tables(const CommandLine& cli) {
  const std::string dir = cli.value("dir").value_or("");
  const std::string version = cli.value("version").value_or("v1.0-trainval");
  const auto threads = static_cast<int>(cli.positive("threads").value_or(2));
  if (dir.empty()) throw usage_error("tables needs --dir (write a table set with bench_nuscenes_gen)");
  const auto t0 = Clock::now();
  const auto t = data::nuscenes::NuscenesTables::load(dir, version, threads);
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("tables %s/%s threads %d\n", dir.c_str(), version.c_str(), threads);
  std::printf("  %.2f GB of JSON in %.1f s (%.0f MB/s); peak RSS %.2f GiB\n", t.stats.bytes / 1e9, secs,
              t.stats.bytes / 1e6 / secs, flexmap::peak_resident_gib());
  std::printf("  rows: scene %zu sample %zu sample_data %lld (key frames kept %zu) ego_pose %lld (kept %zu)\n",
              t.scenes.size(), t.samples.size(), static_cast<long long>(t.stats.sample_data_rows), t.key_frames.size(),
              static_cast<long long>(t.stats.ego_pose_rows), t.ego_poses.size());
  // The split index over every scene of the tables (what a dataset builds after the load).
  std::vector<std::string> names;
  for (const auto& s : t.scenes) names.push_back(s.name);
  const auto t1 = Clock::now();
  const auto index = data::nuscenes::index_split(t, names, data::nuscenes::rig_channels());
  std::printf("  index of %zu scenes: %zu samples, %zu problems in %.2f s; peak RSS %.2f GiB\n", names.size(),
              index.samples.size(), index.problems.size(), std::chrono::duration<double>(Clock::now() - t1).count(),
              flexmap::peak_resident_gib());
  return 0;
}

// Writes `count` 1600 x 900 JPEGs with photo-like detail (textured noise, edges) at quality 92:
// about 300 KB each, at the heavy end of nuScenes' camera JPEGs (the decode cost grows with the
// file size).
std::vector<std::string> write_images(const std::string& dir, int count) {
  std::filesystem::create_directories(dir);
  std::mt19937 rng(3);
  std::vector<std::string> files;
  for (int i = 0; i < count; ++i) {
    cv::Mat noise(900, 1600, CV_8UC3), img;
    cv::randu(noise, cv::Scalar::all(0), cv::Scalar::all(255));
    cv::GaussianBlur(noise, img, cv::Size(0, 0), 1.6);
    for (int k = 0; k < 40; ++k) {
      cv::line(img, {static_cast<int>(rng() % 1600), static_cast<int>(rng() % 900)},
               {static_cast<int>(rng() % 1600), static_cast<int>(rng() % 900)},
               cv::Scalar(rng() % 255, rng() % 255, rng() % 255), 1 + static_cast<int>(rng() % 6));
    }
    const std::string f = dir + "/" + std::to_string(i) + ".jpg";
    cv::imwrite(f, img, {cv::IMWRITE_JPEG_QUALITY, 92});
    files.push_back(f);
  }
  return files;
}

double decode_rate(const std::vector<std::string>& files, int threads, int64_t h, int64_t w, bool reduced) {
  std::atomic<size_t> next{0};
  const size_t total = files.size() * 2;  // two passes
  const auto t0 = Clock::now();
  std::vector<std::thread> pool;
  std::mutex mutex;
  std::exception_ptr error;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      try {
        for (size_t k; (k = next.fetch_add(1)) < total;) {
          (void)data::load_resized_image(files[k % files.size()], 1600, 900, h, w, reduced, "bench");
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        error = std::current_exception();
        next = total;
      }
    });
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return static_cast<double>(total) / std::chrono::duration<double>(Clock::now() - t0).count();
}

int bench_images(const CommandLine& cli) {
  const auto count = static_cast<int>(cli.positive("count").value_or(120));
  const auto threads = static_cast<int>(cli.positive("threads").value_or(2));
  const std::string dir = std::filesystem::temp_directory_path().string() + "/flexmap_bench_jpeg";
  const std::string from = cli.value("from").value_or("");
  std::vector<std::string> files;
  if (from.empty()) {
    files = write_images(dir, count);
  } else {  // 1600 x 900 JPEGs of a folder (e.g. a nuScenes samples/CAM_FRONT)
    if (!std::filesystem::is_directory(from)) throw usage_error("--from " + from + ": no such folder");
    for (const auto& e : std::filesystem::directory_iterator(from)) {
      if (static_cast<int>(files.size()) < count && e.path().extension() == ".jpg") files.push_back(e.path().string());
    }
    if (files.empty()) throw usage_error("--from " + from + " holds no .jpg file");
  }
  std::printf("images: %zu JPEGs of 1600 x 900, %.0f KB each, %d decoding threads\n", files.size(),
              static_cast<double>(std::filesystem::file_size(files[0])) / 1024.0, threads);
  for (const std::string preset : {"paper", "smoke"}) {
    const auto size = experiment::preset_image_size(preset);
    const int64_t h = size[0], w = size[1];
    for (const bool reduced : {false, true}) {
      const int factor = reduced ? data::reduced_decode_factor(1600, 900, h, w) : 1;
      std::printf("  -> %lld x %lld, decode 1/%d: %.0f frames/s\n", static_cast<long long>(w),
                  static_cast<long long>(h), factor, decode_rate(files, threads, h, w, reduced));
    }
  }
  if (from.empty()) std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{
      "bench_nuscenes", "nuScenes reading speed: the tables at v1.0-trainval size, JPEG decoding.", false, {}};
  spec.commands = {{"tables", "read and index the tables of --dir (bench_nuscenes_gen writes them)"},
                   {"images", "decode and resize JPEGs to the paper's and the smoke recipe's sizes"}};
  spec.options = {{"dir", "D", "tables: the table folder's parent", false},
                  {"version", "V", "tables: the table folder (default v1.0-trainval)", false},
                  {"threads", "N", "threads (default 2)", false},
                  {"count", "N", "images: JPEGs (default 120)", false},
                  {"from", "DIR", "images: decode the JPEGs of DIR instead of generated ones", false}};
  return flexmap::experiment::run_app(spec, argc, argv, [](flexmap::experiment::AppContext& ctx) {
    return ctx.cli.command() == "tables" ? bench_tables(ctx.cli) : bench_images(ctx.cli);
  });
}
