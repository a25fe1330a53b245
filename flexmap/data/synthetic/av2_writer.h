#pragma once
// The synthetic dataset written to disk in the Argoverse 2 sensor-dataset layout, so the AV2
// reader, its GT extraction and the training path are tested end to end with images:
//   <root>/<split>/<log id>/calibration/intrinsics.feather, egovehicle_SE3_sensor.feather
//   <root>/<split>/<log id>/city_SE3_egovehicle.feather     a pose at every sweep and image timestamp
//   <root>/<split>/<log id>/sensors/lidar/<t>.feather        one sweep per sample (x y z float16,
//                                                            intensity, laser_number uint8, offset_ns int32)
//   <root>/<split>/<log id>/sensors/cameras/<camera>/<t + k ms>.jpg   camera k of the rig fires k ms after
//                                                            the sweep (k = 0..6, inside the 25 ms tolerance)
//   <root>/<split>/<log id>/map/log_map_archive_<log id>____SYN_city_<seed>.json
//   <root>/splits.json                                     {"train": [log ids], "val": [log ids]}
// Arrow files are LZ4_FRAME-compressed, as the release's. Each synthetic scene is its own log.
// The synthetic ego frame is written as AV2's ego frame (poses, camera extrinsics), timestamps in ns.
// Map: drivable areas = the road surfaces; crossings from the rectangles (edge1 = corners 0-1,
// edge2 = corners 3-2); each divider line becomes the shared boundary of two lane segments that
// are each other's neighbours (the left one's right boundary, the right one's left boundary), so
// MapTRv2's lane-based extraction (av2_map_gt.h) finds exactly the synthetic dividers.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "flexmap/data/data_options.h"
#include "flexmap/data/synthetic/road_network.h"

namespace flexmap::data::synthetic {

struct Av2WriteOptions {
  std::string root;         // output folder (created)
  int64_t max_scenes = -1;  // per split; -1 = every scene of the config
  int jpeg_quality = 92;
  int64_t image_scale = 2;  // written images: data.image_size x this (intrinsics scaled)
  bool show_progress = true;
};

struct Av2WriteSummary {
  int64_t logs = 0, samples = 0, images = 0;
};

// The AV2 log id of a synthetic scene name (a UUID derived from it).
std::string av2_log_id(const std::string& scene_name);

// The map archive JSON of one road network (lane width w for the lanes beside each divider).
nlohmann::ordered_json av2_map_json(const RoadNetwork& network, double lane_width = 3.5);

// Writes train and val splits of data.synthetic. Throws flexmap::Error on I/O failures.
Av2WriteSummary write_av2(const DataOptions& options, const Av2WriteOptions& write);

}  // namespace flexmap::data::synthetic
