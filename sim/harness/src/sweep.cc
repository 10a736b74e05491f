#include "sparksim/harness/sweep.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numbers>
#include <optional>

#include "sparksim/asset/asset.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/interrupt.h"
#include "sparksim/core/progress.h"
#include "sparksim/core/yaml_reader.h"
#include "sparksim/dataset/layout.h"
#include "sparksim/detector/keypoint_accuracy.h"
#include "sparksim/geometry/random.h"
#include "sparksim/harness/detector_config.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/io/image_io.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/stage.h"

namespace sparksim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> Axis(const YamlMap& map, const std::string& key,
                         const std::vector<double>& default_value) {
  if (!map.Has(key)) return default_value;
  if (map.IsMap(key)) {
    const YamlMap a = map.Map(key);
    const double from = a.Require<double>("from"), to = a.Require<double>("to");
    const double step = a.Require<double>("step");
    a.Check(step > 0.0 && std::isfinite(step), "step", "must be positive");
    a.Check(to >= from, "to", "must be >= from");
    a.Check((to - from) / step <= 1e5, "step", "too many values (at most 100000)");
    std::vector<double> values;
    for (int i = 0;; ++i) {
      const double v = from + i * step;
      if (v > to + 1e-9) break;
      values.push_back(v);
    }
    return values;
  }
  const std::vector<double> values = map.Get<std::vector<double>>(key, {});
  map.Check(!values.empty(), key, "needs at least one value");
  for (double v : values) map.Check(std::isfinite(v), key, "values must be finite");
  return values;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = p * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  if (i + 1 >= v.size()) return v.back();
  return v[i] + (pos - i) * (v[i + 1] - v[i]);
}

struct Variant {
  double noise_px, t_vis, focal_error, distortion_error;
  PnpMethod pnp;
  PnpOptions::RowTime row_time = PnpOptions::RowTime::kOff;
};

