#include "flexmap/core/command_line.h"

#include <algorithm>
#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/core/text.h"

namespace flexmap {

namespace {

std::vector<OptionSpec> all_options(const AppSpec& spec) {
  std::vector<OptionSpec> options;
  if (spec.uses_config) {
    options.push_back({"config", "FILE", "experiment config (YAML, `_base_` inheritance)", false});
    options.push_back(
        {"set", "KEY=VALUE", "override a config value, e.g. model.decoder.num_layers=2 (repeatable)", true});
    options.push_back({"work-dir", "DIR", "run folder (default: run.work_dir, else work_dirs/<run.name>)", false});
    options.push_back({"check-config", "", "validate the config, write the resolved config.yaml and exit", false});
  }
  options.insert(options.end(), spec.options.begin(), spec.options.end());
  options.push_back({"help", "", "show this help and exit", false});
  return options;
}

}  // namespace

std::string CommandLine::help_text(const AppSpec& spec) {
  auto line = [](std::string left, const std::string& help) {
    if (left.size() < 28)
      left.resize(28, ' ');
    else
      left += "  ";
    return left + help + "\n";
  };
  std::string text = "usage: " + spec.name + (spec.commands.empty() ? "" : " COMMAND") +
                     (spec.uses_config ? " --config FILE [options]" : " [options]") + "\n\n" + spec.summary + "\n\n";
  if (!spec.commands.empty()) {
    text += "commands:\n";
    for (const auto& c : spec.commands) text += line("  " + c.name, c.help);
    text += "\n";
  }
  text += "options:\n";
  for (const auto& o : all_options(spec)) {
    text += line("  --" + o.name + (o.value_name.empty() ? "" : " " + o.value_name), o.help);
  }
  return text;
}

CommandLine CommandLine::parse(const AppSpec& spec, int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
  return parse(spec, args);
}

CommandLine CommandLine::parse(const AppSpec& spec, const std::vector<std::string>& args) {
  const auto options = all_options(spec);
  CommandLine cli;
  size_t first = 0;
  if (!spec.commands.empty()) {
    std::vector<std::string> names;
    for (const auto& c : spec.commands) names.push_back(c.name);
    const bool help = !args.empty() && (args[0] == "-h" || args[0] == "--help");
    if (args.empty() || (!help && std::find(names.begin(), names.end(), args[0]) == names.end())) {
      throw usage_error((args.empty() ? "missing command" : "unknown command '" + args[0] + "'") +
                        " (commands: " + join(names, ", ") + "; see " + spec.name + " --help)");
    }
    if (!help) cli.command_ = args[first++];
  }
  for (size_t i = first; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "-h" || arg == "--help") {
      cli.help_ = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0 || arg.size() == 2) {
      throw usage_error("unexpected argument '" + arg + "' (see " + spec.name + " --help)");
    }
    std::string name = arg.substr(2);
    std::optional<std::string> inline_value;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name.resize(eq);
    }
    const auto it = std::find_if(options.begin(), options.end(), [&](const OptionSpec& o) { return o.name == name; });
    if (it == options.end()) throw usage_error("unknown option --" + name + " (see " + spec.name + " --help)");
    std::string value;
    if (it->value_name.empty()) {
      if (inline_value) throw usage_error("option --" + name + " takes no value");
    } else if (inline_value) {
      value = *inline_value;
    } else {
      if (i + 1 >= args.size()) throw usage_error("option --" + name + " needs a value " + it->value_name);
      value = args[++i];
    }
    if (!it->value_name.empty() && value.empty()) throw usage_error("option --" + name + " needs a non-empty value");
    auto& slot = cli.values_[name];
    if (!slot.empty() && !it->repeatable) throw usage_error("option --" + name + " given twice");
    slot.push_back(value);
  }
  if (cli.help_) return cli;
  if (spec.uses_config) {
    const auto config = cli.value("config");
    if (!config) throw usage_error("missing --config FILE (see " + spec.name + " --help)");
    cli.config_ = *config;
    cli.overrides_ = cli.values("set");
  }
  return cli;
}

std::optional<std::string> CommandLine::value(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

namespace {

// The whole of `item` as an integer (stoll) or a finite number (stod); nullopt for anything else.
std::optional<int64_t> whole_integer(const std::string& item) {
  try {
    size_t pos = 0;
    const long long n = std::stoll(item, &pos);
    if (pos == item.size()) return n;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

std::optional<double> whole_number(const std::string& item) {
  try {
    size_t pos = 0;
    const double x = std::stod(item, &pos);
    if (pos == item.size() && std::isfinite(x)) return x;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

// `text` split at every comma (empty items kept, so that they are refused), each item converted;
// an item `convert` refuses is a usage error "--<name>: expected <what>, got '<item>'".
template <class T, class F>
std::vector<T> convert_items(const std::string& name, const std::string& text, const std::string& what, F convert) {
  std::vector<T> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::optional<T> x = convert(item);
    if (!x) throw usage_error("--" + name + ": expected " + what + ", got '" + item + "'");
    out.push_back(*x);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

std::optional<std::vector<int64_t>> CommandLine::positive_list(const std::string& name) const {
  const auto text = value(name);
  if (!text) return std::nullopt;
  return convert_items<int64_t>(name, *text, "positive integers", [](const std::string& item) {
    const auto n = whole_integer(item);
    return n && *n >= 1 ? n : std::nullopt;
  });
}

std::optional<std::vector<std::string>> CommandLine::list(const std::string& name) const {
  const auto text = value(name);
  if (!text) return std::nullopt;
  return split_list(*text);
}

std::optional<int64_t> CommandLine::positive(const std::string& name) const {
  const auto list = positive_list(name);
  if (!list) return std::nullopt;
  if (list->size() != 1) throw usage_error("--" + name + ": expected one positive integer, got '" + *value(name) + "'");
  return list->front();
}

std::optional<int64_t> CommandLine::non_negative(const std::string& name) const {
  const auto text = value(name);
  if (!text) return std::nullopt;
  const auto n = whole_integer(*text);
  if (!n || *n < 0) throw usage_error("--" + name + ": expected an integer >= 0, got '" + *text + "'");
  return n;
}

std::optional<std::vector<double>> CommandLine::number_list(const std::string& name) const {
  const auto text = value(name);
  if (!text) return std::nullopt;
  return convert_items<double>(name, *text, "numbers", whole_number);
}

std::optional<double> CommandLine::number(const std::string& name) const {
  const auto list = number_list(name);
  if (!list) return std::nullopt;
  if (list->size() != 1) throw usage_error("--" + name + ": expected one number, got '" + *value(name) + "'");
  return list->front();
}

std::vector<std::string> CommandLine::values(const std::string& name) const {
  const auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

}  // namespace flexmap
