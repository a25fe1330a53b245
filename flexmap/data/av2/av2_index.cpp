#include "flexmap/data/av2/av2_index.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <fstream>
#include <mutex>
#include <system_error>
#include <thread>

#include <nlohmann/json.hpp>

#include "flexmap/core/error.h"

namespace flexmap::data::av2 {
namespace {

int64_t ms_to_ns(double ms) { return static_cast<int64_t>(std::llround(ms * 1e6)); }

struct LogResult {
  std::vector<Av2Sample> samples;
  std::string map_file, city;
  std::vector<Problem> problems;
  int64_t candidates = 0, dropped = 0;
};

LogResult index_log(const Av2Options& options, const std::string& dir, const std::string& log_id,
                    const std::vector<std::string>& cameras, int64_t interval) {
  LogResult r;
  Av2Log log;
  try {
    log = Av2Log::load(dir, cameras);
  } catch (const Error& e) {
    r.problems.push_back({"log " + log_id, e.what()});
    return r;
  }
  r.map_file = log.map_file;
  r.city = log.city;
  const int64_t camera_tol = ms_to_ns(options.camera_tolerance_ms());
  const int64_t pose_tol = ms_to_ns(options.pose_tolerance_ms());
  std::vector<geometry::CameraModel> models;
  for (const auto& c : cameras) models.push_back(log.calibration.camera(c));
  for (size_t k = 0; k < log.lidar_timestamps.size(); k += static_cast<size_t>(interval)) {
    const int64_t t = log.lidar_timestamps[k];
    ++r.candidates;
    Av2Sample s;
    s.token = log_id + "/" + std::to_string(t);
    s.timestamp_ns = t;
    bool complete = true;
    try {
      s.reference_to_city = log.poses.at(t, pose_tol);
      const geometry::Rigid3 city_to_reference = s.reference_to_city.inverse();
      for (size_t c = 0; c < cameras.size(); ++c) {
        const auto& stamps = log.image_timestamps.at(cameras[c]);
        const int64_t i = nearest_index(stamps, t);
        if (i < 0 || std::llabs(stamps[static_cast<size_t>(i)] - t) > camera_tol) {
          complete = false;
          break;
        }
        Av2CameraFrame f;
        f.timestamp_ns = stamps[static_cast<size_t>(i)];
        f.intrinsics = models[c].intrinsics;
        f.ego_to_city = log.poses.at(f.timestamp_ns, pose_tol);
        f.cam_to_reference = city_to_reference * f.ego_to_city * models[c].cam_to_ego;
        s.cameras.push_back(f);
      }
    } catch (const Error& e) {
      r.problems.push_back({"log " + log_id, e.what()});
      r.samples.clear();
      return r;
    }
    if (!complete) {
      ++r.dropped;
      continue;
    }
    r.samples.push_back(std::move(s));
  }
  return r;
}

std::vector<std::string> read_json_lists(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw input_error(file, "cannot open the excluded-log list (data.av2.excluded_logs_file)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw input_error(file, std::string("malformed JSON: ") + e.what());
  }
  if (!j.is_object()) throw input_error(file, "expected an object: reason -> log ids");
  std::vector<std::string> out;
  for (const auto& kv : j.items()) {
    if (!kv.value().is_array()) throw input_error(file, "'" + kv.key() + "' must be a list of log ids");
    for (const auto& v : kv.value()) {
      if (!v.is_string()) throw input_error(file, "'" + kv.key() + "' must be a list of log ids");
      out.push_back(v.get<std::string>());
    }
  }
  return out;
}

}  // namespace

std::vector<std::string> split_logs(const Av2Options& options, const std::string& split) {
  return read_split_list(options.split_file(), split, "data.av2.split_file");
}

std::vector<std::string> excluded_logs(const Av2Options& options) {
  return options.excluded_logs_file().empty() ? std::vector<std::string>{}
                                              : read_json_lists(options.excluded_logs_file());
}

Av2SplitIndex index_av2_split(const Av2Options& options, const std::string& split,
                              const std::vector<std::string>& log_ids, const std::vector<std::string>& cameras,
                              int64_t interval, int threads) {
  Av2SplitIndex index;
  index.cameras = cameras;
  const std::vector<std::string> excluded = excluded_logs(options);
  std::vector<std::string> ids, dirs;
  for (const auto& id : log_ids) {
    if (std::find(excluded.begin(), excluded.end(), id) != excluded.end()) {
      index.excluded_logs.push_back(id);
      continue;
    }
    const std::string dir = find_log_dir(options.root(), split, id);
    if (dir.empty()) {
      index.problems.push_back({"log " + id, "not found under " + options.root() + "/{" + split + ",train,val,test}"});
      continue;
    }
    ids.push_back(id);
    dirs.push_back(dir);
  }
  std::vector<LogResult> results(ids.size());
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (size_t k; (k = next.fetch_add(1)) < ids.size();) {
      try {
        results[k] = index_log(options, dirs[k], ids[k], cameras, interval);
      } catch (...) {  // not a data problem (those are collected): stop and rethrow on the calling thread
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = ids.size();
      }
    }
  };
  std::vector<std::thread> pool;
  try {
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  } catch (const std::system_error&) {
    // Fewer threads than asked for.
  }
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  for (size_t k = 0; k < ids.size(); ++k) {
    LogResult& r = results[k];
    index.candidate_frames += r.candidates;
    index.dropped_frames += r.dropped;
    index.problems.insert(index.problems.end(), r.problems.begin(), r.problems.end());
    if (!r.problems.empty() || r.samples.empty()) continue;
    const auto log = static_cast<int64_t>(index.log_ids.size());
    for (auto& s : r.samples) {
      s.log = log;
      index.samples.push_back(std::move(s));
    }
    index.log_ids.push_back(ids[k]);
    index.log_dirs.push_back(dirs[k]);
    index.map_files.push_back(r.map_file);
    index.cities.push_back(r.city);
    index.log_lengths.push_back(static_cast<int64_t>(r.samples.size()));
  }
  return index;
}

}  // namespace flexmap::data::av2
