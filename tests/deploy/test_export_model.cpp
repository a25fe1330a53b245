#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>

#include "flexmap/core/error.h"
#include "flexmap/deploy/export_model.h"
#include "support/catch.h"
#include "support/fixtures.h"
#include "support/train_test_support.h"

using namespace flexmap;
using flexmap::experiment::ExperimentOptions;
using namespace flexmap::deploy;

namespace {

// The small experiment's untrained model (seed 0) exported for 1 and 2 views (T = 1) and 2 views
// with T = 2, once for the whole file.
struct Exported {
  ExperimentOptions o = testing::small_experiment();
  model::FlexMap net{nullptr};
  ExportSettings s;
  std::string path;
  Exported() {
    torch::manual_seed(0);
    net = model::FlexMap(o.model());
    s.targets = {{1, 1}, {2, 1}, {2, 2}};
    s.height = o.data().image_size()[0];
    s.width = o.data().image_size()[1];
    s.top_k = 5;
    s.bev_range = o.data().gt().bev_range();
    s.config_text = "model: {}\n";
    s.checkpoint = "test";
    path = testing::temp_dir("export_model") + "/model.pt";
    save_export(export_model(net, s), export_metadata(net, s), path);
  }
};

Exported& exported() {
  static const auto e = std::make_unique<Exported>();
  return *e;
}

torch::Tensor random_images(int64_t frames, int64_t h, int64_t w, uint64_t seed) {
  torch::manual_seed(seed);
  return torch::rand({1, frames, 3, h, w});
}

// Runs a command, returns its standard output (empty on failure) and exit code.
std::pair<std::string, int> capture(const std::string& command) {
  std::string out;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return {"", -1};
  char buf[4096];
  for (size_t n; (n = fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  const int status = pclose(pipe);
  return {out, WIFEXITED(status) ? WEXITSTATUS(status) : -1};
}

// "scores [1, 2, 5] sum 3.2" -> 3.2 for the line starting with `what`.
double sum_of(const std::string& text, const std::string& what) {
  const size_t at = text.find(what + " ");
  REQUIRE(at != std::string::npos);
  const size_t sum = text.find("sum ", at);
  return std::stod(text.substr(sum + 4));
}

}  // namespace

TEST_CASE("the exported model gives the eager model's predictions for every configuration", "[deploy]") {
  Exported& e = exported();
  LoadedExport loaded = load_export(e.path);
  for (const ExportTarget& t : e.s.targets) {
    INFO(t.method());
    const auto images = random_images(t.views * t.frames, e.s.height, e.s.width, 7 + t.views * 10 + t.frames);
    const ExportOutputs eager = run_eager(e.net, images, t, e.s);
    const ExportOutputs traced = run_export(loaded.module, images);
    CHECK(compare_outputs(eager, traced, 1e-4).empty());
    CHECK(traced.scores.sizes() == torch::IntArrayRef({1, t.views, 5}));
    CHECK(traced.labels.scalar_type() == torch::kInt64);
    CHECK(traced.points.sizes() == torch::IntArrayRef({1, t.views, 5, e.o.model().decoder().num_points(), 2}));
    // Not a constant: other images give other scores, and the points are metres inside bev_range.
    const ExportOutputs other = run_export(loaded.module, random_images(t.views * t.frames, e.s.height, e.s.width, 99));
    CHECK((other.scores - traced.scores).abs().max().item<double>() > 1e-6);
    CHECK(traced.points.select(-1, 0).min().item<double>() >= e.s.bev_range[0] - 1e-4);
    CHECK(traced.points.select(-1, 0).max().item<double>() <= e.s.bev_range[2] + 1e-4);
  }
  // A changed weight is seen by the eager model but not by the export: the comparison can fail.
  const auto images = random_images(1, e.s.height, e.s.width, 5);
  const ExportOutputs before = run_export(loaded.module, images);
  ExperimentOptions o = e.o;
  torch::manual_seed(1);
  model::FlexMap other(o.model());
  CHECK_FALSE(compare_outputs(run_eager(other, images, {1, 1}, e.s), before, 1e-4).empty());
  // Non-finite outputs never compare equal (NaN fails every <= test).
  ExportOutputs nan = before;
  nan.scores = before.scores.clone();
  nan.scores[0][0][0] = std::numeric_limits<float>::quiet_NaN();
  CHECK_THAT(compare_outputs(before, nan, 1e-4), Catch::Contains("non-finite"));
  CHECK(compare_outputs(before, before, 1e-4).empty());
}

TEST_CASE("export.bf16 stores the geometry transformer in bfloat16 and still checks itself", "[deploy]") {
  const ExperimentOptions o = testing::small_experiment();
  torch::manual_seed(0);
  model::FlexMap net(o.model());
  ExportSettings s;
  s.targets = {{2, 1}};
  s.height = o.data().image_size()[0];
  s.width = o.data().image_size()[1];
  s.top_k = 5;
  s.bev_range = o.data().gt().bev_range();
  s.bf16 = true;
  const torch::jit::Module module = export_model(net, s);  // the self-check at 2e-2 passes
  CHECK(net->aggregator->camera_token.scalar_type() == torch::kBFloat16);
  CHECK(net->decoder->parameters().front().scalar_type() == torch::kFloat32);
  CHECK(export_metadata(net, s)["geometry_dtype"] == "BFloat16");
  const std::string path = testing::temp_dir("export_bf16") + "/model.pt";
  save_export(module, export_metadata(net, s), path);
  LoadedExport loaded = load_export(path);
  const auto images = random_images(2, s.height, s.width, 3);
  const ExportOutputs traced = run_export(loaded.module, images);
  CHECK(traced.scores.scalar_type() == torch::kFloat32);
  CHECK(traced.scores.isfinite().all().item<bool>());
  CHECK(compare_outputs(run_eager(net, images, {2, 1}, s), traced, 2e-2).empty());
  // The float32 model of the same weights gives nearly, not exactly, the same scores.
  torch::manual_seed(0);
  model::FlexMap fp32(o.model());
  const ExportOutputs full = run_eager(fp32, images, {2, 1}, s);
  const double diff =
      (std::get<0>(full.scores.sort(-1)) - std::get<0>(traced.scores.sort(-1))).abs().max().item<double>();
  CHECK(diff > 0);
  CHECK(diff < 0.05);
}

TEST_CASE("the export's metadata travels in the archive", "[deploy]") {
  Exported& e = exported();
  const nlohmann::json m = load_export(e.path).metadata;
  CHECK(m["format"] == "flexmap-torchscript");
  CHECK(m["format_version"] == 1);
  CHECK(m["project_version"] == FLEXMAP_PROJECT_VERSION);
  CHECK(m["classes"] == nlohmann::json({"divider", "ped_crossing", "boundary"}));
  CHECK(m["bev_range"].get<std::vector<double>>() == e.s.bev_range);
  CHECK(m["image_size"] == nlohmann::json({e.s.height, e.s.width}));
  CHECK(m["top_k"] == 5);
  CHECK(m["num_points"] == e.o.model().decoder().num_points());
  REQUIRE(m["targets"].size() == 3);
  CHECK(m["targets"][2]["method"] == "run_v2_t2");
  CHECK(m["targets"][1]["stream_ids"] == nlohmann::json({0, 1}));
  CHECK(m["targets"][2]["stream_ids"] == nlohmann::json({0, 1, 0, 1}));
  CHECK(m["targets"][2]["time_ids"] == nlohmann::json({0, 0, 1, 1}));
  CHECK(m["config"] == "model: {}\n");
  CHECK(m["checkpoint"] == "test");
}

TEST_CASE("a wrong input shape or dtype is a clear error naming the expected shapes", "[deploy]") {
  Exported& e = exported();
  LoadedExport loaded = load_export(e.path);
  auto message = [&](const torch::Tensor& x) -> std::string {
    try {
      run_export(loaded.module, x);
    } catch (const std::exception& ex) {
      return ex.what();
    }
    return "";
  };
  const std::string three = message(torch::rand({1, 3, 3, e.s.height, e.s.width}));
  CHECK_THAT(three, Catch::Contains("expected images [1, S, 3, 56, 98] float32"));
  CHECK_THAT(three, Catch::Contains("got [1, 3, 3, 56, 98]"));
  CHECK_THAT(message(torch::rand({1, 1, 3, 56, 112})), Catch::Contains("got [1, 1, 3, 56, 112]"));
  CHECK_THAT(message(torch::rand({1, 1, 3, 56, 98}, torch::kFloat64)), Catch::Contains("float32"));
  CHECK_THAT(message(torch::rand({2, 1, 3, 56, 98})), Catch::Contains("got [2, 1, 3, 56, 98]"));
}

TEST_CASE("export settings that cannot work are usage errors", "[deploy]") {
  ExperimentOptions o = testing::small_experiment();
  torch::manual_seed(0);
  model::FlexMap net(o.model());
  ExportSettings s;
  s.height = 56;
  s.width = 98;
  s.targets = {{2, 1}, {1, 2}};
  CHECK_THROWS_WITH(export_model(net, s), Catch::Contains("S = V*T = 2"));
  s.targets = {{1, 1}};
  s.width = 100;
  CHECK_THROWS_WITH(export_model(net, s), Catch::Contains("multiples of the patch size 14"));
  s.width = 98;
  s.targets = {{0, 1}};
  CHECK_THROWS_WITH(export_model(net, s), Catch::Contains("must be >= 1"));
}

TEST_CASE("a file that is not a FlexMap export is an error naming it", "[deploy]") {
  const std::string dir = testing::temp_dir("export_bad");
  std::ofstream(dir + "/junk.pt") << "not a zip archive";
  CHECK_THROWS_WITH(load_export(dir + "/junk.pt"),
                    Catch::Contains(dir + "/junk.pt") && Catch::Contains("cannot load the TorchScript model"));
  CHECK_THROWS_WITH(load_export(dir + "/missing.pt"), Catch::Contains(dir + "/missing.pt"));
}

TEST_CASE("a C++ program linking only libtorch runs the export", "[deploy]") {
  Exported& e = exported();
  const auto [out, code] = capture(std::string(FLEXMAP_PLAIN_LOADER) + " " + e.path + " 2 56 98 11");
  INFO(out);
  REQUIRE(code == 0);
  LoadedExport loaded = load_export(e.path);
  const ExportOutputs mine = run_export(loaded.module, random_images(2, 56, 98, 11));
  CHECK_THAT(out, Catch::Contains("scores [1, 2, 5]"));
  CHECK_THAT(out, Catch::Contains("points [1, 2, 5, " + std::to_string(e.o.model().decoder().num_points()) + ", 2]"));
  CHECK(sum_of(out, "scores") == Approx(mine.scores.sum().item<double>()).margin(1e-5));
  CHECK(sum_of(out, "points") == Approx(mine.points.sum().item<double>()).margin(1e-3));
  CHECK(static_cast<int64_t>(sum_of(out, "labels")) == mine.labels.sum().item<int64_t>());
}

TEST_CASE("Python's torch.jit.load runs the export (when python3 with torch is installed)", "[deploy]") {
  // $FLEXMAP_PYTHON, else the first of python3 on the PATH and Debian's /usr/bin/python3 that has torch.
  std::string python;
  const char* env = std::getenv("FLEXMAP_PYTHON");
  for (const std::string& candidate :
       {std::string(env ? env : ""), std::string("python3"), std::string("/usr/bin/python3")}) {
    if (!candidate.empty() && python.empty() && capture(candidate + " -c 'import torch'").second == 0)
      python = candidate;
  }
  if (python.empty()) {
    WARN("skipped: no python3 with torch (Debian: apt install python3-torch; or set FLEXMAP_PYTHON)");
    return;
  }
  Exported& e = exported();
  const std::string images_path = testing::temp_dir("export_python") + "/images.f32";
  const auto images = random_images(2, 56, 98, 13).contiguous();
  std::ofstream(images_path, std::ios::binary)
      .write(reinterpret_cast<const char*>(images.data_ptr<float>()), static_cast<std::streamsize>(images.numel() * 4));
  const auto [out, code] = capture(python + " " + (testing::project_dir() + "/tests/deploy/run_export.py") + " " +
                                   e.path + " " + images_path + " 2 56 98");
  INFO(out);
  REQUIRE(code == 0);
  LoadedExport loaded = load_export(e.path);
  const ExportOutputs mine = run_export(loaded.module, images);
  CHECK(sum_of(out, "scores") == Approx(mine.scores.sum().item<double>()).margin(1e-5));
  CHECK(sum_of(out, "points") == Approx(mine.points.sum().item<double>()).margin(1e-3));
  CHECK_THAT(out, Catch::Contains("metadata format flexmap-torchscript"));
}
