#include "flexmap/data/nuscenes/nuscenes_index.h"

#include <filesystem>
#include <unordered_map>
#include <unordered_set>

#include "flexmap/core/error.h"
#include "flexmap/geometry/patch_frame.h"

namespace flexmap::data::nuscenes {
namespace {

// The channel of a key frame, or "" when its calibrated sensor or sensor is unknown.
const std::string& channel_of(const NuscenesTables& t, const KeyFrameRecord& k) {
  static const std::string none;
  const int64_t c = lookup(t.calibrated_sensor_index, k.calibrated_sensor);
  if (c < 0) return none;
  const int64_t s = lookup(t.sensor_index, t.calibrated_sensors[static_cast<size_t>(c)].sensor);
  return s < 0 ? none : t.sensors[static_cast<size_t>(s)].channel;
}

class Indexer {
 public:
  Indexer(const NuscenesTables& t, SplitIndex& out) : t_(t), out_(out) {}

  // The scene's samples in chain order, or false (with problems) when the chain is broken.
  bool chain(const SceneRecord& scene, std::vector<int64_t>& rows) {
    const std::string where = "scene " + scene.name;
    std::unordered_set<Token, TokenHash> seen;
    Token prev;
    for (Token t = scene.first_sample; !t.empty();) {
      const int64_t i = lookup(t_.sample_index, t);
      if (i < 0) return problem(where, "its sample chain reaches an unknown sample " + t.str());
      const SampleRecord& s = t_.samples[static_cast<size_t>(i)];
      if (!seen.insert(t).second) return problem(where, "its sample chain loops back to sample " + t.str());
      if (s.scene != scene.token) return problem(where, "sample " + t.str() + " of its chain belongs to another scene");
      if (s.prev != prev) {
        return problem(where, "sample " + t.str() + " has prev " + (s.prev.empty() ? "\"\"" : s.prev.str()) +
                                  ", but the chain reaches it from " + (prev.empty() ? "the scene start" : prev.str()));
      }
      rows.push_back(i);
      prev = t;
      t = s.next;
    }
    if (rows.empty()) return problem(where, "has no first sample");
    if (prev != scene.last_sample) {
      return problem(
          where, "its sample chain ends at " + prev.str() + ", not at last_sample_token " + scene.last_sample.str());
    }
    if (static_cast<int64_t>(rows.size()) != scene.nbr_samples) {
      return problem(where, "nbr_samples is " + std::to_string(scene.nbr_samples) + " but its chain has " +
                                std::to_string(rows.size()) + " samples");
    }
    return true;
  }

