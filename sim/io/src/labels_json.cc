#include "sparksim/io/labels_json.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <numbers>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include <nlohmann/json.hpp>

#include "sparksim/core/json_writer.h"

namespace sparksim {
namespace {

using Json = nlohmann::ordered_json;

constexpr double kDeg = 180.0 / std::numbers::pi;

// heading_deg / azimuth_deg back to radians: the double nearest deg / kDeg that the writer
// maps to exactly `deg` again (rad * kDeg == deg), so that writing parsed labels reproduces
// the text. Degrees have fewer doubles than radians in some binades, so a few radians values
// share their degrees value with a neighbour: the radians come back to within 1 ulp.
double RadFromDeg(double deg) {
  const double rad = deg / kDeg;
  if (rad * kDeg == deg) return rad;
  double up = rad, down = rad;
  for (int i = 0; i < 4; ++i) {
    up = std::nextafter(up, std::numeric_limits<double>::infinity());
    if (up * kDeg == deg) return up;
    down = std::nextafter(down, -std::numeric_limits<double>::infinity());
    if (down * kDeg == deg) return down;
  }
  return rad;
}

// ---------------------------------------------------------------------------------------------
// Writing (JsonWriter: nlohmann's dump(1) layout, or dump()'s).

void WriteMatrix(JsonWriter& w, const Eigen::Isometry3d& t) {
  w.BeginArray();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) w.Double(t.matrix()(r, c));
  w.EndArray();
}

void WriteBox(JsonWriter& w, const std::array<double, 4>& b) {
  w.BeginArray();
  for (const double x : b) w.Double(x);
  w.EndArray();
}

void WriteOccluder(JsonWriter& w, const KeypointLabel& k) {
  switch (k.occluder) {
    case Occluder::kNone:
      break;
    case Occluder::kSelf:
      w.PlainString("self");
      return;
    case Occluder::kCar: {
      char buf[16] = {'c', 'a', 'r', ':'};
      const char* end = std::to_chars(buf + 4, buf + sizeof(buf), k.occluder_id).ptr;
      w.PlainString(std::string_view(buf, static_cast<std::size_t>(end - buf)));
      return;
    }
    case Occluder::kTrack:
      w.PlainString("track");
      return;
  }
  w.PlainString("");
}

// ---------------------------------------------------------------------------------------------
// Reading. The fast path reads exactly what FrameLabelsToJson writes (keys in its order, any
// JSON whitespace), numbers with std::from_chars (correctly rounded, like the strtod behind
// nlohmann); it accepts only text that nlohmann would parse to the same labels and gives up
// (returns false) on anything else. Other input (hand-edited files, reordered keys, integers
// where doubles are expected, escapes in strings, errors) goes through nlohmann, which gives
// the result and the error messages.

class JsonReader {
 public:
  explicit JsonReader(std::string_view text) : p_(text.data()), end_(p_ + text.size()) {}

  bool Begin(char c) {
    if (!Comma() || p_ == end_ || *p_ != c) return false;
    ++p_;
    return true;  // need_comma_ stays false
  }
  bool End(char c) {
    SkipWhitespace();
    if (p_ == end_ || *p_ != c) return false;
    ++p_;
    need_comma_ = true;
    return true;
  }
  bool TryEnd(char c) { return End(c); }  // false without consuming when `c` is not next
  bool AtEnd() {
    SkipWhitespace();
    return p_ == end_;
  }

  bool Field(std::string_view key) {
    if (!Comma() || !IsKey(key)) return false;
    p_ += key.size() + 2;
    SkipWhitespace();
    if (p_ == end_ || *p_ != ':') return false;
    ++p_;
    return true;
  }
  // Whether the next key is `key` (consumes at most the separating comma).
  bool NextFieldIs(std::string_view key) { return Comma() && IsKey(key); }

