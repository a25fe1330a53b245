#pragma once
// Reports of an evaluation: the per-class table (classes x thresholds with #GT, #dets, recall, AP)
// as text and Markdown, the settings it was computed with stated above it, and metrics.json
// (docs/design.md 4.1: {"mAP", "ap", "per_view", "num_gt", "num_dets", "miou"}, AP as fractions, null
// where undefined; "recall", "streams", "num_samples", "miou_note", "scene_miou" (scene_map.h) and
// "scene_miou_note" are added).
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexmap/evaluation/evaluator.h"

namespace flexmap::evaluation {

// Settings stated above every table, in order: e.g. {"thresholds", "0.5, 1.0, 1.5 m"}.
using ReportSettings = std::vector<std::pair<std::string, std::string>>;

// 0.5 -> "0.5", 1 -> "1.0", 1.25 -> "1.25" (the keys of metrics.json).
std::string threshold_key(double threshold);

// One configuration in the docs/design.md 4.1 shape.
nlohmann::json config_metrics_json(const ConfigMetrics& m, const EvalResult& r);
// {"settings": {...}, "configs": {name: config_metrics_json}, "warnings": [...]}.
nlohmann::json metrics_json(const EvalResult& r, const ReportSettings& settings);

// The plain-text table of one configuration (printed by the app).
std::string format_table(const ConfigMetrics& m, const EvalResult& r);
// Settings, then every configuration's table, then the warnings (Markdown).
std::string metrics_markdown(const EvalResult& r, const ReportSettings& settings);
// Plain-text settings lines + tables of every configuration.
std::string format_report(const EvalResult& r, const ReportSettings& settings);

// Writes <dir>/metrics.json, <dir>/metrics.md and <dir>/<config>/metrics.json (4.1 shape), atomically.
void write_reports(const std::string& dir, const EvalResult& r, const ReportSettings& settings);

}  // namespace flexmap::evaluation
