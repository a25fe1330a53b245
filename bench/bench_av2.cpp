// The Argoverse 2 reader's figures (docs/datasets.md):
//   bench_av2 log [--fixture DIR] [--work W] [--threads 2]
//       One log at the release's scale, built from the fixture log (its real calibration, poses
//       and map) with a sweep file every 100 ms and empty image files at 20 Hz per ring camera
//       over the pose track (the index lists file names only): time to index it, time and
//       samples/s to build its GT on 1 and `threads` threads, peak RSS, and the extrapolation to
//       the 700 training logs.
//   bench_av2 picture [--fixture DIR] [--out docs/av2_fixture_gt.png] [--pose 902]
//       The GT of the fixture log at one pose, projected into the seven ring cameras (blank images at
//       1/4 size) and drawn in each view frame (the picture in docs/datasets.md).
//   bench_av2 arrow [--fixture DIR] [--repeat 300]
//       Feather reads of the fixture's city_SE3_egovehicle.feather (LZ4_FRAME): MB/s and rows/s,
//       next to liblz4's frame decompression of the same column bytes alone (the roof).
// Peak memory is the process's maximum resident set (getrusage), read right after the step.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "flexmap/core/error.h"
#include "flexmap/core/memory_usage.h"
#include "flexmap/data/av2/av2_gt.h"
#include "flexmap/data/av2/av2_index.h"
#include "flexmap/data/av2/av2_map_gt.h"
#include "flexmap/data/av2/log_reader.h"
#include "flexmap/data/av2/log_views.h"
#include "flexmap/data/av2/map_archive.h"
#include "flexmap/data/synthetic/sample_drawing.h"
#include "flexmap/experiment/app.h"
#include "flexmap/geometry/gt_pipeline.h"
#include "flexmap/io/arrow/arrow_reader.h"
#include "flexmap/io/arrow/arrow_writer.h"
#include "flexmap/io/lz4_frame.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace {

using namespace flexmap;
using namespace flexmap::data::av2;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

const char* kLog = "7fab2350-7eaf-3b7e-a39d-6937a4c1bede";

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string fixture_log(const CommandLine& cli) {
  return cli.value("fixture").value_or("tests/fixtures/av2/val") + "/" + kLog;
}

int bench_log(const CommandLine& cli) {
  const std::string src = fixture_log(cli);
  const std::string work = cli.value("work").value_or("work_dirs/bench_av2");
  const auto threads = static_cast<int>(cli.positive("threads").value_or(2));
  const std::string dir = work + "/val/" + kLog;
  fs::remove_all(work);
  fs::create_directories(dir + "/sensors/lidar");
  fs::copy(src + "/calibration", dir + "/calibration", fs::copy_options::recursive);
  fs::copy(src + "/map", dir + "/map", fs::copy_options::recursive);
  fs::copy_file(src + "/city_SE3_egovehicle.feather", dir + "/city_SE3_egovehicle.feather");
  const PoseTrack poses = PoseTrack::from_table(io::arrow::read_arrow_file(dir + "/city_SE3_egovehicle.feather"));
  const int64_t t0 = poses.timestamps().front(), t1 = poses.timestamps().back();
  int64_t sweeps = 0, images = 0;
  for (int64_t t = t0; t <= t1; t += 100000000, ++sweeps)
    std::ofstream(dir + "/sensors/lidar/" + std::to_string(t) + ".feather");
  for (size_t c = 0; c < ring_cameras().size(); ++c) {
    const std::string cam_dir = dir + "/sensors/cameras/" + ring_cameras()[c];
    fs::create_directories(cam_dir);
    for (int64_t t = t0 + static_cast<int64_t>(c) * 2000000; t <= t1; t += 50000000, ++images) {
      std::ofstream(cam_dir + "/" + std::to_string(t) + ".jpg");
    }
  }
  std::printf("log %s: %lld poses, %lld sweeps, %lld ring images over %.1f s\n", kLog,
              static_cast<long long>(poses.timestamps().size()), static_cast<long long>(sweeps),
              static_cast<long long>(images), static_cast<double>(t1 - t0) * 1e-9);
  data::Av2Options options;
  options.root(work).excluded_logs_file("");
  auto start = Clock::now();
  const Av2SplitIndex index = index_av2_split(options, "val", {kLog}, ring_cameras(), 1, 1);
  const double index_s = seconds_since(start);
  if (!index.problems.empty()) throw input_error(dir, index.problems[0].str());
  std::printf("  index: %.3f s (%lld samples, %lld dropped); peak RSS %.3f GiB\n", index_s,
              static_cast<long long>(index.samples.size()), static_cast<long long>(index.dropped_frames),
              flexmap::peak_resident_gib());
  geometry::GtOptions gt;
  double gt_s[2] = {0, 0};
  int64_t elements = 0, points = 0;
  for (int k = 0; k < 2; ++k) {
    const int n = k == 0 ? 1 : threads;
    start = Clock::now();
    const data::GtCache cache = build_av2_gt_cache(index, gt, n, false, "GT");
    gt_s[k] = seconds_since(start);
    elements = cache.num_elements();
    points = cache.num_points();
    std::printf("  GT on %d thread(s): %.2f s, %.0f samples/s (%lld elements, %lld points); peak RSS %.3f GiB\n", n,
                gt_s[k], static_cast<double>(index.samples.size()) / gt_s[k], static_cast<long long>(elements),
                static_cast<long long>(points), flexmap::peak_resident_gib());
  }
  std::printf("  700 training logs: index %.0f s, GT %.0f min on 1 thread, %.0f min on %d, cache %.2f GB\n",
              700 * index_s, 700 * gt_s[0] / 60, 700 * gt_s[1] / 60, threads,
              700 * (16.0 * points + 24.0 * elements) / 1e9);
  fs::remove_all(work);
  return 0;
}

