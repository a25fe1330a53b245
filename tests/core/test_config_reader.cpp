#include <torch/arg.h>

#include "flexmap/core/config_reader.h"
#include "flexmap/core/error.h"
#include "support/catch.h"

using flexmap::config::ConfigTree;
using flexmap::config::read_options;

namespace {

struct InnerOptions {
  TORCH_ARG(int64_t, num_layers) = 6;
  TORCH_ARG(double, dropout) = 0.1;

 public:
  template <class V> void visit(V& v) {
    v("num_layers", num_layers());
    v("dropout", dropout());
    v.check(num_layers() >= 1, "num_layers", "must be >= 1");
  }
};

struct OuterOptions {
  TORCH_ARG(std::string, name) = "";
  TORCH_ARG(bool, enabled) = false;
  TORCH_ARG(std::vector<int64_t>, layers) = {4, 11};
  TORCH_ARG(std::vector<double>, range) = {};
  TORCH_ARG(InnerOptions, decoder) = {};
  using Rigs = std::map<std::string, std::vector<std::string>>;
  TORCH_ARG(Rigs, rigs) = {};

 public:
  template <class V> void visit(V& v) {
    v.required("name", name());
    v("enabled", enabled());
    v("layers", layers());
    v("range", range());
    v("decoder", decoder());
    v("rigs", rigs());
  }
};

OuterOptions read(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  auto tree = ConfigTree::from_string(yaml, "configs/x.yaml");
  tree.apply_overrides(overrides);
  return read_options<OuterOptions>(tree);
}

}  // namespace

TEST_CASE("fields are read with their types and defaults", "[core][config]") {
  const auto o = read(
      "name: run\nenabled: yes\nrange: [-30, -30.5, 30, 30]\ndecoder: {dropout: 0.25}\n"
      "rigs: {front: [CAM_FRONT], pair: [CAM_FRONT, CAM_BACK]}\n");
  CHECK(o.name() == "run");
  CHECK(o.enabled());
  CHECK(o.layers() == std::vector<int64_t>{4, 11});  // default kept
  REQUIRE(o.range().size() == 4);
  CHECK(o.range()[1] == Approx(-30.5).margin(0));
  CHECK(o.decoder().num_layers() == 6);
  CHECK(o.decoder().dropout() == Approx(0.25).margin(0));
  CHECK(o.rigs().at("pair") == std::vector<std::string>{"CAM_FRONT", "CAM_BACK"});
}

TEST_CASE("overrides are typed by the target field", "[core][config]") {
  const auto o = read("name: run\n", {"decoder.num_layers=2", "decoder.dropout=3", "enabled=true", "name=123",
                                      "layers=[1,2,3]", "range=[0.5, 1]"});
  CHECK(o.decoder().num_layers() == 2);
  CHECK(o.decoder().dropout() == Approx(3.0).margin(0));  // "3" into a float field
  CHECK(o.enabled());
  CHECK(o.name() == "123");  // "123" into a string field stays a string
  CHECK(o.layers() == std::vector<int64_t>{1, 2, 3});
  CHECK(o.range() == std::vector<double>{0.5, 1.0});
}

TEST_CASE("unknown keys are errors with a suggestion", "[core][config]") {
  CHECK_THROWS_WITH(read("name: r\ndecoder: {num_layer: 2}\n"),
                    "configs/x.yaml: decoder.num_layer: unknown key (did you mean num_layers?)");
  CHECK_THROWS_WITH(read("name: r\nbogus: 1\n"), "configs/x.yaml: bogus: unknown key");
  CHECK_THROWS_WITH(read("name: r\n", {"bogus.key=1"}), "--set bogus.key=1: bogus: unknown key");
  CHECK_THROWS_WITH(read("name: r\n", {"decoder.dropuot=0.2"}),
                    "--set decoder.dropuot=0.2: decoder.dropuot: unknown key (did you mean dropout?)");
}