  bool Double(double& v) {
    const char *b, *e;
    bool is_float;
    if (!Number(b, e, is_float) || !is_float) return false;  // integers: nlohmann's rules
    const auto r = std::from_chars(b, e, v);
    return r.ec == std::errc() && r.ptr == e;
  }
  bool Doubles(double* v, int n) {
    if (!Begin('[')) return false;
    for (int i = 0; i < n; ++i)
      if (!Double(v[i])) return false;
    return End(']');
  }
  template <typename Int>
  bool Integer(Int& v) {
    const char *b, *e;
    bool is_float;
    if (!Number(b, e, is_float) || is_float) return false;
    const auto r = std::from_chars(b, e, v);  // out of range: give up
    return r.ec == std::errc() && r.ptr == e;
  }
  bool Bool(bool& v) {
    if (Literal("true")) {
      v = true;
    } else if (Literal("false")) {
      v = false;
    } else {
      return false;
    }
    return true;
  }
  bool Null() { return Literal("null"); }  // false without consuming the value
  // Printable ASCII without escapes only.
  bool String(std::string_view& s) {
    if (!Comma() || p_ == end_ || *p_ != '"') return false;
    const char* const b = ++p_;
    while (p_ < end_ && *p_ != '"') {
      const auto c = static_cast<unsigned char>(*p_);
      if (c < 0x20 || c >= 0x80 || c == '\\') return false;
      ++p_;
    }
    if (p_ == end_) return false;
    s = std::string_view(b, static_cast<std::size_t>(p_ - b));
    ++p_;
    need_comma_ = true;
    return true;
  }

 private:
  void SkipWhitespace() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\n' || *p_ == '\r' || *p_ == '\t')) ++p_;
  }
  // Skips the comma before an element or key when one is due.
  bool Comma() {
    SkipWhitespace();
    if (need_comma_) {
      if (p_ == end_ || *p_ != ',') return false;
      ++p_;
      need_comma_ = false;
      SkipWhitespace();
    }
    return true;
  }
  bool IsKey(std::string_view key) const {
    return static_cast<std::size_t>(end_ - p_) >= key.size() + 2 && p_[0] == '"' &&
           std::memcmp(p_ + 1, key.data(), key.size()) == 0 && p_[key.size() + 1] == '"';
  }
  bool Literal(std::string_view word) {
    if (!Comma() || static_cast<std::size_t>(end_ - p_) < word.size() ||
        std::memcmp(p_, word.data(), word.size()) != 0) {
      return false;
    }
    p_ += word.size();
    need_comma_ = true;
    return true;
  }
  static bool IsDigit(char c) { return c >= '0' && c <= '9'; }
  // A JSON number token; is_float when it has a fraction or an exponent.
  bool Number(const char*& b, const char*& e, bool& is_float) {
    if (!Comma()) return false;
    const char* q = p_;
    if (q < end_ && *q == '-') ++q;
    if (q == end_ || !IsDigit(*q)) return false;
    if (*q++ != '0')
      while (q < end_ && IsDigit(*q)) ++q;
    is_float = false;
    if (q < end_ && *q == '.') {
      ++q;
      if (q == end_ || !IsDigit(*q)) return false;
      while (q < end_ && IsDigit(*q)) ++q;
      is_float = true;
    }
    if (q < end_ && (*q == 'e' || *q == 'E')) {
      ++q;
      if (q < end_ && (*q == '+' || *q == '-')) ++q;
      if (q == end_ || !IsDigit(*q)) return false;
      while (q < end_ && IsDigit(*q)) ++q;
      is_float = true;
    }
    b = p_;
    e = q;
    p_ = q;
    need_comma_ = true;
    return true;
  }

  const char* p_;
  const char* end_;
  bool need_comma_ = false;  // a value was read in the current container
};

bool FastMatrix(JsonReader& r, Eigen::Isometry3d& t) {
  double m[16];
  if (!r.Doubles(m, 16)) return false;
  t = Eigen::Isometry3d::Identity();
  for (int row = 0; row < 3; ++row)
    for (int c = 0; c < 4; ++c) t.matrix()(row, c) = m[4 * row + c];
  return true;
}

