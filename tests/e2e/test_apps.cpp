// The apps as a user runs them: exit codes, the one-line error, the resolved config in the work dir.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "flexmap/data/nuscenes/nuscenes_dataset.h"
#include "flexmap/experiment/experiment_config.h"
#include "flexmap/geometry/polyline.h"
#include "support/catch.h"
#include "support/fixtures.h"

namespace {

struct Result {
  int code = -1;
  std::string output;  // stdout + stderr
};

Result run_command(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  Result r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buf[4096];
  while (size_t n = std::fread(buf, 1, sizeof buf, pipe)) r.output.append(buf, n);
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

Result run(const std::string& app, const std::string& args) {
  return run_command(std::string(FLEXMAP_APP_DIR) + "/" + app + " " + args);
}

std::string last_line(const std::string& text) {
  std::string t = text;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  const auto nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

// Runs every config-driven app on the smoke config with `extra` arguments, in a fresh work dir.
std::vector<std::pair<std::string, Result>> run_config_apps(const std::string& extra, const std::string& tag) {
  const std::string wd = flexmap::testing::temp_dir(tag);
  std::vector<std::pair<std::string, Result>> results;
  for (const char* app : {"flexmap_train", "flexmap_eval", "flexmap_export", "flexmap_infer"}) {
    results.emplace_back(app, run(app, "--config configs/smoke.yaml " + extra + " --work-dir " + wd));
  }
  return results;
}

// The baseline protocol's scoring of a prepared ground_truth.json against itself (every element
// a prediction of score 0.9) through flexmap_eval: every configuration scores mAP 1. Returns the
// metrics.
nlohmann::json score_ground_truth_itself(const nlohmann::json& ground_truth, const std::string& gt_path,
                                         const std::string& args, const std::string& wd) {
  nlohmann::json predictions = ground_truth;
  for (auto& frame : predictions["frames"]) {
    for (auto& e : frame["elements"]) e["score"] = 0.9;
  }
  std::ofstream(wd + "/predictions.json") << predictions.dump();
  const auto e = run("flexmap_eval", args + " --predictions " + wd + "/predictions.json --ground-truth " + gt_path +
                                         " --work-dir " + wd + "/eval");
  INFO(e.output);
  REQUIRE(e.code == 0);
  std::ifstream m(wd + "/eval/metrics.json");
  const auto metrics = nlohmann::json::parse(m);
  for (const auto& [name, c] : metrics["configs"].items()) CHECK(c["mAP"].get<double>() == Approx(1.0));
  return metrics;
}

// A MapTR nuscmap_results.json as hustvl/MapTR's _format_bbox writes it (mmcv.dump of
// {"meta": modality, "results": [{sample_token, vectors: [{pts, pts_num, cls_name, type,
// confidence_level}]}]}), holding the nuScenes copy's own patch GT as predictions: each element
// resampled to MapTR's 20 points, in MapTR's LiDAR axes (x right = -y here, y forward = x here)
// unless `maptr_axes` is false (the control: the points written in this project's axes).
void write_maptr_results(const std::string& path, const std::vector<std::string>& config_args, bool maptr_axes) {
  namespace fx = flexmap;
  const auto options =
      fx::experiment::load_experiment_config(fx::testing::project_dir() + "/configs/smoke_nuscenes.yaml", config_args)
          .options;
  const fx::data::nuscenes::NuscenesDataset dataset(options.data(), fx::data::Split::kVal, false);
  const char* names[] = {"divider", "ped_crossing", "boundary"};
  nlohmann::json results = nlohmann::json::array();
  for (int64_t i = 0; i < dataset.size(); ++i) {
    nlohmann::json vectors = nlohmann::json::array();
    for (const auto& e : dataset.gt_cache().elements(i)) {
      const auto pts =
          e.area ? fx::geometry::resample_ring(e.points, 20) : fx::geometry::resample_by_length(e.points, 20);
      nlohmann::json xy = nlohmann::json::array();
      for (const auto& p : pts) xy.push_back(maptr_axes ? nlohmann::json{-p.y(), p.x()} : nlohmann::json{p.x(), p.y()});
      vectors.push_back(
          {{"pts", xy}, {"pts_num", 20}, {"cls_name", names[e.cls]}, {"type", e.cls}, {"confidence_level", 0.9}});
    }
    results.push_back({{"sample_token", dataset.token(i)}, {"vectors", vectors}});
  }
  const nlohmann::json meta = {
      {"use_lidar", false}, {"use_camera", true}, {"use_radar", false}, {"use_map", false}, {"use_external", true}};
  std::ofstream(path) << nlohmann::json{{"meta", meta}, {"results", results}}.dump();
}

}  // namespace

TEST_CASE("an app started without the OpenMP / OpenBLAS settings restarts itself with them", "[e2e]") {
  const auto bare = run("flexmap_env", "");  // under ctest the variables are test properties
  CHECK(bare.code == 0);
  const auto r = [] {
    const std::string cmd =
        "env -u OMP_WAIT_POLICY -u OPENBLAS_NUM_THREADS -u OPENBLAS_THREAD_TIMEOUT "
        "-u FLEXMAP_RUNTIME_ENV OPENBLAS_NUM_THREADS=1 ";
    return run_command(cmd + FLEXMAP_APP_DIR + "/flexmap_env");
  }();
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK_THAT(r.output, Catch::Contains("OMP_WAIT_POLICY") && Catch::Contains("PASSIVE"));
  CHECK_THAT(r.output, Catch::Contains("OPENBLAS_THREAD_TIMEOUT") && Catch::Contains(": 4"));
  CHECK_THAT(r.output, Catch::Contains("restarted once"));
  CHECK_THAT(r.output, Catch::Matches("[\\s\\S]*OPENBLAS_NUM_THREADS *: 1\\n[\\s\\S]*"));  // a user value is kept
  const auto off =
      run_command("env -u OMP_WAIT_POLICY FLEXMAP_RUNTIME_ENV=0 " + std::string(FLEXMAP_APP_DIR) + "/flexmap_env");
  CHECK_THAT(off.output, Catch::Contains("unset (runtime default)") && Catch::Contains("as inherited"));
}

TEST_CASE("an unknown override exits 2 and names the key", "[e2e]") {
  for (const auto& [app, r] : run_config_apps("--set bogus.key=1", "app_bogus")) {
    INFO(app << ": " << r.output);
    CHECK(r.code == 2);
    CHECK(last_line(r.output) == app + ": error: --set bogus.key=1: bogus: unknown key");
  }
}

TEST_CASE("config and usage errors exit 2 with one line", "[e2e]") {
  const std::string wd = flexmap::testing::temp_dir("app_usage");
  auto r = run("flexmap_train", "--config configs/nope.yaml");
  CHECK(r.code == 2);
  CHECK(r.output == "flexmap_train: error: configs/nope.yaml: cannot open config file\n");
  r = run("flexmap_train", "--set a=1");
  CHECK(r.code == 2);
  CHECK(r.output == "flexmap_train: error: missing --config FILE (see flexmap_train --help)\n");
  r = run("flexmap_eval", "--config configs/smoke.yaml --frobnicate");
  CHECK(r.code == 2);
  r = run("flexmap_train", "--config configs/smoke.yaml --set model.decoder.num_layers=two --work-dir " + wd);
  CHECK(r.code == 2);
  CHECK_THAT(r.output, Catch::Contains("model.decoder.num_layers: expected an integer, got 'two'"));
}

TEST_CASE("help prints the options and exits 0", "[e2e]") {
  for (const char* app : {"flexmap_env", "flexmap_train", "flexmap_eval", "flexmap_export", "flexmap_infer",
                          "flexmap_bench", "flexmap_synth"}) {
    const auto r = run(app, "--help");
    INFO(app);
    CHECK(r.code == 0);
    CHECK_THAT(r.output, Catch::StartsWith(std::string("usage: ") + app));
  }
  CHECK_THAT(run("flexmap_train", "--help").output, Catch::Contains("--resume"));
}

TEST_CASE("the benchmarks take the apps' command line: help, unknown options and bad numbers", "[e2e]") {
  auto bench = [](const std::string& name, const std::string& args) {
    return run_command(std::string(FLEXMAP_BENCH_DIR) + "/" + name + " " + args);
  };
  for (const char* b : {"bench_model", "bench_train", "bench_vggt", "bench_eval", "bench_synthetic", "bench_av2",
                        "bench_nuscenes", "bench_nuscenes_gen", "bench_dist"}) {
    INFO(b);
    const auto help = bench(b, "--help");
    CHECK(help.code == 0);
    CHECK_THAT(help.output, Catch::StartsWith(std::string("usage: ") + b));
    const auto unknown = bench(b, "--bogus 1");
    CHECK(unknown.code == 2);
    CHECK_THAT(unknown.output, Catch::Contains(std::string(b) + ": error: "));
  }
  // A program of several commands names them; a value that is not a number is a usage error.
  auto r = bench("bench_av2", "graph");
  CHECK(r.code == 2);
  CHECK(r.output ==
        "bench_av2: error: unknown command 'graph' (commands: log, arrow, picture; see bench_av2 --help)\n");
  r = bench("bench_model", "--views 1,x");
  CHECK(r.code == 2);
  CHECK(r.output == "bench_model: error: --views: expected positive integers, got 'x'\n");
  r = bench("bench_synthetic", "--texel abc");
  CHECK(r.code == 2);
  CHECK(r.output == "bench_synthetic: error: --texel: expected numbers, got 'abc'\n");
  // The presets' image sizes come from the shipped configs.
  r = bench("bench_model", "--views 1 --frames 1 --repeats 0 --threads 1");
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK_THAT(r.output, Catch::Contains("image 112x196"));
}

TEST_CASE("check-config validates and writes the resolved config and log", "[e2e]") {
  const std::string wd = flexmap::testing::temp_dir("app_check");
  const auto r =
      run("flexmap_train", "--config configs/smoke.yaml --set train.max_iters=7 --check-config --work-dir " + wd);
  INFO(r.output);
  CHECK(r.code == 0);
  std::ifstream in(wd + "/config.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  CHECK_THAT(ss.str(), Catch::Contains("max_iters: 7"));
  CHECK(std::filesystem::exists(wd + "/log.txt"));
}

TEST_CASE("flexmap_export without a checkpoint or with a bad option is a usage error", "[e2e]") {
  const std::string wd = flexmap::testing::temp_dir("app_export_usage");
  auto r = run("flexmap_export", "--config configs/smoke.yaml --work-dir " + wd);
  INFO(r.output);
  CHECK(r.code == 2);
  CHECK_THAT(last_line(r.output), Catch::Contains("--checkpoint"));
  r = run("flexmap_export", "--config configs/smoke.yaml --checkpoint x.pt --views 0 --work-dir " + wd);
  CHECK(r.code == 2);
  CHECK_THAT(last_line(r.output), Catch::Contains("--views: expected positive integers, got '0'"));
}

TEST_CASE("flexmap_bench checks its options", "[e2e]") {
  auto r = run("flexmap_bench", "--devices gpu --preset tiny --views 1 --frames 1 --repeats 1");
  CHECK(r.code == 2);
  CHECK_THAT(last_line(r.output), Catch::Contains("--devices: expected cpu, cuda or cuda:N, got 'gpu'"));
  r = run("flexmap_bench", "--preset export");
  CHECK(r.code == 2);
  CHECK_THAT(last_line(r.output), Catch::Contains("--preset: expected tiny and/or paper"));
}

TEST_CASE("flexmap_infer checks its inputs", "[e2e]") {
  const std::string wd = flexmap::testing::temp_dir("app_infer_usage");
  auto r = run("flexmap_infer", "--config configs/smoke.yaml --work-dir " + wd);
  CHECK(r.code == 2);
  CHECK_THAT(last_line(r.output), Catch::Contains("--model"));
  r = run("flexmap_infer", "--config configs/smoke.yaml --model m.pt --images a.png --samples 2 --work-dir " + wd);
  CHECK(r.code == 2);
  CHECK_THAT(last_line(r.output), Catch::Contains("exactly one of --images and --samples"));
  std::ofstream(wd + "/junk.pt") << "junk";
  r = run("flexmap_infer", "--config configs/smoke.yaml --model " + wd + "/junk.pt --samples 1 --work-dir " + wd);
  INFO(r.output);
  CHECK(r.code == 1);  // a bad input file, not a usage error
  CHECK_THAT(last_line(r.output), Catch::Contains(wd + "/junk.pt") && Catch::Contains("neither a FlexMap export"));
}

TEST_CASE("a missing checkpoint is a runtime error naming the file", "[e2e]") {
  const std::string wd = flexmap::testing::temp_dir("app_ckpt");
  auto r = run("flexmap_eval", "--config configs/smoke.yaml --checkpoint " + wd + "/nope.pt --work-dir " + wd);
  INFO(r.output);
  CHECK(r.code == 1);
  CHECK_THAT(last_line(r.output), Catch::Contains("nope.pt"));
  r = run("flexmap_train", "--config configs/smoke.yaml --resume --work-dir " + wd);
  CHECK(r.code == 2);
  CHECK_THAT(last_line(r.output), Catch::Contains("--resume: no checkpoint"));
}

TEST_CASE("the main job path trains, checkpoints, evaluates and plots in a short run", "[e2e][main_job]") {
  // The CI version of scripts/run_main.sh: the same config and apps, a few steps, a few samples.
  const std::string wd = flexmap::testing::temp_dir("app_main");
  const std::string args =
      "--config configs/smoke.yaml --set train.max_iters=4 --set train.log_interval=2 "
      "--set train.checkpoint_interval=2 --set eval.num_samples=3 --set eval.vis=1 "
      "--set eval.camera_configs=[front,all6] --work-dir " +
      wd;
  const auto r = run("flexmap_train", args);
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.output, Catch::Contains("report:"));
  for (const char* f : {"/checkpoints/iter_2/model.pt", "/checkpoints/iter_4/optimizer.pt", "/train_log.jsonl",
                        "/loss_curve.png", "/eval/iter_4/metrics.json", "/eval/iter_4/front/predictions.json",
                        "/eval/iter_4/all6/ground_truth.json", "/eval/iter_4/vis/all6/scene_0.png"}) {
    INFO(f);
    CHECK(std::filesystem::exists(wd + f));
  }
  // Mode (a) of flexmap_eval on the checkpoint just written reproduces the trainer's metrics file.
  const auto e =
      run("flexmap_eval", "--config configs/smoke.yaml --checkpoint " + wd +
                              "/checkpoints/iter_4 --configs front,all6 --set eval.num_samples=3 --work-dir " + wd +
                              "/eval_a");
  INFO(e.output);
  REQUIRE(e.code == 0);
  const auto read = [](const std::string& path) {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
  };
  CHECK(read(wd + "/eval_a/metrics.json")["configs"] == read(wd + "/eval/iter_4/metrics.json")["configs"]);

  // Export and deployment runner: the exported model and the checkpoint give the same predictions.
  const auto x = run("flexmap_export", "--config configs/smoke.yaml --checkpoint " + wd +
                                           "/checkpoints/iter_4 --work-dir " + wd + "/export");
  INFO(x.output);
  REQUIRE(x.code == 0);
  const std::string exported = wd + "/export/model.torchscript.pt";
  REQUIRE(std::filesystem::exists(exported));
  for (const std::string& m : {exported, wd + "/checkpoints/iter_4"}) {
    const auto i =
        run("flexmap_infer", "--config configs/smoke.yaml --model " + m + " --samples 2 --out " + wd +
                                 (m == exported ? "/infer_exported" : "/infer_eager") + " --work-dir " + wd + "/infer");
    INFO(i.output);
    REQUIRE(i.code == 0);
  }
  CHECK(std::filesystem::exists(wd + "/infer_exported/synth-0-val-0_CAM_FRONT_cam.png"));
  CHECK(std::filesystem::exists(wd + "/infer_exported/synth-0-val-0_CAM_BACK_bev.png"));
  const auto a = read(wd + "/infer_exported/predictions.json")["frames"];
  const auto b = read(wd + "/infer_eager/predictions.json")["frames"];
  REQUIRE(a.size() == 12);  // 2 samples x 6 views
  REQUIRE(b.size() == a.size());
  double worst = 0;
  for (size_t f = 0; f < a.size(); ++f) {
    REQUIRE(a[f]["elements"].size() == b[f]["elements"].size());
    for (size_t e = 0; e < a[f]["elements"].size(); ++e) {
      const auto& p = a[f]["elements"][e];
      const auto& q = b[f]["elements"][e];
      CHECK(p["class"] == q["class"]);
      worst = std::max(worst, std::abs(p["score"].get<double>() - q["score"].get<double>()));
      for (size_t k = 0; k < p["points"].size(); ++k) {
        for (size_t c = 0; c < 2; ++c) {
          worst = std::max(worst, std::abs(p["points"][k][c].get<double>() - q["points"][k][c].get<double>()));
        }
      }
    }
  }
  CHECK(worst < 1e-4);

  // Image files of another size (the camera drawings just written), 6 views.
  std::string files;
  for (const char* cam :
       {"CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_FRONT_LEFT", "CAM_BACK", "CAM_BACK_LEFT", "CAM_BACK_RIGHT"}) {
    files += (files.empty() ? "" : ",") + wd + "/infer_exported/synth-0-val-0_" + cam + "_cam.png";
  }
  const auto f = run("flexmap_infer", "--config configs/smoke.yaml --model " + exported + " --images " + files +
                                          " --out " + wd + "/infer_files --work-dir " + wd + "/infer");
  INFO(f.output);
  REQUIRE(f.code == 0);
  const auto p = read(wd + "/infer_files/predictions.json")["frames"];
  REQUIRE(p.size() == 6);
  std::set<std::string> views;  // named after the camera configuration (all6)
  for (const auto& frame : p) views.insert(frame["view"].get<std::string>());
  CHECK(views == std::set<std::string>{"CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_FRONT_LEFT", "CAM_BACK", "CAM_BACK_LEFT",
                                       "CAM_BACK_RIGHT"});
  CHECK(p[0]["elements"].size() == 30);  // eval.top_k of the smoke config
  CHECK(std::filesystem::exists(wd + "/infer_files/images_CAM_BACK_bev.png"));
}

TEST_CASE("a nuScenes-format copy is prepared, scored and trained on through the nuScenes reader", "[e2e][nuscenes]") {
  namespace fs = std::filesystem;
  const std::string wd = flexmap::testing::temp_dir("app_nuscenes");
  const std::string root = wd + "/data";
  const std::string world =
      "--set data.synthetic.num_train_samples=6 --set data.synthetic.num_val_samples=3 "
      "--set data.synthetic.frames_per_scene=3";
  const auto w = run("flexmap_synth", "--config configs/smoke.yaml " + world + " --nuscenes " + root +
                                          " --image-size 320x180 --work-dir " + wd + "/synth");
  INFO(w.output);
  REQUIRE(w.code == 0);
  const std::string data =
      world + " --set data.nuscenes.root=" + root + " --set data.nuscenes.split_file=" + root + "/splits.json";
  const auto p = run("flexmap_prepare", "--config configs/smoke_nuscenes.yaml " + data + " --work-dir " + wd + "/prep");
  INFO(p.output);
  REQUIRE(p.code == 0);
  const std::string gt = root + "/flexmap_cache/ground_truth_val.json";
  CHECK(last_line(p.output) == gt);
  CHECK(fs::is_regular_file(root + "/flexmap_cache/gt_train.bin"));
  CHECK(fs::is_regular_file(root + "/flexmap_cache/gt_val.bin"));
  std::ifstream in(gt);
  const auto j = nlohmann::json::parse(in);
  REQUIRE(j["frames"].size() == 3 * 6);
  const auto& f0 = j["frames"][0];
  CHECK(f0.contains("camera"));
  CHECK(f0.contains("ego_pose"));
  CHECK(f0["scene"] == "synth-0-val-0000");
  CHECK(fs::is_regular_file(fs::path(gt).parent_path() / f0["image"].get<std::string>()));
  // The baseline protocol's scoring against this file: the GT scores itself at mAP 1.
  score_ground_truth_itself(j, gt, "--config configs/smoke_nuscenes.yaml " + data, wd);
  // MapTR's result file as that repository writes it, holding the patch GT: mAP 1 through the
  // LiDAR-axes conversion; the same points left in this project's axes score far lower.
  const std::vector<std::string> overrides = {"data.synthetic.num_train_samples=6", "data.synthetic.num_val_samples=3",
                                              "data.synthetic.frames_per_scene=3", "data.nuscenes.root=" + root,
                                              "data.nuscenes.split_file=" + root + "/splits.json"};
  for (const bool axes : {true, false}) {
    const std::string file = wd + (axes ? "/nuscmap_results.json" : "/nuscmap_results_wrong_axes.json");
    write_maptr_results(file, overrides, axes);
    const std::string out = wd + (axes ? "/eval_maptr" : "/eval_maptr_wrong");
    const auto e = run("flexmap_eval", "--config configs/smoke_nuscenes.yaml " + data + " --predictions " + file +
                                           " --ground-truth " + gt + " --work-dir " + out);
    INFO(e.output);
    REQUIRE(e.code == 0);
    CHECK_THAT(e.output, Catch::Contains("MapTR nuscmap_results.json"));
    std::ifstream m(out + "/metrics.json");
    const auto metrics = nlohmann::json::parse(m);
    for (const auto& [name, c] : metrics["configs"].items()) {
      INFO(name);
      if (axes) CHECK(c["mAP"].get<double>() > 0.99);
      if (!axes) CHECK(c["mAP"].get<double>() < 0.5);
    }
  }
  // A file of neither kind is refused with a message naming it.
  std::ofstream(wd + "/neither.json") << R"({"meta": {}, "predictions": []})";
  const auto neither =
      run("flexmap_eval", "--config configs/smoke_nuscenes.yaml " + data + " --predictions " + wd +
                              "/neither.json --ground-truth " + gt + " --work-dir " + wd + "/eval_bad");
  CHECK(neither.code == 1);
  CHECK_THAT(last_line(neither.output), Catch::Contains("neither.json") && Catch::Contains("nor MapTR"));
  // Two training steps read through the nuScenes reader.
  const auto t =
      run("flexmap_train", "--config configs/smoke_nuscenes.yaml " + data +
                               " --set train.max_iters=2 --set train.log_interval=1 --set eval.num_samples=2 "
                               "--set eval.camera_configs=[front] --set eval.vis=0 --work-dir " +
                               wd + "/train");
  INFO(t.output);
  CHECK(t.code == 0);
  // The preflight lists every problem: a missing image, a missing map location, an old map version.
  std::string image, back_image;
  for (const auto& entry : fs::directory_iterator(root + "/samples/CAM_FRONT")) image = entry.path().string();
  for (const auto& entry : fs::directory_iterator(root + "/samples/CAM_BACK")) back_image = entry.path().string();
  fs::remove(image);
  fs::remove(back_image);
  fs::remove(root + "/maps/expansion/synth-0-train-0001.json");
  {
    std::ifstream mi(root + "/maps/expansion/synth-0-val-0000.json");
    auto map = nlohmann::json::parse(mi);
    map["version"] = "1.2";
    std::ofstream(root + "/maps/expansion/synth-0-val-0000.json") << map.dump();
  }
  const auto bad =
      run("flexmap_prepare", "--config configs/smoke_nuscenes.yaml " + data + " --work-dir " + wd + "/prep2");
  INFO(bad.output);
  CHECK(bad.code == 1);
  CHECK_THAT(bad.output, Catch::Contains("missing image file") && Catch::Contains(image) &&
                             Catch::Contains("synth-0-train-0001.json") && Catch::Contains("version 1.2") &&
                             Catch::Contains("4 problem(s) found"));
}

TEST_CASE("an AV2-layout copy is prepared, scored and trained on through the AV2 reader", "[e2e][av2]") {
  namespace fs = std::filesystem;
  const std::string wd = flexmap::testing::temp_dir("app_av2");
  const std::string root = wd + "/data";
  const std::string world =
      "--set data.synthetic.num_train_samples=6 --set data.synthetic.num_val_samples=3 "
      "--set data.synthetic.frames_per_scene=3";
  const auto w = run("flexmap_synth", "--config configs/smoke_av2.yaml " + world + " --av2 " + root +
                                          " --image-scale 2 --work-dir " + wd + "/synth");
  INFO(w.output);
  REQUIRE(w.code == 0);
  const std::string data =
      world + " --set data.av2.root=" + root + " --set data.av2.split_file=" + root + "/splits.json";
  const auto p = run("flexmap_prepare", "--config configs/smoke_av2_data.yaml " + data + " --work-dir " + wd + "/prep");
  INFO(p.output);
  REQUIRE(p.code == 0);
  const std::string gt = root + "/flexmap_cache/ground_truth_val.json";
  CHECK(last_line(p.output) == gt);
  CHECK(fs::is_regular_file(root + "/flexmap_cache/gt_train.bin"));
  std::ifstream in(gt);
  const auto j = nlohmann::json::parse(in);
  REQUIRE(j["frames"].size() == 3 * 7);
  const auto& f0 = j["frames"][0];
  CHECK(f0["view"] == "ring_front_center");
  CHECK(f0.contains("camera"));
  CHECK(fs::is_regular_file(fs::path(gt).parent_path() / f0["image"].get<std::string>()));
  // The GT scores itself at mAP 1 through flexmap_eval, in front, rear and full.
  CHECK(score_ground_truth_itself(j, gt, "--config configs/smoke_av2_data.yaml " + data, wd)["configs"].size() == 3);
  // Two training steps through the AV2 reader.
  const auto t =
      run("flexmap_train", "--config configs/smoke_av2_data.yaml " + data +
                               " --set train.max_iters=2 --set train.log_interval=1 --set eval.num_samples=2 "
                               "--set eval.camera_configs=[front] --set eval.vis=0 --work-dir " +
                               wd + "/train");
  INFO(t.output);
  CHECK(t.code == 0);
  // The preflight lists every problem: a log without intrinsics, a broken map archive.
  const auto splits = nlohmann::json::parse(std::ifstream(root + "/splits.json"));
  const std::string train0 = root + "/train/" + splits["train"][0].get<std::string>();
  const std::string val0 = root + "/val/" + splits["val"][0].get<std::string>();
  fs::remove(train0 + "/calibration/intrinsics.feather");
  for (const auto& entry : fs::directory_iterator(val0 + "/map"))
    std::ofstream(entry.path()) << "{\"lane_segments\": [";
  const auto bad =
      run("flexmap_prepare", "--config configs/smoke_av2_data.yaml " + data + " --work-dir " + wd + "/prep2");
  INFO(bad.output);
  CHECK(bad.code == 1);
  CHECK_THAT(bad.output, Catch::Contains("intrinsics.feather") && Catch::Contains("malformed JSON") &&
                             Catch::Contains("2 problem(s) found"));
}

TEST_CASE("flexmap_eval without an input is a usage error", "[e2e]") {
  const std::string wd = flexmap::testing::temp_dir("app_eval_usage");
  const auto r = run("flexmap_eval", "--config configs/smoke.yaml --work-dir " + wd);
  INFO(r.output);
  CHECK(r.code == 2);
  CHECK_THAT(last_line(r.output), Catch::Contains("give --predictions FILE and --ground-truth FILE"));
}

TEST_CASE("flexmap_env reports the BLAS and allocator", "[e2e]") {
  const auto r = run("flexmap_env", "");
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK_THAT(r.output, Catch::Contains("BLAS:") && Catch::Contains("OpenBLAS"));
#if defined(FLEXMAP_WITH_TCMALLOC)
  CHECK_THAT(r.output, Catch::Contains("allocator:         tcmalloc"));
  CHECK_THAT(r.output, !Catch::Contains("WARNING"));
#endif
}
