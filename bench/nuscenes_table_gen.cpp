#include "bench/nuscenes_table_gen.h"

#include <time.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace flexmap::bench {
namespace {

// ---- counts of v1.0-trainval ------------------------------------------------------------------
constexpr int64_t kRealScenes = 850;
constexpr int64_t kRealSamples = 34149;
constexpr int64_t kRealSampleData = 2631083;
constexpr int64_t kRealLogs = 68;
constexpr int kMinSamplesPerScene = 39, kMaxSamplesPerScene = 41;
constexpr int kNumSensors = 12;
constexpr int kNumLocations = 4;
constexpr double kPi = 3.14159265358979323846;

enum Modality { kCamera, kLidar, kRadar };

struct SensorDef {
  const char* channel;
  Modality modality;
  double yaw_deg;         // mounting yaw in the ego frame
  double tx, ty, tz;      // mounting position in the ego frame (m)
  int64_t key_offset_us;  // key frame time relative to the sample time
  int sweep_weight;       // share of the sweeps: (rate - 2 Hz) of the sensor
};

// Mounting poses close to the nuScenes rig; sweep weights: cameras 12 Hz, lidar 20 Hz, radar ~13 Hz,
// each less the 2 Hz of the key frames.
constexpr SensorDef kSensors[kNumSensors] = {
    {"CAM_FRONT", kCamera, 0.0, 1.70, 0.016, 1.51, -30000, 10},
    {"CAM_FRONT_RIGHT", kCamera, -55.0, 1.55, -0.49, 1.50, -20000, 10},
    {"CAM_FRONT_LEFT", kCamera, 55.0, 1.52, 0.49, 1.51, -40000, 10},
    {"CAM_BACK", kCamera, 180.0, 0.03, 0.003, 1.58, 20000, 10},
    {"CAM_BACK_LEFT", kCamera, 110.0, 1.04, 0.48, 1.56, 30000, 10},
    {"CAM_BACK_RIGHT", kCamera, -110.0, 1.03, -0.48, 1.56, 10000, 10},
    {"LIDAR_TOP", kLidar, -90.0, 0.94, 0.0, 1.84, 0, 18},
    {"RADAR_FRONT", kRadar, 0.0, 3.41, 0.0, 0.50, -15000, 11},
    {"RADAR_FRONT_LEFT", kRadar, 90.0, 2.42, 0.80, 0.78, 25000, 11},
    {"RADAR_FRONT_RIGHT", kRadar, -90.0, 2.42, -0.80, 0.77, -5000, 11},
    {"RADAR_BACK_LEFT", kRadar, 180.0, -0.56, 0.63, 0.53, 35000, 11},
    {"RADAR_BACK_RIGHT", kRadar, 180.0, -0.56, -0.62, 0.53, -35000, 11},
};

struct LocationDef {
  const char* name;
  const char* vehicle;
  int tz_hours;  // local time offset of the log file names
  int weight;    // share of the logs
};
constexpr LocationDef kLocations[kNumLocations] = {
    {"singapore-onenorth", "n015", 8, 14},
    {"singapore-hollandvillage", "n015", 8, 7},
    {"singapore-queenstown", "n015", 8, 10},
    {"boston-seaport", "n008", -4, 37},
};

constexpr const char* kDescriptionParts[] = {
    "Parked truck",
    "construction",
    "intersection",
    "turn left",
    "turn right",
    "following a van",
    "ped crossing",
    "wait at intersection",
    "night",
    "rain",
    "peds on sidewalk",
    "lane change",
    "congestion",
    "bus stop",
    "overtake parked cars",
    "nature",
    "parking lot",
    "u-turn",
    "bicycle rack",
    "big street",
};

// Table ids of the token spaces (an ego_pose shares the token of its sample_data).
enum TokenSpace : uint64_t {
  kTokScene = 1,
  kTokSample,
  kTokSampleData,
  kTokCalib,
  kTokSensor,
  kTokLog,
  kTokMap,
  kTokMapFile
};

// ---- deterministic randomness and tokens --------------------------------------------------------
uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

struct Rng {
  uint64_t s;
  explicit Rng(uint64_t seed) : s(mix64(seed) ^ 0x243f6a8885a308d3ULL) {}
  uint64_t next() { return mix64(s += 0x9e3779b97f4a7c15ULL); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
  int64_t range(int64_t lo, int64_t hi) {  // [lo, hi]
    return lo + static_cast<int64_t>(next() % static_cast<uint64_t>(hi - lo + 1));
  }
};

// 32 lowercase hex digits; the high half is a bijection of (space, index) for one seed, so tokens are
// unique across all tables.
struct Tokens {
  uint64_t salt;
  explicit Tokens(uint64_t seed) : salt(mix64(seed * 0x9e3779b97f4a7c15ULL + 0x6a09e667f3bcc909ULL)) {}
  void write(char* out, uint64_t space, uint64_t index) const {
    const uint64_t hi = mix64((space << 40) + index + salt);
    const uint64_t lo = mix64(hi ^ 0xb7e151628aed2a6bULL);
    static constexpr char kHex[] = "0123456789abcdef";
    for (int i = 0; i < 16; ++i) out[i] = kHex[(hi >> (60 - 4 * i)) & 15];
    for (int i = 0; i < 16; ++i) out[16 + i] = kHex[(lo >> (60 - 4 * i)) & 15];
  }
  std::string str(uint64_t space, uint64_t index) const {
    std::string s(32, '0');
    write(s.data(), space, index);
    return s;
  }
};

// ---- the writer: json.dump(..., indent=0) layout, buffered -------------------------------------
class JsonWriter {
 public:
  explicit JsonWriter(const std::string& path) : path_(path) {
    f_ = std::fopen(path.c_str(), "wb");
    if (!f_) throw std::runtime_error("nuscenes_table_gen: cannot open " + path);
    buf_.reserve(kFlushBytes + (1 << 16));
  }
  ~JsonWriter() {
    if (f_) std::fclose(f_);
  }
  JsonWriter(const JsonWriter&) = delete;
  JsonWriter& operator=(const JsonWriter&) = delete;

