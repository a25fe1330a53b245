#include <fstream>

#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/io/state_dict.h"
#include "flexmap/io/torch_zip.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;
using flexmap::io::NamedTensors;

TEST_CASE("torch zip: libtorch's own reader accepts what we write", "[core][torch_zip]") {
  const std::string dir = flexmap::testing::temp_dir("torch_zip_compat");
  const io::NamedTensors tensors = {{"w", torch::randn({3, 4})},
                                    {"b", torch::arange(5, torch::kInt64)},
                                    {"h", torch::randn({2}).to(torch::kBFloat16)}};
  const std::string path = dir + "/sd.pt";
  flexmap::io::save_torch_zip(path, tensors);
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto dict = torch::pickle_load(bytes).toGenericDict();  // the file libtorch (and torch.load) reads
  REQUIRE(dict.size() == 3);
  CHECK(torch::equal(dict.at("w").toTensor(), tensors[0].second));
  CHECK(torch::equal(dict.at("b").toTensor(), tensors[1].second));
  CHECK(torch::equal(dict.at("h").toTensor(), tensors[2].second));
}

TEST_CASE("torch zip: one-item dicts (SETITEM), 1001-item OrderedDicts read back in order", "[core][torch_zip]") {
  const std::string dir = flexmap::testing::temp_dir("torch_zip_setitem");
  for (const int n : {1, 1001}) {
    io::NamedTensors tensors;
    for (int i = 0; i < n; ++i) tensors.emplace_back("k" + std::to_string(i), torch::full({2}, static_cast<float>(i)));
    const std::string path = dir + "/n" + std::to_string(n) + ".pt";
    flexmap::io::save_torch_zip(path, tensors, /*ordered_dict=*/n > 1);
    const auto back = flexmap::io::read_state_dict(path);
    REQUIRE(back.size() == static_cast<size_t>(n));
    CHECK(back.back().first == "k" + std::to_string(n - 1));
    CHECK(torch::equal(back.back().second, tensors.back().second));
  }
}

TEST_CASE("torch zip: non-contiguous and 0-dim tensors, views are materialised", "[core][torch_zip]") {
  const std::string dir = flexmap::testing::temp_dir("torch_zip_views");
  const auto base = torch::randn({4, 6});
  const io::NamedTensors tensors = {{"t", base.t()}, {"scalar", torch::tensor(7, torch::kInt64)}};
  flexmap::io::save_torch_zip(dir + "/v.pt", tensors);
  const auto back = flexmap::io::read_state_dict(dir + "/v.pt");
  CHECK(torch::equal(back[0].second, base.t()));
  CHECK(back[1].second.dim() == 0);
  CHECK(back[1].second.item<int64_t>() == 7);
}

TEST_CASE("torch zip: the official fixtures read lazily, with their dtypes and shapes", "[core][torch_zip]") {
  const std::string base = flexmap::testing::fixture_dir();
  auto reader = flexmap::io::open_state_dict(base + "/vggt_tiny/checkpoint.pt");
  REQUIRE(reader->tensors().size() > 100);
  CHECK(reader->tensors()[0].key.rfind("aggregator.", 0) == 0);
  // inputs.pt is a one-item dict: Python pickles it with SETITEM, which torch::pickle_load rejects.
  const auto inputs = flexmap::io::read_state_dict(base + "/vggt_tiny/inputs.pt");
  REQUIRE(inputs.size() == 1);
  CHECK(inputs[0].first == "images");
  CHECK(inputs[0].second.dim() == 5);
}
