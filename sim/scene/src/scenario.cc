#include "sparksim/scene/scenario.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/yaml_reader.h"

namespace sparksim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Num(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

double Sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

// Shape-preserving three-point end slope (SciPy PchipInterpolator, MATLAB pchip): h0 and m0
// belong to the end interval, h1 and m1 to its neighbour.
double EndSlope(double h0, double h1, double m0, double m1) {
  double d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
  if (Sign(d) != Sign(m0)) {
    d = 0.0;
  } else if (Sign(m0) != Sign(m1) && std::abs(d) > 3.0 * std::abs(m0)) {
    d = 3.0 * m0;
  }
  return d;
}

// PCHIP slope at knot i of (x, y): n >= 2 knots, x strictly increasing.
double PchipSlope(const std::vector<double>& x, const std::vector<double>& y, std::size_t i) {
  const std::size_t n = x.size();
  auto h = [&](std::size_t k) { return x[k + 1] - x[k]; };
  auto delta = [&](std::size_t k) { return (y[k + 1] - y[k]) / h(k); };
  if (n == 2) return delta(0);
  if (i == 0) return EndSlope(h(0), h(1), delta(0), delta(1));
  if (i == n - 1) return EndSlope(h(n - 2), h(n - 3), delta(n - 2), delta(n - 3));
  const double d0 = delta(i - 1);
  const double d1 = delta(i);
  if (Sign(d0) * Sign(d1) <= 0.0) return 0.0;  // a local extreme or a flat neighbour
  const double w1 = 2.0 * h(i) + h(i - 1);
  const double w2 = h(i) + 2.0 * h(i - 1);
  return (w1 + w2) / (w1 / d0 + w2 / d1);
}

// Piecewise cubic Hermite interpolation of (x, y) at t with PCHIP slopes; the end values are
// held outside [x.front(), x.back()].
double Pchip(const std::vector<double>& x, const std::vector<double>& y, double t) {
  if (t <= x.front()) return y.front();
  if (t >= x.back()) return y.back();
  const std::size_t k =
      static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), t) - x.begin()) - 1;
  const double h = x[k + 1] - x[k];
  const double u = (t - x[k]) / h;
  if (u == 0.0) return y[k];
  const double m0 = PchipSlope(x, y, k);
  const double m1 = PchipSlope(x, y, k + 1);
  const double u2 = u * u;
  const double u3 = u2 * u;
  // The cubic Hermite basis with h00 = 1 - h01 folded in, so that a hold between equal
  // keyframes (both slopes 0) is exactly constant.
  const double h10 = u3 - 2.0 * u2 + u;
  const double h01 = -2.0 * u3 + 3.0 * u2;
  const double h11 = u3 - u2;
  return y[k] + h01 * (y[k + 1] - y[k]) + h * (h10 * m0 + h11 * m1);
}

// The derivative of Pchip(x, y, t) in t: 0 outside [x.front(), x.back()) (the held ends), the
// right derivative at a knot.
double PchipDerivative(const std::vector<double>& x, const std::vector<double>& y, double t) {
  if (t < x.front() || t >= x.back()) return 0.0;
  const std::size_t k =
      static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), t) - x.begin()) - 1;
  const double h = x[k + 1] - x[k];
  const double u = (t - x[k]) / h;
  const double m0 = PchipSlope(x, y, k);
  const double m1 = PchipSlope(x, y, k + 1);
  // d/du of the basis above, times du/dt = 1 / h.
  const double d10 = 3.0 * u * u - 4.0 * u + 1.0;
  const double d01 = -6.0 * u * u + 6.0 * u;
  const double d11 = 3.0 * u * u - 2.0 * u;
  return d01 * (y[k + 1] - y[k]) / h + d10 * m0 + d11 * m1;
}