  void begin_record() {
    buf_ += records_ == 0 ? "[\n{\n" : ",\n{\n";
    ++records_;
    first_field_ = true;
  }
  void end_record() {
    buf_ += "\n}";
    if (buf_.size() >= kFlushBytes) flush();
  }
  void field_str(const char* key, std::string_view v) {
    key_(key);
    buf_ += '"';
    buf_ += v;
    buf_ += '"';
  }
  void field_token(const char* key, const Tokens& t, uint64_t space, uint64_t index) {
    key_(key);
    buf_ += '"';
    const size_t at = buf_.size();
    buf_.append(32, '0');
    t.write(buf_.data() + at, space, index);
    buf_ += '"';
  }
  // A token field that may be empty (prev/next at the ends of a chain): index < 0 gives "".
  void field_link(const char* key, const Tokens& t, uint64_t space, int64_t index) {
    if (index < 0)
      field_str(key, "");
    else
      field_token(key, t, space, static_cast<uint64_t>(index));
  }
  void field_int(const char* key, int64_t v) {
    key_(key);
    append_int(v);
  }
  void field_bool(const char* key, bool v) {
    key_(key);
    buf_ += v ? "true" : "false";
  }
  void field_doubles(const char* key, const double* v, int n) {
    key_(key);
    append_doubles(v, n);
  }
  void field_matrix3(const char* key, const double m[9]) {
    key_(key);
    buf_ += "[\n";
    for (int r = 0; r < 3; ++r) {
      if (r) buf_ += ",\n";
      append_doubles(m + 3 * r, 3);
    }
    buf_ += "\n]";
  }
  void field_strings(const char* key, const std::vector<std::string>& v) {
    key_(key);
    if (v.empty()) {
      buf_ += "[]";
      return;
    }
    buf_ += "[\n";
    for (size_t i = 0; i < v.size(); ++i) {
      if (i) buf_ += ",\n";
      buf_ += '"';
      buf_ += v[i];
      buf_ += '"';
    }
    buf_ += "\n]";
  }
  // Closes the list and the file; returns the bytes written.
  int64_t finish() {
    buf_ += records_ == 0 ? "[]" : "\n]";
    flush();
    if (std::fclose(f_) != 0) {
      f_ = nullptr;
      throw std::runtime_error("nuscenes_table_gen: cannot write " + path_);
    }
    f_ = nullptr;
    return bytes_;
  }

