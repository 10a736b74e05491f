#include "sparksim/geometry/labels.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace sparksim {
namespace {

using Json = nlohmann::ordered_json;

constexpr double kDeg = 180.0 / std::numbers::pi;

Json MatrixJson(const Eigen::Isometry3d& t) {
  Json m = Json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(t.matrix()(r, c));
  return m;
}

const Json& At(const Json& j, const char* key) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument(std::string("labels.json: missing key '") + key + "'");
  }
  return j.at(key);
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

std::string OccluderName(const KeypointLabel& k) {
  switch (k.occluder) {
    case Occluder::kNone:
      return "";
    case Occluder::kSelf:
      return "self";
    case Occluder::kCar:
      return "car:" + std::to_string(k.occluder_id);
    case Occluder::kTrack:
      return "track";
  }
  return "";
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
    k.occluder_id = std::stoi(s.substr(4));
  } else {
    throw std::invalid_argument("labels.json: unknown occluder '" + s + "'");
  }
}

Json Box(const std::array<double, 4>& b) { return Json::array({b[0], b[1], b[2], b[3]}); }

std::array<double, 4> BoxFrom(const Json& j) {
  if (!j.is_array() || j.size() != 4)
    throw std::invalid_argument("labels.json: a box needs 4 numbers");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>(), j[3].get<double>()};
}

}  // namespace

std::array<Eigen::Vector3d, 8> BoxCorners(double l, double w, double h) {
  const double x = l / 2, y = w / 2;
  return {Eigen::Vector3d(x, y, 0),   Eigen::Vector3d(-x, y, 0), Eigen::Vector3d(-x, -y, 0),
          Eigen::Vector3d(x, -y, 0),  Eigen::Vector3d(x, y, h),  Eigen::Vector3d(-x, y, h),
          Eigen::Vector3d(-x, -y, h), Eigen::Vector3d(x, -y, h)};
}

int KittiOccludedLevel(double occlusion) {
  if (occlusion < 0.05) return 0;
  if (occlusion < 0.5) return 1;
  return 2;
}

std::string FrameLabelsToJson(const FrameLabels& labels) {
  Json j;
  j["frame"] = labels.frame;
  j["time_s"] = labels.time_s;
  j["seed"] = labels.seed;
  j["scene"] = labels.scene;
  if (!labels.split.empty()) j["split"] = labels.split;
  const CameraIntrinsics& c = labels.camera;
  Json k = Json::array();
  const Eigen::Matrix3d km = c.K();
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) k.push_back(km(r, col));
  j["camera"] = {{"width", c.width}, {"height", c.height}, {"K", k}, {"dist", c.dist}};
  j["world_from_cam"] = MatrixJson(labels.world_from_cam);
  Json cars = Json::array();
  for (const CarLabel& car : labels.cars) {
    Json o;
    o["id"] = car.id;
    o["cam_from_car"] = MatrixJson(car.cam_from_car);
    o["world_from_car"] = MatrixJson(car.world_from_car);
    o["dims"] = {{"l", car.length}, {"w", car.width}, {"h", car.height}};
    Json kps = Json::array();
    Json depth = Json::array();
    Json occluders = Json::array();
    for (const KeypointLabel& kp : car.keypoints) {
      kps.push_back({kp.uv.x(), kp.uv.y(), kp.vis});
      depth.push_back(kp.depth_m);
      occluders.push_back(OccluderName(kp));
    }
    o["keypoints"] = kps;
    o["keypoint_depth_m"] = depth;
    o["occluders"] = occluders;
    o["num_visible"] = car.num_visible;
    o["num_in_image"] = car.num_in_image;
    o["in_view"] = car.in_view;
    o["box2d"] = Box(car.box2d);
    o["box2d_visible"] = car.box2d_visible ? Box(*car.box2d_visible) : Json(nullptr);
    o["truncation"] = car.truncation;
    o["occlusion"] = car.occlusion;
    o["occlusion_from_pixels"] = car.occlusion_from_pixels;
    o["kitti_occluded"] = car.kitti_occluded;
    o["distance_m"] = car.distance_m;
    o["heading_deg"] = car.heading * kDeg;
    o["azimuth_deg"] = car.azimuth * kDeg;
    Json corners = Json::array();
    for (const Eigen::Vector3d& p : BoxCorners(car.length, car.width, car.height)) {
      const Eigen::Vector3d q = car.cam_from_car * p;
      corners.push_back({q.x(), q.y(), q.z()});
    }
    o["box3d_cam"] = corners;  // derived from cam_from_car and dims, for convenience
    cars.push_back(o);
  }
  j["cars"] = cars;
  return j.dump(1);
}

FrameLabels FrameLabelsFromJson(const std::string& text) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::parse_error& e) {
    throw std::invalid_argument(std::string("labels.json: ") + e.what());
  }
  FrameLabels labels;
  try {
    labels.frame = At(j, "frame").get<std::int64_t>();
    labels.time_s = At(j, "time_s").get<double>();
    labels.seed = At(j, "seed").get<std::uint64_t>();
    labels.scene = j.value("scene", "");
    labels.split = j.value("split", "");
    const Json& cam = At(j, "camera");
    labels.camera.width = At(cam, "width").get<int>();
    labels.camera.height = At(cam, "height").get<int>();
    const Json& k = At(cam, "K");
    if (!k.is_array() || k.size() != 9)
      throw std::invalid_argument("labels.json: K needs 9 numbers");
    labels.camera.fx = k[0].get<double>();
    labels.camera.cx = k[2].get<double>();
    labels.camera.fy = k[4].get<double>();
    labels.camera.cy = k[5].get<double>();
    labels.camera.dist = At(cam, "dist").get<std::vector<double>>();
    labels.world_from_cam = MatrixFrom(j, "world_from_cam");
    for (const Json& o : At(j, "cars")) {
      CarLabel car;
      car.id = At(o, "id").get<int>();
      car.cam_from_car = MatrixFrom(o, "cam_from_car");
      car.world_from_car = MatrixFrom(o, "world_from_car");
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
        kp.vis = kps[i].at(2).get<int>();
        if (kp.vis < 0 || kp.vis > 2)
          throw std::invalid_argument("labels.json: vis must be 0, 1 or 2");
        kp.depth_m = depth.at(i).get<double>();
        ParseOccluder(occluders.at(i).get<std::string>(), kp);
      }
      car.num_visible = At(o, "num_visible").get<int>();
      car.num_in_image = At(o, "num_in_image").get<int>();
      car.in_view = At(o, "in_view").get<bool>();
      car.box2d = BoxFrom(At(o, "box2d"));
      if (!At(o, "box2d_visible").is_null()) car.box2d_visible = BoxFrom(o.at("box2d_visible"));
      car.truncation = At(o, "truncation").get<double>();
      car.occlusion = At(o, "occlusion").get<double>();
      car.occlusion_from_pixels = At(o, "occlusion_from_pixels").get<bool>();
      car.kitti_occluded = At(o, "kitti_occluded").get<int>();
      car.distance_m = At(o, "distance_m").get<double>();
      car.heading = At(o, "heading_deg").get<double>() / kDeg;
      car.azimuth = At(o, "azimuth_deg").get<double>() / kDeg;
      labels.cars.push_back(car);
    }
  } catch (const Json::exception& e) {
    throw std::invalid_argument(std::string("labels.json: ") + e.what());
  }
  return labels;
}

}  // namespace sparksim
