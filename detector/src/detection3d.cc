#include "sparksim/detector/detection3d.h"

#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

namespace sparksim {
namespace {

using Json = nlohmann::ordered_json;

constexpr double kDeg = 180.0 / std::numbers::pi;

Json RowMajor(const Eigen::Isometry3d& t) {
  Json m = Json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(t.matrix()(r, c));
  return m;
}

Json DiscardJson(const DiscardCounts& c) {
  return {{"too_few_points", c.too_few_points},
          {"solver_failed", c.solver_failed},
          {"behind_camera", c.behind_camera},
          {"below_road", c.below_road},
          {"nonfinite_keypoints", c.nonfinite_keypoints}};
}

}  // namespace

DiscardCounts& DiscardCounts::operator+=(const DiscardCounts& o) {
  too_few_points += o.too_few_points;
  solver_failed += o.solver_failed;
  behind_camera += o.behind_camera;
  below_road += o.below_road;
  nonfinite_keypoints += o.nonfinite_keypoints;
  return *this;
}

std::string DiscardCountsToJson(const DiscardCounts& counts) { return DiscardJson(counts).dump(); }

namespace {

Json KeypointsJson(const KeypointDetection& d) {
  Json kps = Json::array();
  for (const DetectedKeypoint& k : d.keypoints) kps.push_back({k.uv.x(), k.uv.y(), k.vis_score});
  return kps;
}

}  // namespace

std::string KeypointDetectionsToJson(std::int64_t frame, const std::string& detector,
                                     const std::vector<KeypointDetection>& detections) {
  Json j;
  j["frame"] = frame;
  j["detector"] = detector;
  Json list = Json::array();
  for (const KeypointDetection& d : detections) {
    Json o;
    o["score"] = d.score;
    o["box2d"] = d.box;
    o["keypoints"] = KeypointsJson(d);
    if (d.source_id != 0) o["source_id"] = d.source_id;
    list.push_back(o);
  }
  j["detections"] = list;
  return j.dump(1) + "\n";
}

std::string DetectionsToJson(const FrameDetections& f) {
  Json j;
  j["frame"] = f.frame;
  j["seed"] = f.seed;
  j["detector"] = f.detector;
  j["discarded"] = DiscardJson(f.discarded);
  Json list = Json::array();
  for (const Detection3D& d : f.detections) {
    Json o;
    o["score"] = d.score;
    o["cam_from_car"] = RowMajor(d.cam_from_car);
    o["position_ego_m"] = {d.position_ego.x(), d.position_ego.y(), d.position_ego.z()};
    o["yaw_ego_deg"] = d.yaw_ego * kDeg;
    o["dims"] = {{"l", d.length}, {"w", d.width}, {"h", d.height}};
    o["distance_m"] = d.distance_m;
    o["num_points"] = d.num_points;
    Json used = Json::array();
    for (int i = 0; i < kNumKeypoints; ++i) {
      if (d.used[i]) used.push_back(kKeypointNames[i]);
    }
    o["points_used"] = used;
    o["reprojection_rmse_px"] = d.reprojection_rmse_px;
    o["box2d"] = d.keypoints.box;
    o["source_id"] = d.keypoints.source_id;
    o["keypoints"] = KeypointsJson(d.keypoints);
    list.push_back(o);
  }
  j["detections"] = list;
  return j.dump(1) + "\n";
}

KittiObject KittiObjectFromDetection(const Detection3D& d) {
  KittiObject o = KittiObjectFromPose(d.cam_from_car, d.length, d.width, d.height);
  o.bbox = d.keypoints.box;
  o.score = d.score;
  return o;
}

std::string KittiDetectionText(const std::vector<Detection3D>& detections) {
  std::string text;
  for (const Detection3D& d : detections) text += KittiObjectText(KittiObjectFromDetection(d));
  return text;
}

}  // namespace sparksim