 private:
  static constexpr size_t kFlushBytes = 8u << 20;

  void key_(const char* key) {
    if (!first_field_) buf_ += ",\n";
    first_field_ = false;
    buf_ += '"';
    buf_ += key;
    buf_ += "\": ";
  }
  void append_int(int64_t v) {
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof(tmp), v);
    buf_.append(tmp, r.ptr);
  }
  // Python's repr(float): shortest round trip, fixed notation for 1e-4 <= |v| < 1e16 (with ".0" when
  // integral), scientific ("1e-05") otherwise.
  void append_double(double v) {
    char tmp[64];
    const double a = std::fabs(v);
    if (a == 0.0 || (a >= 1e-4 && a < 1e16)) {
      const auto r = std::to_chars(tmp, tmp + sizeof(tmp), v, std::chars_format::fixed);
      buf_.append(tmp, r.ptr);
      if (std::find(tmp, r.ptr, '.') == r.ptr) buf_ += ".0";
    } else {
      const auto r = std::to_chars(tmp, tmp + sizeof(tmp), v, std::chars_format::scientific);
      buf_.append(tmp, r.ptr);
    }
  }
  void append_doubles(const double* v, int n) {
    if (n == 0) {
      buf_ += "[]";
      return;
    }
    buf_ += "[\n";
    for (int i = 0; i < n; ++i) {
      if (i) buf_ += ",\n";
      append_double(v[i]);
    }
    buf_ += "\n]";
  }
  void flush() {
    if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size())
      throw std::runtime_error("nuscenes_table_gen: cannot write " + path_);
    bytes_ += static_cast<int64_t>(buf_.size());
    buf_.clear();
  }

  std::string path_;
  FILE* f_ = nullptr;
  std::string buf_;
  int64_t records_ = 0;
  int64_t bytes_ = 0;
  bool first_field_ = true;
};

// ---- geometry ------------------------------------------------------------------------------------
using Quat = std::array<double, 4>;  // w, x, y, z

Quat qmul(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3], a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1], a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}
Quat qaxis(int axis, double angle) {
  Quat q{std::cos(angle / 2), 0.0, 0.0, 0.0};
  q[1 + axis] = std::sin(angle / 2);
  return q;
}
Quat qnormalize(Quat q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& c : q) c /= n;
  return q;
}

// Distributes `total` over `weights` (largest remainder); the parts sum to `total` exactly.
std::vector<int64_t> apportion(int64_t total, const std::vector<double>& weights) {
  double sum = 0.0;
  for (double w : weights) sum += w;
  std::vector<int64_t> out(weights.size());
  std::vector<std::pair<double, size_t>> rest;
  int64_t used = 0;
  for (size_t i = 0; i < weights.size(); ++i) {
    const double exact = static_cast<double>(total) * weights[i] / sum;
    out[i] = static_cast<int64_t>(std::floor(exact));
    used += out[i];
    rest.push_back({exact - static_cast<double>(out[i]), i});
  }
  std::sort(rest.begin(), rest.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (size_t k = 0; used < total; ++k, ++used) ++out[rest[k % rest.size()].second];
  return out;
}

std::string format_utc(int64_t seconds, const char* fmt) {
  const time_t t = static_cast<time_t>(seconds);
  tm parts{};
  gmtime_r(&t, &parts);
  char buf[64];
  std::strftime(buf, sizeof(buf), fmt, &parts);
  return buf;
}

struct LogInfo {
  int location = 0;
  std::string logfile, date;
  int64_t start_us = 0;
};

struct SceneInfo {
  int log = 0;
  int samples = 0;
  int64_t sample_base = 0;  // global index of its first sample
  int64_t start_us = 0;
};

struct Frame {
  int64_t t;
  int sensor;
  int chain;   // position in the sensor's chain within the scene
  int sample;  // scene-local index of the nearest sample
  bool key;
};

}  // namespace

