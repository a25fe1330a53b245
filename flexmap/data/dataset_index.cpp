#include "flexmap/data/dataset_index.h"

#include <algorithm>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "flexmap/core/error.h"

namespace flexmap::data {

void fail_with_problems(const std::vector<Problem>& problems, const std::string& root) {
  for (const auto& p : problems) std::fprintf(stderr, "problem: %s\n", p.str().c_str());
  throw input_error(root, std::to_string(problems.size()) + " problem(s) found (listed above)");
}

std::vector<std::string> read_split_list(const std::string& split_file, const std::string& split,
                                         const std::string& option) {
  std::ifstream in(split_file);
  if (!in) throw input_error(split_file, "cannot open the split list (" + option + ")");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw input_error(split_file, std::string("malformed JSON: ") + e.what());
  }
  if (!j.is_object()) throw input_error(split_file, "expected an object: split name -> names");
  if (!j.contains(split)) {
    std::string known;
    for (const auto& kv : j.items()) known += (known.empty() ? "" : ", ") + kv.key();
    throw input_error(split_file, "no split '" + split + "' (it has: " + known + ")");
  }
  const auto& list = j.at(split);
  std::vector<std::string> names;
  if (list.is_array()) {
    for (const auto& n : list) {
      if (!n.is_string()) break;
      names.push_back(n.get<std::string>());
    }
  }
  if (!list.is_array() || names.size() != list.size()) {
    throw input_error(split_file, "split '" + split + "' must be a list of names");
  }
  return names;
}

std::vector<std::string> configured_cameras(const DataOptions& options, const std::vector<std::string>& rig_order) {
  std::vector<std::string> used;
  for (const auto& kv : options.camera_configs()) {
    for (const auto& c : kv.second) {
      if (std::find(used.begin(), used.end(), c) == used.end()) used.push_back(c);
    }
  }
  std::vector<std::string> out;
  for (const auto& c : rig_order) {
    if (std::find(used.begin(), used.end(), c) != used.end()) out.push_back(c);
  }
  for (const auto& c : used) {
    if (std::find(out.begin(), out.end(), c) == out.end()) out.push_back(c);
  }
  return out;
}

void throw_if_problems(const std::vector<Problem>& problems, const std::string& label, const std::string& what) {
  if (problems.empty()) return;
  std::string text;
  const size_t shown = std::min<size_t>(problems.size(), 5);
  for (size_t i = 0; i < shown; ++i) text += "\n  " + problems[i].str();
  if (problems.size() > shown) text += "\n  ... and " + std::to_string(problems.size() - shown) + " more";
  throw input_error(
      label, std::to_string(problems.size()) + " problem(s) in " + what + " (flexmap_prepare lists them all):" + text);
}

std::vector<geometry::ViewElement> view_gt(const std::vector<geometry::MapElement>& patch,
                                           const geometry::CameraModel& camera, const geometry::GtOptions& gt,
                                           int64_t num_points, const std::string& token) {
  try {
    std::vector<geometry::ViewElement> out = geometry::ego_elements_to_view(patch, camera, gt);
    geometry::resample_elements(out, num_points);
    return out;
  } catch (const Error& e) {
    throw e.with_context(token + ": " + camera.name);
  }
}

}  // namespace flexmap::data