// Mean seconds of one parse of `bytes`.
double read_seconds(const std::string& bytes, const std::string& name, int repeat, io::arrow::Table& t) {
  const auto start = Clock::now();
  for (int i = 0; i < repeat; ++i)
    t = io::arrow::parse_arrow_file(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), name);
  return seconds_since(start) / repeat;
}

size_t decoded_bytes(const io::arrow::Table& t) {
  size_t n = 0;
  for (const auto& c : t.columns()) n += c.values().size() + c.validity().size();
  return n;
}

int bench_picture(const CommandLine& cli) {
  const std::string log = fixture_log(cli);
  const std::string out = cli.value("out").value_or("docs/av2_fixture_gt.png");
  const auto k = static_cast<size_t>(cli.non_negative("pose").value_or(902));
  const PoseTrack poses = PoseTrack::from_table(io::arrow::read_arrow_file(log + "/city_SE3_egovehicle.feather"));
  if (k >= poses.timestamps().size())
    throw usage_error("--pose must be below " + std::to_string(poses.timestamps().size()));
  const Calibration calib = Calibration::load(log);
  std::string map_file;
  for (const auto& e : fs::directory_iterator(log + "/map")) {
    if (e.path().filename().string().rfind("log_map_archive_", 0) == 0) map_file = e.path().string();
  }
  const Av2Map map = Av2Map::load(map_file);
  geometry::GtOptions gt;
  const auto elements = av2_patch_elements(map, poses.at(poses.timestamps()[k], 0), gt.patch_size());
  const data::Sample sample =
      ring_gt_sample(elements, calib, gt, 0.25, std::string(kLog) + "/" + std::to_string(poses.timestamps()[k]));
  cv::Mat picture = data::synthetic::draw_sample(sample, gt, 160);
  cv::cvtColor(picture, picture, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(out, picture)) throw runtime_error(out, "cannot write PNG");
  std::printf("%s (%zu patch elements)\n", out.c_str(), elements.size());
  return 0;
}

