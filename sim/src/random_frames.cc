#include "sparksim/random_frames.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "sparksim/error.h"
#include "sparksim/file_util.h"
#include "sparksim/random.h"

namespace sparksim {
long g_walk_f=0,g_root_f=0,g_accept=0,g_acc_view=0,g_acc_overlap=0,g_acc_road=0,g_ok=0,g_walks=0,g_cross=0;
namespace {

using Json = nlohmann::ordered_json;

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr int kMaxCars = 8;
constexpr int kMaxAttempts = 10000;
constexpr double kSplitTolerance = 1e-9;
// Root finding along the track: the smallest scan step and the root finder's final bracket.
constexpr double kMinScanStep = 0.01;    // m
constexpr double kRootTolerance = 1e-9;  // m of s

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// A {min, max} key as read, so that checks can name the right sub-key.
struct RangeField {
  UniformRange value;
  YamlMap parent;
  std::string key;
  std::optional<YamlMap> map;  // set when given as a mapping
  double scale = 1.0;          // SI units per YAML unit

  [[noreturn]] void Fail(const std::string& sub, const std::string& message) const {
    if (map) map->Fail(sub, message);
    parent.Fail(key, message);
  }
  void Check(bool condition, const std::string& sub, const std::string& message) const {
    if (!condition) Fail(sub, message);
  }
  double MinYaml() const { return value.min / scale; }
  double MaxYaml() const { return value.max / scale; }
};

// Reads `key` as {min, max} (either may be left out) or as one number (min = max). `def` and
// the result are in SI units; the YAML value is multiplied by `scale`.
RangeField ParseRange(const YamlMap& parent, const std::string& key, UniformRange def,
                      double scale = 1.0) {
  RangeField field{def, parent, key, std::nullopt, scale};
  if (parent.IsMap(key)) {
    field.map = parent.Map(key);
    if (const std::optional<double> v = field.map->GetOptional<double>("min")) {
      field.value.min = *v * scale;
    }
    if (const std::optional<double> v = field.map->GetOptional<double>("max")) {
      field.value.max = *v * scale;
    }
    field.Check(
        field.value.min <= field.value.max, "min",
        "min (" + Num(field.MinYaml()) + ") must not exceed max (" + Num(field.MaxYaml()) + ")");
  } else if (const std::optional<double> v = parent.GetOptional<double>(key)) {
    field.value = {*v * scale, *v * scale};
  }
  return field;
}

Json RangeJson(const UniformRange& r) { return Json{{"min", r.min}, {"max", r.max}}; }

std::string Hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

Eigen::Isometry3d WorldFromCarOnTrack(const Track& track, double s, double d, double yaw) {
  Eigen::Isometry3d pose = track.WorldFromTrack(s, d);
  pose.linear() =
      pose.linear() * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

// The camera of one frame and its ground frame, exactly as labeler.cc defines it.
struct View {
  Eigen::Isometry3d world_from_cam;
  Eigen::Isometry3d cam_from_world;
  Eigen::Vector3d eye;
  Eigen::Vector3d forward;  // optical axis projected on the world x-y plane, unit
  Eigen::Vector3d left;     // z cross forward
};

View MakeView(const Eigen::Isometry3d& world_from_cam) {
  View v;
  v.world_from_cam = world_from_cam;
  v.cam_from_world = world_from_cam.inverse();
  v.eye = world_from_cam.translation();
  Eigen::Vector3d forward = world_from_cam.linear() * Eigen::Vector3d::UnitZ();
  forward.z() = 0.0;
  if (forward.norm() < 1e-9) forward = world_from_cam.linear() * -Eigen::Vector3d::UnitY();
  forward.z() = 0.0;
  v.forward = forward.normalized();
  v.left = Eigen::Vector3d::UnitZ().cross(v.forward);
  return v;
}

// Everything the placement of one car needs.
struct PlaceContext {
  const Track* track;
  const Camera* lens;
  const View* view;
  const std::vector<Eigen::Isometry3d>* placed;  // ego first, then the placed cars
  double length, width, height;                  // car box, m
  double min_gap, image_margin;
  double lipschitz, edge_margin;
};

// The yaw relative to the track at (s, d) that gives relative heading `heading`.
double SolveYaw(const PlaceContext& c, const Eigen::Matrix3d& world_from_track, double heading) {
  const Eigen::Vector3d t = world_from_track.col(0), n = world_from_track.col(1);
  const Eigen::Vector2d a(t.dot(c.view->forward), t.dot(c.view->left));
  const Eigen::Vector2d b(n.dot(c.view->forward), n.dot(c.view->left));
  const Eigen::Vector2d u(std::cos(heading), std::sin(heading));
  // The car's x axis in the ground frame is cos(yaw) a + sin(yaw) b; make it parallel to u.
  double yaw = std::atan2(-Cross(u, a), Cross(u, b));
  if ((std::cos(yaw) * a + std::sin(yaw) * b).dot(u) < 0.0) yaw += kPi;
  return std::remainder(yaw, kTwoPi);
}

// Checks a candidate at (s, d): view, overlap, road. Sets `pose` when accepted.
bool Accept(const PlaceContext& c, double s, double d, double heading, CarOnTrack* pose) {
  const Track& track = *c.track;
  ++g_accept;
  const Eigen::Isometry3d world_from_track = track.WorldFromTrack(s, d);
  const double yaw = SolveYaw(c, world_from_track.linear(), heading);
  Eigen::Isometry3d world_from_car = world_from_track;
  world_from_car.linear() = world_from_track.linear() *
                            Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();

  // In view: the box centre in front, inside the lens model and the (grown) image.
  const Eigen::Vector3d centre = world_from_car * Eigen::Vector3d(0, 0, 0.5 * c.height);
  const Projection proj = c.lens->Project(c.view->cam_from_world * centre);
  ++g_acc_view;
  if (!proj.in_front || !proj.in_model) return false;
  const double m = c.image_margin;
  if (proj.uv.x() < -0.5 - m || proj.uv.x() >= c.lens->width() - 0.5 + m ||
      proj.uv.y() < -0.5 - m || proj.uv.y() >= c.lens->height() - 0.5 + m) {
    return false;
  }
  --g_acc_view; ++g_acc_overlap;
  // Clear of the ego and the cars placed so far.
  for (const Eigen::Isometry3d& other : *c.placed) {
    if (FootprintsOverlap(world_from_car, other, c.length, c.width, 0.5 * c.min_gap)) {
      return false;
    }
  }
  --g_acc_overlap; ++g_acc_road;
  // On the road: a quick bound, then every corner of the footprint.
  const double half = track.half_width();
  const double across =
      0.5 * c.length * std::abs(std::sin(yaw)) + 0.5 * c.width * std::abs(std::cos(yaw));
  if (std::abs(d) + across > half + 0.5) return false;
  for (const double x : {-0.5 * c.length, 0.5 * c.length}) {
    for (const double y : {-0.5 * c.width, 0.5 * c.width}) {
      const TrackCoordinates tc = track.ProjectToTrack(world_from_car * Eigen::Vector3d(x, y, 0));
      if (!(std::abs(tc.d) <= half)) return false;
    }
  }
  --g_acc_road; ++g_ok;
  *pose = {track.WrapS(s), d, yaw};
  return true;
}

// A root of f in [a, b], f(a) and f(b) of opposite signs: the Illinois variant of regula
// falsi, which keeps the bracket and converges superlinearly; stops when the bracket is below
// kRootTolerance or |f| below 1e-12.
template <typename F>
double FindRoot(const F& f, double a, double fa, double b, double fb) {
  int side = 0;
  for (int iteration = 0; iteration < 200 && b - a > kRootTolerance; ++iteration) {
    double x = (a * fb - b * fa) / (fb - fa);
    if (!(x > a && x < b)) x = 0.5 * (a + b);
    const double fx = f(x);
    ++g_root_f; --g_walk_f;
    if (std::abs(fx) < 1e-12) return x;
    if ((fx < 0.0) == (fa < 0.0)) {
      a = x;
      fa = fx;
      if (side == -1) fb *= 0.5;
      side = -1;
    } else {
      b = x;
      fb = fx;
      if (side == 1) fa *= 0.5;
      side = 1;
    }
  }
  return std::abs(fa) < std::abs(fb) ? a : b;
}

// Walks forward from the ego's s at lateral offset d and tries every crossing of the range in
// order. Returns the first accepted pose.
std::optional<CarOnTrack> PlaceCar(const PlaceContext& c, double ego_s, double range,
                                   double heading, double d) {
  const Track& track = *c.track;
  const double window = 2.0 * range + c.length;
  const double s_end = track.closed() ? ego_s + std::min(window, track.length())
                                      : std::min(ego_s + window, track.length() - c.edge_margin);
  const Eigen::Vector3d raise(0, 0, 0.5 * c.height);
  ++g_walks;
  auto f = [&](double s) {
    ++g_walk_f;
    return (track.WorldFromTrack(track.WrapS(s), d) * raise - c.view->eye).norm() - range;
  };
  double s = ego_s;
  double fs = f(s);
  CarOnTrack pose;
  while (s < s_end) {
    const double s_next = std::min(s + std::max(std::abs(fs) / c.lipschitz, kMinScanStep), s_end);
    const double f_next = f(s_next);
    if ((fs < 0.0) != (f_next < 0.0)) {
      ++g_cross;
      const double root = FindRoot(f, s, fs, s_next, f_next);
      if (std::abs(f(root)) < 1e-6 && Accept(c, track.WrapS(root), d, heading, &pose)) {
        return pose;
      }
    }
    s = s_next;
    fs = f_next;
  }
  return std::nullopt;
}

// Largest |d/ds| of the box centre's position over the track and the road band, sampled every
// 0.5 m, with a safety factor (the scan steps by |distance - range| / this).
double EstimateLipschitz(const Track& track, double height) {
  const double step = 0.5;
  const Eigen::Vector3d raise(0, 0, 0.5 * height);
  double worst = 1.0;
  for (const double d : {-track.half_width(), 0.0, track.half_width()}) {
    Eigen::Vector3d prev = track.WorldFromTrack(0.0, d) * raise;
    for (double s = step; s <= track.length(); s += step) {
      const Eigen::Vector3d p = track.WorldFromTrack(s, d) * raise;
      worst = std::max(worst, (p - prev).norm() / step);
      prev = p;
    }
  }
  return std::min(1.25 * worst + 0.05, 50.0);
}

}  // namespace

void RandomFramesLoadOptions::Check() const {
  for (const double v : {car_length, car_width, car_height}) {
    if (!(std::isfinite(v) && v > 0.0)) {
      throw std::invalid_argument("RandomFramesLoadOptions: car dimensions must be positive");
    }
  }
}

std::unique_ptr<RandomFrames> RandomFrames::FromYaml(YamlFile& file,
                                                     const RandomFramesLoadOptions& options) {
  options.Check();
  std::unique_ptr<RandomFrames> out(new RandomFrames());
  out->options_ = options;
  RandomFramesConfig& c = out->config_;
  const YamlMap root = file.Root();

  // Scenes: the files must exist; they are loaded after the configuration is complete.
  const std::vector<YamlMap> scene_maps = root.MapList("scenes");
  root.Check(!scene_maps.empty(), "scenes", "needs at least one scene ({file: path, weight: w})");
  for (const YamlMap& entry : scene_maps) {
    RandomFramesConfig::SceneEntry scene;
    scene.file = entry.Require<std::string>("file");
    scene.path = ResolveRelativeTo(entry.file(), scene.file);
    std::error_code error;
    entry.Check(std::filesystem::is_regular_file(scene.path, error), "file",
                "scene file not found: " + scene.path);
    scene.weight = entry.Get<double>("weight", 1.0);
    entry.Check(scene.weight > 0.0, "weight", "must be positive");
    c.scenes.push_back(scene);
  }
  out->camera_ = ParseCameraRig(root, "camera");

  // Distributions.
  {
    RangeField cars = ParseRange(root, "cars", {double(c.cars_min), double(c.cars_max)});
    const auto is_int = [](double v) { return v == std::floor(v); };
    cars.Check(is_int(cars.value.min), "min", "expected an integer");
    cars.Check(is_int(cars.value.max), "max", "expected an integer");
    cars.Check(cars.value.min >= 0, "min", "must be >= 0");
    cars.Check(cars.value.max <= kMaxCars, "max", "must be <= " + std::to_string(kMaxCars));
    c.cars_min = static_cast<int>(cars.value.min);
    c.cars_max = static_cast<int>(cars.value.max);
  }
  const RangeField range = ParseRange(root, "range_m", c.range_m);
  range.Check(range.value.min > 0.0, "min", "must be positive");
  c.range_m = range.value;
  const RangeField heading = ParseRange(root, "heading_deg", c.heading, kDegToRad);
  heading.Check(heading.value.max - heading.value.min <= kTwoPi * (1 + 1e-12), "max",
                "max - min must not exceed 360");
  c.heading = heading.value;
  c.lateral_m = ParseRange(root, "lateral_m", c.lateral_m).value;
  std::optional<RangeField> ego_d;
  if (const std::optional<YamlMap> ego = root.OptionalMap("ego")) {
    ego_d = ParseRange(*ego, "d_m", c.ego_d_m);
    c.ego_d_m = ego_d->value;
    c.ego_max_attempts = ego->Get<int>("max_attempts", c.ego_max_attempts);
    ego->Check(c.ego_max_attempts >= 1 && c.ego_max_attempts <= kMaxAttempts, "max_attempts",
               "must be in 1.." + std::to_string(kMaxAttempts));
  }
  if (const std::optional<YamlMap> sun = root.OptionalMap("sun")) {
    const RangeField elevation = ParseRange(*sun, "elevation_deg", c.sun_elevation, kDegToRad);
    elevation.Check(elevation.value.min >= -0.5 * kPi * (1 + 1e-12), "min", "must be >= -90");
    elevation.Check(elevation.value.max <= 0.5 * kPi * (1 + 1e-12), "max", "must be <= 90");
    c.sun_elevation = elevation.value;
    const RangeField azimuth = ParseRange(*sun, "azimuth_deg", c.sun_azimuth, kDegToRad);
    azimuth.Check(azimuth.value.max - azimuth.value.min <= kTwoPi * (1 + 1e-12), "max",
                  "max - min must not exceed 360");
    c.sun_azimuth = azimuth.value;
  }
  c.livery_names = root.Get<std::vector<std::string>>("livery", {});
  for (const std::string& name : c.livery_names) {
    try {
      c.liveries.push_back(ParseColor(name));
    } catch (const std::invalid_argument& e) {
      root.Fail("livery", "'" + name + "': " + e.what());
    }
  }
  const RangeField exposure = ParseRange(root, "exposure", c.exposure);
  exposure.Check(exposure.value.min > 0.0, "min", "must be positive");
  c.exposure = exposure.value;
  if (const std::optional<YamlMap> split = root.OptionalMap("split")) {
    c.split_train = split->Get<double>("train", 0.0);
    c.split_val = split->Get<double>("val", 0.0);
    c.split_test = split->Get<double>("test", 0.0);
    for (const char* key : {"train", "val", "test"}) {
      split->Check(split->Get<double>(key, 0.0) >= 0.0, key, "must be >= 0");
    }
    const double sum = c.split_train + c.split_val + c.split_test;
    root.Check(std::abs(sum - 1.0) <= kSplitTolerance, "split",
               "train + val + test must sum to 1, got " + Num(sum));
  }
  c.min_gap_m = root.Get<double>("min_gap_m", c.min_gap_m);
  root.Check(c.min_gap_m >= 0.0, "min_gap_m", "must be >= 0");
  c.max_attempts = root.Get<int>("max_attempts", c.max_attempts);
  root.Check(c.max_attempts >= 1 && c.max_attempts <= kMaxAttempts, "max_attempts",
             "must be in 1.." + std::to_string(kMaxAttempts));
  c.image_margin_px = root.Get<double>("image_margin_px", c.image_margin_px);
  const CameraIntrinsics& in = out->camera_.intrinsics;
  root.Check(c.image_margin_px > -0.5 * std::min(in.width, in.height), "image_margin_px",
             "must be more than minus half the smaller image side");
  file.Finish();

  // Scenes and what the sampler needs of each.
  out->lens_.emplace(in);
  const double half_diagonal = 0.5 * std::hypot(options.car_length, options.car_width);
  const double camera_ahead = std::max(0.0, out->camera_.vehicle_from_cam.translation().x());
  double total_weight = 0.0;
  for (std::size_t i = 0; i < c.scenes.size(); ++i) {
    const RandomFramesConfig::SceneEntry& entry = c.scenes[i];
    out->scenes_.push_back(LoadScene(entry.path));
    out->scene_hashes_.push_back(PurposeId(ReadFile(entry.path)));
    const Track& track = out->scenes_.back().track;
    const std::string scene_name = "scene '" + out->scenes_.back().name + "'";
    SceneBounds b;
    const double band = track.half_width() - 0.5 * options.car_width;
    const auto within_road = [&](const UniformRange& r) {
      return UniformRange{std::max(r.min, -band), std::min(r.max, band)};
    };
    b.lateral = within_road(c.lateral_m);
    const std::string off_road =
        "does not meet the road band |d| <= " + Num(band) + " m of " + scene_name;
    if (!(b.lateral.min <= b.lateral.max)) root.Fail("lateral_m", off_road);
    b.ego_d = within_road(c.ego_d_m);
    if (!(b.ego_d.min <= b.ego_d.max)) {
      if (ego_d) ego_d->parent.Fail("d_m", off_road);
      root.Fail("ego", off_road);
    }
    b.edge_margin = half_diagonal;
    if (track.closed()) {
      b.ego_s = {0.0, track.length()};
    } else {
      b.ego_s = {half_diagonal, track.length() - half_diagonal - camera_ahead - c.range_m.max};
      if (!(b.ego_s.min < b.ego_s.max)) {
        scene_maps[i].Fail("file", "the open track of " + scene_name + " (" + Num(track.length()) +
                                       " m) is too short for range_m.max " + Num(c.range_m.max) +
                                       " m ahead of the ego");
      }
    }
    b.lipschitz = EstimateLipschitz(track, options.car_height);
    out->bounds_.push_back(b);
    total_weight += entry.weight;
    out->cumulative_weight_.push_back(total_weight);
  }
  for (double& w : out->cumulative_weight_) w /= total_weight;
  out->cumulative_weight_.back() = 1.0;
  return out;
}

FramePlan RandomFrames::Plan(std::int64_t frame, std::uint64_t seed) const {
  return Sample(frame, seed).plan;
}

RandomFrame RandomFrames::Sample(std::int64_t frame, std::uint64_t seed) const {
  if (frame < 0) throw std::out_of_range("RandomFrames::Sample: negative frame");
  const std::uint64_t k = static_cast<std::uint64_t>(frame);
  const RandomFramesConfig& c = config_;
  RandomFrame out;
  FramePlan& plan = out.plan;
  plan.frame = frame;
  plan.time_s = 0.0;

  CounterRng scene_rng(seed, k, "scene");
  const double u_scene = scene_rng.Uniform();
  plan.scene = static_cast<int>(
      std::upper_bound(cumulative_weight_.begin(), cumulative_weight_.end() - 1, u_scene) -
      cumulative_weight_.begin());
  const Scene& scene = scenes_[plan.scene];
  const Track& track = scene.track;
  const SceneBounds& b = bounds_[plan.scene];

  // The opponents' targets, fixed over the ego's attempts.
  CounterRng count_rng(seed, k, "cars");
  const int n = c.cars_min + static_cast<int>(count_rng.Below(c.cars_max - c.cars_min + 1));
  std::vector<SampledCar> targets(n);
  std::vector<std::optional<Eigen::Vector3f>> liveries(n);
  for (int i = 0; i < n; ++i) {
    CounterRng rng(seed, k, HashCombine(PurposeId("car"), static_cast<std::uint64_t>(i)));
    targets[i].range_m = rng.Uniform(c.range_m.min, c.range_m.max);
    const double h = std::fmod(rng.Uniform(c.heading.min, c.heading.max), kTwoPi);
    targets[i].heading = h < 0.0 ? h + kTwoPi : h;
    if (targets[i].heading >= kTwoPi) targets[i].heading = 0.0;
    if (!c.liveries.empty()) liveries[i] = c.liveries[rng.Below(c.liveries.size())];
  }

  // Ego attempts: the first that places every opponent, else the one that places the most
  // (the earliest among equals).
  CounterRng ego_rng(seed, k, "ego");
  int best_placed = -1;
  for (int a = 0; a < c.ego_max_attempts && best_placed < n; ++a) {
    CarOnTrack ego;
    ego.s = track.WrapS(ego_rng.Uniform(b.ego_s.min, b.ego_s.max));
    ego.d = ego_rng.Uniform(b.ego_d.min, b.ego_d.max);
    ego.yaw = 0.0;
    const Eigen::Isometry3d world_from_ego = WorldFromCarOnTrack(track, ego.s, ego.d, ego.yaw);
    const View view = MakeView(world_from_ego * camera_.vehicle_from_cam);
    std::vector<Eigen::Isometry3d> placed = {world_from_ego};
    const PlaceContext context{&track,
                               &*lens_,
                               &view,
                               &placed,
                               options_.car_length,
                               options_.car_width,
                               options_.car_height,
                               c.min_gap_m,
                               c.image_margin_px,
                               b.lipschitz,
                               b.edge_margin};
    std::vector<SampledCar> cars = targets;
    std::vector<PlannedCar> planned;
    bool abandoned = false;
    for (int i = 0; i < n; ++i) {
      if (static_cast<int>(planned.size()) + (n - i) <= best_placed) {
        abandoned = true;  // cannot beat the best attempt any more
        break;
      }
      CounterRng rng(seed, k,
                     HashCombine(HashCombine(PurposeId("lateral"), static_cast<std::uint64_t>(i)),
                                 static_cast<std::uint64_t>(a)));
      SampledCar& car = cars[i];
      for (int attempt = 0; attempt < c.max_attempts; ++attempt) {
        car.lateral_m = rng.Uniform(b.lateral.min, b.lateral.max);
        car.attempts = attempt + 1;
        if (const std::optional<CarOnTrack> pose =
                PlaceCar(context, ego.s, car.range_m, car.heading, car.lateral_m)) {
          car.plan_index = static_cast<int>(planned.size());
          planned.push_back({*pose, liveries[i]});
          placed.push_back(WorldFromCarOnTrack(track, pose->s, pose->d, pose->yaw));
          break;
        }
      }
    }
    if (abandoned || static_cast<int>(planned.size()) <= best_placed) continue;
    best_placed = static_cast<int>(planned.size());
    plan.ego = ego;
    plan.cars = std::move(planned);
    out.cars = std::move(cars);
    out.ego_attempt = a + 1;
  }

  CounterRng sun_rng(seed, k, "sun");
  Sun sun = scene.sun;
  sun.elevation = sun_rng.Uniform(c.sun_elevation.min, c.sun_elevation.max);
  sun.azimuth = sun_rng.Uniform(c.sun_azimuth.min, c.sun_azimuth.max);
  plan.sun = sun;
  CounterRng exposure_rng(seed, k, "exposure");
  plan.exposure = exposure_rng.Uniform(c.exposure.min, c.exposure.max);
  CounterRng split_rng(seed, k, "split");
  const double u_split = split_rng.Uniform();
  plan.split = u_split < c.split_train                 ? "train"
               : u_split < c.split_train + c.split_val ? "val"
                                                       : "test";
  return out;
}

std::string RandomFrames::ConfigJson() const {
  const RandomFramesConfig& c = config_;
  Json out;
  out["type"] = "random";
  Json scenes = Json::array();
  for (std::size_t i = 0; i < c.scenes.size(); ++i) {
    scenes.push_back({{"file", c.scenes[i].file},
                      {"name", scenes_[i].name},
                      {"weight", c.scenes[i].weight},
                      {"fnv1a64", Hex64(scene_hashes_[i])}});
  }
  out["scenes"] = scenes;
  out["camera"] = CameraConfigJson(camera_);
  out["car"] = {{"length_m", options_.car_length},
                {"width_m", options_.car_width},
                {"height_m", options_.car_height}};
  out["cars"] = {{"min", c.cars_min}, {"max", c.cars_max}};
  out["range_m"] = RangeJson(c.range_m);
  out["heading"] = RangeJson(c.heading);
  out["lateral_m"] = RangeJson(c.lateral_m);
  out["ego"] = {{"d_m", RangeJson(c.ego_d_m)}, {"max_attempts", c.ego_max_attempts}};
  out["sun"] = {{"elevation", RangeJson(c.sun_elevation)}, {"azimuth", RangeJson(c.sun_azimuth)}};
  Json liveries = Json::array();
  for (std::size_t i = 0; i < c.liveries.size(); ++i) {
    const Eigen::Vector3f& rgb = c.liveries[i];
    liveries.push_back({{"name", c.livery_names[i]}, {"linear_rgb", {rgb.x(), rgb.y(), rgb.z()}}});
  }
  out["livery"] = liveries;
  out["exposure"] = RangeJson(c.exposure);
  out["split"] = {{"train", c.split_train}, {"val", c.split_val}, {"test", c.split_test}};
  out["min_gap_m"] = c.min_gap_m;
  out["max_attempts"] = c.max_attempts;
  out["image_margin_px"] = c.image_margin_px;
  return out.dump();
}

std::unique_ptr<RandomFrames> LoadRandomFrames(const std::string& path,
                                               const RandomFramesLoadOptions& options) {
  YamlFile file = YamlFile::Load(path);
  return RandomFrames::FromYaml(file, options);
}

std::unique_ptr<RandomFrames> LoadRandomFramesFromString(const std::string& text,
                                                         const std::string& name,
                                                         const RandomFramesLoadOptions& options) {
  YamlFile file = YamlFile::FromString(text, name);
  return RandomFrames::FromYaml(file, options);
}

}  // namespace sparksim