std::string Number(double v) {
  if (std::isnan(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

}  // namespace

SweepConfig LoadSweep(const std::string& path) {
  YamlFile file = YamlFile::Load(path);
  YamlMap root = file.Root();
  SweepConfig c;
  c.name = root.Get<std::string>("name", std::filesystem::path(path).stem().string());
  c.scene_path = ResolveRelativeTo(path, root.Require<std::string>("scene"));
  if (const std::optional<YamlMap> ego = root.OptionalMap("ego")) {
    c.ego_s = ego->Get<double>("s", c.ego_s);
    c.ego_d = ego->Get<double>("d", c.ego_d);
  }
  c.range_m = Axis(root, "range_m", [] {
    std::vector<double> r;
    for (int i = 1; i <= 24; ++i) r.push_back(5.0 * i);
    return r;
  }());
  for (double r : c.range_m) root.Check(r > 0.0, "range_m", "ranges must be positive");
  c.heading_deg = Axis(root, "heading_deg", [] {
    std::vector<double> h;
    for (int i = 0; i < 24; ++i) h.push_back(15.0 * i);
    return h;
  }());
  c.lateral_m = Axis(root, "lateral_m", {2.0});
  const std::string detector = root.Get<std::string>("detector", "exact");
  try {
    if (detector.rfind("onnx:", 0) == 0) {
      c.network = ResolveRelativeTo(path, ParseDetectorSpec(detector, "detector").argument);
      c.network_options = ResolveNetworkOptions(c.network, {}, "detector");
      c.render.spp = root.Get<int>("spp", c.render.spp);
      c.render.edge_spp = root.Get<int>("edge_spp", c.render.edge_spp);
      try {
        c.render.Check();
      } catch (const std::invalid_argument& e) {
        root.Fail("edge_spp", e.what());
      }
    } else {
      c.base = LoadOracleOptions(ResolveOraclePreset(detector, path));
    }
  } catch (const InputError& e) {
    if (e.line() > 0) throw;  // an error inside the oracle file names that file
    root.Fail("detector", e.what());
  }
  root.Check(c.network.empty() || !root.Has("noise_px"), "noise_px",
             "a network makes its own keypoint errors: noise_px is for an oracle detector");
  c.noise_px = Axis(root, "noise_px", {});
  for (double n : c.noise_px) root.Check(n >= 0.0, "noise_px", "noise must be >= 0");
  c.t_vis = Axis(root, "t_vis", {0.5});
  for (double t : c.t_vis) root.Check(t >= 0.0 && t <= 1.0, "t_vis", "must be in [0, 1]");
  for (const std::string& m : root.Get<std::vector<std::string>>("pnp", {"sqpnp"})) {
    const std::optional<PnpMethod> method = ParsePnpMethod(m);
    root.Check(method.has_value(), "pnp", "'" + m + "' is not sqpnp, epnp, iterative or ransac");
    c.pnp.push_back(*method);
  }
  root.Check(!c.pnp.empty(), "pnp", "needs at least one method");
  c.focal_error = Axis(root, "focal_error", {0.0});
  c.distortion_error = Axis(root, "distortion_error", {0.0});
  for (double e : c.focal_error)
    root.Check(e > -0.5 && e < 0.5, "focal_error", "must be in (-0.5, 0.5)");
  c.repeats = root.Get<int>("repeats", c.repeats);
  root.Check(c.repeats >= 1 && c.repeats <= 100000, "repeats", "must be in [1, 100000]");
  c.seed = static_cast<std::uint64_t>(root.Get<int>("seed", 1));
  c.camera = ParseCameraRig(root, "camera");
  for (const char* key : {"ego_speed_mps", "ego_yaw_rate_deg_s", "relative_speed_mps",
                          "readout_ms", "pnp_row_time"}) {
    c.motion |= root.Has(key);
  }
  c.ego_speed_mps = Axis(root, "ego_speed_mps", c.ego_speed_mps);
  for (double v : c.ego_speed_mps) {
    root.Check(v >= 0.0 && v <= 150.0, "ego_speed_mps", "must be in [0, 150]");
  }
  c.ego_yaw_rate_deg_s = Axis(root, "ego_yaw_rate_deg_s", c.ego_yaw_rate_deg_s);
  for (double v : c.ego_yaw_rate_deg_s) {
    root.Check(std::abs(v) <= 180.0, "ego_yaw_rate_deg_s", "must be within +-180");
  }
  c.relative_speed_mps = Axis(root, "relative_speed_mps", c.relative_speed_mps);
  for (double v : c.relative_speed_mps) {
    root.Check(std::abs(v) <= 100.0, "relative_speed_mps", "must be within +-100");
  }
  c.readout_ms = Axis(root, "readout_ms", {1e3 * c.camera.shutter.readout_s});
  for (double v : c.readout_ms) {
    root.Check(v >= 0.0 && v <= 1000.0, "readout_ms", "must be within [0, 1000]");
  }
  if (root.Has("pnp_row_time")) {
    c.pnp_row_time.clear();
    for (const std::string& b : root.Get<std::vector<std::string>>("pnp_row_time", {})) {
      const std::optional<PnpOptions::RowTime> mode = ParseRowTime(b);
      root.Check(mode.has_value(), "pnp_row_time", "'" + b + "' is not off, rotation or full");
      c.pnp_row_time.push_back(*mode);
    }
    root.Check(!c.pnp_row_time.empty(), "pnp_row_time", "needs at least one value");
  }
  file.Finish();
  return c;
}

namespace {

struct Geometry {
  double range, heading, lateral;
  double ego_speed = 0, ego_yaw_rate = 0, relative_speed = 0;
  int readout = 0;  // index into the config's readout_ms
};

// The detector variants (noise, t_vis, PnP method, calibration error), in axis order.
std::vector<Variant> MakeVariants(const SweepConfig& c) {
  std::vector<Variant> variants;
  const std::vector<double> noises =
      c.noise_px.empty() ? std::vector<double>{c.base.pixel_sigma_px} : c.noise_px;
  for (double noise : noises)
    for (double t_vis : c.t_vis)
      for (PnpMethod pnp : c.pnp)
        for (double f : c.focal_error)
          for (double k : c.distortion_error)
            for (PnpOptions::RowTime row_time : c.pnp_row_time)
              variants.push_back({noise, t_vis, f, k, pnp, row_time});
  return variants;
}

// A variant's PnP, on the camera it believes in (the calibration errors applied).
PnpEstimator MakeEstimator(const SweepConfig& c, const CarModel& model, const Variant& v) {
  CameraIntrinsics believed = c.camera.intrinsics;
  believed.fx *= 1.0 + v.focal_error;
  believed.fy *= 1.0 + v.focal_error;
  for (std::size_t i = 0; i < believed.dist.size(); ++i) {
    if (i == 0 || i == 1 || i == 4) believed.dist[i] *= 1.0 + v.distortion_error;
  }
  PnpOptions p;
  p.method = v.pnp;
  p.t_vis = v.t_vis;
  p.row_time = v.row_time;
  return PnpEstimator(believed, c.camera.vehicle_from_cam, model, p);
}

// A cell's statistics from its repeats' best detections.
void Summarise(const std::vector<std::optional<Detection3D>>& best, const CarLabel& truth,
               const Eigen::Isometry3d& vehicle_from_cam, SweepCell& cell) {
  const Eigen::Isometry3d ego_from_car = vehicle_from_cam * truth.cam_from_car;
  const double true_yaw = std::atan2(ego_from_car.linear()(1, 0), ego_from_car.linear()(0, 0));
  std::vector<double> t, depth, lateral, yaw;
  for (const std::optional<Detection3D>& b : best) {
    if (!b) continue;
    const Eigen::Vector3d dt = b->cam_from_car.translation() - truth.cam_from_car.translation();
    t.push_back((b->position_ego - ego_from_car.translation()).head<2>().norm());
    depth.push_back(std::abs(dt.z()));
    lateral.push_back(std::abs(dt.x()));
    yaw.push_back(std::abs(std::remainder(b->yaw_ego - true_yaw, 2.0 * std::numbers::pi)) / kDeg);
  }
  cell.detected = static_cast<int>(t.size());
  cell.detection_rate = static_cast<double>(cell.detected) / cell.repeats;
  cell.translation_median = Percentile(t, 0.5);
  cell.translation_p90 = Percentile(t, 0.9);
  cell.depth_median = Percentile(depth, 0.5);
  cell.depth_p90 = Percentile(depth, 0.9);
  cell.lateral_median = Percentile(lateral, 0.5);
  cell.lateral_p90 = Percentile(lateral, 0.9);
  cell.yaw_median_deg = Percentile(yaw, 0.5);
  cell.yaw_p90_deg = Percentile(yaw, 0.9);
}

// The sweep's work: the scene's stages, the frame pipeline, the detectors.
class SweepRun {
 public:
  SweepRun(const SweepConfig& c, const SweepOptions& options)
      : c_(c),
        options_(options),
        car_(LoadCarAsset(options.asset)),
        model_(CarModelFromAsset(car_)),
        variants_(MakeVariants(c)),
        stages_({LoadScene(c.scene_path)}, car_) {
    // A pipeline per readout (the camera's shutter differs).
    for (double readout : c.readout_ms) {
      CameraConfig camera = c.camera;
      camera.shutter.readout_s = 1e-3 * readout;
      pipelines_.push_back(std::make_unique<FramePipeline>(car_, camera, FrameOptionsOf(c)));
    }
    for (const Variant& v : variants_) {
      OracleOptions o = c.base;
      o.pixel_sigma_px = v.noise_px;
      oracles_.emplace_back(o);
      estimators_.push_back(MakeEstimator(c, model_, v));
    }
    if (!c.network.empty()) {
      // Fail on a bad model before any cell runs.
      networks_.local() = LoadNetwork(c.network, c.network_options);
    }
  }

  const std::vector<Variant>& variants() const { return variants_; }

  // Geometry cell g: its frame made (rendered once per repeat for a network) and every variant
  // run on it, into cells[0 .. variants).
  void RunCell(std::size_t g, const Geometry& geo, SweepCell* cells) {
    ThrowIfInterrupted();
    Stage& stage = stages_.Local(0);
    const FramePlan plan = SweepCellPlan(c_, car_.dims, g, geo.range, geo.heading, geo.lateral,
                                         geo.ego_speed, geo.ego_yaw_rate, geo.relative_speed);
    const FramePipeline& pipeline = *pipelines_.at(static_cast<std::size_t>(geo.readout));
    const PlacedFrame placed = pipeline.Place(stage, plan);
    Frame frame;
    std::vector<std::vector<KeypointDetection>> rendered;  // a network's, per repeat
    std::optional<CarLabel> truth;
    const int renders = c_.network.empty() ? 1 : c_.repeats;
    for (int r = 0; r < renders; ++r) {
      pipeline.Shoot(stage, plan, placed, SweepRepeatSeed(c_.seed, r), 0, frame);
      if (!truth) truth = frame.labels.cars.at(0);
      if (c_.network.empty()) break;
      if (!options_.frames_dir.empty()) SaveFrame(g, r, frame);
      rendered.push_back(Detect(frame, *truth));
    }
    for (std::size_t v = 0; v < variants_.size(); ++v) {
      SweepCell& cell = cells[v];
      cell.range_m = geo.range;
      cell.heading_deg = geo.heading;
      cell.lateral_m = geo.lateral;
      cell.noise_px = variants_[v].noise_px;
      cell.t_vis = variants_[v].t_vis;
      cell.pnp = variants_[v].pnp;
      cell.focal_error = variants_[v].focal_error;
      cell.distortion_error = variants_[v].distortion_error;
      cell.pnp_row_time = variants_[v].row_time;
      cell.ego_speed_mps = geo.ego_speed;
      cell.ego_yaw_rate_deg_s = geo.ego_yaw_rate;
      cell.relative_speed_mps = geo.relative_speed;
      cell.readout_ms = c_.readout_ms.at(static_cast<std::size_t>(geo.readout));
      cell.visible_keypoints = truth->num_visible;
      cell.repeats = c_.repeats;
      std::vector<std::optional<Detection3D>> best(static_cast<std::size_t>(c_.repeats));
      for (int r = 0; r < c_.repeats; ++r) {
        const std::vector<KeypointDetection> keypoints =
            c_.network.empty() ? oracles_[v].Detect(frame.labels, SweepRepeatSeed(c_.seed, r))
                               : rendered[static_cast<std::size_t>(r)];
        for (const KeypointDetection& k : keypoints) {
          if (c_.network.empty() && k.source_id != truth->id) continue;
          const PoseEstimate e = estimators_[v].Estimate(k, frame.labels.camera_motion);
          std::optional<Detection3D>& b = best[static_cast<std::size_t>(r)];
          if (e.status == PoseStatus::kOk && (!b || e.detection.score > b->score)) {
            b = e.detection;
          }
        }
      }
      Summarise(best, *truth, c_.camera.vehicle_from_cam, cell);
    }
  }

 private:
  static FrameOptions FrameOptionsOf(const SweepConfig& c) {
    FrameOptions o;
    o.render = c.render;
    o.images = !c.network.empty();
    // Checked before the pipeline allocates the camera's ray table.
    if (o.images) {
      CheckImageMemory({c.camera.intrinsics}, tbb::this_task_arena::max_concurrency(), "camera",
                       c.camera.sensor);
    }
    return o;
  }

  // The network's detections of the car: those whose box it finds as KeypointAccuracy counts.
  std::vector<KeypointDetection> Detect(const Frame& frame, const CarLabel& truth) {
    std::unique_ptr<OnnxYoloPose>& net = networks_.local();
    if (!net) net = LoadNetwork(c_.network, c_.network_options);
    const Image<std::uint8_t>& rgb = frame.image.rgb;
    const cv::Mat image(rgb.height, rgb.width, CV_8UC3, const_cast<std::uint8_t*>(rgb.data.data()));
    std::vector<KeypointDetection> found;
    const double min_iou = KeypointAccuracyOptions{}.min_iou;
    for (KeypointDetection& k : net->Detect(image)) {
      if (BoxIou(k.box, truth.box2d) >= min_iou) found.push_back(k);
    }
    return found;
  }

  void SaveFrame(std::size_t g, int r, const Frame& frame) const {
    const std::string dir =
        (std::filesystem::path(options_.frames_dir) /
         (FrameName(static_cast<std::int64_t>(g), 0) + "_r" + std::to_string(r)))
            .string();
    ImageWriteOptions write;
    write.description = frame.image_description;
    WriteImage(dir + "/rgb.jpg", frame.image.rgb, write);
    WriteTextAtomically(dir + "/labels.json", FrameLabelsToJson(frame.labels));
  }

  const SweepConfig& c_;
  const SweepOptions& options_;
  const CarAsset car_;
  const CarModel model_;
  const std::vector<Variant> variants_;
  std::vector<OracleKeypoints> oracles_;
  std::vector<PnpEstimator> estimators_;
  StagePool stages_;  // a stage per thread (each moves its own cars)
  std::vector<std::unique_ptr<FramePipeline>> pipelines_;  // per readout_ms
  tbb::enumerable_thread_specific<std::unique_ptr<OnnxYoloPose>> networks_;
};

}  // namespace

std::uint64_t SweepRepeatSeed(std::uint64_t seed, int repeat) {
  return HashCombine(seed, static_cast<std::uint64_t>(repeat));
}

FramePlan SweepCellPlan(const SweepConfig& c, const CarDimensions& car, std::int64_t cell,
                        double range_m, double heading_deg, double lateral_m,
                        double ego_speed_mps, double ego_yaw_rate_deg_s,
                        double relative_speed_mps) {
  // The box centre `range` from the camera: along the track by the remaining distance.
  const Eigen::Vector3d mount = c.camera.vehicle_from_cam.translation();
  const double dy = lateral_m - mount.y(), dz = 0.5 * car.height - mount.z();
  const double along = std::sqrt(std::max(0.0, range_m * range_m - dy * dy - dz * dz));
  FramePlan plan;
  plan.frame = cell;
  plan.ego = {c.ego_s, c.ego_d, 0.0};
  const CarOnTrack car_pose{c.ego_s + mount.x() + along, c.ego_d + lateral_m, heading_deg * kDeg};
  plan.cars = {PlannedCar{car_pose, std::nullopt, CarOnTrackRate{}}};
  if (c.motion) {
    plan.ego_rate = {ego_speed_mps, 0.0, ego_yaw_rate_deg_s * kDeg};
    plan.cars[0].rate = {ego_speed_mps + relative_speed_mps, 0.0, 0.0};
  }
  return plan;
}

SweepResult RunSweep(const SweepConfig& c, const SweepOptions& options) {
  std::optional<tbb::global_control> limit;
  if (options.threads > 0) {
    limit.emplace(tbb::global_control::max_allowed_parallelism, options.threads);
  }
  SweepRun run(c, options);
  std::vector<Geometry> geometry;
  for (double r : c.range_m)
    for (double h : c.heading_deg)
      for (double l : c.lateral_m)
        for (double speed : c.ego_speed_mps)
          for (double yaw_rate : c.ego_yaw_rate_deg_s)
            for (double relative : c.relative_speed_mps)
              for (std::size_t k = 0; k < c.readout_ms.size(); ++k) {
                geometry.push_back({r, h, l, speed, yaw_rate, relative, static_cast<int>(k)});
              }
  const std::size_t num_variants = run.variants().size();
  SweepResult result;
  result.motion = c.motion;
  result.cells.resize(geometry.size() * num_variants);
  result.pose_evaluations =
      static_cast<std::int64_t>(result.cells.size()) * static_cast<std::int64_t>(c.repeats);
  // Each cell's own parallel work (rendering) is isolated, so that a waiting thread never takes
  // up another cell on the stage it is using.
  const ProgressTask progress(options.progress, "sweep",
                              static_cast<std::int64_t>(geometry.size()));
  tbb::parallel_for(std::size_t{0}, geometry.size(), [&](std::size_t g) {
    tbb::this_task_arena::isolate(
        [&] { run.RunCell(g, geometry[g], &result.cells[g * num_variants]); });
    progress.Add();
  });
  return result;
}

std::string SweepCsvHeader(bool motion) {
  return std::string(
             "range_m,heading_deg,lateral_m,noise_px,t_vis,pnp,focal_error,distortion_error,"
             "visible_keypoints,repeats,detected,detection_rate,translation_median_m,"
             "translation_p90_m,depth_median_m,depth_p90_m,lateral_median_m,lateral_p90_m,"
             "yaw_median_deg,yaw_p90_deg") +
         (motion ? ",ego_speed_mps,ego_yaw_rate_deg_s,relative_speed_mps,readout_ms,pnp_row_time"
                 : "");
}

std::string SweepCsv(const SweepResult& result) {
  std::string csv = SweepCsvHeader(result.motion) + "\n";
  for (const SweepCell& c : result.cells) {
    const std::string fields[] = {Number(c.range_m),
                                  Number(c.heading_deg),
                                  Number(c.lateral_m),
                                  Number(c.noise_px),
                                  Number(c.t_vis),
                                  std::string(PnpMethodName(c.pnp)),
                                  Number(c.focal_error),
                                  Number(c.distortion_error),
                                  std::to_string(c.visible_keypoints),
                                  std::to_string(c.repeats),
                                  std::to_string(c.detected),
                                  Number(c.detection_rate),
                                  Number(c.translation_median),
                                  Number(c.translation_p90),
                                  Number(c.depth_median),
                                  Number(c.depth_p90),
                                  Number(c.lateral_median),
                                  Number(c.lateral_p90),
                                  Number(c.yaw_median_deg),
                                  Number(c.yaw_p90_deg)};
    for (std::size_t i = 0; i < std::size(fields); ++i) {
      csv += fields[i];
      csv += i + 1 < std::size(fields) ? ',' : '\n';
    }
    if (result.motion) {
      csv.back() = ',';
      csv += Number(c.ego_speed_mps) + ',' + Number(c.ego_yaw_rate_deg_s) + ',' +
             Number(c.relative_speed_mps) + ',' + Number(c.readout_ms) + ',' +
             std::string(RowTimeName(c.pnp_row_time)) + '\n';
    }
  }
  return csv;
}

}  // namespace sparksim
