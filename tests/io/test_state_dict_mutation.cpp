// Seeded mutation test of the state-dict readers (docs/reliability.md): thousands of truncated,
// bit-flipped, length-corrupted and spliced variants of a torch.save zip and of a safetensors
// file. Each ends in tensors or in a flexmap::Error naming the file: no crash, no other
// exception, no absurd allocation (the sanitizer run covers these tests).
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/io/safetensors.h"
#include "flexmap/io/state_dict.h"
#include "support/catch.h"
#include "support/fixtures.h"
#include "support/mutation.h"

using namespace flexmap;

using testing::mutate_binary;
using testing::read_bytes;

TEST_CASE("seeded mutations of torch.save zips and safetensors files end in tensors or an error naming the file",
          "[core][mutation]") {
  const std::string dir = testing::temp_dir("state_dict_mutation");
  torch::manual_seed(3);
  const io::NamedTensors tensors = {{"a.weight", torch::randn({4, 3})},
                                    {"a.bias", torch::randn({4}).to(torch::kFloat16)},
                                    {"b.steps", torch::arange(5, torch::kInt64)},
                                    {"c.flag", torch::tensor({true, false})}};
  io::save_state_dict(dir + "/model.pt", tensors);
  io::save_safetensors(dir + "/model.safetensors", tensors);
  std::mt19937_64 rng(41);
  for (const std::string name : {"model.pt", "model.safetensors"}) {
    const std::string original = read_bytes(dir + "/" + name);
    const std::string path = dir + "/mutant_" + name;
    int ok = 0, refused = 0;
    for (int i = 0; i < 2000; ++i) {
      std::ofstream(path, std::ios::binary | std::ios::trunc) << mutate_binary(original, rng, i % 5);
      try {
        const auto reader = io::open_state_dict(path);
        for (size_t k = 0; k < reader->tensors().size(); ++k) (void)reader->load(k).sum().item<double>();
        ++ok;
      } catch (const Error& e) {
        const std::string what = e.what();
        if (what.find(path) == std::string::npos) FAIL("variant " << i << ": " << what);
        ++refused;
      }
    }
    INFO(name << ": read " << ok << ", refused " << refused);
    CHECK(refused > 1000);
  }
  std::filesystem::remove_all(dir);
}
