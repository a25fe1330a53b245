#pragma once
// The command line shared by every app: --help, --config FILE, --set KEY=VALUE (repeatable),
// --work-dir DIR, --check-config, plus options an app declares for itself, and for a program of
// several commands (`bench_av2 log ...`) the command first. `--opt value` and `--opt=value` are both
// accepted. Errors are flexmap::Error of kind kUsage (exit code 2): an unknown option or command,
// a missing value, a value that is not what the option takes.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace flexmap {

struct OptionSpec {
  std::string name;        // without the leading "--"
  std::string value_name;  // "" = a flag without a value
  std::string help;
  bool repeatable = false;
};

struct CommandSpec {
  std::string name;  // "log"
  std::string help;
};

struct AppSpec {
  std::string name;                        // "flexmap_train"
  std::string summary;                     // one sentence for --help
  bool uses_config = true;                 // false: --config/--set/--work-dir/--check-config are not offered
  std::vector<OptionSpec> options;         // app-specific
  std::vector<CommandSpec> commands = {};  // non-empty: the first argument is one of them (CommandLine::command)
};

class CommandLine {
 public:
  static CommandLine parse(const AppSpec& spec, const std::vector<std::string>& args);
  static CommandLine parse(const AppSpec& spec, int argc, char** argv);

  bool help_requested() const { return help_; }
  static std::string help_text(const AppSpec& spec);

  // Value of a single-valued option, or nullopt when not given.
  std::optional<std::string> value(const std::string& name) const;
  // The value as positive integers, comma separated ("1,2,6"), or nullopt when not given; anything
  // else is a usage error "--<name>: expected positive integers, got '<item>'".
  std::optional<std::vector<int64_t>> positive_list(const std::string& name) const;
  // The value as a comma-separated list of names ("front,all6"; empty items left out), or nullopt
  // when not given.
  std::optional<std::vector<std::string>> list(const std::string& name) const;
  // The same for a single positive integer.
  std::optional<int64_t> positive(const std::string& name) const;
  // A single integer >= 0 ("--threads 0"), or nullopt when not given.
  std::optional<int64_t> non_negative(const std::string& name) const;
  // Finite numbers, comma separated ("25,1", "0.5"), or nullopt when not given; anything else is a
  // usage error "--<name>: expected numbers, got '<item>'".
  std::optional<std::vector<double>> number_list(const std::string& name) const;
  // A single finite number ("--scale 0.5", "1e-3"), or nullopt when not given.
  std::optional<double> number(const std::string& name) const;
  // Every value of a repeatable option, in order.
  std::vector<std::string> values(const std::string& name) const;
  bool flag(const std::string& name) const { return values_.count(name) > 0; }

  // The command (AppSpec::commands), "" for an app without commands.
  const std::string& command() const { return command_; }
  const std::string& config_file() const { return config_; }
  const std::vector<std::string>& overrides() const { return overrides_; }
  std::optional<std::string> work_dir() const { return value("work-dir"); }
  bool check_config_only() const { return flag("check-config"); }

 private:
  bool help_ = false;
  std::string command_;
  std::string config_;
  std::vector<std::string> overrides_;
  std::map<std::string, std::vector<std::string>> values_;
};

}  // namespace flexmap
