#include "flexmap/evaluation/result_file_parse.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>
#include <vector>

#include "flexmap/core/error.h"

namespace flexmap::evaluation::detail {

namespace {

using io::json::Cursor;
using io::json::Type;

// The members of a small object, kept as text for checks in a fixed order (whatever the order
// in the file). A key given twice is an error.
class ObjectFields {
 public:
  ObjectFields(Cursor& c, const std::string& where) {
    c.begin_object();
    std::string key;
    for (bool first = true; c.next_key(first, key);) {
      if (find(key) != nullptr) throw input_error(where, "duplicate key \"" + key + "\"");
      const std::string_view text = c.skip_value();
      fields_.push_back({key, {text, c.offset() - text.size()}});
    }
  }
  bool has(std::string_view key) const { return find(key) != nullptr; }
  // The member's value (nullopt-like: has() first), or "missing" as an input error.
  Cursor get(std::string_view key, const std::string& where) const {
    const auto* f = find(key);
    if (f == nullptr) throw input_error(where, "missing \"" + std::string(key) + "\"");
    return Cursor(f->first, f->second);
  }

 private:
  const std::pair<std::string_view, uint64_t>* find(std::string_view key) const {
    for (const auto& f : fields_) {
      if (f.first == key) return &f.second;
    }
    return nullptr;
  }
  std::vector<std::pair<std::string, std::pair<std::string_view, uint64_t>>> fields_;
};

std::string got(Type t) { return std::string(", got ") + io::json::type_name(t); }

double number(Cursor& c, const std::string& where) {
  const Type t = c.peek_type();
  if (t != Type::kNumber) throw input_error(where, "expected a number" + got(t));
  const double d = c.read_number().value;
  if (!std::isfinite(d)) throw input_error(where, "value is not finite");
  return d;
}

std::string string_of(Cursor& c, const std::string& where) {
  const Type t = c.peek_type();
  if (t != Type::kString) throw input_error(where, "expected a string" + got(t));
  return c.read_string();
}

// The number of elements of the array at the cursor (the cursor is not moved).
size_t array_size(Cursor c) {
  size_t n = 0;
  c.begin_array();
  for (bool first = true; c.next_element(first); ++n) c.skip_value();
  return n;
}

std::vector<double> numbers(Cursor& c, size_t size, const std::string& where) {
  if (c.peek_type() != Type::kArray || array_size(c) != size) {
    throw input_error(where, "expected a list of " + std::to_string(size) + " numbers");
  }
  std::vector<double> out;
  c.begin_array();
  for (bool first = true; c.next_element(first);) {
    out.push_back(number(c, where + "[" + std::to_string(out.size()) + "]"));
  }
  return out;
}

geometry::Rigid3 parse_pose(Cursor& c, const std::string& where) {
  if (c.peek_type() != Type::kObject)
    throw input_error(where, "expected an object {\"rotation\": [w,x,y,z], \"translation\": [x,y,z]}");
  const ObjectFields f(c, where);
  Cursor r = f.get("rotation", where);
  const auto rotation = numbers(r, 4, where + ".rotation");
  Cursor t = f.get("translation", where);
  return geometry::Rigid3::from_lists(rotation, numbers(t, 3, where + ".translation"), where);
}

geometry::CameraModel parse_camera(Cursor& c, const std::string& view, const std::string& where) {
  if (c.peek_type() != Type::kObject)
    throw input_error(where, "expected an object with intrinsics, image_size, sensor2ego");
  const ObjectFields f(c, where);
  Cursor k = f.get("intrinsics", where);
  if (k.peek_type() != Type::kArray || array_size(k) != 3)
    throw input_error(where + ".intrinsics", "expected a 3x3 matrix");
  Eigen::Matrix3d m;
  k.begin_array();
  int r = 0;
  for (bool first = true; k.next_element(first); ++r) {
    const auto row = numbers(k, 3, where + ".intrinsics[" + std::to_string(r) + "]");
    for (int col = 0; col < 3; ++col) m(r, col) = row[static_cast<size_t>(col)];
  }
  Cursor s = f.get("image_size", where);
  const auto size = numbers(s, 2, where + ".image_size");  // [H, W]
  geometry::CameraModel cam;
  cam.name = view;
  cam.intrinsics = geometry::Intrinsics::from_matrix(m, size[1], size[0], where);
  Cursor e = f.get("sensor2ego", where);
  cam.cam_to_ego = parse_pose(e, where + ".sensor2ego");
  cam.validate();
  return cam;
}

// "points": at least 2 finite [x, y]; the common case read by the cursor's fast path.
void parse_points(Cursor& c, geometry::Polyline& out, const std::string& element_where) {
  if (c.peek_type() != Type::kArray)
    throw input_error(element_where + ".points", "needs a list of at least 2 [x, y] points");
  // Read into a per-thread scratch list, then copied once at its exact size (no growth steps,
  // no spare capacity kept for every element of a whole dataset).
  thread_local geometry::Polyline scratch;
  scratch.clear();
  c.begin_array();
  for (bool first = true; c.next_element(first);) {
    double x = 0, y = 0;
    const Cursor at = c;
    if (c.try_read_pair(x, y) && std::isfinite(x) && std::isfinite(y)) {
      scratch.emplace_back(x, y);
      continue;
    }
    // Re-read the point only to word the error at its exact place.
    const std::string where = element_where + ".points[" + std::to_string(scratch.size()) + "]";
    Cursor p = at;
    numbers(p, 2, where);
    throw input_error(where, "invalid point");
  }
  if (scratch.size() < 2) throw input_error(element_where + ".points", "needs a list of at least 2 [x, y] points");
  out.assign(scratch.begin(), scratch.end());
}

// One element. Its class and score are checked when the object ends (in that order); its points
// as they are read.
ResultElement parse_element(Cursor& c, FileKind kind, size_t num_classes, const std::string& frame_where, size_t j) {
  auto where = [&] { return frame_where + ": elements[" + std::to_string(j) + "]"; };
  if (c.peek_type() != Type::kObject) throw input_error(where(), "expected an object");
  ResultElement out;
  c.begin_object();
  std::string key;
  bool have_class = false, have_score = false, have_points = false;
  Cursor cls(std::string_view{}), score(std::string_view{});
  std::string_view class_text;
  std::vector<std::string> other_keys;  // keys this reader does not use (rare)
  for (bool first = true; c.next_key(first, key);) {
    bool* seen = key == "class" ? &have_class : key == "score" ? &have_score : key == "points" ? &have_points : nullptr;
    const bool repeated =
        seen != nullptr ? *seen : std::find(other_keys.begin(), other_keys.end(), key) != other_keys.end();
    if (repeated) throw input_error(where(), "duplicate key \"" + key + "\"");
    if (seen != nullptr) {
      *seen = true;
    } else {
      other_keys.push_back(key);
    }
    if (key == "points") {
      parse_points(c, out.points, where());
    } else if (key == "class" || key == "score") {
      const std::string_view text = c.skip_value();
      (key == "class" ? cls : score) = Cursor(text, c.offset() - text.size());
      if (key == "class") class_text = text;
    } else {
      c.skip_value();
    }
  }
  if (!have_class) throw input_error(where(), "missing \"class\"");
  const Type t = cls.peek_type();
  const io::json::Number n = t == Type::kNumber ? cls.read_number() : io::json::Number{};
  if (t != Type::kNumber || !n.is_integer) throw input_error(where() + ".class", "expected an integer class id");
  if (!n.fits_int64 || n.integer < 0 || n.integer >= static_cast<int64_t>(num_classes)) {
    throw input_error(where() + ".class", "class id " + std::string(class_text) + " is outside [0, " +
                                              std::to_string(num_classes) + ") of meta.classes");
  }
  out.cls = static_cast<int>(n.integer);
  if (kind == FileKind::kPredictions) {
    if (!have_score) throw input_error(where(), "missing \"score\" (every prediction needs one)");
    out.score = number(score, where() + ".score");
  } else if (have_score) {
    throw input_error(where(), "ground truth must not carry \"score\" (is this a prediction file?)");
  }
  if (!have_points) throw input_error(where(), "missing \"points\"");
  return out;
}

void parse_elements(Cursor& c, ResultFrame& frame, FileKind kind, size_t num_classes, const std::string& where) {
  if (c.peek_type() != Type::kArray)
    throw input_error(where + ".elements", "expected a list (empty for a frame without elements)");
  c.begin_array();
  for (bool first = true; c.next_element(first);) {
    frame.elements.push_back(parse_element(c, kind, num_classes, where, frame.elements.size()));
  }
}

}  // namespace

ResultMeta parse_meta(Cursor& c, const std::string& where) {
  if (c.peek_type() != Type::kObject) throw input_error(where, "expected an object");
  const ObjectFields f(c, where);
  ResultMeta meta;
  Cursor range = f.get("bev_range", where);
  meta.bev_range = numbers(range, 4, where + ".bev_range");
  if (!(meta.bev_range[0] < meta.bev_range[2] && meta.bev_range[1] < meta.bev_range[3])) {
    throw input_error(where + ".bev_range", "needs x_min < x_max and y_min < y_max");
  }
  Cursor cls = f.get("classes", where);
  if (cls.peek_type() != Type::kArray || array_size(cls) == 0)
    throw input_error(where + ".classes", "expected a non-empty list of names");
  meta.classes.clear();
  cls.begin_array();
  for (bool first = true; cls.next_element(first);) meta.classes.push_back(string_of(cls, where + ".classes"));
  Cursor fr = f.get("frame", where);
  const std::string frame = string_of(fr, where + ".frame");
  if (frame == "view") {
    meta.frame = CoordinateFrame::kView;
  } else if (frame == "ego") {
    meta.frame = CoordinateFrame::kEgo;
  } else {
    throw input_error(where + ".frame", "must be \"view\" or \"ego\" (got \"" + frame + "\")");
  }
  Cursor units = f.get("units", where);
  meta.units = string_of(units, where + ".units");
  if (meta.units != "m") throw input_error(where + ".units", "must be \"m\" (got \"" + meta.units + "\")");
  return meta;
}

ResultFrame parse_frame(Cursor& c, const ResultMeta& meta, FileKind kind, const std::string& source, size_t index,
                        std::string* identity) {
  std::string where = source + ": frames[" + std::to_string(index) + "]";
  if (c.peek_type() != Type::kObject) throw input_error(where, "expected an object");
  const bool ego = meta.frame == CoordinateFrame::kEgo;
  ResultFrame frame;
  // Members other than "elements" are small: kept as text and checked in a fixed order. The
  // elements are read in place once the identity (sample, view) is checked, which is at once in
  // files written by this project (sample and view come first).
  std::vector<std::pair<std::string, Cursor>> fields;
  auto field = [&fields](std::string_view key) -> Cursor* {
    for (auto& f : fields) {
      if (f.first == key) return &f.second;
    }
    return nullptr;
  };
  bool identity_checked = false, have_elements = false;
  auto check_identity = [&] {
    Cursor* sample = field("sample");
    if (sample == nullptr) throw input_error(where, "missing \"sample\"");
    frame.sample = string_of(*sample, where + ".sample");
    Cursor* view = field("view");
    if (ego) {
      if (view != nullptr)
        throw input_error(where, "an ego-frame file (meta.frame \"ego\") has one frame per sample and no \"view\"");
    } else {
      if (view == nullptr) throw input_error(where, "missing \"view\"");
      frame.view = string_of(*view, where + ".view");
      if (frame.view.empty()) throw input_error(where + ".view", "must not be empty");
    }
    *identity = frame_key(frame.sample, frame.view);
    where += " (" + *identity + ")";
    identity_checked = true;
  };
  std::optional<Cursor> deferred_elements;
  c.begin_object();
  std::string key;
  for (bool first = true; c.next_key(first, key);) {
    if (field(key) != nullptr || (key == "elements" && have_elements)) {
      throw input_error(where, "duplicate key \"" + key + "\"");
    }
    if (key == "elements") {
      have_elements = true;
      if (field("sample") != nullptr && (ego || field("view") != nullptr)) {
        if (!identity_checked) check_identity();
        parse_elements(c, frame, kind, meta.classes.size(), where);
      } else {
        const std::string_view text = c.skip_value();
        deferred_elements = Cursor(text, c.offset() - text.size());
      }
      continue;
    }
    const std::string_view text = c.skip_value();
    fields.emplace_back(key, Cursor(text, c.offset() - text.size()));
  }
  if (!identity_checked) check_identity();
  if (!have_elements) throw input_error(where, "missing \"elements\"");
  if (deferred_elements) parse_elements(*deferred_elements, frame, kind, meta.classes.size(), where);
  if (Cursor* cam = field("camera")) frame.camera = parse_camera(*cam, frame.view, where + ".camera");
  if (Cursor* pose = field("ego_pose")) frame.ego_pose = parse_pose(*pose, where + ".ego_pose");
  if (Cursor* scene = field("scene")) frame.scene = string_of(*scene, where + ".scene");
  if (Cursor* image = field("image")) frame.image = string_of(*image, where + ".image");
  if (Cursor* ts = field("timestamp")) {
    const Type t = ts->peek_type();
    const io::json::Number n = t == Type::kNumber ? ts->read_number() : io::json::Number{};
    if (t != Type::kNumber || !n.is_integer) throw input_error(where + ".timestamp", "expected an integer");
    if (!n.fits_int64) throw input_error(where + ".timestamp", "integer out of the int64 range");
    frame.timestamp = n.integer;
  }
  return frame;
}

}  // namespace flexmap::evaluation::detail
