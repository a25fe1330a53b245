#include "flexmap/evaluation/pictures.h"

#include <filesystem>
#include <map>
#include <set>
#include <unordered_map>

#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>

#include "flexmap/core/error.h"

namespace flexmap::evaluation {

namespace {

// The first `count` samples of a configuration, and the samples of each of their scenes when the
// scene map can be drawn (every GT frame of the scene has "camera" and "ego_pose").
struct PictureSamples {
  std::vector<std::vector<const ResultFrame*>> first;
  std::map<std::string, std::vector<std::vector<const ResultFrame*>>> scenes;  // posed scenes only
  std::set<std::string> unposed;
};

PictureSamples picture_samples(const ResultFile& gt, const NamedConfig& config, int64_t count) {
  const auto samples = config_samples(gt, config);
  PictureSamples out;
  std::set<std::string> scenes;
  for (size_t i = 0; i < samples.size() && static_cast<int64_t>(i) < count; ++i) {
    out.first.push_back(samples[i]);
    scenes.insert(samples[i].front()->scene);
  }
  for (const auto& views : samples) {
    const std::string& scene = views.front()->scene;
    if (scenes.count(scene) == 0) continue;
    bool posed = true;
    for (const ResultFrame* g : views) posed = posed && g->camera && g->ego_pose;
    if (!posed) out.unposed.insert(scene);
    out.scenes[scene].push_back(views);
  }
  for (const std::string& scene : out.unposed) out.scenes.erase(scene);
  return out;
}

}  // namespace

std::unordered_set<std::string> picture_frames(const ResultFile& gt, const NamedConfig& config, int64_t count) {
  const PictureSamples ps = picture_samples(gt, config, count);
  std::unordered_set<std::string> keys;
  for (const auto& views : ps.first) {
    for (const ResultFrame* g : views) keys.insert(frame_key(g->sample, g->view));
  }
  for (const auto& [scene, samples] : ps.scenes) {
    for (const auto& views : samples) {
      for (const ResultFrame* g : views) keys.insert(frame_key(g->sample, g->view));
    }
  }
  return keys;
}

void write_config_pictures(const std::string& dir, const ResultFile& gt, const ResultFile& pred,
                           const NamedConfig& config, int64_t count, const DrawSettings& ds,
                           const std::string& gt_dir) {
  std::unordered_map<std::string, const ResultFrame*> pred_by_key;
  for (const ResultFrame& f : pred.frames) pred_by_key.emplace(frame_key(f.sample, f.view), &f);
  auto pred_of = [&](const ResultFrame* g) {
    const auto it = pred_by_key.find(frame_key(g->sample, g->view));
    if (it == pred_by_key.end()) {
      throw runtime_error(pred.source, "no prediction frame " + frame_key(g->sample, g->view) + " to draw");
    }
    return it->second;
  };
  const PictureSamples ps = picture_samples(gt, config, count);
  const std::string out = dir + "/vis/" + config.first;
  for (const auto& views : ps.first) {
    for (const ResultFrame* g : views) {
      const ResultFrame* p = pred_of(g);
      const std::string stem = out + "/" + g->sample + "_" + g->view;
      write_png(stem + "_bev.png", draw_bev_view(*g, p, ds));
      if (g->camera) {
        cv::Mat image;
        if (!g->image.empty()) {
          const std::filesystem::path path = std::filesystem::path(gt_dir) / g->image;
          image = cv::imread(path.string(), cv::IMREAD_COLOR);
          if (image.empty()) spdlog::warn("{}: cannot read image {}; drawing on a blank canvas", stem, path.string());
        }
        write_png(stem + "_cam.png", draw_camera_view(*g, p, image, ds));
      }
    }
  }
  for (const std::string& scene : ps.unposed) {
    spdlog::warn("scene {}: no scene map (it needs \"camera\" and \"ego_pose\" on every ground-truth frame)",
                 scene.empty() ? "all" : scene);
  }
  for (const auto& [scene, samples] : ps.scenes) {
    std::vector<std::vector<const ResultFrame*>> preds;
    for (const auto& views : samples) {
      std::vector<const ResultFrame*> p;
      for (const ResultFrame* g : views) p.push_back(pred_of(g));
      preds.push_back(std::move(p));
    }
    write_png(out + "/scene_" + (scene.empty() ? "all" : scene) + ".png", draw_scene_map(samples, preds, ds));
  }
  spdlog::info("pictures of {}: {}", config.first, out);
}

}  // namespace flexmap::evaluation
