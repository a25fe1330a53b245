#include <fstream>

#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/io/state_dict.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;
using flexmap::io::NamedTensors;

namespace {

struct Net : torch::nn::Module {
  Net() {
    fc = register_module("fc", torch::nn::Linear(4, 3));
    scale = register_parameter("scale", torch::ones({3}));
    stats = register_buffer("stats", torch::zeros({2}));
  }
  torch::nn::Linear fc{nullptr};
  torch::Tensor scale, stats;
};

io::NamedTensors state_of(torch::nn::Module& m, const std::string& prefix, torch::Dtype dtype) {
  io::NamedTensors out;
  for (const auto& p : m.named_parameters()) out.emplace_back(prefix + p.key(), p.value().detach().to(dtype));
  for (const auto& b : m.named_buffers()) out.emplace_back(prefix + b.key(), b.value().to(dtype));
  return out;
}

}  // namespace

TEST_CASE("state dict round trip in both formats and every stored float dtype", "[core][state_dict]") {
  const std::string dir = flexmap::testing::temp_dir("state_dict_roundtrip");
  torch::manual_seed(0);
  Net src;
  {
    torch::NoGradGuard ng;
    src.stats.normal_();
  }
  for (const std::string ext : {".pt", ".safetensors"}) {
    for (const auto dtype : {torch::kFloat32, torch::kFloat16, torch::kBFloat16}) {
      const std::string path = dir + "/net" + ext;
      auto tensors = state_of(src, "model.", dtype);
      tensors.emplace_back("head.weight", torch::zeros({5}));  // outside the prefix: ignored
      flexmap::io::save_state_dict(path, tensors);
      Net dst;
      flexmap::io::LoadSettings lo;
      lo.prefix = "model.";
      const auto report = flexmap::io::load_state_dict(dst, path, lo);
      CHECK(report.clean());
      CHECK(report.loaded == 4);
      CHECK(report.ignored == 1);
      CHECK(dst.fc->weight.scalar_type() == torch::kFloat32);  // converted to the module's dtype
      CHECK(dst.fc->weight.requires_grad());
      CHECK(torch::equal(dst.fc->weight, src.fc->weight.detach().to(dtype).to(torch::kFloat32)));
      CHECK(torch::equal(dst.stats, src.stats.to(dtype).to(torch::kFloat32)));
    }
  }
}

TEST_CASE("strict load lists every missing, unexpected and mismatched key", "[core][state_dict]") {
  const std::string dir = flexmap::testing::temp_dir("state_dict_strict");
  Net net;
  io::NamedTensors tensors = {{"fc.weight", torch::zeros({3, 5})},  // mismatched
                              {"fc.bias", torch::zeros({3})},
                              {"extra.one", torch::zeros({1})},   // unexpected
                              {"extra.two", torch::zeros({1})}};  // unexpected; scale, stats missing
  const std::string path = dir + "/bad.safetensors";
  flexmap::io::save_state_dict(path, tensors);
  try {
    flexmap::io::load_state_dict(net, path, {});
    FAIL("no error");
  } catch (const flexmap::Error& e) {
    const std::string msg = e.what();
    CHECK(e.kind() == flexmap::ErrorKind::kInput);
    for (const auto* key : {"fc.weight", "extra.one", "extra.two", "scale", "stats", "2 missing", "2 unexpected",
                            "1 shape-mismatched", path.c_str()}) {
      INFO(key);
      CHECK(msg.find(key) != std::string::npos);
    }
  }
  // Nothing was loaded by the failed strict attempt; non-strict loads the matching key.
  flexmap::io::LoadSettings lo;
  lo.strict = false;
  const auto report = flexmap::io::load_state_dict(net, path, lo);
  CHECK(report.loaded == 1);
  CHECK(report.missing.size() == 2);
  CHECK(report.unexpected.size() == 2);
  CHECK(report.mismatched.size() == 1);
  CHECK(torch::equal(net.fc->bias, torch::zeros({3})));
}

TEST_CASE("non-checkpoint, missing and truncated files give clear errors", "[core][state_dict]") {
  const std::string dir = flexmap::testing::temp_dir("state_dict_bad");
  CHECK_THROWS_WITH(flexmap::io::open_state_dict(dir + "/none.pt"), Catch::Contains("not found"));
  { std::ofstream(dir + "/text.pt") << "hello, this is not a checkpoint at all"; }
  CHECK_THROWS_WITH(flexmap::io::open_state_dict(dir + "/text.pt"), Catch::Contains("not a checkpoint"));
  {
    std::ofstream out(dir + "/legacy.pt", std::ios::binary);
    out << "\x80\x02\x8a\x0alegacy torch.save magic";
  }
  CHECK_THROWS_WITH(flexmap::io::open_state_dict(dir + "/legacy.pt"), Catch::Contains("legacy"));

  io::NamedTensors tensors = {{"a", torch::randn({64, 64})}, {"b", torch::randn({100})}};
  for (const std::string ext : {".pt", ".safetensors"}) {
    const std::string path = dir + "/full" + ext;
    flexmap::io::save_state_dict(path, tensors);
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string cut = dir + "/cut" + ext;
    std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
    INFO(ext);
    CHECK_THROWS_AS(flexmap::io::read_state_dict(cut), flexmap::Error);
    CHECK_THROWS_WITH(flexmap::io::read_state_dict(cut), Catch::Contains(cut));
  }
}
