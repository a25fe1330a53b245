// bench_eval: speed of the evaluation (docs/evaluation.md).
// Metrics: N frames x 50 predictions x 20 GT elements of 100 points, one stream, Chamfer AP at
// 0.5 / 1.0 / 1.5 m, with 1 and 2 threads; then the scene-level mIoU (200 x 400 canvas) on the
// same frames. Prints frames/s and the time projected for nuScenes val (6019 samples x 6 views).
//   bench_eval [--frames N] [--threads 1,2] [--miou-frames M]
// Result files at dataset scale: writes a nuScenes-val-sized pair (6019 samples x 6 views, 50
// predictions and 20 GT elements of P points per view) into DIR, then times what flexmap_eval
// does with it: read both files, evaluate the 6-camera configuration, write the metrics. Prints
// sizes, MB/s, frames/s, each stage and the peak memory (VmHWM) as one JSON line at the end; the
// files stay in DIR for timing `flexmap_eval --predictions DIR/predictions.json
// --ground-truth DIR/ground_truth.json` as a whole process.
//   bench_eval --val-files DIR [--points 100] [--samples 6019] [--threads 2] [--read-only] [--whole]
// (--read-only: only the reading part, on files written before; it runs in a child process
// anyway, so that its memory figures and page faults are those of a fresh process. The
// predictions are streamed through the matching as flexmap_eval does; --whole reads them into
// memory first, then evaluates: the peer that shows what streaming saves.)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <sys/mman.h>

#include <spdlog/spdlog.h>

#include "flexmap/core/memory_usage.h"
#include "flexmap/evaluation/evaluator.h"
#include "flexmap/evaluation/report.h"
#include "flexmap/evaluation/result_file.h"
#include "flexmap/experiment/app.h"
#include "flexmap/geometry/polyline.h"