// Keyframes as columns: the knots and each coordinate's values.
struct KeyframeColumns {
  std::vector<double> t, s, d, yaw;
};
KeyframeColumns Columns(const std::vector<Keyframe>& keyframes) {
  KeyframeColumns c;
  for (const Keyframe& k : keyframes) {
    c.t.push_back(k.t);
    c.s.push_back(k.s);
    c.d.push_back(k.d);
    c.yaw.push_back(k.yaw);
  }
  return c;
}

Eigen::Isometry3d WorldFromCar(const Track& track, const CarOnTrack& car) {
  Eigen::Isometry3d pose = track.WorldFromTrack(car.s, car.d);
  pose.linear() = pose.linear() * Eigen::AngleAxisd(car.yaw, Eigen::Vector3d::UnitZ());
  return pose;
}

// Line of a mapping itself (Line() of a key it does not have).
int OwnLine(const YamlMap& map) { return map.Line(std::string(1, '\0')); }

bool HasKey(const YamlMap& map, const std::string& key) {
  const std::vector<std::string> keys = map.Keys();
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

nlohmann::ordered_json MotionJson(const Motion& motion) {
  nlohmann::ordered_json out;
  if (motion.speed) {
    const Keyframe& k = motion.keyframes.front();
    out["s"] = k.s;
    out["d"] = k.d;
    out["yaw"] = k.yaw;
    out["speed"] = *motion.speed;
    return out;
  }
  nlohmann::ordered_json keyframes = nlohmann::ordered_json::array();
  for (const Keyframe& k : motion.keyframes) {
    keyframes.push_back({{"t", k.t}, {"s", k.s}, {"d", k.d}, {"yaw", k.yaw}});
  }
  out["keyframes"] = keyframes;
  return out;
}

nlohmann::ordered_json LimitsJson(const Limits& limits) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (const LimitField& f : LimitFields()) {
    if (limits.*f.member) out[f.json_key] = *(limits.*f.member);
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Expectations.

const std::vector<LimitField>& LimitFields() {
  static const std::vector<LimitField> fields = {
      {&Limits::min_recall, "min_recall", "min_recall", 0.0, true, 1.0, true, 1.0,
       "must be within [0, 1]"},
      {&Limits::max_ate_m, "max_ate_m", "max_ate_m", 0.0, false, kInf, false, 1.0,
       "must be positive"},
      {&Limits::max_aoe, "max_aoe_deg", "max_aoe", 0.0, false, 180.0, true, kDeg,
       "must be within (0, 180]"},
      {&Limits::min_found_2d, "min_found_2d", "min_found_2d", 0.0, true, 1.0, true, 1.0,
       "must be within [0, 1]"},
      {&Limits::max_keypoint_error_px, "max_keypoint_error_px", "max_keypoint_error_px", 0.0, false,
       kInf, false, 1.0, "must be positive"},
  };
  return fields;
}

bool Limits::empty() const {
  for (const LimitField& f : LimitFields()) {
    if (this->*f.member) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Motion.

CarOnTrack Motion::At(double t) const {
  if (keyframes.empty()) throw std::logic_error("Motion::At: no keyframes");
  const Keyframe& first = keyframes.front();
  if (speed) return {first.s + *speed * (t - first.t), first.d, first.yaw};
  if (keyframes.size() == 1) return {first.s, first.d, first.yaw};
  const KeyframeColumns c = Columns(keyframes);
  return {Pchip(c.t, c.s, t), Pchip(c.t, c.d, t), Pchip(c.t, c.yaw, t)};
}

CarOnTrackRate Motion::RateAt(double t) const {
  if (keyframes.empty()) throw std::logic_error("Motion::RateAt: no keyframes");
  if (speed) return {*speed, 0.0, 0.0};
  if (keyframes.size() == 1) return {};
  const KeyframeColumns c = Columns(keyframes);
  return {PchipDerivative(c.t, c.s, t), PchipDerivative(c.t, c.d, t),
          PchipDerivative(c.t, c.yaw, t)};
}

Motion KeyframedMotion(std::vector<Keyframe> keyframes) {
  Motion m;
  m.keyframes = std::move(keyframes);
  return m;
}

Motion ConstantSpeedMotion(double s, double d, double speed, double yaw) {
  Motion m;
  m.keyframes = {Keyframe{0.0, s, d, yaw}};
  m.speed = speed;
  return m;
}

void ScenarioLoadOptions::Check() const {
  if (!(car_length > 0.0) || !std::isfinite(car_length)) {
    throw std::invalid_argument("ScenarioLoadOptions: car_length must be positive");
  }
  if (!(car_width > 0.0) || !std::isfinite(car_width)) {
    throw std::invalid_argument("ScenarioLoadOptions: car_width must be positive");
  }
  if (!(min_gap_m >= 0.0) || !std::isfinite(min_gap_m)) {
    throw std::invalid_argument("ScenarioLoadOptions: min_gap_m must be >= 0");
  }
}

// ---------------------------------------------------------------------------------------------
// Scenario.

CarOnTrack Scenario::EgoAt(double t) const {
  CarOnTrack ego = ego_.At(t);
  ego.s = scenes_.front().track.WrapS(ego.s);
  return ego;
}

std::vector<CarOnTrack> Scenario::OpponentsAt(double t) const {
  const Track& track = scenes_.front().track;
  const CarOnTrack ego = ego_.At(t);  // unwrapped: offsets add to the raw s
  std::vector<CarOnTrack> out;
  for (const ScenarioCar& car : opponents_) {
    CarOnTrack pose = car.motion.At(t);
    if (car.relative_to_ego) {
      pose.s += ego.s;
      pose.d += ego.d;
    }
    pose.s = track.WrapS(pose.s);
    out.push_back(pose);
  }
  return out;
}

FramePlan Scenario::Plan(std::int64_t frame, std::uint64_t /*seed*/) const {
  if (frame < 0 || frame >= num_frames_) {
    throw std::out_of_range("scenario '" + name_ + "': frame " + std::to_string(frame) +
                            " outside [0, " + std::to_string(num_frames_) + ")");
  }
  FramePlan plan;
  plan.frame = frame;
  plan.time_s = FrameTime(frame);
  plan.scene = 0;
  plan.ego = EgoAt(plan.time_s);
  plan.ego_rate = ego_.RateAt(plan.time_s);
  const std::vector<CarOnTrack> poses = OpponentsAt(plan.time_s);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    CarOnTrackRate rate = opponents_[i].motion.RateAt(plan.time_s);
    if (opponents_[i].relative_to_ego) {  // offsets from the ego: their rates add
      rate.s += plan.ego_rate.s;
      rate.d += plan.ego_rate.d;
    }
    plan.cars.push_back(PlannedCar{poses[i], opponents_[i].livery, rate});
  }
  plan.sun = sun_;
  if (exposure_) plan.exposure = *exposure_;
  plan.split = "test";
  return plan;
}

std::string Scenario::ConfigJson() const {
  using Json = nlohmann::ordered_json;
  Json out;
  out["type"] = "scenario";
  out["name"] = name_;
  out["description"] = description_;
  out["scene"] = {{"path", scene_path_}, {"name", scenes_.front().name}};
  out["camera"] = CameraConfigJson(camera_);
  out["visibility"] = VisibilityModelName(visibility_);
  out["ground_truth_min_visible"] = ground_truth_min_visible_;
  out["rate_hz"] = rate_hz_;
  out["duration_s"] = duration_s_;
  out["num_frames"] = num_frames_;
  out["sun"] = sun_ ? Json{{"elevation", sun_->elevation}, {"azimuth", sun_->azimuth}} : Json();
  out["exposure"] = exposure_ ? Json(*exposure_) : Json();
  out["ego"] = {{"motion", MotionJson(ego_)}};
  Json opponents = Json::array();
  for (std::size_t i = 0; i < opponents_.size(); ++i) {
    const ScenarioCar& car = opponents_[i];
    Json livery;
    if (car.livery) livery = {(*car.livery)[0], (*car.livery)[1], (*car.livery)[2]};
    opponents.push_back({{"id", i + 1},
                         {"name", car.name},
                         {"relative_to", car.relative_to_ego ? "ego" : "track"},
                         {"livery", livery},
                         {"motion", MotionJson(car.motion)}});
  }
  out["opponents"] = opponents;
  if (expectations_) {
    Json bins = Json::array();
    for (const RangeLimits& bin : expectations_->range_bins) {
      bins.push_back({{"range_m", {bin.min_m, bin.max_m}}, {"limits", LimitsJson(bin.limits)}});
    }
    out["expect"] = {{"detector", expectations_->detector},
                     {"overall", LimitsJson(expectations_->overall)},
                     {"range_bins", bins}};
  } else {
    out["expect"] = Json();
  }
  return out.dump();
}

// ---------------------------------------------------------------------------------------------
// Parsing.

class ScenarioParser {
 public:
  ScenarioParser(YamlFile& file, const ScenarioLoadOptions& options)
      : file_(file), options_(options) {}

  std::unique_ptr<Scenario> Parse() {
    options_.Check();
    std::unique_ptr<Scenario> sc(new Scenario());
    YamlMap root = file_.Root();
    sc->path_ = file_.path();
    sc->name_ = root.Get<std::string>("name", std::filesystem::path(file_.path()).stem().string());
    root.Check(!sc->name_.empty(), "name", "must not be empty");
    sc->description_ = root.Get<std::string>("description", "");

    // Scene and camera.
    sc->scene_path_ = root.Require<std::string>("scene");
    const std::string scene_path = ResolveRelativeTo(file_.path(), sc->scene_path_);
    std::error_code error;  // a path the system refuses (too long, say) is not found either
    root.Check(std::filesystem::is_regular_file(scene_path, error), "scene",
               "scene file '" + scene_path + "' not found" +
                   (error ? " (" + error.message() + ")" : std::string()));
    sc->scenes_.push_back(LoadScene(scene_path));
    try {
      sc->camera_ = ParseCameraRig(root, "camera");
    } catch (const InputError& e) {
      // A camera file that cannot be opened: point at the key that names it.
      if (e.line() == 0 && e.key().empty() && e.file() != file_.path()) {
        root.Fail("camera", e.what());
      }
      throw;
    }

    sc->visibility_ = ParseVisibilityModel(root);
    sc->ground_truth_min_visible_ = root.Get<int>("ground_truth_min_visible", 0);
    root.Check(sc->ground_truth_min_visible_ >= 0 && sc->ground_truth_min_visible_ <= 9,
               "ground_truth_min_visible", "must be in 0..9 (0: every car in view)");

    // Timing.
    sc->rate_hz_ = root.Get<double>("rate_hz", 20.0);
    root.Check(sc->rate_hz_ > 0.0 && sc->rate_hz_ <= 1000.0, "rate_hz",
               "must be in (0, 1000], got " + Num(sc->rate_hz_));
    sc->duration_s_ = root.Require<double>("duration_s");
    root.Check(sc->duration_s_ > 0.0 && sc->duration_s_ <= 3600.0, "duration_s",
               "must be in (0, 3600], got " + Num(sc->duration_s_));
    sc->num_frames_ =
        static_cast<std::int64_t>(std::floor(sc->duration_s_ * sc->rate_hz_ + 1e-9)) + 1;
    t_last_ = sc->FrameTime(sc->num_frames_ - 1);
    rate_hz_ = sc->rate_hz_;
    duration_s_ = sc->duration_s_;

    // Sun and exposure.
    if (const std::optional<YamlMap> sun = root.OptionalMap("sun")) {
      Sun value = sc->scenes_.front().sun;
      if (const std::optional<double> deg = sun->GetOptional<double>("elevation_deg")) {
        value.elevation = *deg * kDeg;
        sun->Check(std::abs(*deg) <= 90.0, "elevation_deg", "must be within [-90, 90]");
      }
      if (const std::optional<double> deg = sun->GetOptional<double>("azimuth_deg")) {
        value.azimuth = *deg * kDeg;
      }
      sc->sun_ = value;
    }
    if (const std::optional<double> exposure = root.GetOptional<double>("exposure")) {
      root.Check(*exposure > 0.0, "exposure", "must be positive, got " + Num(*exposure));
      sc->exposure_ = *exposure;
    }

    // Cars.
    const YamlMap ego = root.Map("ego");
    sc->ego_ = ParseMotion(ego, /*relative=*/false);
    cars_.push_back({"ego", ego});
    const std::vector<YamlMap> opponents = root.MapList("opponents");
    std::set<std::string> names;
    for (std::size_t i = 0; i < opponents.size(); ++i) {
      const YamlMap& map = opponents[i];
      ScenarioCar car;
      car.name = map.Get<std::string>("name", "car" + std::to_string(i + 1));
      map.Check(!car.name.empty(), "name", "must not be empty");
      map.Check(names.insert(car.name).second, "name",
                "another opponent is already called '" + car.name + "'");
      if (HasKey(map, "livery")) {
        const std::string value = map.Get<std::string>("livery", "");
        if (!map.Has("livery")) {
          map.Fail("livery",
                   "empty colour (a '#' starts a YAML comment: quote hex colours, \"#rrggbb\")");
        }
        try {
          car.livery = ParseColor(value);
        } catch (const std::invalid_argument& e) {
          map.Fail("livery", e.what());
        }
      }
      const std::string relative_to = map.Get<std::string>("relative_to", "track");
      if (relative_to == "ego") {
        car.relative_to_ego = true;
      } else if (relative_to != "track") {
        map.Fail("relative_to", "expected track or ego, got '" + relative_to + "'");
      }
      car.motion = ParseMotion(map, car.relative_to_ego);
      sc->opponents_.push_back(std::move(car));
      cars_.push_back({"opponents[" + std::to_string(i) + "]", map});
    }

    // Expectations.
    if (const std::optional<YamlMap> expect = root.OptionalMap("expect")) {
      Expectations e;
      e.line = root.Line("expect");
      e.detector = expect->Get<std::string>("detector", "");
      e.overall = ParseLimits(*expect);
      for (const YamlMap& bin_map : expect->MapList("range_bins")) {
        RangeLimits bin;
        const std::vector<double> range = bin_map.Require<std::vector<double>>("range_m");
        bin_map.Check(range.size() == 2, "range_m", "expected [min, max] in metres");
        bin.min_m = range[0];
        bin.max_m = range[1];
        bin_map.Check(bin.min_m >= 0.0, "range_m",
                      "the lower bound must not be negative, got " + Num(bin.min_m));
        bin_map.Check(
            bin.min_m < bin.max_m, "range_m",
            "min must be below max, got [" + Num(bin.min_m) + ", " + Num(bin.max_m) + "]");
        bin.limits = ParseLimits(bin_map);
        e.range_bins.push_back(bin);
      }
      sc->expectations_ = std::move(e);
    }

    file_.Finish();
    CheckFrames(*sc);
    return sc;
  }

 private:
  struct CarKey {
    std::string key;  // "ego", "opponents[2]"
    YamlMap map;
  };

  Motion ParseMotion(const YamlMap& map, bool relative) {
    Motion motion;
    if (HasKey(map, "keyframes")) {
      for (const char* key : {"s", "d", "speed_mps", "yaw_deg"}) {
        if (HasKey(map, key)) {
          map.Fail(key, "give either keyframes or s/d/speed_mps/yaw_deg, not both");
        }
      }
      const std::vector<YamlMap> maps = map.MapList("keyframes");
      map.Check(!maps.empty(), "keyframes", "needs at least one keyframe");
      for (std::size_t j = 0; j < maps.size(); ++j) {
        const YamlMap& k = maps[j];
        Keyframe kf;
        kf.t = k.Require<double>("t");
        kf.s = k.Require<double>("s");
        kf.d = k.Get<double>("d", 0.0);
        kf.yaw = k.GetAngleDeg("yaw_deg", 0.0);
        if (j > 0) {
          const double prev = motion.keyframes.back().t;
          k.Check(kf.t > prev, "t",
                  "keyframe times must increase strictly: t = " + Num(kf.t) +
                      " s follows t = " + Num(prev) + " s");
        }
        motion.keyframes.push_back(kf);
      }
      maps.front().Check(motion.keyframes.front().t <= 0.0, "t",
                         "the first keyframe is at t = " + Num(motion.keyframes.front().t) +
                             " s, after the first frame at t = 0: start the keyframes at t = 0");
      maps.back().Check(motion.keyframes.back().t >= t_last_ - 1e-9, "t",
                        "the keyframes end at t = " + Num(motion.keyframes.back().t) +
                            " s, before the last frame at t = " + Num(t_last_) + " s (duration_s " +
                            Num(duration_s_) + " at rate_hz " + Num(rate_hz_) +
                            "): add a keyframe at or after it");
      return motion;
    }
    map.Check(map.Has("s"), "s", "required: give keyframes, or s (with d, speed_mps, yaw_deg)");
    const double s = map.Require<double>("s");
    const double d = map.Get<double>("d", 0.0);
    const double speed = map.Get<double>("speed_mps", 0.0);
    map.Check(relative || speed >= 0.0, "speed_mps",
              "must not be negative for a car placed relative to the track, got " + Num(speed));
    const double yaw = map.GetAngleDeg("yaw_deg", 0.0);
    return ConstantSpeedMotion(s, d, speed, yaw);
  }

  static Limits ParseLimits(const YamlMap& map) {
    Limits limits;
    for (const LimitField& f : LimitFields()) {
      const std::optional<double> value = map.GetOptional<double>(f.yaml_key);
      if (!value) continue;
      const bool above = f.lo_inclusive ? *value >= f.lo : *value > f.lo;
      const bool below = f.hi_inclusive ? *value <= f.hi : *value < f.hi;
      map.Check(above && below, f.yaml_key, std::string(f.bounds) + ", got " + Num(*value));
      limits.*f.member = *value * f.scale;
    }
    return limits;
  }

  [[noreturn]] void FailCar(std::size_t index, const std::string& message) const {
    const CarKey& car = cars_[index];
    throw InputError(car.map.file(), OwnLine(car.map), car.key, message);
  }

  std::string CarName(const Scenario& sc, std::size_t index) const {
    if (index == 0) return "the ego";
    return cars_[index].key + " ('" + sc.opponents_[index - 1].name + "')";
  }

  // The car's footprint (yawed in the track frame) clear of the barrier faces on both sides of
  // the segment it stands on: a car with its centre on the road can still stand in a wall that
  // has no kerb or run-off in front of it.
  void CheckClearOfBarriers(const Scene& scene, std::size_t index, const CarOnTrack& pose,
                            const std::string& when) const {
    const Track& track = scene.track;
    const Roadside& roadside = scene.roadside[track.SegmentAt(pose.s)];
    const double across = 0.5 * options_.car_length * std::abs(std::sin(pose.yaw)) +
                          0.5 * options_.car_width * std::abs(std::cos(pose.yaw));
    for (const int side : {+1, -1}) {
      const SideLayout& layout = side > 0 ? roadside.left : roadside.right;
      if (layout.barrier.type == BarrierType::kNone) continue;
      const double face = track.half_width() + layout.BarrierOffset();  // |d| of the face
      const double reach = side * pose.d + across;                      // towards that side
      if (reach > face + 1e-9) {
        FailCar(index, when + " the car at s = " + Num(pose.s) + " m, d = " + Num(pose.d) +
                           " m reaches " + Num(reach - face) + " m into the barrier on the " +
                           (side > 0 ? "left" : "right") + " (its face at |d| = " + Num(face) +
                           " m; footprint " + Num(options_.car_length) + " x " +
                           Num(options_.car_width) + " m)");
      }
    }
  }

  // Every car on the road and no two footprints overlapping, at every frame.
  void CheckFrames(const Scenario& sc) const {
    const Track& track = sc.scenes_.front().track;
    const double margin = 0.5 * options_.min_gap_m;
    for (std::int64_t frame = 0; frame < sc.num_frames_; ++frame) {
      const double t = sc.FrameTime(frame);
      const std::string when = "at t = " + Num(t) + " s (frame " + std::to_string(frame) + ")";
      const CarOnTrack ego = sc.ego_.At(t);
      std::vector<CarOnTrack> poses = {ego};
      for (const ScenarioCar& car : sc.opponents_) {
        CarOnTrack pose = car.motion.At(t);
        if (car.relative_to_ego) {
          pose.s += ego.s;
          pose.d += ego.d;
        }
        poses.push_back(pose);
      }
      std::vector<Eigen::Isometry3d> world_from_car;
      for (std::size_t i = 0; i < poses.size(); ++i) {
        CarOnTrack& pose = poses[i];
        const std::string where = "s = " + Num(pose.s) + " m, d = " + Num(pose.d) + " m";
        if (!std::isfinite(pose.s) || !std::isfinite(pose.d) || !std::isfinite(pose.yaw)) {
          FailCar(i, when + " the pose is not finite");
        }
        if (!track.closed() && !(pose.s >= 0.0 && pose.s <= track.length())) {
          FailCar(i, when + " the car is at " + where + ", off the open track (s in [0, " +
                         Num(track.length()) + "] m)");
        }
        if (!(std::abs(pose.d) <= track.half_width() + 1e-9)) {
          FailCar(i, when + " the car is at " + where + ", beyond the edge of the road (|d| <= " +
                         Num(track.half_width()) + " m)");
        }
        pose.s = track.WrapS(pose.s);
        CheckClearOfBarriers(sc.scenes_.front(), i, pose, when);
        world_from_car.push_back(WorldFromCar(track, pose));
      }
      for (std::size_t j = 1; j < poses.size(); ++j) {
        for (std::size_t i = 0; i < j; ++i) {
          if (FootprintsOverlap(world_from_car[i], world_from_car[j], options_.car_length,
                                options_.car_width, margin)) {
            const double gap =
                (world_from_car[j].translation() - world_from_car[i].translation()).norm();
            FailCar(j, when + " its footprint (" + Num(options_.car_length) + " x " +
                           Num(options_.car_width) + " m" +
                           (margin > 0.0 ? ", min gap " + Num(options_.min_gap_m) + " m" : "") +
                           ") overlaps " + CarName(sc, i) + ": centres " + Num(gap) +
                           " m apart (s = " + Num(poses[j].s) + ", d = " + Num(poses[j].d) +
                           " against s = " + Num(poses[i].s) + ", d = " + Num(poses[i].d) + ")");
          }
        }
      }
    }
  }

  YamlFile& file_;
  ScenarioLoadOptions options_;
  double t_last_ = 0.0;
  double rate_hz_ = 0.0;
  double duration_s_ = 0.0;
  std::vector<CarKey> cars_;
};

std::unique_ptr<Scenario> LoadScenario(const std::string& path,
                                       const ScenarioLoadOptions& options) {
  YamlFile file = YamlFile::Load(path);
  return ScenarioParser(file, options).Parse();
}

std::unique_ptr<Scenario> LoadScenarioFromString(const std::string& text, const std::string& name,
                                                 const ScenarioLoadOptions& options) {
  YamlFile file = YamlFile::FromString(text, name);
  return ScenarioParser(file, options).Parse();
}

}  // namespace sparksim
