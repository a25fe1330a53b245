#include "flexmap/data/nuscenes/tables.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <unordered_set>

#include "flexmap/core/error.h"
#include "flexmap/data/nuscenes/table_reader.h"

namespace flexmap::data::nuscenes {
namespace {

// Throws for the first token that occurs twice in `tokens` (sorted in place).
void check_unique(std::vector<Token>& tokens, const std::string& path) {
  std::sort(tokens.begin(), tokens.end());
  const auto dup = std::adjacent_find(tokens.begin(), tokens.end());
  if (dup != tokens.end()) throw input_error(path, "duplicate token " + dup->str());
}

template <class R> TokenIndex index_of(const std::vector<R>& rows, const std::string& path) {
  TokenIndex index;
  index.reserve(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    if (!index.emplace(rows[i].token, static_cast<int64_t>(i)).second) {
      throw input_error(path, "duplicate token " + rows[i].token.str());
    }
  }
  return index;
}

geometry::Rigid3 read_pose(const std::vector<double>& rotation, const std::vector<double>& translation,
                           RecordReader& r) {
  try {
    return geometry::Rigid3::from_lists(rotation, translation);
  } catch (const Error& e) {
    throw io::json::SyntaxError(r.record_offset(), "record " + std::to_string(r.index()) + ": " + e.what());
  }
}

std::vector<SensorRecord> read_sensors(const std::string& path, int threads) {
  return read_table<SensorRecord>(
      path,
      [](RecordReader& r, SensorRecord& row) {
        bool t = false, ch = false, mo = false;
        r.members([&](const std::string& k) {
          if (k == "token") return row.token = r.token(), t = true;
          if (k == "channel") return row.channel = r.string(), ch = true;
          if (k == "modality") return row.modality = r.string(), mo = true;
          return false;
        });
        r.require(t, "token"), r.require(ch, "channel"), r.require(mo, "modality");
        return true;
      },
      threads);
}

std::vector<CalibratedSensorRecord> read_calibrated_sensors(const std::string& path, int threads) {
  return read_table<CalibratedSensorRecord>(
      path,
      [](RecordReader& r, CalibratedSensorRecord& row) {
        bool t = false, s = false, tr = false, ro = false, k = false;
        std::vector<double> translation, rotation;
        std::vector<std::vector<double>> intrinsic;
        r.members([&](const std::string& key) {
          if (key == "token") return row.token = r.token(), t = true;
          if (key == "sensor_token") return row.sensor = r.token(), s = true;
          if (key == "translation") return translation = r.numbers(3), tr = true;
          if (key == "rotation") return rotation = r.numbers(4), ro = true;
          if (key == "camera_intrinsic") return intrinsic = r.number_rows(), k = true;
          return false;
        });
        r.require(t, "token"), r.require(s, "sensor_token"), r.require(tr, "translation");
        r.require(ro, "rotation"), r.require(k, "camera_intrinsic");
        row.sensor_to_ego = read_pose(rotation, translation, r);
        if (!intrinsic.empty()) {
          if (intrinsic.size() != 3 || intrinsic[0].size() != 3 || intrinsic[1].size() != 3 ||
              intrinsic[2].size() != 3) {
            r.fail_here("field \"camera_intrinsic\": expected a 3x3 matrix or []");
          }
          Eigen::Matrix3d m;
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) m(i, j) = intrinsic[static_cast<size_t>(i)][static_cast<size_t>(j)];
          row.intrinsic = m;
        }
        return true;
      },
      threads);
}

std::vector<LogRecord> read_logs(const std::string& path, int threads) {
  return read_table<LogRecord>(
      path,
      [](RecordReader& r, LogRecord& row) {
        bool t = false, l = false;
        r.members([&](const std::string& k) {
          if (k == "token") return row.token = r.token(), t = true;
          if (k == "logfile") return row.logfile = r.string(), true;
          if (k == "location") return row.location = r.string(), l = true;
          return false;
        });
        r.require(t, "token"), r.require(l, "location");
        return true;
      },
      threads);
}

std::vector<SceneRecord> read_scenes(const std::string& path, int threads) {
  return read_table<SceneRecord>(
      path,
      [](RecordReader& r, SceneRecord& row) {
        bool t = false, l = false, f = false, la = false, n = false, na = false;
        r.members([&](const std::string& k) {
          if (k == "token") return row.token = r.token(), t = true;
          if (k == "log_token") return row.log = r.token(), l = true;
          if (k == "first_sample_token") return row.first_sample = r.token(), f = true;
          if (k == "last_sample_token") return row.last_sample = r.token(), la = true;
          if (k == "nbr_samples") return row.nbr_samples = r.integer(), n = true;
          if (k == "name") return row.name = r.string(), na = true;
          return false;
        });
        r.require(t, "token"), r.require(l, "log_token"), r.require(f, "first_sample_token");
        r.require(la, "last_sample_token"), r.require(n, "nbr_samples"), r.require(na, "name");
        return true;
      },
      threads);
}

std::vector<SampleRecord> read_samples(const std::string& path, int threads) {
  return read_table<SampleRecord>(
      path,
      [](RecordReader& r, SampleRecord& row) {
        bool t = false, ts = false, s = false, p = false, n = false;
        r.members([&](const std::string& k) {
          if (k == "token") return row.token = r.token(), t = true;
          if (k == "timestamp") return row.timestamp = r.integer(), ts = true;
          if (k == "scene_token") return row.scene = r.token(), s = true;
          if (k == "prev") return row.prev = r.token(), p = true;
          if (k == "next") return row.next = r.token(), n = true;
          return false;
        });
        r.require(t, "token"), r.require(ts, "timestamp"), r.require(s, "scene_token");
        r.require(p, "prev"), r.require(n, "next");
        return true;
      },
      threads);
}

// Every row's token (for the uniqueness check) and, for the rows kept, the record.
template <class R> struct TokenRow {
  Token token;
  std::unique_ptr<R> kept;
};

// Moves the kept records of `rows` to `out`, checks that every row's token is unique (the rows
// are freed first) and returns the number of rows.
template <class R> int64_t keep_rows(std::vector<TokenRow<R>>&& rows, std::vector<R>& out, const std::string& path) {
  const auto count = static_cast<int64_t>(rows.size());
  std::vector<Token> tokens;
  tokens.reserve(rows.size());
  for (auto& row : rows) {
    tokens.push_back(row.token);
    if (row.kept) out.push_back(std::move(*row.kept));
  }
  rows.clear();
  rows.shrink_to_fit();
  check_unique(tokens, path);
  return count;
}

}  // namespace