namespace {

using namespace flexmap;
using namespace flexmap::evaluation;

// A random polyline of 4 vertices, 5 - 40 m long, inside +-28 m, resampled to `points` points.
geometry::Polyline random_line(std::mt19937& rng, int64_t points = 100) {
  std::uniform_real_distribution<double> pos(-28, 28), ang(-M_PI, M_PI), len(5, 40), turn(-0.5, 0.5);
  for (;;) {
    Eigen::Vector2d p(pos(rng), pos(rng));
    double a = ang(rng);
    const double step = len(rng) / 3;
    geometry::Polyline line = {p};
    bool inside = true;
    for (int k = 0; k < 3; ++k) {
      a += turn(rng);
      p += step * Eigen::Vector2d(std::cos(a), std::sin(a));
      inside = inside && std::abs(p.x()) < 30 && std::abs(p.y()) < 30;
      line.push_back(p);
    }
    if (inside) return geometry::resample_by_length(line, points);
  }
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// One GT frame (20 elements: 8 dividers, 4 crossings, 8 boundaries) and its predictions (a
// detection near each GT element, 30 random ones).
void make_frame(std::mt19937& rng, int64_t points, ResultFrame& g, ResultFrame& p) {
  std::normal_distribution<double> jitter(0.0, 0.4);
  std::uniform_real_distribution<double> score(0, 1);
  for (int k = 0; k < 20; ++k) {
    const int cls = k < 8 ? 0 : (k < 12 ? 1 : 2);
    g.elements.push_back({cls, 1.0, random_line(rng, points)});
    geometry::Polyline near = g.elements.back().points;
    const Eigen::Vector2d off(jitter(rng), jitter(rng));
    for (auto& q : near) q += off + 0.1 * Eigen::Vector2d(jitter(rng), jitter(rng));
    p.elements.push_back({cls, score(rng), near});
  }
  for (int k = 0; k < 30; ++k) p.elements.push_back({k % 3, 0.5 * score(rng), random_line(rng, points)});
}

// The machine's roof for filling memory: seconds to first-touch 1 GiB of fresh anonymous memory
// (one write per 4 KiB page). On this VM it is large and varies with the host (see
// docs/evaluation.md); every byte the reader keeps pays it once.
double first_touch_s_per_gib() {
  const size_t n = size_t{1} << 30;
  void* p = mmap(nullptr, n, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) return -1;
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t i = 0; i < n; i += 4096) static_cast<volatile char*>(p)[i] = 1;
  const double s = seconds_since(t0);
  munmap(p, n);
  return s;
}

double file_mb(const std::string& path) { return static_cast<double>(std::filesystem::file_size(path)) / 1e6; }

const std::vector<std::string>& nuscenes_cameras() {
  static const std::vector<std::string> cams = {"CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_FRONT_LEFT",
                                                "CAM_BACK",  "CAM_BACK_LEFT",   "CAM_BACK_RIGHT"};
  return cams;
}

// Generates and writes the nuScenes-val-sized pair (see the header).
void write_val_files(const std::string& dir, int64_t samples, int64_t points, int threads) {
  const auto& cams = nuscenes_cameras();
  std::filesystem::create_directories(dir);
  std::mt19937 rng(0);
  ResultFile gt, pred;
  const auto t0 = std::chrono::steady_clock::now();
  for (int64_t s = 0; s < samples; ++s) {
    for (const auto& cam : cams) {
      ResultFrame g, p;
      g.sample = p.sample = "sample_" + std::to_string(s);
      g.view = p.view = cam;
      make_frame(rng, points, g, p);
      gt.frames.push_back(std::move(g));
      pred.frames.push_back(std::move(p));
    }
  }
  const double gen_s = seconds_since(t0);
  // What an evaluation of a model (flexmap_eval --checkpoint, the trainer's) holds for one camera
  // configuration at a time: its predictions and ground truth in memory.
  const double frames_mib = resident_mib();
  auto t = std::chrono::steady_clock::now();
  write_result_file(dir + "/predictions.json", pred, FileKind::kPredictions, threads);
  const double write_pred_s = seconds_since(t);
  t = std::chrono::steady_clock::now();
  write_result_file(dir + "/ground_truth.json", gt, FileKind::kGroundTruth, threads);
  const double write_gt_s = seconds_since(t);
  const double pred_mb = file_mb(dir + "/predictions.json"), gt_mb = file_mb(dir + "/ground_truth.json");
  std::printf(
      "generated %lld samples x %zu views x (50 predictions + 20 GT) x %lld points (%.1f s), %.0f MiB in memory\n",
      static_cast<long long>(samples), cams.size(), static_cast<long long>(points), gen_s, frames_mib);
  std::printf(
      "wrote predictions %.0f MB in %.1f s (%.0f MB/s), ground truth %.0f MB in %.1f s (%.0f MB/s), %d threads\n",
      pred_mb, write_pred_s, pred_mb / write_pred_s, gt_mb, write_gt_s, gt_mb / write_gt_s, threads);
  std::printf(
      "{\"predictions_mb\": %.1f, \"ground_truth_mb\": %.1f, \"write_predictions_s\": %.2f, "
      "\"write_ground_truth_s\": %.2f, \"write_mb_per_s\": %.0f, \"frames_in_memory_mib\": %.0f}\n",
      pred_mb, gt_mb, write_pred_s, write_gt_s, (pred_mb + gt_mb) / (write_pred_s + write_gt_s), frames_mib);
  std::fflush(stdout);
}

// The memory the streamed evaluation may take beyond the ground truth it holds: the read blocks
// ((threads + 2) x 8 MiB), the matches (a few numbers per prediction: ~70 MB for 36k frames x 50
// predictions) and the metrics. Exceeding it makes --val-files exit 1.
constexpr double kStreamingBoundMib = 256;

// What flexmap_eval does with the pair, in a fresh process (its heap as the app's would be): read
// both files, evaluate the 6-camera configuration, write the metrics.
int read_val_files(const std::string& dir, int threads, bool whole) {
  const std::string pred_path = dir + "/predictions.json", gt_path = dir + "/ground_truth.json";
  const double pred_mb = file_mb(pred_path), gt_mb = file_mb(gt_path);
  ReadSettings ro;
  ro.num_threads = threads;
  EvalOptions o;
  o.num_threads(threads);
  o.miou("off");
  const std::vector<NamedConfig> configs = {{"all6", nuscenes_cameras()}};
  const std::vector<double> bev_range = {-30, -30, 30, 30};
  const auto t_total = std::chrono::steady_clock::now();
  auto t = t_total;
  const ResultFile gt = read_result_file(gt_path, FileKind::kGroundTruth, ro);
  const double read_gt_s = seconds_since(t);
  const double rss_gt = resident_mib();
  const double frames = static_cast<double>(gt.frames.size());
  double read_pred_s = 0, eval_s = 0;
  EvalResult r;
  t = std::chrono::steady_clock::now();
  if (whole) {
    // The predictions read into memory first, then evaluated.
    const ResultFile pred = read_result_file(pred_path, FileKind::kPredictions, ro);
    read_pred_s = seconds_since(t);
    t = std::chrono::steady_clock::now();
    r = evaluate(gt, pred, configs, o, bev_range);
    eval_s = seconds_since(t);
  } else {
    // What flexmap_eval does: the predictions streamed through the matching.
    r = evaluate_file(gt, pred_path, configs, o, bev_range, ro);
    eval_s = seconds_since(t);
  }
  t = std::chrono::steady_clock::now();
  write_reports(dir, r, {{"bench", "bench_eval --val-files"}});
  const double report_s = seconds_since(t);
  const double total_s = seconds_since(t_total);
  std::printf("read ground truth %.1f s (%.0f MB/s, %.0f frames/s), %d threads\n", read_gt_s, gt_mb / read_gt_s,
              frames / read_gt_s, threads);
  if (whole) {
    std::printf("read predictions whole %.1f s (%.0f MB/s, %.0f frames/s), then evaluate %.1f s (%.0f frames/s)\n",
                read_pred_s, pred_mb / read_pred_s, frames / read_pred_s, eval_s, frames / eval_s);
  } else {
    std::printf("predictions streamed through the matching: read + evaluate %.1f s (%.0f MB/s, %.0f frames/s)\n",
                eval_s, pred_mb / eval_s, frames / eval_s);
  }
  std::printf("mAP %.4f, write metrics %.2f s; read + evaluate + write: %.1f s\n", r.configs[0].map.value_or(-1),
              report_s, total_s);
  const double peak = peak_resident_mib();
  const double touch = first_touch_s_per_gib();  // after the peak is read: its 1 GiB would count
  std::printf("memory: %.0f MiB after the ground truth, peak %.0f MiB\n", rss_gt, peak);
  // The stated bound of the streamed evaluation (docs/reliability.md): the ground truth plus at
  // most kStreamingBoundMib, whatever the size of the predictions.
  const bool within = whole || peak - rss_gt <= kStreamingBoundMib;
  if (!whole) {
    std::printf("streaming bound: peak - ground truth = %.0f MiB, bound %.0f MiB: %s\n", peak - rss_gt,
                kStreamingBoundMib, within ? "within" : "EXCEEDED");
  }
  std::printf("machine: first touch of fresh memory %.2f s/GiB, i.e. about %.1f s of the total for the peak alone\n",
              touch, touch * peak / 1024.0);
  std::printf(
      "{\"frames\": %.0f, \"threads\": %d, \"mode\": \"%s\", \"predictions_mb\": %.1f, \"ground_truth_mb\": %.1f, "
      "\"read_ground_truth_s\": %.2f, \"read_predictions_s\": %.2f, \"evaluate_s\": %.2f, "
      "\"read_mb_per_s\": %.0f, \"read_frames_per_s\": %.0f, \"write_metrics_s\": %.3f, \"total_s\": %.2f, "
      "\"map\": %.6f, \"rss_after_gt_mib\": %.0f, \"peak_rss_mib\": %.0f, \"first_touch_s_per_gib\": %.2f}\n",
      frames, threads, whole ? "whole" : "streamed", pred_mb, gt_mb, read_gt_s, read_pred_s, eval_s,
      whole ? (pred_mb + gt_mb) / (read_gt_s + read_pred_s) : gt_mb / read_gt_s,
      whole ? 2 * frames / (read_gt_s + read_pred_s) : frames / read_gt_s, report_s, total_s,
      r.configs[0].map.value_or(-1), rss_gt, peak, touch);
  return within ? 0 : 1;
}

}  // namespace

