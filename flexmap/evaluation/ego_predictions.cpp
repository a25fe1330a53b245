#include "flexmap/evaluation/ego_predictions.h"

#include <unordered_map>
#include <unordered_set>

#include "flexmap/core/error.h"
#include "flexmap/core/threading/parallel_for.h"
#include "flexmap/geometry/gt_pipeline.h"

namespace flexmap::evaluation {

ResultFile ego_predictions_to_views(const ResultFile& ego, const ResultFile& gt, const std::set<std::string>& views,
                                    const geometry::GtOptions& gt_options, int64_t num_threads) {
  if (ego.meta.frame != CoordinateFrame::kEgo) throw runtime_error(ego.source, "expected an ego-frame prediction file");
  if (ego.meta.classes != gt.meta.classes)
    throw input_error(ego.source + ": meta.classes", "differ from the ground truth's");
  int crossing = -1;
  for (size_t c = 0; c < ego.meta.classes.size(); ++c) {
    if (ego.meta.classes[c] == "ped_crossing") crossing = static_cast<int>(c);
  }
  std::unordered_map<std::string, const ResultFrame*> by_sample;
  for (const ResultFrame& f : ego.frames) by_sample.emplace(f.sample, &f);
  std::unordered_set<std::string> gt_samples;
  for (const ResultFrame& f : gt.frames) gt_samples.insert(f.sample);
  for (const ResultFrame& f : ego.frames) {
    if (gt_samples.count(f.sample) == 0) {
      throw input_error(ego.source, "sample " + f.sample + " has no ground-truth frame");
    }
  }
  ResultFile out;
  out.meta = gt.meta;
  out.meta.frame = CoordinateFrame::kView;
  out.source = ego.source + " (moved to the view frames)";
  std::vector<const ResultFrame*> todo;
  for (const ResultFrame& g : gt.frames) {
    if (views.count(g.view) == 0) continue;
    if (!g.camera) {
      throw input_error(gt.source + ": " + frame_key(g.sample, g.view),
                        "ego-frame predictions need the ground-truth frame's \"camera\" metadata (docs/evaluation.md)");
    }
    if (by_sample.count(g.sample) == 0) {
      throw input_error(ego.source, "sample " + g.sample +
                                        " has no prediction frame; write a sample without "
                                        "predictions as \"elements\": []");
    }
    todo.push_back(&g);
  }
  out.frames.resize(todo.size());
  threading::parallel_for(
      todo.size(), num_threads,
      [&](size_t i) {
        const ResultFrame& g = *todo[i];
        const ResultFrame& src = *by_sample.at(g.sample);
        // Consecutive duplicates are removed first; an element left with one point is invisible in
        // every view and stays out of the pipeline; a "ring" left with < 4 points is clipped as a line.
        std::vector<geometry::MapElement> valid;
        std::vector<size_t> index;  // valid[k] came from src.elements[index[k]]
        for (size_t k = 0; k < src.elements.size(); ++k) {
          const ResultElement& e = src.elements[k];
          geometry::MapElement m;
          m.cls = e.cls;
          m.points = geometry::remove_duplicates(e.points);
          if (m.points.size() < 2) continue;
          m.area = e.cls == crossing && geometry::is_closed(m.points, 1e-6);
          valid.push_back(std::move(m));
          index.push_back(k);
        }
        ResultFrame f;
        f.sample = g.sample;
        f.view = g.view;
        try {
          for (const geometry::ViewElement& v : geometry::ego_elements_to_view(valid, *g.camera, gt_options)) {
            f.elements.push_back({v.cls, src.elements[index[static_cast<size_t>(v.source)]].score, v.points});
          }
        } catch (const Error& e) {
          throw e.with_context(ego.source + ": " + frame_key(g.sample, g.view));
        }
        out.frames[i] = std::move(f);
      },
      8);
  return out;
}

}  // namespace flexmap::evaluation
