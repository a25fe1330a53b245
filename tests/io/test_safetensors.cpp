#include <cstring>
#include <fstream>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "flexmap/core/error.h"
#include "flexmap/io/safetensors.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;
using flexmap::io::NamedTensors;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {(std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST_CASE("safetensors: header layout as the reference writer", "[core][safetensors]") {
  const std::string dir = flexmap::testing::temp_dir("safetensors_header");
  const io::NamedTensors tensors = {{"a", torch::ones({2, 3})}, {"b", torch::zeros({4}, torch::kFloat16)}};
  const std::string path = dir + "/x.safetensors";
  flexmap::io::save_safetensors(path, tensors, {{"format", "pt"}});
  const std::string bytes = slurp(path);
  uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  CHECK(n % 8 == 0);
  const auto header = nlohmann::json::parse(bytes.substr(8, n));
  CHECK(header["__metadata__"]["format"] == "pt");
  CHECK(header["a"]["dtype"] == "F32");
  CHECK(header["a"]["shape"] == nlohmann::json::array({2, 3}));
  CHECK(header["a"]["data_offsets"] == nlohmann::json::array({0, 24}));
  CHECK(header["b"]["dtype"] == "F16");
  CHECK(header["b"]["data_offsets"] == nlohmann::json::array({24, 32}));
  CHECK(bytes.size() == 8 + n + 32);
  auto reader = flexmap::io::open_safetensors(path);
  REQUIRE(reader->tensors().size() == 2);
  CHECK(reader->tensors()[0].key == "a");  // data order
  CHECK(torch::equal(reader->load(1), tensors[1].second));
}

TEST_CASE("safetensors: corrupt headers are reported with the file and key", "[core][safetensors]") {
  const std::string dir = flexmap::testing::temp_dir("safetensors_bad");
  auto write = [&](const std::string& name, const std::string& header, size_t data_bytes) {
    const std::string path = dir + "/" + name;
    std::ofstream out(path, std::ios::binary);
    const uint64_t n = header.size();
    out.write(reinterpret_cast<const char*>(&n), 8);
    out << header << std::string(data_bytes, '\0');
    return path;
  };
  const auto p1 = write("dtype.safetensors", R"({"w": {"dtype": "F8", "shape": [1], "data_offsets": [0, 1]}})", 1);
  CHECK_THROWS_WITH(flexmap::io::open_safetensors(p1), Catch::Contains("w") && Catch::Contains("F8"));
  const auto p2 = write("size.safetensors", R"({"w": {"dtype": "F32", "shape": [4], "data_offsets": [0, 12]}})", 12);
  CHECK_THROWS_WITH(flexmap::io::open_safetensors(p2), Catch::Contains("do not match"));
  const auto p3 = write("short.safetensors", R"({"w": {"dtype": "F32", "shape": [4], "data_offsets": [0, 16]}})", 8);
  CHECK_THROWS_WITH(flexmap::io::open_safetensors(p3), Catch::Contains("truncated"));
  const auto p4 = write("json.safetensors", R"({"w": {"dtype": )", 0);
  CHECK_THROWS_WITH(flexmap::io::open_safetensors(p4), Catch::Contains("JSON"));
}
