#include "flexmap/evaluation/scene_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include "flexmap/core/error.h"

namespace flexmap::evaluation {

namespace {

// View frame -> global frame of a GT view (camera and ego_pose present).
Pose2 view_to_global(const ResultFrame& f) { return planar(*f.ego_pose) * view_to_ego(*f.camera); }

}  // namespace

SceneCanvas scene_canvas(const std::vector<std::vector<const ResultFrame*>>& samples,
                         const std::vector<double>& bev_range, const MiouSettings& s, size_t max_pixels) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  std::string scene;
  for (const auto& views : samples) {
    for (const ResultFrame* f : views) {
      scene = f->scene;
      const Pose2 pose = view_to_global(*f);
      for (const double x : {bev_range[0], bev_range[2]}) {
        for (const double y : {bev_range[1], bev_range[3]}) {
          const Eigen::Vector2d g = pose.apply({x, y});
          x0 = std::min(x0, g.x());
          y0 = std::min(y0, g.y());
          x1 = std::max(x1, g.x());
          y1 = std::max(y1, g.y());
        }
      }
    }
  }
  if (!(x1 > x0)) throw runtime_error("scene map", "scene '" + scene + "' has no views");
  // The per-sample canvas's metres per pixel on each axis.
  const double mx = (s.range[2] - s.range[0]) / static_cast<double>(s.width);
  const double my = (s.range[3] - s.range[1]) / static_cast<double>(s.height);
  const double margin = s.line_width;
  x0 -= margin;
  y0 -= margin;
  x1 += margin;
  y1 += margin;
  const double w = std::ceil((x1 - x0) / mx), h = std::ceil((y1 - y0) / my);
  if (w * h > static_cast<double>(max_pixels)) {
    throw input_error("scene '" + scene + "'",
                      "its views span " + std::to_string(static_cast<int64_t>(x1 - x0)) + " m x " +
                          std::to_string(static_cast<int64_t>(y1 - y0)) + " m: the scene map would need " +
                          std::to_string(static_cast<int64_t>(w * h)) + " pixels (at most " +
                          std::to_string(max_pixels) + "); check its ego poses, or set eval.miou=off");
  }
  SceneCanvas c;
  c.settings = s;
  c.settings.width = static_cast<int64_t>(w);
  c.settings.height = static_cast<int64_t>(h);
  c.settings.range = {x0, y0, x0 + w * mx, y0 + h * my};
  return c;
}

struct SceneMapMiou::Scene {
  std::string name;
  std::vector<size_t> samples;
  std::mutex mutex;  // guards the maps and the count below
  size_t left = 0;   // samples not added yet
  SceneCanvas canvas;
  std::vector<cv::Mat> gt, pred;  // [class], allocated at the first sample, freed after the last
  std::vector<int64_t> intersection, union_px;
};

SceneMapMiou::SceneMapMiou(const std::vector<std::vector<const ResultFrame*>>& samples,
                           const std::vector<double>& bev_range, const MiouSettings& s)
    : samples_(samples), bev_range_(bev_range), settings_(s) {
  for (const auto& views : samples_) {
    for (const ResultFrame* f : views) {
      const char* missing = f->scene.empty() ? "scene" : !f->camera ? "camera" : !f->ego_pose ? "ego_pose" : nullptr;
      if (missing != nullptr) {
        note_ = std::string("scene-level mIoU not computed: ground-truth frame ") + frame_key(f->sample, f->view) +
                " has no \"" + missing + "\" metadata (docs/evaluation.md)";
        return;
      }
    }
  }
  std::map<std::string, size_t> index;
  scene_of_.resize(samples_.size());
  for (size_t si = 0; si < samples_.size(); ++si) {
    if (samples_[si].empty()) throw runtime_error("scene map", "a sample without views");
    const std::string& name = samples_[si].front()->scene;
    const auto [it, fresh] = index.emplace(name, scenes_.size());
    if (fresh) {
      scenes_.push_back(std::make_unique<Scene>());
      scenes_.back()->name = name;
    }
    scene_of_[si] = it->second;
    scenes_[it->second]->samples.push_back(si);
  }
  const size_t nc = static_cast<size_t>(s.num_classes);
  for (auto& scene : scenes_) {
    std::vector<std::vector<const ResultFrame*>> views;
    for (const size_t si : scene->samples) views.push_back(samples_[si]);
    try {
      scene->canvas = scene_canvas(views, bev_range_, settings_);
    } catch (const Error& e) {  // bad poses: the scene-level mIoU is left out, the rest goes on
      note_ = std::string("scene-level mIoU not computed: ") + e.what();
      scenes_.clear();
      return;
    }
    scene->left = scene->samples.size();
    scene->intersection.assign(nc, 0);
    scene->union_px.assign(nc, 0);
  }
}

SceneMapMiou::~SceneMapMiou() = default;

size_t SceneMapMiou::num_scenes() const { return scenes_.size(); }

void SceneMapMiou::add_sample(size_t si, const std::vector<const ResultFrame*>& preds) {
  if (!note_.empty()) return;
  const auto& views = samples_.at(si);
  const size_t nc = static_cast<size_t>(settings_.num_classes);
  std::vector<std::vector<geometry::Polyline>> gt(nc), pred(nc);
  for (size_t v = 0; v < views.size(); ++v) {
    const Pose2 pose = view_to_global(*views[v]);
    add_moved_lines(*views[v], pose, false, settings_, gt);
    if (preds.at(v) != nullptr) add_moved_lines(*preds[v], pose, true, settings_, pred);
  }
  Scene& scene = *scenes_[scene_of_[si]];
  std::lock_guard<std::mutex> lock(scene.mutex);
  if (scene.left == 0) throw runtime_error("scene map", "sample " + std::to_string(si) + " added twice");
  const MiouSettings& cs = scene.canvas.settings;
  if (scene.gt.empty()) {
    for (size_t c = 0; c < nc; ++c) {
      scene.gt.push_back(cv::Mat::zeros(static_cast<int>(cs.height), static_cast<int>(cs.width), CV_8U));
      scene.pred.push_back(cv::Mat::zeros(static_cast<int>(cs.height), static_cast<int>(cs.width), CV_8U));
    }
  }
  for (size_t c = 0; c < nc; ++c) {
    draw_lines(scene.gt[c], gt[c], cs);
    draw_lines(scene.pred[c], pred[c], cs);
  }
  if (--scene.left > 0) return;
  for (size_t c = 0; c < nc; ++c) add_counts(scene.gt[c], scene.pred[c], c, scene.intersection, scene.union_px);
  std::vector<cv::Mat>().swap(scene.gt);  // frees the maps
  std::vector<cv::Mat>().swap(scene.pred);
}

MiouResult SceneMapMiou::result() const {
  const size_t nc = static_cast<size_t>(settings_.num_classes);
  std::vector<int64_t> inter(nc, 0), uni(nc, 0);
  for (const auto& scene : scenes_) {
    if (scene->left != 0) {
      throw runtime_error("scene map",
                          "scene '" + scene->name + "' still waits for " + std::to_string(scene->left) + " sample(s)");
    }
    for (size_t c = 0; c < nc; ++c) {
      inter[c] += scene->intersection[c];
      uni[c] += scene->union_px[c];
    }
  }
  return miou_from_counts(std::move(inter), std::move(uni));
}

}  // namespace flexmap::evaluation
