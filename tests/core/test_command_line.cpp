#include "flexmap/core/command_line.h"
#include "flexmap/core/error.h"
#include "support/catch.h"

using flexmap::AppSpec;
using flexmap::CommandLine;

namespace {
const AppSpec kSpec{
    "flexmap_eval",
    "Evaluate.",
    true,
    {{"checkpoint", "FILE", "checkpoint", false}, {"vis", "N", "pictures", false}, {"strict", "", "a flag", false}}};
}

TEST_CASE("the shared options and app options parse", "[core][cli]") {
  const auto cli = CommandLine::parse(kSpec, {"--config", "configs/smoke.yaml", "--set", "a.b=1", "--set=c.d=[1,2]",
                                              "--work-dir=/tmp/w", "--checkpoint", "x.pt", "--strict"});
  CHECK(cli.config_file() == "configs/smoke.yaml");
  CHECK(cli.overrides() == std::vector<std::string>{"a.b=1", "c.d=[1,2]"});
  CHECK(cli.work_dir() == std::optional<std::string>("/tmp/w"));
  CHECK(cli.value("checkpoint") == std::optional<std::string>("x.pt"));
  CHECK_FALSE(cli.value("vis"));
  CHECK(cli.flag("strict"));
  CHECK_FALSE(cli.check_config_only());
}

TEST_CASE("help needs no config and lists every option", "[core][cli]") {
  const auto cli = CommandLine::parse(kSpec, {"--help"});
  CHECK(cli.help_requested());
  const auto text = CommandLine::help_text(kSpec);
  for (const char* opt : {"--config FILE", "--set KEY=VALUE", "--work-dir DIR", "--check-config", "--checkpoint FILE",
                          "--vis N", "--help"}) {
    CHECK_THAT(text, Catch::Contains(opt));
  }
}

TEST_CASE("bad command lines are usage errors", "[core][cli]") {
  auto fails_with = [](const std::vector<std::string>& args, const std::string& message) {
    try {
      CommandLine::parse(kSpec, args);
      FAIL("no error for " << args.size() << " args");
    } catch (const flexmap::Error& e) {
      CHECK(e.kind() == flexmap::ErrorKind::kUsage);
      CHECK(e.exit_code() == 2);
      CHECK(std::string(e.what()) == message);
    }
  };
  fails_with({}, "missing --config FILE (see flexmap_eval --help)");
  fails_with({"--config"}, "option --config needs a value FILE");
  fails_with({"--config", "a.yaml", "--bogus"}, "unknown option --bogus (see flexmap_eval --help)");
  fails_with({"--config", "a.yaml", "stray"}, "unexpected argument 'stray' (see flexmap_eval --help)");
  fails_with({"--config", "a.yaml", "--config", "b.yaml"}, "option --config given twice");
  fails_with({"--config", "a.yaml", "--strict=1"}, "option --strict takes no value");
  fails_with({"--config="}, "option --config needs a non-empty value");
}

TEST_CASE("apps without a config take no --config", "[core][cli]") {
  const AppSpec env{"flexmap_env", "Env.", false, {{"bench", "", "measure", false}}};
  CHECK(CommandLine::parse(env, {"--bench"}).flag("bench"));
  CHECK_THROWS_WITH(CommandLine::parse(env, {"--config", "x"}), "unknown option --config (see flexmap_env --help)");
}

TEST_CASE("positive integers and lists of them parse or are usage errors naming the option", "[core][cli]") {
  auto parse = [](const std::string& vis) { return CommandLine::parse(kSpec, {"--config", "c.yaml", "--vis", vis}); };
  CHECK(parse("1,2,6").positive_list("vis") == std::optional<std::vector<int64_t>>({1, 2, 6}));
  CHECK(parse("3").positive("vis") == std::optional<int64_t>(3));
  CHECK_FALSE(CommandLine::parse(kSpec, {"--config", "c.yaml"}).positive("vis"));
  for (const std::string bad : {"0", "-1", "2x", "1,,2", "1,", "1.5", "99999999999999999999"}) {
    INFO(bad);
    const auto cli = parse(bad);
    try {
      cli.positive_list("vis");
      FAIL("no error");
    } catch (const flexmap::Error& e) {
      CHECK(e.exit_code() == 2);
      CHECK_THAT(e.what(), Catch::StartsWith("--vis: expected positive integers, got '"));
    }
  }
  CHECK_THROWS_WITH(parse("1,2").positive("vis"), Catch::Contains("--vis: expected one positive integer, got '1,2'"));
}