NuscenesTables NuscenesTables::load(const std::string& root, const std::string& version, int threads) {
  const auto start = std::chrono::steady_clock::now();
  NuscenesTables t;
  t.folder = root + "/" + version;
  std::error_code ec;
  if (!std::filesystem::is_directory(t.folder, ec)) {
    throw input_error(t.folder, "no nuScenes table folder (data.nuscenes.root / data.nuscenes.version)");
  }
  for (const char* table : {"scene", "sample", "sample_data", "calibrated_sensor", "sensor", "ego_pose", "log"}) {
    const std::string path = t.table_path(table);
    check_table_exists(path);
    t.stats.bytes += static_cast<int64_t>(std::filesystem::file_size(path, ec));
  }
  t.sensors = read_sensors(t.table_path("sensor"), threads);
  t.sensor_index = index_of(t.sensors, t.table_path("sensor"));
  t.calibrated_sensors = read_calibrated_sensors(t.table_path("calibrated_sensor"), threads);
  t.calibrated_sensor_index = index_of(t.calibrated_sensors, t.table_path("calibrated_sensor"));
  t.logs = read_logs(t.table_path("log"), threads);
  t.log_index = index_of(t.logs, t.table_path("log"));
  t.scenes = read_scenes(t.table_path("scene"), threads);
  t.scene_index = index_of(t.scenes, t.table_path("scene"));
  t.samples = read_samples(t.table_path("sample"), threads);
  t.sample_index = index_of(t.samples, t.table_path("sample"));

  // The calibrated sensors whose key frames are kept: cameras and LIDAR_TOP.
  std::unordered_set<Token, TokenHash> kept_sensors, known_sensors;
  for (const auto& c : t.calibrated_sensors) {
    known_sensors.insert(c.token);
    const int64_t s = lookup(t.sensor_index, c.sensor);
    if (s < 0) {
      throw input_error(t.table_path("calibrated_sensor"),
                        "calibrated sensor " + c.token.str() + " names an unknown sensor " + c.sensor.str());
    }
    const auto& sensor = t.sensors[static_cast<size_t>(s)];
    if (sensor.modality == "camera" || sensor.channel == "LIDAR_TOP") kept_sensors.insert(c.token);
  }

  const std::string sd_path = t.table_path("sample_data");
  auto sd_rows = read_table<TokenRow<KeyFrameRecord>>(
      sd_path,
      [&kept_sensors, &known_sensors](RecordReader& r, TokenRow<KeyFrameRecord>& row) {
        KeyFrameRecord k;
        bool tok = false, s = false, e = false, c = false, ts = false, key = false, kf = false;
        r.members([&](const std::string& name) {
          if (name == "token") return k.token = r.token(), tok = true;
          if (name == "sample_token") return k.sample = r.token(), s = true;
          if (name == "ego_pose_token") return k.ego_pose = r.token(), e = true;
          if (name == "calibrated_sensor_token") return k.calibrated_sensor = r.token(), c = true;
          if (name == "timestamp") return k.timestamp = r.integer(), ts = true;
          if (name == "is_key_frame") return key = r.boolean(), kf = true;
          if (name == "width") return k.width = r.integer(), true;
          if (name == "height") return k.height = r.integer(), true;
          if (name == "filename") return k.filename = r.string(), true;
          return false;
        });
        r.require(tok, "token"), r.require(s, "sample_token"), r.require(e, "ego_pose_token");
        r.require(c, "calibrated_sensor_token"), r.require(ts, "timestamp"), r.require(kf, "is_key_frame");
        row.token = k.token;
        // Key frames of an unknown calibrated sensor are kept too, for the index to report.
        if (key && (kept_sensors.count(k.calibrated_sensor) || !known_sensors.count(k.calibrated_sensor)))
          row.kept = std::make_unique<KeyFrameRecord>(std::move(k));
        return true;
      },
      threads);
  t.stats.sample_data_rows = keep_rows(std::move(sd_rows), t.key_frames, sd_path);
  std::unordered_set<Token, TokenHash> needed_poses;
  needed_poses.reserve(t.key_frames.size());
  for (size_t i = 0; i < t.key_frames.size(); ++i) {
    const auto& k = t.key_frames[i];
    needed_poses.insert(k.ego_pose);
    t.key_frames_of_sample[k.sample].push_back(static_cast<int64_t>(i));
  }

  const std::string pose_path = t.table_path("ego_pose");
  auto pose_rows = read_table<TokenRow<EgoPoseRecord>>(
      pose_path,
      [&needed_poses](RecordReader& r, TokenRow<EgoPoseRecord>& row) {
        EgoPoseRecord p;
        bool tok = false, ts = false, ro = false, tr = false;
        std::vector<double> rotation, translation;
        r.members([&](const std::string& name) {
          if (name == "token") return p.token = r.token(), tok = true;
          if (name == "timestamp") return p.timestamp = r.integer(), ts = true;
          if (name == "rotation") return rotation = r.numbers(4), ro = true;
          if (name == "translation") return translation = r.numbers(3), tr = true;
          return false;
        });
        r.require(tok, "token"), r.require(ts, "timestamp"), r.require(ro, "rotation"), r.require(tr, "translation");
        row.token = p.token;
        if (needed_poses.count(p.token)) {
          p.ego_to_global = read_pose(rotation, translation, r);
          row.kept = std::make_unique<EgoPoseRecord>(std::move(p));
        }
        return true;
      },
      threads);
  t.stats.ego_pose_rows = keep_rows(std::move(pose_rows), t.ego_poses, pose_path);
  t.ego_pose_index = index_of(t.ego_poses, pose_path);
  t.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return t;
}

}  // namespace flexmap::data::nuscenes
