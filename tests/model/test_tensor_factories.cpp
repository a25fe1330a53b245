// The device check of the sources (tests/support/factory_scan.h): every tensor factory in the
// model, training and inference code follows its inputs' device, is a parameter, or says why it is
// meant for the CPU. The second case shows that the scan finds the RoPE tables' old code.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/catch.h"
#include "support/factory_scan.h"
#include "support/fixtures.h"

using flexmap::testing::find_device_less_factories;

TEST_CASE("every tensor factory in flexmap/model, training and inference fixes its device", "[model][device]") {
  namespace fs = std::filesystem;
  int files = 0;
  std::string findings;
  for (const char* area : {"flexmap/model", "flexmap/training", "flexmap/inference"}) {
    for (const auto& entry : fs::recursive_directory_iterator(flexmap::testing::project_dir() + "/" + area)) {
      const auto ext = entry.path().extension();
      if (ext != ".cpp" && ext != ".h") continue;
      std::ifstream in(entry.path());
      std::stringstream text;
      text << in.rdbuf();
      ++files;
      for (const auto& f : find_device_less_factories(text.str())) {
        findings += fs::relative(entry.path(), flexmap::testing::project_dir()).string() + ":" +
                    std::to_string(f.line) + ": " + f.call + "\n";
      }
    }
  }
  INFO(
      "tensor factories without a device (pass options that follow an input, move the result with "
      ".to(device), or mark a CPU tensor with // host: <why>):\n"
      << findings);
  CHECK(files > 40);
  CHECK(findings.empty());
}

TEST_CASE("the factory scan finds device-less factories and accepts the device-correct forms", "[model][device]") {
  // The RoPE positions as they were before the GPU issue: three CPU tensors.
  const std::string rope = R"(
torch::Tensor frame_positions(int64_t num_special, int64_t grid_h, int64_t grid_w) {
  auto y = torch::arange(grid_h, torch::kInt64).view({grid_h, 1}).expand({grid_h, grid_w});
  auto x = torch::arange(grid_w, torch::kInt64).view({1, grid_w}).expand({grid_h, grid_w});
  auto special = torch::zeros({num_special, 2}, torch::kInt64);
  const auto e = torch::linspace(-1.0, 1.0, 5, torch::TensorOptions(dtype));
  const auto f = torch::zeros({options.size(), 2});
})";
  const auto found = find_device_less_factories(rope);
  REQUIRE(found.size() == 5);
  CHECK(found[0].line == 3);
  CHECK(found[0].call == "torch::arange(grid_h, torch::kInt64)");
  CHECK(found[2].line == 5);
  CHECK(found[2].call == "torch::zeros({num_special, 2}, torch::kInt64)");
  CHECK(found[3].line == 6);
  CHECK(found[4].line == 7);

  const std::string fine = R"(
  const auto a = torch::arange(n, torch::TensorOptions(torch::kInt64).device(device));
  const auto b = torch::zeros({n, 2}, x.options());
  const auto c = torch::empty({n}, opts.dtype(torch::kInt64));
  const auto d = torch::tensor(v, torch::kLong).to(device);
  const auto e = torch::from_blob(p, {n}, torch::kFloat32).clone().to(logits.options());
  weight = register_parameter("weight", torch::empty({out, in}));
  // host: built by the loader's workers, moved with the batch
  auto g = torch::zeros({n}, torch::kFloat32);
  auto h = torch::zeros({n});  // host: Hungarian costs live on the CPU
  const auto s = std::string("torch::zeros(");
  auto k = torch::zeros_like(x);
)";
  const auto none = find_device_less_factories(fine);
  std::string calls;
  for (const auto& f : none) calls += std::to_string(f.line) + ": " + f.call + "\n";
  INFO(calls);
  CHECK(none.empty());
}