bool FastBox(JsonReader& r, std::array<double, 4>& b) { return r.Doubles(b.data(), 4); }

// "", "self", "track" or "car:<digits>".
bool FastOccluder(std::string_view s, KeypointLabel& k) {
  k.occluder_id = 0;
  if (s.empty()) {
    k.occluder = Occluder::kNone;
  } else if (s == "self") {
    k.occluder = Occluder::kSelf;
  } else if (s == "track") {
    k.occluder = Occluder::kTrack;
  } else if (s.size() > 4 && s.substr(0, 4) == "car:" && s[4] >= '0' && s[4] <= '9') {
    k.occluder = Occluder::kCar;
    const auto r = std::from_chars(s.data() + 4, s.data() + s.size(), k.occluder_id);
    return r.ec == std::errc() && r.ptr == s.data() + s.size();
  } else {
    return false;
  }
  return true;
}

bool FastCar(JsonReader& r, CarLabel& car) {
  if (!(r.Begin('{') && r.Field("id") && r.Integer(car.id) && r.Field("cam_from_car") &&
        FastMatrix(r, car.cam_from_car) && r.Field("world_from_car") &&
        FastMatrix(r, car.world_from_car))) {
    return false;
  }
  if (r.NextFieldIs("label_time_s") &&
      !(r.Field("label_time_s") && r.Double(car.label_time_s.emplace()))) {
    return false;
  }
  if (!(r.Field("dims") && r.Begin('{') && r.Field("l") &&
        r.Double(car.length) && r.Field("w") && r.Double(car.width) && r.Field("h") &&
        r.Double(car.height) && r.End('}') && r.Field("keypoints") && r.Begin('['))) {
    return false;
  }
  for (KeypointLabel& kp : car.keypoints) {
    if (!(r.Begin('[') && r.Double(kp.uv.x()) && r.Double(kp.uv.y()) && r.Integer(kp.vis) &&
          r.End(']') && kp.vis >= 0 && kp.vis <= 2)) {
      return false;
    }
  }
  if (!(r.End(']') && r.Field("keypoint_depth_m") && r.Begin('['))) return false;
  for (KeypointLabel& kp : car.keypoints)
    if (!r.Double(kp.depth_m)) return false;
  if (!(r.End(']') && r.Field("occluders") && r.Begin('['))) return false;
  for (KeypointLabel& kp : car.keypoints) {
    std::string_view name;
    if (!(r.String(name) && FastOccluder(name, kp))) return false;
  }
  if (!(r.End(']') && r.Field("num_visible") && r.Integer(car.num_visible) &&
        r.Field("num_in_image") && r.Integer(car.num_in_image) && r.Field("in_view") &&
        r.Bool(car.in_view) && r.Field("box2d") && FastBox(r, car.box2d) &&
        r.Field("box2d_visible"))) {
    return false;
  }
  if (!r.Null() && !FastBox(r, car.box2d_visible.emplace())) return false;
  double heading_deg, azimuth_deg;
  if (!(r.Field("truncation") && r.Double(car.truncation) && r.Field("occlusion") &&
        r.Double(car.occlusion) && r.Field("occlusion_from_pixels") &&
        r.Bool(car.occlusion_from_pixels) && r.Field("kitti_occluded") &&
        r.Integer(car.kitti_occluded) && r.Field("distance_m") && r.Double(car.distance_m) &&
        r.Field("heading_deg") && r.Double(heading_deg) && r.Field("azimuth_deg") &&
        r.Double(azimuth_deg) && r.Field("box3d_cam") && r.Begin('['))) {
    return false;
  }
  car.heading = RadFromDeg(heading_deg);
  car.azimuth = RadFromDeg(azimuth_deg);
  for (int i = 0; i < 8; ++i) {
    double corner[3];
    if (!r.Doubles(corner, 3)) return false;
  }
  return r.End(']') && r.End('}');
}

