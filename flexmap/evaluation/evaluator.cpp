#include "flexmap/evaluation/evaluator.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

#include "flexmap/core/error.h"
#include "flexmap/evaluation/average_precision.h"
#include "flexmap/evaluation/chamfer.h"

namespace flexmap::evaluation {

geometry::Polyline prepare_points(const geometry::Polyline& points, const MatchSettings& s, bool is_gt,
                                  int64_t* clamped, const std::string& context) {
  geometry::Polyline out;
  if (static_cast<int64_t>(points.size()) == s.num_points) {
    out = points;
  } else if (geometry::polyline_length(points) > 0) {
    out = geometry::resample_by_length(points, s.num_points, context);
  } else if (is_gt) {
    throw input_error(context, "ground-truth element has zero length");
  } else {
    out.assign(static_cast<size_t>(s.num_points), points.front());
  }
  const auto& r = s.bev_range;
  for (auto& p : out) {
    const Eigen::Vector2d q(std::clamp(p.x(), r[0], r[2]), std::clamp(p.y(), r[1], r[3]));
    if (q != p) {
      p = q;
      if (clamped != nullptr) ++*clamped;
    }
  }
  return out;
}

FrameMatch match_frame(const std::vector<ResultElement>& preds, const std::vector<ResultElement>& gts,
                       const MatchSettings& s, const std::string& context) {
  const size_t nc = static_cast<size_t>(s.num_classes);
  const size_t nt = s.thresholds.size();
  const double max_thr = *std::max_element(s.thresholds.begin(), s.thresholds.end());
  FrameMatch out;
  out.num_gt.assign(nc, 0);
  out.dets.resize(preds.size());
  std::vector<PointSet> pred_sets(preds.size()), gt_sets(gts.size());
  std::vector<std::vector<size_t>> pred_of(nc), gt_of(nc);
  for (size_t i = 0; i < preds.size(); ++i) {
    const ResultElement& e = preds[i];
    if (e.cls < 0 || static_cast<size_t>(e.cls) >= nc) throw input_error(context, "prediction class id out of range");
    pred_sets[i] = make_point_set(
        prepare_points(e.points, s, false, &out.clamped_points, context + ": prediction " + std::to_string(i)));
    out.dets[i] = {e.cls, e.score, 0u};
    pred_of[static_cast<size_t>(e.cls)].push_back(i);
  }
  for (size_t j = 0; j < gts.size(); ++j) {
    const ResultElement& e = gts[j];
    if (e.cls < 0 || static_cast<size_t>(e.cls) >= nc) throw input_error(context, "ground-truth class id out of range");
    gt_sets[j] = make_point_set(
        prepare_points(e.points, s, true, &out.clamped_points, context + ": ground truth " + std::to_string(j)));
    gt_of[static_cast<size_t>(e.cls)].push_back(j);
    ++out.num_gt[static_cast<size_t>(e.cls)];
  }
  std::vector<const PointSet*> ps, gs;
  for (size_t c = 0; c < nc; ++c) {
    if (pred_of[c].empty() || gt_of[c].empty()) continue;  // no GT: every prediction is an FP
    ps.clear();
    gs.clear();
    std::vector<double> scores;
    for (size_t i : pred_of[c]) {
      ps.push_back(&pred_sets[i]);
      scores.push_back(preds[i].score);
    }
    for (size_t j : gt_of[c]) gs.push_back(&gt_sets[j]);
    const Eigen::MatrixXd cd = chamfer_matrix(ps, gs, max_thr);
    std::vector<std::vector<char>> taken(nt, std::vector<char>(gs.size(), 0));
    for (size_t k : order_by_score(scores)) {
      Eigen::Index best = 0;
      const double d = cd.row(static_cast<Eigen::Index>(k)).minCoeff(&best);
      uint32_t mask = 0;
      for (size_t t = 0; t < nt; ++t) {
        if (d <= s.thresholds[t] && !taken[t][static_cast<size_t>(best)]) {
          taken[t][static_cast<size_t>(best)] = 1;
          mask |= 1u << t;
        }
      }
      out.dets[pred_of[c][k]].tp_mask = mask;
    }
  }
  return out;
}

StreamMetrics stream_metrics(const std::vector<const FrameMatch*>& frames, const MatchSettings& s) {
  const size_t nc = static_cast<size_t>(s.num_classes);
  const size_t nt = s.thresholds.size();
  StreamMetrics out(nc);
  std::vector<std::vector<const Detection*>> dets(nc);
  for (const FrameMatch* f : frames) {
    for (size_t c = 0; c < nc; ++c) out[c].num_gt += f->num_gt[c];
    for (const Detection& d : f->dets) dets[static_cast<size_t>(d.cls)].push_back(&d);
  }
  for (size_t c = 0; c < nc; ++c) {
    std::vector<double> scores;
    scores.reserve(dets[c].size());
    for (const Detection* d : dets[c]) scores.push_back(d->score);
    const std::vector<size_t> order = order_by_score(scores);
    out[c].num_dets = static_cast<int64_t>(dets[c].size());
    std::vector<char> tp(order.size());
    for (size_t t = 0; t < nt; ++t) {
      for (size_t k = 0; k < order.size(); ++k) tp[k] = (dets[c][order[k]]->tp_mask >> t) & 1u;
      const ApResult r = average_precision(tp, out[c].num_gt);
      out[c].ap.push_back(r.ap);
      out[c].recall.push_back(r.recall);
    }
  }
  return out;
}

StreamMetrics average_streams(const std::vector<StreamMetrics>& streams, const MatchSettings& s) {
  const size_t nc = static_cast<size_t>(s.num_classes);
  const size_t nt = s.thresholds.size();
  StreamMetrics out(nc);
  for (size_t c = 0; c < nc; ++c) {
    for (const StreamMetrics& m : streams) {
      out[c].num_gt += m[c].num_gt;
      out[c].num_dets += m[c].num_dets;
    }
    for (size_t t = 0; t < nt; ++t) {
      double ap = 0, rec = 0;
      int n = 0;
      for (const StreamMetrics& m : streams) {
        if (!m[c].ap[t]) continue;
        ap += *m[c].ap[t];
        rec += *m[c].recall[t];
        ++n;
      }
      out[c].ap.push_back(n > 0 ? std::optional<double>(ap / n) : std::nullopt);
      out[c].recall.push_back(n > 0 ? std::optional<double>(rec / n) : std::nullopt);
    }
  }
  return out;
}

std::optional<double> mean_ap(const StreamMetrics& m) {
  double sum = 0;
  int n = 0;
  for (const ClassMetrics& c : m) {
    if (c.ap.empty() || !c.ap.front()) continue;
    double mean = 0;
    for (const auto& a : c.ap) mean += a.value_or(0.0);
    sum += mean / static_cast<double>(c.ap.size());
    ++n;
  }
  if (n == 0) return std::nullopt;
  return sum / n;
}

std::vector<std::vector<const ResultFrame*>> config_samples(const ResultFile& gt, const NamedConfig& config) {
  std::unordered_map<std::string, const ResultFrame*> by_key;
  for (const ResultFrame& f : gt.frames) by_key.emplace(frame_key(f.sample, f.view), &f);
  const std::set<std::string> streams(config.second.begin(), config.second.end());
  std::vector<std::string> samples;
  std::set<std::string> seen;
  std::set<std::string> streams_seen;
  for (const ResultFrame& f : gt.frames) {
    if (streams.count(f.view) == 0) continue;
    streams_seen.insert(f.view);
    if (seen.insert(f.sample).second) samples.push_back(f.sample);
  }
  const std::string where = gt.source + ": camera configuration '" + config.first + "'";
  for (const std::string& s : config.second) {
    if (streams_seen.count(s) == 0) throw input_error(where, "the ground truth has no frame of stream " + s);
  }
  std::vector<std::vector<const ResultFrame*>> out;
  out.reserve(samples.size());
  for (const std::string& sample : samples) {
    std::vector<const ResultFrame*> views;
    for (const std::string& s : config.second) {
      const auto it = by_key.find(frame_key(sample, s));
      if (it == by_key.end())
        throw input_error(where, "sample " + sample + " has no ground-truth frame of stream " + s);
      views.push_back(it->second);
    }
    out.push_back(std::move(views));
  }
  return out;
}

}  // namespace flexmap::evaluation
