#include "flexmap/core/error.h"
#include "support/catch.h"

using flexmap::ErrorKind;

TEST_CASE("error kinds map onto exit codes", "[core][error]") {
  CHECK(flexmap::usage_error("x").exit_code() == 2);
  CHECK(flexmap::config_error("a.yaml", "k", "bad").exit_code() == 2);
  CHECK(flexmap::input_error("f", "bad").exit_code() == 1);
  CHECK(flexmap::runtime_error("", "bad").exit_code() == 1);
}

TEST_CASE("error messages start with their context", "[core][error]") {
  CHECK(std::string(flexmap::config_error("configs/a.yaml", "model.x", "unknown key").what()) ==
        "configs/a.yaml: model.x: unknown key");
  CHECK(std::string(flexmap::config_error("configs/a.yaml", "", "syntax").what()) == "configs/a.yaml: syntax");
  CHECK(std::string(flexmap::input_error("scene-0001/token", "empty view").what()) == "scene-0001/token: empty view");
  const auto e = flexmap::input_error("ckpt.pt", "truncated").with_context("loading model");
  CHECK(std::string(e.what()) == "loading model: ckpt.pt: truncated");
  CHECK(e.kind() == ErrorKind::kInput);
}
