// Seeded mutation test of the state-dict readers (docs/reliability.md): thousands of truncated,
// bit-flipped, length-corrupted and spliced variants of a torch.save zip and of a safetensors
// file. Each ends in tensors or in a flexmap::Error naming the file: no crash, no other
// exception, no absurd allocation (the sanitizer run covers these tests).
#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/core/safetensors.h"
#include "flexmap/core/state_dict.h"
#include "support/fixtures.h"

using namespace flexmap;

namespace {

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string mutate(std::string bytes, std::mt19937_64& rng, int kind) {
  const size_t at = rng() % bytes.size();
  switch (kind) {
    case 0:
      bytes.resize(at);
      break;
    case 1:
      for (int k = 0, n = 1 + static_cast<int>(rng() % 4); k < n; ++k)
        bytes[rng() % bytes.size()] ^= static_cast<char>(1 << (rng() % 8));
      break;
    case 2: {  // a 4- or 8-byte word (zip sizes and offsets, the safetensors header length) set to an extreme value
      const size_t w = rng() % 2 ? 8 : 4;
      const uint64_t choices[] = {0, 1, ~uint64_t{0}, uint64_t{1} << 31, uint64_t{1} << 40, rng() % 100000, rng()};
      const uint64_t v = choices[rng() % 7];
      if (at + w <= bytes.size()) std::memcpy(&bytes[at], &v, w);
      break;
    }
    default: {
      const size_t n = 1 + rng() % 16;
      if (rng() % 2) {
        bytes.insert(at, std::string(n, static_cast<char>(rng())));
      } else {
        bytes.erase(at, n);
      }
    }
  }
  return bytes;
}

}  // namespace

TEST_CASE("seeded mutations of torch.save zips and safetensors files end in tensors or an error naming the file",
          "[core][mutation]") {
  const std::string dir = testing::temp_dir("state_dict_mutation");
  torch::manual_seed(3);
  const NamedTensors tensors = {{"a.weight", torch::randn({4, 3})},
                                {"a.bias", torch::randn({4}).to(torch::kFloat16)},
                                {"b.steps", torch::arange(5, torch::kInt64)},
                                {"c.flag", torch::tensor({true, false})}};
  save_state_dict(dir + "/model.pt", tensors);
  save_safetensors(dir + "/model.safetensors", tensors);
  std::mt19937_64 rng(41);
  for (const std::string name : {"model.pt", "model.safetensors"}) {
    const std::string original = read_bytes(dir + "/" + name);
    const std::string path = dir + "/mutant_" + name;
    int ok = 0, refused = 0;
    for (int i = 0; i < 2000; ++i) {
      std::ofstream(path, std::ios::binary | std::ios::trunc) << mutate(original, rng, i % 4);
      try {
        const auto reader = open_state_dict(path);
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