TableGenSummary generate_nuscenes_tables(const TableGenSettings& o) {
  if (!(o.scale > 0.0)) throw std::invalid_argument("nuscenes_table_gen: scale must be > 0");
  if (o.dir.empty()) throw std::invalid_argument("nuscenes_table_gen: dir is empty");
  const std::filesystem::path out_dir = std::filesystem::path(o.dir) / o.version;
  std::filesystem::create_directories(out_dir);
  const Tokens tok(o.seed);

  // ---- counts ----
  const int64_t n_scenes = std::max<int64_t>(1, std::llround(static_cast<double>(kRealScenes) * o.scale));
  const int64_t n_samples = std::clamp<int64_t>(std::llround(static_cast<double>(kRealSamples) * o.scale),
                                                kMinSamplesPerScene * n_scenes, kMaxSamplesPerScene * n_scenes);
  const int64_t n_sample_data =
      std::max<int64_t>(std::llround(static_cast<double>(kRealSampleData) * o.scale), kNumSensors * n_samples);
  const int64_t n_logs =
      std::min<int64_t>(n_scenes, std::max<int64_t>(std::min<int64_t>(kNumLocations, n_scenes),
                                                    std::llround(static_cast<double>(kRealLogs) * o.scale)));

  Rng rng(o.seed);

  // ---- samples per scene: 39..41, summing to n_samples ----
  std::vector<SceneInfo> scenes(static_cast<size_t>(n_scenes));
  {
    const int64_t q = n_samples / n_scenes, r = n_samples % n_scenes;
    for (int64_t k = 0; k < n_scenes; ++k) scenes[k].samples = static_cast<int>(q + (k < r ? 1 : 0));
    for (int64_t i = 0; i < n_scenes; ++i) {  // random moves that keep the sum and the bounds
      SceneInfo& a = scenes[rng.range(0, n_scenes - 1)];
      SceneInfo& b = scenes[rng.range(0, n_scenes - 1)];
      if (&a != &b && a.samples > kMinSamplesPerScene && b.samples < kMaxSamplesPerScene) {
        --a.samples;
        ++b.samples;
      }
    }
    int64_t base = 0;
    for (auto& s : scenes) {
      s.sample_base = base;
      base += s.samples;
    }
  }

  // ---- logs: locations (each present once there are 4 logs), dates, file names ----
  std::vector<LogInfo> logs(static_cast<size_t>(n_logs));
  {
    std::vector<int> location_of;
    if (n_logs < kNumLocations) {
      for (int64_t l = 0; l < n_logs; ++l) location_of.push_back(static_cast<int>(l));
    } else {
      std::vector<double> w;
      for (const auto& loc : kLocations) w.push_back(loc.weight);
      const auto extra = apportion(n_logs - kNumLocations, w);
      for (int j = 0; j < kNumLocations; ++j)
        for (int64_t c = 0; c < 1 + extra[j]; ++c) location_of.push_back(j);
    }
    // Shuffle so that locations interleave in log.json.
    for (size_t i = location_of.size(); i > 1; --i) std::swap(location_of[i - 1], location_of[rng.next() % i]);
    constexpr int64_t kFirstDay = 1532304000;  // 2018-07-23 00:00:00 UTC
    for (int64_t l = 0; l < n_logs; ++l) {
      LogInfo& g = logs[l];
      g.location = location_of[l];
      const LocationDef& loc = kLocations[g.location];
      const int64_t local_s = kFirstDay + rng.range(0, 57) * 86400 + rng.range(9 * 3600, 17 * 3600);
      g.start_us = (local_s - loc.tz_hours * 3600) * 1000000 + rng.range(0, 999999);
      char tz[16];
      std::snprintf(tz, sizeof(tz), "%c%02d00", loc.tz_hours >= 0 ? '+' : '-', std::abs(loc.tz_hours));
      g.logfile = std::string(loc.vehicle) + "-" + format_utc(local_s, "%Y-%m-%d-%H-%M-%S") + tz;
      g.date = format_utc(local_s, "%Y-%m-%d");
    }
    // Scenes: contiguous blocks per log, one after the other in time.
    for (int64_t l = 0; l < n_logs; ++l) {
      int64_t t = logs[l].start_us + rng.range(5, 60) * 1000000;
      for (int64_t k = l * n_scenes / n_logs; k < (l + 1) * n_scenes / n_logs; ++k) {
        scenes[k].log = static_cast<int>(l);
        scenes[k].start_us = t;
        t += scenes[k].samples * 520000LL + rng.range(2, 120) * 1000000;
      }
    }
  }

  // ---- sweeps: per sensor by rate, then per scene by its share of the samples ----
  std::vector<std::vector<int64_t>> sweeps(kNumSensors, std::vector<int64_t>(static_cast<size_t>(n_scenes)));
  {
    std::vector<double> w;
    for (const auto& s : kSensors) w.push_back(s.sweep_weight);
    const auto per_sensor = apportion(n_sample_data - kNumSensors * n_samples, w);
    for (int s = 0; s < kNumSensors; ++s) {
      int64_t prev = 0;
      for (int64_t k = 0; k < n_scenes; ++k) {
        const int64_t cum = scenes[k].sample_base + scenes[k].samples;
        const int64_t upto = per_sensor[s] * cum / n_samples;  // fits: ~1e6 * 4e4 per unit scale
        sweeps[s][k] = upto - prev;
        prev = upto;
      }
    }
  }

  TableGenSummary sum;
  sum.scenes = n_scenes;
  sum.samples = n_samples;
  sum.sample_data = n_sample_data;
  sum.ego_poses = n_sample_data;
  sum.calibrated_sensors = n_scenes * kNumSensors;
  auto path = [&](const char* name) { return (out_dir / name).string(); };

  // ---- sensor.json ----
  {
    JsonWriter w(path("sensor.json"));
    for (int s = 0; s < kNumSensors; ++s) {
      w.begin_record();
      w.field_token("token", tok, kTokSensor, s);
      w.field_str("channel", kSensors[s].channel);
      w.field_str("modality", kSensors[s].modality == kCamera  ? "camera"
                              : kSensors[s].modality == kLidar ? "lidar"
                                                               : "radar");
      w.end_record();
    }
    sum.bytes += w.finish();
  }

  // ---- log.json and map.json ----
  {
    JsonWriter w(path("log.json"));
    for (int64_t l = 0; l < n_logs; ++l) {
      w.begin_record();
      w.field_token("token", tok, kTokLog, l);
      w.field_str("logfile", logs[l].logfile);
      w.field_str("vehicle", kLocations[logs[l].location].vehicle);
      w.field_str("date_captured", logs[l].date);
      w.field_str("location", kLocations[logs[l].location].name);
      w.end_record();
    }
    sum.bytes += w.finish();
  }
  {
    JsonWriter w(path("map.json"));
    for (int j = 0; j < kNumLocations; ++j) {
      std::vector<std::string> log_tokens;
      for (int64_t l = 0; l < n_logs; ++l)
        if (logs[l].location == j) log_tokens.push_back(tok.str(kTokLog, l));
      w.begin_record();
      w.field_str("category", "semantic_prior");
      w.field_token("token", tok, kTokMap, j);
      w.field_str("filename", "maps/" + tok.str(kTokMapFile, j) + ".png");
      w.field_strings("log_tokens", log_tokens);
      w.end_record();
    }
    sum.bytes += w.finish();
  }

  // ---- calibrated_sensor.json: one per scene and sensor, same values within a log ----
  {
    JsonWriter w(path("calibrated_sensor.json"));
    for (int64_t k = 0; k < n_scenes; ++k) {
      for (int s = 0; s < kNumSensors; ++s) {
        const SensorDef& d = kSensors[s];
        Rng r(o.seed * 1000003ULL + static_cast<uint64_t>(scenes[k].log) * 64 + s + 0x51ed);
        const double t[3] = {d.tx + r.uniform(-0.02, 0.02), d.ty + r.uniform(-0.02, 0.02),
                             d.tz + r.uniform(-0.02, 0.02)};
        Quat q = qaxis(2, (d.yaw_deg + r.uniform(-0.5, 0.5)) * kPi / 180.0);
        q = qmul(q, qaxis(1, r.uniform(-0.01, 0.01)));
        q = qmul(q, qaxis(0, r.uniform(-0.01, 0.01)));
        if (d.modality == kCamera) q = qmul(q, Quat{0.5, -0.5, 0.5, -0.5});  // camera axes -> ego axes
        q = qnormalize(q);
        w.begin_record();
        w.field_token("token", tok, kTokCalib, static_cast<uint64_t>(k * kNumSensors + s));
        w.field_token("sensor_token", tok, kTokSensor, s);
        w.field_doubles("translation", t, 3);
        w.field_doubles("rotation", q.data(), 4);
        if (d.modality == kCamera) {
          const double f = (std::string_view(d.channel) == "CAM_BACK" ? 800.0 : 1260.0) + r.uniform(-10.0, 10.0);
          const double m[9] = {f,   0.0, 800.0 + r.uniform(-20.0, 20.0), 0.0, f, 450.0 + r.uniform(-20.0, 20.0), 0.0,
                               0.0, 1.0};
          w.field_matrix3("camera_intrinsic", m);
        } else {
          w.field_doubles("camera_intrinsic", nullptr, 0);
        }
        w.end_record();
      }
    }
    sum.bytes += w.finish();
  }

  // ---- scene.json, sample.json, sample_data.json, ego_pose.json (streamed, scene by scene) ----
  JsonWriter w_scene(path("scene.json")), w_sample(path("sample.json"));
  JsonWriter w_sd(path("sample_data.json")), w_ego(path("ego_pose.json"));
  int64_t sd_base = 0;
  std::vector<int64_t> ts;
  std::vector<Frame> frames;
  std::vector<std::vector<int>> pos_of(kNumSensors);  // (sensor, chain) -> position in `frames`
  for (int64_t k = 0; k < n_scenes; ++k) {
    const SceneInfo& sc = scenes[k];
    const LogInfo& lg = logs[sc.log];
    const int K = sc.samples;
    Rng r(o.seed * 0x100000001b3ULL + static_cast<uint64_t>(k) + 0xc0ffee);

    // scene.json
    {
      std::string desc;
      const int parts = static_cast<int>(r.range(2, 4));
      for (int i = 0; i < parts; ++i) {
        if (i) desc += ", ";
        desc += kDescriptionParts[r.next() % (sizeof(kDescriptionParts) / sizeof(kDescriptionParts[0]))];
      }
      char name[32];
      std::snprintf(name, sizeof(name), "scene-%04lld", static_cast<long long>(k + 1));
      w_scene.begin_record();
      w_scene.field_token("token", tok, kTokScene, k);
      w_scene.field_token("log_token", tok, kTokLog, sc.log);
      w_scene.field_int("nbr_samples", K);
      w_scene.field_token("first_sample_token", tok, kTokSample, sc.sample_base);
      w_scene.field_token("last_sample_token", tok, kTokSample, sc.sample_base + K - 1);
      w_scene.field_str("name", name);
      w_scene.field_str("description", desc);
      w_scene.end_record();
    }

    // sample.json: ~2 Hz key frames
    ts.resize(K);
    ts[0] = sc.start_us;
    for (int i = 1; i < K; ++i) ts[i] = ts[i - 1] + 500000 + r.range(-20000, 20000);
    for (int i = 0; i < K; ++i) {
      w_sample.begin_record();
      w_sample.field_token("token", tok, kTokSample, sc.sample_base + i);
      w_sample.field_int("timestamp", ts[i]);
      w_sample.field_link("prev", tok, kTokSample, i > 0 ? sc.sample_base + i - 1 : -1);
      w_sample.field_link("next", tok, kTokSample, i + 1 < K ? sc.sample_base + i + 1 : -1);
      w_sample.field_token("scene_token", tok, kTokScene, k);
      w_sample.end_record();
    }

    // The frames of every sensor: one key frame per sample, the sweeps spread over the gaps after them.
    frames.clear();
    for (int s = 0; s < kNumSensors; ++s) {
      const int64_t offset = kSensors[s].key_offset_us + r.range(-3000, 3000);
      const int64_t W = sweeps[s][k];
      int chain = 0;
      for (int i = 0; i < K; ++i) {
        const int64_t key_t = ts[i] + offset;
        frames.push_back({key_t, s, chain++, i, true});
        const int64_t m = (i + 1) * W / K - i * W / K;
        const int64_t gap_end = i + 1 < K ? ts[i + 1] + offset : key_t + 500000;
        for (int64_t j = 1; j <= m; ++j) {
          const int64_t t = key_t + j * (gap_end - key_t) / (m + 1);
          int nearest = i;
          for (int c = std::max(0, i - 1); c <= std::min(K - 1, i + 1); ++c)
            if (std::llabs(t - ts[c]) < std::llabs(t - ts[nearest])) nearest = c;
          frames.push_back({t, s, chain++, nearest, false});
        }
      }
      pos_of[s].assign(static_cast<size_t>(chain), -1);
    }
    std::sort(frames.begin(), frames.end(),
              [](const Frame& a, const Frame& b) { return a.t != b.t ? a.t < b.t : a.sensor < b.sensor; });
    for (size_t p = 0; p < frames.size(); ++p) pos_of[frames[p].sensor][frames[p].chain] = static_cast<int>(p);

    // Ego motion: a circular arc at constant speed and yaw rate.
    const double x0 = r.uniform(300.0, 2200.0), y0 = r.uniform(500.0, 1900.0), yaw0 = r.uniform(-kPi, kPi);
    const double speed = r.uniform(0.0, 12.0), yaw_rate = r.uniform(-0.06, 0.06);

    std::string filename;
    for (size_t p = 0; p < frames.size(); ++p) {
      const Frame& f = frames[p];
      const SensorDef& d = kSensors[f.sensor];
      const int64_t idx = sd_base + static_cast<int64_t>(p);
      const auto& chain = pos_of[f.sensor];
      const int64_t prev = f.chain > 0 ? sd_base + chain[f.chain - 1] : -1;
      const int64_t next = f.chain + 1 < static_cast<int>(chain.size()) ? sd_base + chain[f.chain + 1] : -1;

      filename.clear();
      filename += f.key ? "samples/" : "sweeps/";
      filename += d.channel;
      filename += '/';
      filename += lg.logfile;
      filename += "__";
      filename += d.channel;
      filename += "__";
      char tmp[24];
      filename.append(tmp, std::to_chars(tmp, tmp + sizeof(tmp), f.t).ptr);
      filename += d.modality == kCamera ? ".jpg" : d.modality == kLidar ? ".pcd.bin" : ".pcd";

      w_sd.begin_record();
      w_sd.field_token("token", tok, kTokSampleData, idx);
      w_sd.field_token("sample_token", tok, kTokSample, sc.sample_base + f.sample);
      w_sd.field_token("ego_pose_token", tok, kTokSampleData, idx);
      w_sd.field_token("calibrated_sensor_token", tok, kTokCalib, static_cast<uint64_t>(k * kNumSensors + f.sensor));
      w_sd.field_int("timestamp", f.t);
      w_sd.field_str("fileformat", d.modality == kCamera ? "jpg" : "pcd");
      w_sd.field_bool("is_key_frame", f.key);
      w_sd.field_int("height", d.modality == kCamera ? 900 : 0);
      w_sd.field_int("width", d.modality == kCamera ? 1600 : 0);
      w_sd.field_str("filename", filename);
      w_sd.field_link("prev", tok, kTokSampleData, prev);
      w_sd.field_link("next", tok, kTokSampleData, next);
      w_sd.end_record();

      const double tau = static_cast<double>(f.t - sc.start_us) * 1e-6;
      const double yaw = yaw0 + yaw_rate * tau;
      double x, y;
      if (std::fabs(yaw_rate) < 1e-9) {
        x = x0 + speed * tau * std::cos(yaw0);
        y = y0 + speed * tau * std::sin(yaw0);
      } else {
        x = x0 + speed / yaw_rate * (std::sin(yaw) - std::sin(yaw0));
        y = y0 - speed / yaw_rate * (std::cos(yaw) - std::cos(yaw0));
      }
      const double rot[4] = {std::cos(yaw / 2), 0.0, 0.0, std::sin(yaw / 2)};
      const double trans[3] = {x, y, 0.0};
      w_ego.begin_record();
      w_ego.field_token("token", tok, kTokSampleData, idx);
      w_ego.field_int("timestamp", f.t);
      w_ego.field_doubles("rotation", rot, 4);
      w_ego.field_doubles("translation", trans, 3);
      w_ego.end_record();
    }
    sd_base += static_cast<int64_t>(frames.size());
  }
  if (sd_base != n_sample_data) throw std::logic_error("nuscenes_table_gen: sample_data count mismatch");
  sum.bytes += w_scene.finish();
  sum.bytes += w_sample.finish();
  sum.bytes += w_sd.finish();
  sum.bytes += w_ego.finish();
  return sum;
}

}  // namespace flexmap::bench
