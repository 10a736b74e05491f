#include "sparksim/scene/planned_frames.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "sparksim/core/error.h"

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
    std::string names;
    for (const std::string& a : allowed) names += (names.empty() ? "" : ", ") + a;
    CheckInput(std::find(allowed.begin(), allowed.end(), key) != allowed.end(), "", 0,
               option + " " + key, "unknown key (expected one of " + names + ")");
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

FramePlan ParsePlannedFrame(const std::string& ego_text, const std::vector<std::string>& cars,
                            const std::string& ego_key, const std::string& car_key) {
  FramePlan plan;
  const auto ego =
      ParseKeyValues(ego_text, ego_key, {"s", "d", "yaw_deg", "speed_mps", "yaw_rate_deg_s"});
  plan.ego = {NumberOf(ego, "s", 0.0, ego_key), NumberOf(ego, "d", 0.0, ego_key),
              NumberOf(ego, "yaw_deg", 0.0, ego_key) * kDegToRad};
  plan.ego_rate = {NumberOf(ego, "speed_mps", 0.0, ego_key), 0.0,
                   NumberOf(ego, "yaw_rate_deg_s", 0.0, ego_key) * kDegToRad};
  for (const std::string& text : cars) {
    const auto kv = ParseKeyValues(
        text, car_key,
        {"s", "d", "yaw_deg", "livery", "speed_mps", "lateral_mps", "yaw_rate_deg_s"});
    CheckInput(kv.count("s") == 1, "", 0, car_key + " s", "required");
    PlannedCar car;
    car.pose = {NumberOf(kv, "s", 0.0, car_key), NumberOf(kv, "d", 0.0, car_key),
                NumberOf(kv, "yaw_deg", 0.0, car_key) * kDegToRad};
    car.rate = {NumberOf(kv, "speed_mps", 0.0, car_key), NumberOf(kv, "lateral_mps", 0.0, car_key),
                NumberOf(kv, "yaw_rate_deg_s", 0.0, car_key) * kDegToRad};
    if (kv.count("livery")) {
      try {
        car.livery = ParseColor(kv.at("livery"));
      } catch (const std::invalid_argument& e) {
        throw InputError("", 0, car_key + " livery", e.what());
      }
    }
    plan.cars.push_back(car);
  }
  return plan;
}

PlannedFrames::PlannedFrames(Scene scene, CameraConfig camera, FramePlan plan)
    : scenes_{std::move(scene)}, camera_(std::move(camera)), plan_(std::move(plan)) {}

FramePlan PlannedFrames::Plan(std::int64_t frame, std::uint64_t) const {
  FramePlan plan = plan_;
  plan.frame = frame;
  return plan;
}

}  // namespace sparksim