bool FastFrameLabels(std::string_view text, FrameLabels& labels) {
  JsonReader r(text);
  std::string_view scene, split;
  if (!(r.Begin('{') && r.Field("frame") && r.Integer(labels.frame) && r.Field("time_s") &&
        r.Double(labels.time_s) && r.Field("seed") && r.Integer(labels.seed) && r.Field("scene") &&
        r.String(scene))) {
    return false;
  }
  if (r.NextFieldIs("split") && !(r.Field("split") && r.String(split))) return false;
  if (r.NextFieldIs("visibility")) {
    std::string_view visibility;
    if (!(r.Field("visibility") && r.String(visibility))) return false;
    if (visibility == "feature") {
      labels.visibility = VisibilityModel::kFeature;
    } else if (visibility != "point") {
      return false;  // the full parser names the error
    }
  }
  labels.scene = scene;
  labels.split = split;
  CameraIntrinsics& cam = labels.camera;
  double k[9];
  if (!(r.Field("camera") && r.Begin('{') && r.Field("width") && r.Integer(cam.width) &&
        r.Field("height") && r.Integer(cam.height) && r.Field("K") && r.Doubles(k, 9) &&
        r.Field("dist") && r.Begin('['))) {
    return false;
  }
  cam.fx = k[0];
  cam.cx = k[2];
  cam.fy = k[4];
  cam.cy = k[5];
  cam.dist.clear();
  while (!r.TryEnd(']')) {
    if (!r.Double(cam.dist.emplace_back())) return false;
  }
  if (!(r.End('}') && r.Field("world_from_cam") && FastMatrix(r, labels.world_from_cam))) {
    return false;
  }
  if (r.NextFieldIs("vehicle_from_cam") &&
      !(r.Field("vehicle_from_cam") && FastMatrix(r, labels.vehicle_from_cam))) {
    return false;
  }
  if (r.NextFieldIs("camera_motion")) {
    CameraMotion& m = labels.camera_motion;
    if (!(r.Field("camera_motion") && r.Begin('{') && r.Field("row_time_offset_s") &&
          r.Double(m.row_time_offset_s) && r.Field("row_time_per_row_s") &&
          r.Double(m.row_time_per_row_s) && r.Field("angular_velocity_rad_s") &&
          r.Doubles(m.angular_velocity.data(), 3) && r.Field("velocity_mps") &&
          r.Doubles(m.velocity.data(), 3) && r.End('}'))) {
      return false;
    }
  }
  if (!(r.Field("cars") && r.Begin('['))) return false;
  while (!r.TryEnd(']')) {
    if (!FastCar(r, labels.cars.emplace_back())) return false;
  }
  return r.End('}') && r.AtEnd();
}

// The general reader (nlohmann).

const Json& At(const Json& j, const char* key) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument(std::string("labels.json: missing key '") + key + "'");
  }
  return j.at(key);
}

// An integer value of type T: a JSON integer within T's range (a float, say 2e26, is refused
// rather than converted).
template <typename T>
T IntegerOf(const Json& v, const char* key) {
  const bool fits =
      v.is_number_unsigned()
          ? v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max())
          : v.is_number_integer() && std::is_signed_v<T> &&
                v.get<std::int64_t>() >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
                v.get<std::int64_t>() <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
  if (!fits) {
    throw std::invalid_argument(std::string("labels.json: '") + key +
                                "' must be an integer in range, got " + v.dump());
  }
  return v.get<T>();
}

Eigen::Isometry3d MatrixFrom(const Json& j, const char* key) {
  const Json& m = At(j, key);
  if (!m.is_array() || m.size() != 16) {
    throw std::invalid_argument(std::string("labels.json: '") + key + "' must be 16 numbers");
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) t.matrix()(r, c) = m[4 * r + c].get<double>();
  return t;
}