TEST_CASE("lists of names split at commas, empty items left out", "[core][cli]") {
  auto parse = [](const std::string& vis) { return CommandLine::parse(kSpec, {"--config", "c.yaml", "--vis", vis}); };
  CHECK(parse("front,all6").list("vis") == std::optional<std::vector<std::string>>({"front", "all6"}));
  CHECK(parse(",front,,back,").list("vis") == std::optional<std::vector<std::string>>({"front", "back"}));
  CHECK_FALSE(CommandLine::parse(kSpec, {"--config", "c.yaml"}).list("vis"));
}

TEST_CASE("integers >= 0 and numbers parse or are usage errors naming the option", "[core][cli]") {
  auto parse = [](const std::string& vis) { return CommandLine::parse(kSpec, {"--config", "c.yaml", "--vis", vis}); };
  CHECK(parse("0").non_negative("vis") == std::optional<int64_t>(0));
  CHECK(parse("12").non_negative("vis") == std::optional<int64_t>(12));
  CHECK(parse("2.5").number("vis") == std::optional<double>(2.5));
  CHECK(parse("-1e-3").number("vis") == std::optional<double>(-1e-3));
  CHECK_FALSE(CommandLine::parse(kSpec, {"--config", "c.yaml"}).number("vis"));
  for (const std::string bad : {"-1", "1.5", "3x", ""}) {
    INFO(bad);
    if (bad.empty()) continue;  // an empty value is already refused by parse
    CHECK_THROWS_WITH(parse(bad).non_negative("vis"), "--vis: expected an integer >= 0, got '" + bad + "'");
  }
  for (const std::string bad : {"nan", "inf", "1.5.2", "x", "1,,2"}) {
    INFO(bad);
    CHECK_THROWS_WITH(parse(bad).number_list("vis"), Catch::StartsWith("--vis: expected numbers, got '"));
  }
  CHECK(parse("25,1.5").number_list("vis") == std::optional<std::vector<double>>({25.0, 1.5}));
  CHECK_THROWS_WITH(parse("25,1").number("vis"), "--vis: expected one number, got '25,1'");
}

TEST_CASE("a program of several commands takes the command first", "[core][cli]") {
  const AppSpec bench{"bench_av2",
                      "Bench.",
                      false,
                      {{"threads", "N", "threads", false}},
                      {{"log", "one log"}, {"arrow", "feather reads"}}};
  const auto cli = CommandLine::parse(bench, {"arrow", "--threads", "2"});
  CHECK(cli.command() == "arrow");
  CHECK(cli.positive("threads") == std::optional<int64_t>(2));
  CHECK(CommandLine::parse(bench, {"--help"}).help_requested());
  CHECK_THAT(CommandLine::help_text(bench), Catch::Contains("usage: bench_av2 COMMAND [options]") &&
                                                Catch::Contains("commands:\n  log") && Catch::Contains("--threads N"));
  CHECK_THROWS_WITH(CommandLine::parse(bench, {}), "missing command (commands: log, arrow; see bench_av2 --help)");
  CHECK_THROWS_WITH(CommandLine::parse(bench, {"picture"}),
                    "unknown command 'picture' (commands: log, arrow; see bench_av2 --help)");
  CHECK_THROWS_WITH(CommandLine::parse(bench, {"log", "arrow"}), Catch::Contains("unexpected argument 'arrow'"));
}
