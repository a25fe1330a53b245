#pragma once
// The synthetic dataset written to disk in nuScenes on-disk format, so the nuScenes reader can be
// tested on it:
//   <root>/<version>/{scene,sample,sample_data,calibrated_sensor,sensor,ego_pose,log,map}.json
//     (v1.0 tables: JSON lists of records with 32-hex tokens, the official field names; empty
//      category, attribute, visibility, instance, sample_annotation tables so the devkit loads)
//   <root>/maps/expansion/<location>.json   map expansion v1.3 with UUID tokens (node, line, polygon, road_segment,
//     lane, road_divider, lane_divider, ped_crossing, drivable_area, canvas_edge, and the layers the GT
//     does not use: road_block, walkway, stop_line, carpark_area, traffic_light, lane_connector,
//     arcline_path_3, connectivity; a road_segment with a hole inside the road surfaces and two
//     bow-tie polygons that are not valid, none of which changes the GT)
//   <root>/maps/<map token>.png             drivable-area mask, 0.1 m / px (the devkit's semantic prior)
//   <root>/samples/<CHANNEL>/<scene>__<CHANNEL>__<timestamp>.jpg   key-frame camera images, at the
//     output size (default 1600 x 900, as nuScenes) with the intrinsics scaled to it; each camera at
//     its own timestamp with its own ego pose (the rig's fire offsets, before the LiDAR key frame)
//   <root>/samples/LIDAR_TOP/<scene>__LIDAR_TOP__<timestamp>.pcd.bin  a LIDAR_TOP key frame per sample
//     (float32 x, y, z, intensity, ring per point: a grid of ground points, so tools that open it work)
//   <root>/samples/RADAR_*/<scene>__RADAR_*__<timestamp>.pcd   the five radars' key frames (empty .pcd
//     v0.7 clouds), not synchronised to the LiDAR (kRadars: -31 .. +21 ms), each with its own ego pose
//   <root>/sweeps/<CHANNEL>/...              non-key frames between key frames (is_key_frame false): the
//     cameras at 12 Hz (the key frame's image at 1/8 size), LIDAR_TOP at 20 Hz; each its own ego pose
//   <root>/splits.json                      {"train": [scene names], "val": [scene names]}
// Every synthetic scene is its own log and map location ("synth-<seed>-<split>-<scene>"), since each
// scene has its own road network. Sample tokens are the on-the-fly tokens hashed (nuscenes_token),
// images, poses and calibrations are those of SyntheticDataset, so a reader of these files
// reproduces the on-the-fly samples.
// Frames as in nuScenes: the ego pose is the vehicle's (rear axle); LIDAR_TOP sits kLidarTranslation
// ahead of it and up, rotated as on the real car. The synthetic world's ego frame is the reference
// frame the reader reconstructs (geometry/patch_frame.h: the ground point under the LiDAR, turned by
// the LiDAR's yaw error of 0.12 degrees), so the written ego pose is the synthetic one moved back by
// that frame, and the cameras' calibrations forward by it.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "flexmap/data/data_options.h"
#include "flexmap/data/synthetic/road_network.h"

namespace flexmap::data::synthetic {

struct NuscenesWriteSettings {
  std::string root;  // output folder (created)
  std::string version = "v1.0-synthetic";
  int64_t max_scenes = -1;  // per split; -1 = every scene of the config
  int jpeg_quality = 92;
  int64_t image_width = 1600, image_height = 900;  // written image size; intrinsics scaled to it
  bool show_progress = true;
};

struct NuscenesWriteSummary {
  int64_t scenes = 0, samples = 0, images = 0;
};

// LIDAR_TOP -> ego of the writer (a real nuScenes calibration): x, y, z (m) and w, x, y, z.
constexpr double kLidarTranslation[3] = {0.943713, 0.0, 1.84023};
constexpr double kLidarRotation[4] = {0.7077955119163518, -0.006492242056004365, 0.010646214713995808,
                                      -0.7063073142877817};

// Deterministic 32-hex-digit token of a key (two 64-bit hashes).
std::string nuscenes_token(const std::string& key);

// The map expansion (v1.3) JSON of one road network.
nlohmann::json map_expansion_json(const RoadNetwork& network, const std::string& location);

// Writes train and val splits of data.synthetic. Throws flexmap::Error on I/O failures.
NuscenesWriteSummary write_nuscenes(const DataOptions& options, const NuscenesWriteSettings& write);

}  // namespace flexmap::data::synthetic