void ParseOccluder(const std::string& s, KeypointLabel& k) {
  k.occluder_id = 0;
  if (s.empty()) {
    k.occluder = Occluder::kNone;
  } else if (s == "self") {
    k.occluder = Occluder::kSelf;
  } else if (s == "track") {
    k.occluder = Occluder::kTrack;
  } else if (s.rfind("car:", 0) == 0) {
    k.occluder = Occluder::kCar;
    try {
      k.occluder_id = std::stoi(s.substr(4));
    } catch (const std::logic_error&) {  // no number, or out of range
      throw std::invalid_argument("labels.json: unknown occluder '" + s + "'");
    }
  } else {
    throw std::invalid_argument("labels.json: unknown occluder '" + s + "'");
  }
}

std::array<double, 4> BoxFrom(const Json& j) {
  if (!j.is_array() || j.size() != 4)
    throw std::invalid_argument("labels.json: a box needs 4 numbers");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>(), j[3].get<double>()};
}

FrameLabels FrameLabelsFromNlohmann(const std::string& text) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::exception& e) {  // parse_error, or out_of_range for a number like 1e999
    throw std::invalid_argument(std::string("labels.json: ") + e.what());
  }
  FrameLabels labels;
  try {
    labels.frame = IntegerOf<std::int64_t>(At(j, "frame"), "frame");
    labels.time_s = At(j, "time_s").get<double>();
    labels.seed = IntegerOf<std::uint64_t>(At(j, "seed"), "seed");
    labels.scene = j.value("scene", "");
    labels.split = j.value("split", "");
    if (j.contains("visibility")) {
      if (!j["visibility"].is_string()) {
        throw std::invalid_argument("labels.json: 'visibility' must be point or feature");
      }
      try {
        labels.visibility = VisibilityModelFromName(j["visibility"].get<std::string>());
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("labels.json: ") + e.what());
      }
    }
    const Json& cam = At(j, "camera");
    labels.camera.width = IntegerOf<int>(At(cam, "width"), "width");
    labels.camera.height = IntegerOf<int>(At(cam, "height"), "height");
    const Json& k = At(cam, "K");
    if (!k.is_array() || k.size() != 9)
      throw std::invalid_argument("labels.json: K needs 9 numbers");
    labels.camera.fx = k[0].get<double>();
    labels.camera.cx = k[2].get<double>();
    labels.camera.fy = k[4].get<double>();
    labels.camera.cy = k[5].get<double>();
    labels.camera.dist = At(cam, "dist").get<std::vector<double>>();
    labels.world_from_cam = MatrixFrom(j, "world_from_cam");
    if (j.contains("vehicle_from_cam")) labels.vehicle_from_cam = MatrixFrom(j, "vehicle_from_cam");
    if (j.contains("camera_motion")) {
      const Json& m = At(j, "camera_motion");
      CameraMotion& motion = labels.camera_motion;
      motion.row_time_offset_s = At(m, "row_time_offset_s").get<double>();
      motion.row_time_per_row_s = At(m, "row_time_per_row_s").get<double>();
      const auto vector3 = [&](const char* key) {
        const std::vector<double> v = At(m, key).get<std::vector<double>>();
        if (v.size() != 3) {
          throw std::invalid_argument(std::string("labels.json: '") + key + "' needs 3 numbers");
        }
        return Eigen::Vector3d(v[0], v[1], v[2]);
      };
      motion.angular_velocity = vector3("angular_velocity_rad_s");
      motion.velocity = vector3("velocity_mps");
    }
    for (const Json& o : At(j, "cars")) {
      CarLabel car;
      car.id = IntegerOf<int>(At(o, "id"), "id");
      car.cam_from_car = MatrixFrom(o, "cam_from_car");
      car.world_from_car = MatrixFrom(o, "world_from_car");
      if (o.contains("label_time_s")) car.label_time_s = o.at("label_time_s").get<double>();
      const Json& dims = At(o, "dims");
      car.length = At(dims, "l").get<double>();
      car.width = At(dims, "w").get<double>();
      car.height = At(dims, "h").get<double>();
      const Json& kps = At(o, "keypoints");
      if (!kps.is_array() || kps.size() != kNumKeypoints) {
        throw std::invalid_argument("labels.json: a car needs 9 keypoints");
      }
      const Json& depth = At(o, "keypoint_depth_m");
      const Json& occluders = At(o, "occluders");
      for (int i = 0; i < kNumKeypoints; ++i) {
        KeypointLabel& kp = car.keypoints[i];
        kp.uv = {kps[i].at(0).get<double>(), kps[i].at(1).get<double>()};
        kp.vis = IntegerOf<int>(kps[i].at(2), "keypoints");
        if (kp.vis < 0 || kp.vis > 2)
          throw std::invalid_argument("labels.json: vis must be 0, 1 or 2");
        kp.depth_m = depth.at(i).get<double>();
        ParseOccluder(occluders.at(i).get<std::string>(), kp);
      }
      car.num_visible = IntegerOf<int>(At(o, "num_visible"), "num_visible");
      car.num_in_image = IntegerOf<int>(At(o, "num_in_image"), "num_in_image");
      car.in_view = At(o, "in_view").get<bool>();
      car.box2d = BoxFrom(At(o, "box2d"));
      if (!At(o, "box2d_visible").is_null()) car.box2d_visible = BoxFrom(o.at("box2d_visible"));
      car.truncation = At(o, "truncation").get<double>();
      car.occlusion = At(o, "occlusion").get<double>();
      car.occlusion_from_pixels = At(o, "occlusion_from_pixels").get<bool>();
      car.kitti_occluded = IntegerOf<int>(At(o, "kitti_occluded"), "kitti_occluded");
      car.distance_m = At(o, "distance_m").get<double>();
      car.heading = RadFromDeg(At(o, "heading_deg").get<double>());
      car.azimuth = RadFromDeg(At(o, "azimuth_deg").get<double>());
      labels.cars.push_back(car);
    }
  } catch (const Json::exception& e) {
    throw std::invalid_argument(std::string("labels.json: ") + e.what());
  }
  return labels;
}

}  // namespace

