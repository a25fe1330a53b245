#include "flexmap/evaluation/report.h"

#include <cmath>
#include <cstdio>

#include "flexmap/core/atomic_file.h"

namespace flexmap::evaluation {

namespace {

using nlohmann::json;

json opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string pct(const std::optional<double>& v) { return v ? fmt("%.2f", 100.0 * *v) : "-"; }

std::string pad(const std::string& s, size_t w, bool right) {
  if (s.size() >= w) return s;
  return right ? std::string(w - s.size(), ' ') + s : s + std::string(w - s.size(), ' ');
}

// Rows of the per-class table: class, threshold, #GT, #dets, recall, AP (text cells).
std::vector<std::vector<std::string>> table_rows(const ConfigMetrics& m, const EvalResult& r) {
  std::vector<std::vector<std::string>> rows;
  for (size_t c = 0; c < r.classes.size(); ++c) {
    const ClassMetrics& cm = m.overall[c];
    for (size_t t = 0; t < r.thresholds.size(); ++t) {
      rows.push_back({r.classes[c], threshold_key(r.thresholds[t]), std::to_string(cm.num_gt),
                      std::to_string(cm.num_dets), pct(cm.recall[t]), pct(cm.ap[t])});
    }
  }
  return rows;
}

const std::vector<std::string> kHeader = {"class", "thr (m)", "#GT", "#dets", "recall (%)", "AP (%)"};

std::string miou_text(const char* what, const std::optional<MiouResult>& miou, const std::string& note,
                      const EvalResult& r) {
  if (!miou) return note;
  std::string s = std::string(what) + " " + pct(miou->mean) + " (";
  for (size_t c = 0; c < r.classes.size(); ++c) s += (c ? ", " : "") + r.classes[c] + " " + pct(miou->iou[c]);
  return s + ")";
}

std::string miou_line(const ConfigMetrics& m, const EvalResult& r) {
  const std::string sample = miou_text("mIoU", m.miou, m.miou_note, r);  // per sample
  const std::string scene = miou_text("scene-level mIoU", m.scene_miou, m.scene_miou_note, r);
  return scene.empty() ? sample : sample + "; " + scene;
}

nlohmann::json miou_json(const std::optional<MiouResult>& miou, const EvalResult& r) {
  if (!miou) return nullptr;
  nlohmann::json mi = nlohmann::json::object();
  for (size_t c = 0; c < r.classes.size(); ++c) {
    mi[r.classes[c]] = opt(miou->iou[c]);
  }
  mi["mean"] = opt(miou->mean);
  return mi;
}

std::string per_view_line(const ConfigMetrics& m, const EvalResult& r) {
  std::string s = "per-view mAP:";
  for (const auto& v : m.streams) s += " " + v + " " + pct(mean_ap(m.per_view.at(v)));
  (void)r;
  return s;
}

}  // namespace

std::string threshold_key(double t) {
  if (t == std::floor(t)) return fmt("%.1f", t);
  return fmt("%g", t);
}

json config_metrics_json(const ConfigMetrics& m, const EvalResult& r) {
  auto per_class = [&](const StreamMetrics& sm, bool recall) {
    json j = json::object();
    for (size_t c = 0; c < r.classes.size(); ++c) {
      json t = json::object();
      for (size_t k = 0; k < r.thresholds.size(); ++k) {
        t[threshold_key(r.thresholds[k])] = opt(recall ? sm[c].recall[k] : sm[c].ap[k]);
      }
      j[r.classes[c]] = std::move(t);
    }
    return j;
  };
  json out = {{"mAP", opt(m.map)}, {"ap", per_class(m.overall, false)}};
  json pv = json::object();
  for (const auto& v : m.streams) pv[v] = per_class(m.per_view.at(v), false);
  out["per_view"] = std::move(pv);
  json ng = json::object(), nd = json::object();
  for (size_t c = 0; c < r.classes.size(); ++c) {
    ng[r.classes[c]] = m.overall[c].num_gt;
    nd[r.classes[c]] = m.overall[c].num_dets;
  }
  out["num_gt"] = std::move(ng);
  out["num_dets"] = std::move(nd);
  out["miou"] = miou_json(m.miou, r);
  if (!m.miou) out["miou_note"] = m.miou_note;
  out["scene_miou"] = miou_json(m.scene_miou, r);
  if (!m.scene_miou) out["scene_miou_note"] = m.scene_miou_note;
  out["recall"] = per_class(m.overall, true);
  out["streams"] = m.streams;
  out["num_samples"] = m.num_samples;
  return out;
}

json metrics_json(const EvalResult& r, const ReportSettings& settings) {
  json s = json::object();
  for (const auto& [k, v] : settings) s[k] = v;
  json configs = json::object();
  for (const ConfigMetrics& m : r.configs) configs[m.name] = config_metrics_json(m, r);
  return {{"settings", s}, {"configs", configs}, {"warnings", r.warnings}};
}

std::string format_table(const ConfigMetrics& m, const EvalResult& r) {
  const auto rows = table_rows(m, r);
  std::vector<size_t> w(kHeader.size());
  for (size_t i = 0; i < kHeader.size(); ++i) {
    w[i] = kHeader[i].size();
    for (const auto& row : rows) w[i] = std::max(w[i], row[i].size());
  }
  auto line = [&](const std::vector<std::string>& cells) {
    std::string s;
    for (size_t i = 0; i < cells.size(); ++i) s += (i ? "  " : "") + pad(cells[i], w[i], i >= 1);
    return s + "\n";
  };
  std::string out = "config " + m.name + " (";
  for (size_t i = 0; i < m.streams.size(); ++i) out += (i ? ", " : "") + m.streams[i];
  out += "), " + std::to_string(m.num_samples) + " samples\n" + line(kHeader);
  for (const auto& row : rows) out += line(row);
  out += "mAP " + pct(m.map) + "\n" + per_view_line(m, r) + "\n" + miou_line(m, r) + "\n";
  return out;
}

std::string format_report(const EvalResult& r, const ReportSettings& settings) {
  std::string out;
  for (const auto& [k, v] : settings) out += k + ": " + v + "\n";
  for (const ConfigMetrics& m : r.configs) out += "\n" + format_table(m, r);
  for (const std::string& w : r.warnings) out += "warning: " + w + "\n";
  return out;
}

std::string metrics_markdown(const EvalResult& r, const ReportSettings& settings) {
  std::string out = "# Evaluation\n\n";
  for (const auto& [k, v] : settings) out += "- " + k + ": " + v + "\n";
  for (const ConfigMetrics& m : r.configs) {
    out += "\n## " + m.name + " (";
    for (size_t i = 0; i < m.streams.size(); ++i) out += (i ? ", " : "") + m.streams[i];
    out += "), " + std::to_string(m.num_samples) + " samples\n\n|";
    for (const auto& h : kHeader) out += " " + h + " |";
    out += "\n|";
    for (size_t i = 0; i < kHeader.size(); ++i) out += i == 0 ? "---|" : "---:|";
    out += "\n";
    for (const auto& row : table_rows(m, r)) {
      out += "|";
      for (const auto& cell : row) out += " " + cell + " |";
      out += "\n";
    }
    out += "\n**mAP " + pct(m.map) + "**; " + per_view_line(m, r) + "; " + miou_line(m, r) + "\n";
  }
  if (!r.warnings.empty()) {
    out += "\n## Warnings\n\n";
    for (const std::string& w : r.warnings) out += "- " + w + "\n";
  }
  return out;
}

void write_reports(const std::string& dir, const EvalResult& r, const ReportSettings& settings) {
  write_file_atomic(dir + "/metrics.json", metrics_json(r, settings).dump(2) + "\n");
  write_file_atomic(dir + "/metrics.md", metrics_markdown(r, settings));
  for (const ConfigMetrics& m : r.configs) {
    write_file_atomic(dir + "/" + m.name + "/metrics.json", config_metrics_json(m, r).dump(2) + "\n");
  }
}

}  // namespace flexmap::evaluation