  // One sample's frames; false (with problems) when something is missing.
  bool sample(const SampleRecord& s, int64_t scene, IndexedSample& out) {
    const std::string where = "sample " + s.token.str();
    out.token = s.token.str();
    out.timestamp = s.timestamp;
    out.scene = scene;
    const auto kf = t_.key_frames_of_sample.find(s.token);
    std::unordered_map<std::string, const KeyFrameRecord*> by_channel;
    bool ok = true;
    if (kf != t_.key_frames_of_sample.end()) {
      for (const int64_t k : kf->second) {
        const KeyFrameRecord& r = t_.key_frames[static_cast<size_t>(k)];
        const std::string& ch = channel_of(t_, r);
        if (ch.empty()) {
          ok = problem(
              where, "key frame " + r.token.str() + " names an unknown calibrated sensor " + r.calibrated_sensor.str());
          continue;
        }
        if (!by_channel.emplace(ch, &r).second) ok = problem(where, "has two " + ch + " key frames");
      }
    }
    const auto lidar = by_channel.find("LIDAR_TOP");
    geometry::Rigid3 lidar_ego;
    if (lidar == by_channel.end()) {
      ok = problem(where, "has no LIDAR_TOP key frame (its pose is the sample's reference frame)");
    } else if (!pose_of(*lidar->second, where, lidar_ego)) {
      ok = false;
    } else {
      const auto& calib = t_.calibrated_sensors[static_cast<size_t>(
          lookup(t_.calibrated_sensor_index, lidar->second->calibrated_sensor))];
      out.reference_to_global = geometry::lidar_patch_frame(lidar_ego, calib.sensor_to_ego);
      out.lidar_filename = lidar->second->filename;
    }
    for (const auto& ch : out_.channels) {
      const auto it = by_channel.find(ch);
      if (it == by_channel.end()) {
        ok = problem(where, "has no " + ch + " key frame");
        continue;
      }
      const KeyFrameRecord& r = *it->second;
      CameraFrame f;
      f.channel = ch;
      f.filename = r.filename;
      f.timestamp = r.timestamp;
      f.width = r.width;
      f.height = r.height;
      const auto& calib =
          t_.calibrated_sensors[static_cast<size_t>(lookup(t_.calibrated_sensor_index, r.calibrated_sensor))];
      if (!calib.intrinsic) {
        ok = problem(where, ch + " has no camera_intrinsic (calibrated sensor " + calib.token.str() + ")");
        continue;
      }
      if (r.width <= 0 || r.height <= 0) {
        ok = problem(where, ch + " key frame " + r.token.str() + " has no image size (width, height)");
        continue;
      }
      if (!pose_of(r, where, f.ego_to_global)) {
        ok = false;
        continue;
      }
      f.intrinsic = *calib.intrinsic;
      if (ok) f.cam_to_reference = out.reference_to_global.inverse() * f.ego_to_global * calib.sensor_to_ego;
      out.cameras.push_back(std::move(f));
    }
    return ok;
  }

  bool problem(const std::string& where, const std::string& what) {
    out_.problems.push_back({where, what});
    return false;
  }

 private:
  bool pose_of(const KeyFrameRecord& r, const std::string& where, geometry::Rigid3& pose) {
    const int64_t p = lookup(t_.ego_pose_index, r.ego_pose);
    if (p < 0) return problem(where, "key frame " + r.token.str() + " names an unknown ego pose " + r.ego_pose.str());
    pose = t_.ego_poses[static_cast<size_t>(p)].ego_to_global;
    return true;
  }

  const NuscenesTables& t_;
  SplitIndex& out_;
};

}  // namespace

SplitIndex index_split(const NuscenesTables& tables, const std::vector<std::string>& scene_names,
                       const std::vector<std::string>& channels) {
  SplitIndex out;
  out.channels = channels;
  Indexer indexer(tables, out);
  std::unordered_map<std::string, int64_t> scene_by_name;
  for (size_t i = 0; i < tables.scenes.size(); ++i)
    scene_by_name.emplace(tables.scenes[i].name, static_cast<int64_t>(i));
  for (const auto& name : scene_names) {
    const auto it = scene_by_name.find(name);
    if (it == scene_by_name.end()) {
      indexer.problem("scene " + name, "is in the split list but not in " + tables.table_path("scene"));
      continue;
    }
    const SceneRecord& scene = tables.scenes[static_cast<size_t>(it->second)];
    const int64_t log = lookup(tables.log_index, scene.log);
    bool ok = true;
    if (log < 0) ok = indexer.problem("scene " + name, "names an unknown log " + scene.log.str());
    std::vector<int64_t> rows;
    ok = indexer.chain(scene, rows) && ok;
    const int64_t scene_index = static_cast<int64_t>(out.scene_names.size());
    std::vector<IndexedSample> samples(rows.size());
    for (size_t i = 0; i < rows.size(); ++i) {
      ok = indexer.sample(tables.samples[static_cast<size_t>(rows[i])], scene_index, samples[i]) && ok;
    }
    if (!ok) continue;
    out.scene_names.push_back(name);
    out.scene_locations.push_back(tables.logs[static_cast<size_t>(log)].location);
    out.scene_lengths.push_back(static_cast<int64_t>(samples.size()));
    for (auto& s : samples) out.samples.push_back(std::move(s));
  }
  return out;
}

}  // namespace flexmap::data::nuscenes