namespace {

// One car of labels.json's `cars`.
void WriteCar(JsonWriter& w, const CarLabel& car) {
  w.BeginObject();
  w.Key("id");
  w.Integer(car.id);
  w.Key("cam_from_car");
  WriteMatrix(w, car.cam_from_car);
  w.Key("world_from_car");
  WriteMatrix(w, car.world_from_car);
  if (car.label_time_s) {
    w.Key("label_time_s");
    w.Double(*car.label_time_s);
  }
  w.Key("dims");
  w.BeginObject();
  w.Key("l");
  w.Double(car.length);
  w.Key("w");
  w.Double(car.width);
  w.Key("h");
  w.Double(car.height);
  w.EndObject();
  w.Key("keypoints");
  w.BeginArray();
  for (const KeypointLabel& kp : car.keypoints) {
    w.BeginArray();
    w.Double(kp.uv.x());
    w.Double(kp.uv.y());
    w.Integer(kp.vis);
    w.EndArray();
  }
  w.EndArray();
  w.Key("keypoint_depth_m");
  w.BeginArray();
  for (const KeypointLabel& kp : car.keypoints) w.Double(kp.depth_m);
  w.EndArray();
  w.Key("occluders");
  w.BeginArray();
  for (const KeypointLabel& kp : car.keypoints) WriteOccluder(w, kp);
  w.EndArray();
  w.Key("num_visible");
  w.Integer(car.num_visible);
  w.Key("num_in_image");
  w.Integer(car.num_in_image);
  w.Key("in_view");
  w.Bool(car.in_view);
  w.Key("box2d");
  WriteBox(w, car.box2d);
  w.Key("box2d_visible");
  if (car.box2d_visible) {
    WriteBox(w, *car.box2d_visible);
  } else {
    w.Null();
  }
  w.Key("truncation");
  w.Double(car.truncation);
  w.Key("occlusion");
  w.Double(car.occlusion);
  w.Key("occlusion_from_pixels");
  w.Bool(car.occlusion_from_pixels);
  w.Key("kitti_occluded");
  w.Integer(car.kitti_occluded);
  w.Key("distance_m");
  w.Double(car.distance_m);
  w.Key("heading_deg");
  w.Double(car.heading * kDeg);
  w.Key("azimuth_deg");
  w.Double(car.azimuth * kDeg);
  w.Key("box3d_cam");  // derived from cam_from_car and dims, for convenience
  w.BeginArray();
  for (const Eigen::Vector3d& p : BoxCorners(car.length, car.width, car.height)) {
    const Eigen::Vector3d q = car.cam_from_car * p;
    w.BeginArray();
    w.Double(q.x());
    w.Double(q.y());
    w.Double(q.z());
    w.EndArray();
  }
  w.EndArray();
  w.EndObject();
}

}  // namespace

