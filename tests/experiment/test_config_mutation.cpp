// Seeded mutation test of the config reader (docs/reliability.md): variants of a shipped config
// chain (configs/smoke_av2_data.yaml -> smoke_av2.yaml -> smoke.yaml -> the _base_ files), one
// file of the chain damaged per variant (truncations, bit flips, cuts, repeated runs, replaced
// structural characters, extreme numbers). Each ends in options or in a flexmap::Error (exit 2)
// naming a config file (the one that set the damaged key): no crash, no other exception.
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "flexmap/core/error.h"
#include "flexmap/experiment/experiment_config.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;
using namespace flexmap::experiment;
namespace fs = std::filesystem;

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// One random edit of YAML text.
std::string mutate(std::string text, std::mt19937_64& rng) {
  if (text.empty()) return text;
  const size_t at = rng() % text.size();
  switch (rng() % 6) {
    case 0:
      text.resize(at);
      break;
    case 1:
      for (int k = 0, n = 1 + static_cast<int>(rng() % 3); k < n; ++k)
        text[rng() % text.size()] ^= static_cast<char>(1 << (rng() % 8));
      break;
    case 2:
      text.erase(at, 1 + rng() % 40);
      break;
    case 3:
      text.insert(at, text.substr(at, 1 + rng() % 120));
      break;
    case 4: {
      static const char kChars[] = ":-[]{},#&*!|>'\"% \n\t";
      text[at] = kChars[rng() % (sizeof(kChars) - 1)];
      break;
    }
    default: {
      static const char* kValues[] = {"1e308", "-1", "99999999999999999999", "0", "nan", ".inf", "~", "[]", "{}"};
      const size_t d = text.find_first_of("0123456789", at);
      if (d != std::string::npos) text.replace(d, 1, kValues[rng() % 9]);
    }
  }
  return text;
}

}  // namespace

TEST_CASE("seeded mutations of a config chain end in options or a config error naming a file",
          "[experiment][mutation]") {
  const std::string root = testing::temp_dir("config_mutation");
  fs::copy(testing::project_dir() + "/configs", root + "/configs", fs::copy_options::recursive);
  const std::vector<std::string> chain = {"configs/smoke_av2_data.yaml",
                                          "configs/smoke_av2.yaml",
                                          "configs/smoke.yaml",
                                          "configs/_base_/model/flexmap_tiny.yaml",
                                          "configs/_base_/data/synthetic.yaml",
                                          "configs/_base_/train/paper.yaml",
                                          "configs/_base_/cameras/av2.yaml"};
  std::vector<std::string> originals;
  for (const auto& f : chain) originals.push_back(read_text(root + "/" + f));
  REQUIRE_NOTHROW(load_experiment_config(root + "/" + chain[0]));
  std::mt19937_64 rng(43);
  int ok = 0, refused = 0;
  const int kVariants = 1400;
  for (int i = 0; i < kVariants; ++i) {
    const size_t k = static_cast<size_t>(i) % chain.size();
    const std::string file = root + "/" + chain[k];
    std::ofstream(file, std::ios::binary | std::ios::trunc) << mutate(originals[k], rng);
    try {
      (void)load_experiment_config(root + "/" + chain[0]);
      ++ok;
    } catch (const Error& e) {
      const std::string what = e.what();
      // The file named may be any of the chain's (the one that set the damaged key).
      const bool names_a_file =
          what.find(root + "/configs/") != std::string::npos && what.find(".yaml") != std::string::npos;
      if (!names_a_file || e.exit_code() != 2) FAIL("variant " << i << " of " << chain[k] << ": " << what);
      ++refused;
    }
    std::ofstream(file, std::ios::binary | std::ios::trunc) << originals[k];
  }
  INFO("loaded " << ok << ", refused " << refused);
  CHECK(refused > kVariants / 3);
  fs::remove_all(root);
}
