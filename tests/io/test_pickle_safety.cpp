// Pickle safety (docs/reliability.md): the state-dict unpickler accepts only the globals of a
// state dict; a pickle that names os.system or builtins.eval is refused with the name, in the
// GLOBAL (protocol 2) and the STACK_GLOBAL (protocol 4) spelling, and so is one inside a
// torch.save zip.
#include <filesystem>
#include <string>

#include <caffe2/serialize/inline_container.h>
#include <torch/torch.h>

#include "flexmap/core/error.h"
#include "flexmap/io/pickle_reader.h"
#include "flexmap/io/state_dict.h"
#include "flexmap/io/torch_zip.h"
#include "support/catch.h"
#include "support/fixtures.h"

using namespace flexmap;

namespace {

std::string bytes(std::initializer_list<int> b) {
  std::string s;
  for (int c : b) s.push_back(static_cast<char>(c));
  return s;
}

// {"w": os.system("ls")} in protocol 2: GLOBAL 'os system', the argument tuple, REDUCE, SETITEM.
std::string global_call(const std::string& module, const std::string& name) {
  return bytes({0x80, 0x02, '}'}) + "X" + bytes({1, 0, 0, 0}) + "w" + "c" + module + "\n" + name + "\n" + "X" +
         bytes({2, 0, 0, 0}) + "ls" + bytes({0x85, 'R', 's', '.'});
}

// The same in protocol 4: SHORT_BINUNICODE module and name, STACK_GLOBAL.
std::string stack_global_call(const std::string& module, const std::string& name) {
  return bytes({0x80, 0x04, '}', 0x8c, 1}) + "w" + bytes({0x8c, static_cast<int>(module.size())}) + module +
         bytes({0x8c, static_cast<int>(name.size())}) + name + bytes({0x93, 0x8c, 2}) + "ls" +
         bytes({0x85, 'R', 's', '.'});
}

}  // namespace

TEST_CASE("a pickle naming os.system or builtins.eval is refused with the name", "[core][pickle]") {
  for (const auto& [module, name] : {std::pair<std::string, std::string>{"os", "system"},
                                     {"builtins", "eval"},
                                     {"subprocess", "Popen"},
                                     {"__main__", "MyModel"}}) {
    const std::string full = module + "." + name;
    INFO(full);
    for (const std::string& p : {global_call(module, name), stack_global_call(module, name)}) {
      CHECK_THROWS_WITH(
          io::parse_state_dict_pickle(p.data(), p.size(), "evil.pt/data.pkl"),
          Catch::Contains("evil.pt/data.pkl") && Catch::Contains("refused") && Catch::Contains("'" + full + "'"));
    }
  }
  // The same pickle calling collections.OrderedDict (a state dict's own global) is read.
  const std::string ok = global_call("collections", "OrderedDict");
  CHECK(io::parse_state_dict_pickle(ok.data(), ok.size(), "ok.pt/data.pkl").empty());  // no tensor entries
}

TEST_CASE("a torch.save zip whose pickle names os.system is refused when opened", "[core][pickle]") {
  const std::string dir = testing::temp_dir("pickle_safety");
  // A real zip around the evil pickle: write a state dict, then swap its data.pkl.
  const std::string good = dir + "/good.pt";
  io::save_torch_zip(good, {{"w", torch::ones({2})}}, true);
  REQUIRE(io::read_state_dict(good).size() == 1);
  // Rebuild the archive with libtorch's writer so the zip layout is right.
  const std::string evil = dir + "/evil.pt";
  {
    const std::string pkl = global_call("os", "system");
    caffe2::serialize::PyTorchStreamWriter writer(evil);
    writer.writeRecord("data.pkl", pkl.data(), pkl.size());
    writer.writeEndOfFile();
  }
  CHECK_THROWS_WITH(io::read_state_dict(evil), Catch::Contains("evil.pt") && Catch::Contains("'os.system'"));
  std::filesystem::remove_all(dir);
}