std::string FrameLabelsToJson(const FrameLabels& labels, JsonLayout layout) {
  if (!IsValidUtf8(labels.scene))
    throw std::invalid_argument("labels.json: 'scene' is not valid UTF-8");
  if (!IsValidUtf8(labels.split))
    throw std::invalid_argument("labels.json: 'split' is not valid UTF-8");
  const CameraIntrinsics& c = labels.camera;
  // About 2.5 KB per car; the writer grows if needed.
  JsonWriter w(1024 + 3072 * labels.cars.size() + 32 * c.dist.size() +
                   6 * (labels.scene.size() + labels.split.size()),
               layout == JsonLayout::kOneLine ? -1 : 1);
  w.BeginObject();
  w.Key("frame");
  w.Integer(labels.frame);
  w.Key("time_s");
  w.Double(labels.time_s);
  w.Key("seed");
  w.Integer(labels.seed);
  w.Key("scene");
  w.String(labels.scene);
  if (!labels.split.empty()) {
    w.Key("split");
    w.String(labels.split);
  }
  w.Key("visibility");
  w.String(VisibilityModelName(labels.visibility));
  w.Key("camera");
  w.BeginObject();
  w.Key("width");
  w.Integer(c.width);
  w.Key("height");
  w.Integer(c.height);
  w.Key("K");
  w.BeginArray();
  const Eigen::Matrix3d km = c.K();
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) w.Double(km(r, col));
  w.EndArray();
  w.Key("dist");
  w.BeginArray();
  for (const double d : c.dist) w.Double(d);
  w.EndArray();
  w.EndObject();
  w.Key("world_from_cam");
  WriteMatrix(w, labels.world_from_cam);
  w.Key("vehicle_from_cam");
  WriteMatrix(w, labels.vehicle_from_cam);
  if (!labels.camera_motion.still()) {
    const CameraMotion& m = labels.camera_motion;
    w.Key("camera_motion");
    w.BeginObject();
    w.Key("row_time_offset_s");
    w.Double(m.row_time_offset_s);
    w.Key("row_time_per_row_s");
    w.Double(m.row_time_per_row_s);
    for (const auto& [key, v] : {std::pair{"angular_velocity_rad_s", &m.angular_velocity},
                                 std::pair{"velocity_mps", &m.velocity}}) {
      w.Key(key);
      w.BeginArray();
      for (int i = 0; i < 3; ++i) w.Double((*v)[i]);
      w.EndArray();
    }
    w.EndObject();
  }
  w.Key("cars");
  w.BeginArray();
  for (const CarLabel& car : labels.cars) WriteCar(w, car);
  w.EndArray();
  w.EndObject();
  return std::move(w).Finish();
}

FrameLabels FrameLabelsFromJson(const std::string& text) {
  FrameLabels labels;
  if (FastFrameLabels(text, labels)) return labels;
  return FrameLabelsFromNlohmann(text);
}

}  // namespace sparksim