int bench_arrow(const CommandLine& cli) {
  const std::string file = fixture_log(cli) + "/city_SE3_egovehicle.feather";
  const auto repeat = static_cast<int>(cli.positive("repeat").value_or(300));
  std::ifstream in(file, std::ios::binary);
  const std::string bytes{std::istreambuf_iterator<char>(in), {}};
  io::arrow::Table t;
  const double read_s = read_seconds(bytes, file, repeat, t);
  const size_t decoded = decoded_bytes(t);
  std::printf(
      "arrow: the fixture's city_SE3_egovehicle.feather, %.0f KB, %lld rows; buffers: %lld LZ4, %lld stored raw\n",
      bytes.size() / 1024.0, static_cast<long long>(t.num_rows()), static_cast<long long>(t.lz4_buffers),
      static_cast<long long>(t.raw_buffers));
  std::printf("  read: %.3f ms = %.0f MB/s of file, %.0f MB/s decoded, %.1f M rows/s\n", read_s * 1e3,
              bytes.size() / 1e6 / read_s, decoded / 1e6 / read_s, t.num_rows() / 1e6 / read_s);
  // A compressible table (sorted timestamps, smooth poses) of 1M rows, LZ4: the reader against
  // liblz4 decompressing the same frames alone (the roof of a compressed read).
  const int64_t n = 1000000;
  std::vector<int64_t> ts(n);
  std::vector<double> x(n), y(n);
  for (int64_t i = 0; i < n; ++i) {
    ts[static_cast<size_t>(i)] = 315966253572412942 + i * 50000000;
    x[static_cast<size_t>(i)] = std::round(5000.0 + 0.01 * static_cast<double>(i)) / 100;
    y[static_cast<size_t>(i)] = static_cast<double>(i % 1000);
  }
  io::arrow::Table big("big");
  big.add(io::arrow::Column::integers("timestamp_ns", io::arrow::ColumnType::kInt64, ts))
      .add(io::arrow::Column::floats("tx_m", io::arrow::ColumnType::kFloat64, x))
      .add(io::arrow::Column::floats("ty_m", io::arrow::ColumnType::kFloat64, y));
  const std::string big_bytes = io::arrow::serialize_arrow_file(big);
  const int big_repeat = std::max(3, repeat / 30);
  const double big_s = read_seconds(big_bytes, "big", big_repeat, t);
  const size_t big_decoded = decoded_bytes(t);
  std::vector<std::string> frames;
  std::vector<size_t> sizes;
  for (const auto& c : big.columns()) {
    frames.push_back(io::lz4_frame_compress(c.values().data(), c.values().size()));
    sizes.push_back(c.values().size());
  }
  std::vector<uint8_t> out(*std::max_element(sizes.begin(), sizes.end()));
  auto start = Clock::now();
  for (int i = 0; i < big_repeat; ++i) {
    for (size_t k = 0; k < frames.size(); ++k) {
      io::lz4_frame_decompress(reinterpret_cast<const uint8_t*>(frames[k].data()), frames[k].size(), out.data(),
                               sizes[k]);
    }
  }
  const double lz4_s = seconds_since(start) / big_repeat;
  std::printf(
      "  1M-row LZ4 table, %.1f MB file, %.1f MB decoded (buffers: %lld LZ4, %lld raw): read %.1f ms = %.0f MB/s "
      "decoded; liblz4 alone %.1f ms = %.0f MB/s (the reader reaches %.0f %% of it)\n",
      big_bytes.size() / 1e6, big_decoded / 1e6, static_cast<long long>(t.lz4_buffers),
      static_cast<long long>(t.raw_buffers), big_s * 1e3, big_decoded / 1e6 / big_s, lz4_s * 1e3,
      big_decoded / 1e6 / lz4_s, 100 * lz4_s / big_s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  flexmap::AppSpec spec{"bench_av2", "Argoverse 2 reading speed on the fixture log.", false, {}};
  spec.commands = {{"log", "index the fixture log at the release's scale and build its GT"},
                   {"arrow", "Feather (Arrow IPC, LZ4) reads"},
                   {"picture", "the GT of one sweep drawn in each view frame"}};
  spec.options = {{"fixture", "DIR", "the fixture's split folder (default tests/fixtures/av2/val)", false},
                  {"work", "W", "log: the scratch folder (default work_dirs/bench_av2)", false},
                  {"threads", "N", "log: threads (default 2)", false},
                  {"repeat", "N", "arrow: reads of the fixture's pose table (default 300)", false},
                  {"out", "FILE", "picture: the PNG (default docs/av2_fixture_gt.png)", false},
                  {"pose", "K", "picture: the sweep (default 902)", false}};
  return flexmap::experiment::run_app(spec, argc, argv, [](flexmap::experiment::AppContext& ctx) {
    const auto& cli = ctx.cli;
    if (cli.command() == "log") return bench_log(cli);
    if (cli.command() == "arrow") return bench_arrow(cli);
    return bench_picture(cli);
  });
}
