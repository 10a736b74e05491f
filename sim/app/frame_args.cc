#include "frame_args.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "sparksim/error.h"

namespace sparksim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// "s=80,d=-2,yaw_deg=5" -> {s: 80, d: -2, yaw_deg: 5}; every key must be one of `allowed`.
std::map<std::string, std::string> ParseKeyValues(const std::string& text,
                                                  const std::string& option,
                                                  const std::vector<std::string>& allowed) {
  std::map<std::string, std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    CheckInput(eq != std::string::npos, "", 0, option, "expected key=value in '" + item + "'");
    const std::string key = item.substr(0, eq);
    CheckInput(std::find(allowed.begin(), allowed.end(), key) != allowed.end(), "", 0,
               option + " " + key, "unknown key (expected one of s, d, yaw_deg, livery)");
    out[key] = item.substr(eq + 1);
  }
  return out;
}

double NumberOf(const std::map<std::string, std::string>& kv, const std::string& key,
                double fallback, const std::string& option) {
  const auto it = kv.find(key);
  if (it == kv.end()) return fallback;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used == it->second.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw InputError("", 0, option + " " + key, "expected a number, got '" + it->second + "'");
}

}  // namespace

void AddFrameOptions(CLI::App& cmd, FrameArgs& args) {
  cmd.add_option("--scene", args.scene, "Scene YAML (scenes/)")->required();
  cmd.add_option("--camera", args.camera, "Camera YAML")->capture_default_str();
  cmd.add_option("--asset", args.asset, "Car asset (glTF or assimp + keypoints.yaml)")
      ->capture_default_str();
  cmd.add_option("--ego", args.ego, "Ego car in track coordinates: s=M,d=M[,yaw_deg=D]")
      ->capture_default_str();
  cmd.add_option("--car", args.cars,
                 "An opponent: s=M,d=M[,yaw_deg=D][,livery=COLOUR] (repeat for more cars)");
}

Frame BuildFrame(const FrameArgs& args) {
  Frame frame;
  frame.camera = LoadCameraYaml(args.camera);
  frame.stage = std::make_unique<Stage>(LoadScene(args.scene), LoadCarAsset(args.asset));
  const Stage& stage = *frame.stage;

  const auto ego = ParseKeyValues(args.ego, "--ego", {"s", "d", "yaw_deg"});
  frame.ego.s = NumberOf(ego, "s", 0.0, "--ego");
  frame.ego.d = NumberOf(ego, "d", 0.0, "--ego");
  frame.ego.yaw = NumberOf(ego, "yaw_deg", 0.0, "--ego") * kDegToRad;
  try {
    frame.world_from_ego = stage.WorldFromCarOnTrack(frame.ego.s, frame.ego.d, frame.ego.yaw);
  } catch (const std::out_of_range& e) {
    throw InputError("", 0, "--ego s", std::string("outside the track: ") + e.what());
  }
  frame.world_from_cam = frame.world_from_ego * frame.camera.vehicle_from_cam;
  for (const std::string& text : args.cars) {
    const auto kv = ParseKeyValues(text, "--car", {"s", "d", "yaw_deg", "livery"});
    CheckInput(kv.count("s") == 1, "", 0, "--car s", "required");
    CarPlacement car;
    try {
      car.world_from_car = stage.WorldFromCarOnTrack(
          NumberOf(kv, "s", 0.0, "--car"), NumberOf(kv, "d", 0.0, "--car"),
          NumberOf(kv, "yaw_deg", 0.0, "--car") * kDegToRad);
    } catch (const std::out_of_range& e) {
      throw InputError("", 0, "--car s", std::string("outside the track: ") + e.what());
    }
    if (kv.count("livery")) {
      try {
        car.livery = ParseColor(kv.at("livery"));
      } catch (const std::invalid_argument& e) {
        throw InputError("", 0, "--car livery", e.what());
      }
    }
    frame.cars.push_back(car);
  }
  frame.stage->SetCars(frame.cars);
  return frame;
}

}  // namespace sparksim