int run(flexmap::experiment::AppContext& ctx) {
  const auto& cli = ctx.cli;
  const int64_t frames = cli.positive("frames").value_or(6000),
                miou_frames = cli.positive("miou-frames").value_or(1000), points = cli.positive("points").value_or(100),
                samples = cli.positive("samples").value_or(6019);
  const std::vector<int64_t> threads = cli.positive_list("threads").value_or(std::vector<int64_t>{1, 2});
  const std::string val_dir = cli.value("val-files").value_or("");
  const bool read_only = cli.flag("read-only"), whole = cli.flag("whole");
  spdlog::set_level(spdlog::level::warn);
  if (!val_dir.empty()) {
    const int t = static_cast<int>(threads.back());
    if (read_only) return read_val_files(val_dir, t, whole);
    write_val_files(val_dir, samples, points, t);
    const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
    const std::string child = "'" + self + "' --val-files '" + val_dir + "' --threads " + std::to_string(t) +
                              " --read-only" + (whole ? " --whole" : "");
    return std::system(child.c_str()) == 0 ? 0 : 1;
  }
  std::mt19937 rng(0);
  ResultFile gt, pred;
  gt.source = "gt";
  pred.source = "pred";
  const auto t_gen = std::chrono::steady_clock::now();
  for (int64_t i = 0; i < frames; ++i) {
    ResultFrame g, p;
    g.sample = p.sample = "s" + std::to_string(i);
    g.view = p.view = "CAM_FRONT";
    // A front camera (level, 90 deg FOV) for the mIoU run.
    geometry::CameraModel cam;
    cam.name = "CAM_FRONT";
    cam.intrinsics = {800, 800, 800, 450, 1600, 900};
    Eigen::Matrix3d r;
    r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    cam.cam_to_ego = geometry::Rigid3::from_matrix(r, {1.5, 0, 1.6});
    g.camera = cam;
    make_frame(rng, 100, g, p);
    gt.frames.push_back(std::move(g));
    pred.frames.push_back(std::move(p));
  }
  std::printf("generated %lld frames x 50 predictions x 20 GT x 100 points in %.1f s\n", static_cast<long long>(frames),
              seconds_since(t_gen));
  const double val_frames = 6019.0 * 6.0;
  // One timed evaluation of the front stream with `t` threads and mIoU on or off.
  auto timed_eval = [](const ResultFile& g, const ResultFile& p, int64_t t, const char* miou) {
    EvalOptions o;
    o.num_threads(t);
    o.miou(miou);
    const auto t0 = std::chrono::steady_clock::now();
    EvalResult r = evaluate(g, p, {{"front", {"CAM_FRONT"}}}, o, {-30, -30, 30, 30});
    return std::make_pair(std::move(r), seconds_since(t0));
  };
  for (const int64_t t : threads) {
    const auto [r, s] = timed_eval(gt, pred, t, "off");
    std::printf("AP   threads %lld: %.2f s, %.0f frames/s, mAP %.4f; nuScenes val 6019 x 6 views: %.1f s\n",
                static_cast<long long>(t), s, static_cast<double>(frames) / s, r.configs[0].map.value_or(-1),
                val_frames / (static_cast<double>(frames) / s));
  }
  if (miou_frames > 0) {
    gt.frames.resize(static_cast<size_t>(std::min(miou_frames, frames)));
    pred.frames.resize(gt.frames.size());
    for (const int64_t t : threads) {
      const auto [r, s] = timed_eval(gt, pred, t, "on");
      std::printf("AP+mIoU threads %lld: %zu frames in %.2f s, %.0f frames/s, mIoU %.4f; 6019 x 6 views: %.1f s\n",
                  static_cast<long long>(t), gt.frames.size(), s, static_cast<double>(gt.frames.size()) / s,
                  r.configs[0].miou->mean.value_or(-1), val_frames / (static_cast<double>(gt.frames.size()) / s));
    }
  }
  return 0;
}

int main(int argc, char** argv) {
  flexmap::AppSpec spec{
      "bench_eval", "Speed of the evaluation: metrics, mIoU, result files at dataset scale.", false, {}};
  spec.options = {
      {"frames", "N", "view frames of the metrics run (default 6000)", false},
      {"threads", "LIST", "thread counts, comma separated (default 1,2; --val-files: the last)", false},
      {"miou-frames", "M", "view frames of the mIoU run (default 1000)", false},
      {"val-files", "DIR", "write a nuScenes-val-sized result-file pair into DIR and time reading and scoring it",
       false},
      {"points", "P", "--val-files: points per element (default 100)", false},
      {"samples", "N", "--val-files: samples (default 6019)", false},
      {"read-only", "", "--val-files: time the files already in DIR (the benchmark's second process)", false},
      {"whole", "", "--val-files: time the whole flexmap_eval path", false}};
  return flexmap::experiment::run_app(spec, argc, argv, run);
}
