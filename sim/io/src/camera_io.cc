#include "sparksim/io/camera_io.h"
#include "sparksim/core/file_util.h"
#include "sparksim/geometry/option_error.h"

#include <cmath>
#include <filesystem>
#include <numbers>
#include <stdexcept>

namespace sparksim {

Eigen::Matrix3d VehicleFromCamRotation(double yaw, double pitch, double roll) {
  Eigen::Matrix3d looking_ahead;
  // Columns: camera x, y, z axes expressed in the vehicle frame.
  looking_ahead << 0, 0, 1,  //
      -1, 0, 0,              //
      0, -1, 0;
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  return turn * looking_ahead;
}

namespace {

Eigen::Isometry3d ParseMount(const YamlMap& mount) {
  const std::vector<double> t = mount.Get<std::vector<double>>("translation", {0, 0, 0});
  mount.Check(t.size() == 3, "translation", "expected [x, y, z]");
  Eigen::Isometry3d vehicle_from_cam = Eigen::Isometry3d::Identity();
  vehicle_from_cam.linear() =
      VehicleFromCamRotation(mount.GetAngleDeg("yaw_deg", 0.0), mount.GetAngleDeg("pitch_deg", 0.0),
                             mount.GetAngleDeg("roll_deg", 0.0));
  vehicle_from_cam.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return vehicle_from_cam;
}

template <std::size_t N>
void GetArray(const YamlMap& map, const std::string& key, std::array<double, N>& out) {
  if (!map.Has(key)) return;
  const std::vector<double> v = map.Get<std::vector<double>>(key, {});
  map.Check(v.size() == N, key, "expected " + std::to_string(N) + " values");
  std::copy(v.begin(), v.end(), out.begin());
}

SensorOptions ParseSensor(const YamlMap& parent) {
  if (!parent.IsMap("sensor")) {
    try {
      return SensorPreset(parent.Get<std::string>("sensor", "ideal"));
    } catch (const OptionError& e) {
      parent.Fail("sensor", e.message());
    }
  }
  const YamlMap map = parent.Map("sensor");
  SensorOptions o;
  try {
    o = SensorPreset(map.Get<std::string>("preset", "ideal"));
  } catch (const OptionError& e) {
    map.Fail("preset", e.message());
  }
  if (o.ideal) {
    for (const std::string& key : map.Keys()) {
      map.Check(key == "preset", key, "the ideal sensor has no parameters (start from preset: "
                                      "imx728_like)");
    }
    return o;
  }
  o.photosites_per_pixel = map.Get<int>("photosites_per_pixel", o.photosites_per_pixel);
  o.corner_illumination = map.Get<double>("corner_illumination", o.corner_illumination);
  GetArray(map, "lateral_ca_px", o.lateral_ca_px);
  o.psf_sigma_px = map.Get<double>("psf_sigma_px", o.psf_sigma_px);
  o.full_well_e = map.Get<double>("full_well_e", o.full_well_e);
  o.saturation = map.Get<double>("saturation", o.saturation);
  GetArray(map, "sensitivity", o.sensitivity);
  o.prnu = map.Get<double>("prnu", o.prnu);
  o.dark_e = map.Get<double>("dark_e", o.dark_e);
  o.dsnu_e = map.Get<double>("dsnu_e", o.dsnu_e);
  o.read_noise_e = map.Get<double>("read_noise_e", o.read_noise_e);
  o.shot_noise = map.Get<bool>("shot_noise", o.shot_noise);
  o.adc_bits = map.Get<int>("adc_bits", o.adc_bits);
  o.black_level = map.Get<int>("black_level", o.black_level);
  const int pattern_seed = map.Get<int>("pattern_seed", static_cast<int>(o.pattern_seed));
  map.Check(pattern_seed >= 0, "pattern_seed", "must be non-negative");
  o.pattern_seed = static_cast<std::uint64_t>(pattern_seed);
  GetArray(map, "white_balance", o.white_balance);
  try {
    o.demosaic = ParseDemosaic(map.Get<std::string>("demosaic", DemosaicName(o.demosaic)));
  } catch (const std::invalid_argument& e) {
    map.Fail("demosaic", e.what());
  }
  o.auto_exposure = map.Get<bool>("auto_exposure", o.auto_exposure);
  o.ae_target = map.Get<double>("ae_target", o.ae_target);
  o.ae_min_gain = map.Get<double>("ae_min_gain", o.ae_min_gain);
  o.ae_max_gain = map.Get<double>("ae_max_gain", o.ae_max_gain);
  try {
    o.tone = ParseTone(map.Get<std::string>("tone", ToneName(o.tone)));
  } catch (const std::invalid_argument& e) {
    map.Fail("tone", e.what());
  }
  try {
    o.Check();
  } catch (const OptionError& e) {
    map.Fail(e.key(), e.message());
  }
  return o;
}

}  // namespace

CameraConfig ParseCamera(const YamlMap& map) {
  CameraConfig config;
  CameraIntrinsics& in = config.intrinsics;
  config.name = map.Get<std::string>("name", config.name);
  in.width = map.Get<int>("width", in.width);
  map.Check(in.width > 0, "width", "must be positive");
  in.height = map.Get<int>("height", in.height);
  map.Check(in.height > 0, "height", "must be positive");

  const bool has_focal = map.Has("fx") || map.Has("fy");
  if (map.Has("hfov_deg")) {
    map.Check(!has_focal, "hfov_deg", "give either hfov_deg or fx/fy, not both");
    const double hfov = map.GetAngleDeg("hfov_deg", 70.0);
    map.Check(hfov > 0.0 && hfov < std::numbers::pi, "hfov_deg", "must be in (0, 180)");
    in.fx = in.fy = 0.5 * in.width / std::tan(0.5 * hfov);
  } else {
    in.fx = map.Get<double>("fx", in.fx);
    in.fy = map.Get<double>("fy", in.fy);
  }
  map.Check(in.fx > 0.0, "fx", "must be positive");
  map.Check(in.fy > 0.0, "fy", "must be positive");
  in.cx = map.Get<double>("cx", 0.5 * (in.width - 1));
  in.cy = map.Get<double>("cy", 0.5 * (in.height - 1));
  in.dist = map.Get<std::vector<double>>("distortion", {});
  const std::size_t n = in.dist.size();
  map.Check(
      n == 0 || n == 4 || n == 5 || n == 8, "distortion",
      "needs 0, 4, 5 or 8 coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got " + std::to_string(n));

  if (const std::optional<YamlMap> mount = map.OptionalMap("vehicle_from_cam")) {
    config.vehicle_from_cam = ParseMount(*mount);
  } else {
    config.vehicle_from_cam.linear() = VehicleFromCamRotation(0.0, 0.0, 0.0);
  }
  if (const std::optional<YamlMap> shutter = map.OptionalMap("shutter")) {
    Shutter& s = config.shutter;
    s.exposure_s = 1e-3 * shutter->Get<double>("exposure_ms", 0.0);
    shutter->Check(s.exposure_s >= 0.0 && s.exposure_s <= 1.0, "exposure_ms",
                   "must be within [0, 1000] ms");
    s.readout_s = 1e-3 * shutter->Get<double>("readout_ms", 0.0);
    shutter->Check(s.readout_s >= 0.0 && s.readout_s <= 1.0, "readout_ms",
                   "must be within [0, 1000] ms");
    const std::string timestamp = shutter->Get<std::string>("timestamp", "middle");
    try {
      s.timestamp = ParseShutterTimestamp(timestamp);
    } catch (const std::invalid_argument& e) {
      shutter->Fail("timestamp", e.what());
    }
  }
  config.sensor = ParseSensor(map);
  try {
    in.Check();
  } catch (const std::invalid_argument& e) {
    map.Fail("", e.what());
  }
  return config;
}

CameraConfig LoadCameraYaml(const std::string& path) {
  YamlFile file = YamlFile::Load(path);
  CameraConfig config = ParseCamera(file.Root());
  file.Finish();
  return config;
}

CameraConfig ParseCameraRig(const YamlMap& parent, const std::string& key) {
  if (!parent.IsMap(key)) {
    return LoadCameraYaml(ResolveRelativeTo(parent.file(), parent.Require<std::string>(key)));
  }
  const YamlMap rig = parent.Map(key);
  CameraConfig config =
      LoadCameraYaml(ResolveRelativeTo(rig.file(), rig.Require<std::string>("file")));
  if (const std::optional<YamlMap> mount = rig.OptionalMap("vehicle_from_cam")) {
    config.vehicle_from_cam = ParseMount(*mount);
  }
  return config;
}

nlohmann::ordered_json CameraConfigJson(const CameraConfig& camera) {
  using Json = nlohmann::ordered_json;
  const CameraIntrinsics& in = camera.intrinsics;
  Json mount = Json::array();
  for (int r = 0; r < 4; ++r) {
    Json row = Json::array();
    for (int c = 0; c < 4; ++c) row.push_back(camera.vehicle_from_cam.matrix()(r, c));
    mount.push_back(row);
  }
  Json out = {{"name", camera.name}, {"width", in.width}, {"height", in.height},
              {"fx", in.fx},         {"fy", in.fy},       {"cx", in.cx},
              {"cy", in.cy},         {"dist", in.dist},   {"vehicle_from_cam", mount}};
  if (!camera.shutter.still()) {
    out["shutter"] = {{"exposure_s", camera.shutter.exposure_s},
                      {"readout_s", camera.shutter.readout_s},
                      {"timestamp", ShutterTimestampName(camera.shutter.timestamp)}};
  }
  if (!camera.sensor.ideal) out["sensor"] = SensorOptionsJson(camera.sensor);
  return out;
}

nlohmann::ordered_json SensorOptionsJson(const SensorOptions& o) {
  if (o.ideal) return {{"preset", "ideal"}};
  return {{"preset", o.preset},
          {"photosites_per_pixel", o.photosites_per_pixel},
          {"corner_illumination", o.corner_illumination},
          {"lateral_ca_px", o.lateral_ca_px},
          {"psf_sigma_px", o.psf_sigma_px},
          {"full_well_e", o.full_well_e},
          {"saturation", o.saturation},
          {"sensitivity", o.sensitivity},
          {"prnu", o.prnu},
          {"dark_e", o.dark_e},
          {"dsnu_e", o.dsnu_e},
          {"read_noise_e", o.read_noise_e},
          {"shot_noise", o.shot_noise},
          {"adc_bits", o.adc_bits},
          {"black_level", o.black_level},
          {"pattern_seed", o.pattern_seed},
          {"white_balance", o.white_balance},
          {"demosaic", DemosaicName(o.demosaic)},
          {"auto_exposure", o.auto_exposure},
          {"ae_target", o.ae_target},
          {"ae_min_gain", o.ae_min_gain},
          {"ae_max_gain", o.ae_max_gain},
          {"tone", ToneName(o.tone)}};
}

}  // namespace sparksim