TEST_CASE("wrong types are errors naming the key", "[core][config]") {
  CHECK_THROWS_WITH(read("name: r\ndecoder: {num_layers: two}\n"),
                    "configs/x.yaml: decoder.num_layers: expected an integer, got 'two'");
  CHECK_THROWS_WITH(read("name: r\ndecoder: {num_layers: 2.5}\n"),
                    "configs/x.yaml: decoder.num_layers: expected an integer, got '2.5'");
  CHECK_THROWS_WITH(read("name: r\nenabled: maybe\n"), "configs/x.yaml: enabled: expected true or false, got 'maybe'");
  CHECK_THROWS_WITH(read("name: r\ndecoder: {dropout: [1]}\n"),
                    "configs/x.yaml: decoder.dropout: expected a number, got a list");
  CHECK_THROWS_WITH(read("name: [a]\n"), "configs/x.yaml: name: expected a string, got a list");
  CHECK_THROWS_WITH(read("name: r\nlayers: 4\n"), "configs/x.yaml: layers: expected a list, got '4'");
  CHECK_THROWS_WITH(read("name: r\nlayers: [4, x]\n"), "configs/x.yaml: layers[1]: expected an integer, got 'x'");
  CHECK_THROWS_WITH(read("name: r\ndecoder: 3\n"), "configs/x.yaml: decoder: expected a map, got '3'");
  CHECK_THROWS_WITH(read("name: r\n", {"decoder.num_layers=abc"}),
                    "--set decoder.num_layers=abc: decoder.num_layers: expected an integer, got 'abc'");
  CHECK_THROWS_WITH(read("name: r\n", {"decoder.dropout=fast"}),
                    "--set decoder.dropout=fast: decoder.dropout: expected a number, got 'fast'");
}

TEST_CASE("missing required keys and failed checks are errors", "[core][config]") {
  CHECK_THROWS_WITH(read("enabled: true\n"), "configs/x.yaml: name: missing required key");
  CHECK_THROWS_WITH(read("name: r\ndecoder: {num_layers: 0}\n"), "configs/x.yaml: decoder.num_layers: must be >= 1");
  CHECK_THROWS_WITH(read("name: r\n", {"decoder.num_layers=-1"}),
                    "--set decoder.num_layers=-1: decoder.num_layers: must be >= 1");
  try {
    read("name: r\ndecoder: {num_layers: 0}\n");
    FAIL("no error");
  } catch (const flexmap::Error& e) {
    CHECK(e.kind() == flexmap::ErrorKind::kConfig);
    CHECK(e.exit_code() == 2);
  }
}

TEST_CASE("the writer emits every field and reads back the same options", "[core][config]") {
  const auto o = read("name: run\nlayers: [7]\ndecoder: {dropout: 0.3}\nrigs: {f: [A]}\n");
  const std::string yaml = flexmap::config::to_yaml(o);
  CHECK_THAT(yaml, Catch::Contains("num_layers: 6"));  // defaults included
  const auto back = read(yaml);
  CHECK(back.name() == o.name());
  CHECK(back.layers() == o.layers());
  CHECK(back.decoder().num_layers() == 6);
  CHECK(back.decoder().dropout() == Approx(0.3).margin(0));
  CHECK(back.rigs() == o.rigs());
}

TEST_CASE("closest_key suggests only near misses", "[core][config]") {
  using flexmap::config::closest_key;
  CHECK(closest_key("num_layer", {"num_layers", "num_points"}) == "num_layers");
  CHECK(closest_key("bogus", {"model", "data", "train"}).empty());
  CHECK(closest_key("lr", {"lr_min", "l2"}) == "l2");
}

TEST_CASE("doubles are written in their shortest exact form", "[core][config]") {
  using flexmap::config::format_double;
  CHECK(format_double(2.0) == "2.0");
  CHECK(format_double(2e-4) == "2e-04");
  CHECK(format_double(1e-5) == "1e-05");
  CHECK(format_double(1.0 / 3.0) == "0.3333333333333333");
  CHECK(std::stod(format_double(1.0 / 3.0)) == 1.0 / 3.0);
  CHECK(format_double(-30.0) == "-30.0");
}
