#include "flexmap/core/config_tree.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "flexmap/core/error.h"

namespace fs = std::filesystem;

namespace flexmap::config {

std::string join_key(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

namespace {

constexpr const char* kBaseKey = "_base_";
constexpr const char* kDeleteKey = "_delete_";

// Limits on one config file (a real one is a few KB with a few hundred nodes). A file over
// kMaxConfigBytes is refused before it is read; a document whose tree, with YAML aliases expanded
// as the merge expands them, has more than kMaxConfigNodes nodes is refused before the merge (a
// few lines of nested aliases make billions: "billion laughs"). yaml-cpp itself refuses nesting
// deeper than about 2000 levels.
constexpr std::uintmax_t kMaxConfigBytes = std::uintmax_t{1} << 20;
constexpr int64_t kMaxConfigNodes = 100000;

// Counts the nodes of `node` with aliases expanded; false once `budget` runs out.
bool within_node_budget(const YAML::Node& node, int64_t& budget) {
  if (--budget < 0) return false;
  if (node.IsMap()) {
    for (const auto& kv : node) {
      if (!within_node_budget(kv.first, budget) || !within_node_budget(kv.second, budget)) return false;
    }
  } else if (node.IsSequence()) {
    for (const auto& item : node) {
      if (!within_node_budget(item, budget)) return false;
    }
  }
  return true;
}

YAML::Node parse_yaml(const std::string& text, const std::string& source) {
  try {
    YAML::Node root = YAML::Load(text);
    int64_t budget = kMaxConfigNodes;
    if (!within_node_budget(root, budget)) {
      throw config_error(source, "",
                         "more than " + std::to_string(kMaxConfigNodes) +
                             " YAML nodes (with aliases expanded): far larger than a config, refused");
    }
    return root;
  } catch (const YAML::Exception& e) {
    // yaml-cpp marks are 0-based.
    throw config_error(source, "",
                       "YAML syntax error at line " + std::to_string(e.mark.line + 1) + ", column " +
                           std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

std::string read_text(const fs::path& path, const std::string& included_from) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::string msg = "cannot open config file";
    if (!included_from.empty()) msg += " (listed in _base_ of " + included_from + ")";
    throw config_error(path.string(), "", msg);
  }
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > kMaxConfigBytes) {
    throw config_error(path.string(), "",
                       "config file of " + std::to_string(size) + " bytes, more than the " +
                           std::to_string(kMaxConfigBytes >> 20) + " MiB limit: not a config, refused");
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool is_delete_map(const YAML::Node& node) {
  if (!node.IsMap() || !node[kDeleteKey]) return false;
  const YAML::Node flag = node[kDeleteKey];
  bool value = false;
  if (!flag.IsScalar() || !YAML::convert<bool>::decode(flag, value)) return false;
  return value;
}

// A clone of `node` without `_delete_` keys anywhere inside it.
YAML::Node strip_directives(const YAML::Node& node) {
  if (!node.IsMap()) return YAML::Clone(node);
  YAML::Node out(YAML::NodeType::Map);
  for (const auto& kv : node) {
    const auto key = kv.first.as<std::string>();
    if (key == kDeleteKey) continue;
    out[key] = strip_directives(kv.second);
  }
  return out;
}

}  // namespace

struct TreeLoader {
  ConfigTree& tree;
  std::vector<std::string> stack;  // canonical paths being loaded, for cycle detection

  // Merges the file at `path` (after its bases) into tree.root_.
  void load(const fs::path& path, const std::string& included_from) {
    const std::string shown = path.lexically_normal().string();
    std::error_code ec;
    fs::path canonical = fs::weakly_canonical(path, ec);
    const std::string key = ec ? shown : canonical.string();
    if (std::find(stack.begin(), stack.end(), key) != stack.end()) {
      std::string chain;
      for (const auto& s : stack) chain += s + " -> ";
      throw config_error(shown, "", "_base_ cycle: " + chain + key);
    }
    const YAML::Node doc = parse_yaml(read_text(path, included_from), shown);
    if (!doc || doc.IsNull()) return;  // an empty file adds nothing
    if (!doc.IsMap()) throw config_error(shown, "", "a config file must be a YAML map at the top level");

    stack.push_back(key);
    if (const YAML::Node bases = doc[kBaseKey]) {
      std::vector<std::string> files;
      if (bases.IsScalar()) {
        files.push_back(bases.as<std::string>());
      } else if (bases.IsSequence()) {
        for (const auto& b : bases) {
          if (!b.IsScalar()) throw config_error(shown, kBaseKey, "entries must be file names");
          files.push_back(b.as<std::string>());
        }
      } else {
        throw config_error(shown, kBaseKey, "must be a file name or a list of file names");
      }
      for (const auto& f : files) load(path.parent_path() / f, shown);
    }
    YAML::Node body(YAML::NodeType::Map);
    for (const auto& kv : doc) {
      const auto k = kv.first.as<std::string>();
      if (k != kBaseKey) body[k] = kv.second;
    }
    tree.merge_into(tree.root_, body, "", shown);
    stack.pop_back();
  }
};

ConfigTree ConfigTree::load_file(const std::string& path) {
  ConfigTree tree;
  tree.main_source_ = fs::path(path).lexically_normal().string();
  TreeLoader loader{tree, {}};
  loader.load(fs::path(path), "");
  return tree;
}

ConfigTree ConfigTree::from_string(const std::string& yaml, const std::string& source) {
  ConfigTree tree;
  tree.main_source_ = source;
  const YAML::Node doc = parse_yaml(yaml, source);
  if (doc && !doc.IsNull()) {
    if (!doc.IsMap()) throw config_error(source, "", "a config must be a YAML map at the top level");
    if (doc[kBaseKey]) throw config_error(source, kBaseKey, "_base_ needs a file (use load_file)");
    tree.merge_into(tree.root_, doc, "", source);
  }
  return tree;
}

void ConfigTree::record_origin(const YAML::Node& node, const std::string& path, const std::string& source) {
  origin_[path] = source;
  if (node.IsMap()) {
    for (const auto& kv : node) record_origin(kv.second, join_key(path, kv.first.as<std::string>()), source);
  }
}

void ConfigTree::forget_origins_under(const std::string& path) {
  const std::string prefix = path + ".";
  for (auto it = origin_.lower_bound(prefix);
       it != origin_.end() && it->first.compare(0, prefix.size(), prefix) == 0;) {
    it = origin_.erase(it);
  }
}

void ConfigTree::merge_into(YAML::Node base, const YAML::Node& overlay, const std::string& path,
                            const std::string& source) {
  for (const auto& kv : overlay) {
    const auto key = kv.first.as<std::string>();
    if (key == kDeleteKey) continue;
    const std::string child_path = join_key(path, key);
    const YAML::Node& value = kv.second;
    if (value.IsNull()) {  // `key: null` removes the inherited value
      base.remove(key);
      origin_.erase(child_path);
      forget_origins_under(child_path);
      continue;
    }
    YAML::Node existing = base[key];
    if (value.IsMap() && existing.IsMap() && !is_delete_map(value)) {
      origin_.emplace(child_path, source);
      merge_into(existing, value, child_path, source);
    } else {
      forget_origins_under(child_path);
      YAML::Node copy = strip_directives(value);
      base[key] = copy;
      record_origin(copy, child_path, source);
    }
  }
}

void ConfigTree::apply_override(const std::string& assignment) {
  const std::string source = "--set " + assignment;
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw config_error(source, "", "an override must look like key.path=value");
  }
  const std::string key_path = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  std::vector<std::string> parts;
  std::stringstream ss(key_path);
  for (std::string part; std::getline(ss, part, '.');) {
    if (part.empty()) throw config_error(source, key_path, "empty component in key path");
    parts.push_back(part);
  }
  if (key_path.back() == '.') throw config_error(source, key_path, "empty component in key path");
  if (text.empty()) throw config_error(source, key_path, "missing value after '='");
  const YAML::Node value = parse_yaml(text, source);

  // Build {a: {b: {c: value}}} and merge it like one more config file.
  YAML::Node overlay = YAML::Clone(value);
  for (auto it = parts.rbegin(); it != parts.rend(); ++it) {
    YAML::Node parent(YAML::NodeType::Map);
    parent[*it] = overlay;
    overlay.reset(parent);  // rebind (operator= on a YAML::Node would assign through it)
  }
  // Scalars cannot hold keys: `--set a.b=1` when `a` is a scalar is an error, not a silent replace.
  YAML::Node cursor = root_;
  std::string walked;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    walked = join_key(walked, parts[i]);
    YAML::Node next = static_cast<const YAML::Node&>(cursor)[parts[i]];
    if (!next) break;
    if (!next.IsMap()) throw config_error(source, walked, "is not a map, it cannot take key '" + parts[i + 1] + "'");
    cursor.reset(next);
  }
  merge_into(root_, overlay, "", source);
}

void ConfigTree::apply_overrides(const std::vector<std::string>& assignments) {
  for (const auto& a : assignments) apply_override(a);
}

std::string ConfigTree::source_of(const std::string& key_path) const {
  std::string path = key_path;
  while (!path.empty()) {
    const auto it = origin_.find(path);
    if (it != origin_.end()) return it->second;
    const auto dot = path.rfind('.');
    if (dot == std::string::npos) break;
    path.resize(dot);
  }
  return main_source_;
}

}  // namespace flexmap::config
