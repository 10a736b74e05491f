#include "sparksim/detector/eval_input.h"

#include <cmath>
#include <numbers>

namespace sparksim {
namespace {

EvalBox BoxFromKitti(const KittiObject& o) {
  EvalBox b;
  b.location = o.location;
  b.length = o.l;
  b.width = o.w;
  b.height = o.h;
  b.rotation_y = o.rotation_y;
  b.box2d_height_px = o.bbox[3] - o.bbox[1];
  b.box2d = o.bbox;
  return b;
}

EvalBox BoxFromPose(const Eigen::Isometry3d& cam_from_car, double l, double w, double h,
                    const std::array<double, 4>& box2d) {
  EvalBox b = BoxFromKitti(KittiObjectFromPose(cam_from_car, l, w, h));
  b.box2d_height_px = box2d[3] - box2d[1];
  b.box2d = box2d;
  return b;
}

Eigen::Vector3d KittiForward(double rotation_y) {
  return {std::cos(rotation_y), 0.0, -std::sin(rotation_y)};
}

double KittiRange(const KittiObject& o) {
  return (o.location - Eigen::Vector3d(0.0, 0.5 * o.h, 0.0)).norm();
}

}  // namespace

double RelativeHeadingFromForward(const Eigen::Vector3d& f) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double heading = std::atan2(-f.x(), f.z());
  if (heading < 0.0) heading += kTwoPi;
  return heading >= kTwoPi ? 0.0 : heading;
}

EvalFrame EvalFrameFromLabels(const FrameLabels& labels, const FrameDetections& detections) {
  EvalFrame frame;
  for (const CarLabel& car : labels.cars) {
    if (!car.in_view) continue;
    EvalGroundTruth g;
    g.box = BoxFromPose(car.cam_from_car, car.length, car.width, car.height, car.box2d);
    g.truncation = car.truncation;
    g.occluded = car.kitti_occluded;
    g.range_m = car.distance_m;
    g.heading = car.heading;
    g.num_visible = car.num_visible;
    frame.ground_truth.push_back(g);
  }
  for (const Detection3D& d : detections.detections) {
    EvalDetection e;
    e.box = BoxFromPose(d.cam_from_car, d.length, d.width, d.height, d.keypoints.box);
    e.score = d.score;
    e.range_m = d.distance_m;
    e.heading = RelativeHeadingFromForward(d.cam_from_car.linear().col(0));
    frame.detections.push_back(e);
  }
  return frame;
}

EvalGroundTruth EvalGroundTruthFromKitti(const KittiObject& o) {
  EvalGroundTruth g;
  g.box = BoxFromKitti(o);
  g.truncation = o.truncated;
  g.occluded = o.occluded;
  g.range_m = KittiRange(o);
  g.heading = RelativeHeadingFromForward(KittiForward(o.rotation_y));
  g.num_visible = -1;
  return g;
}

EvalDetection EvalDetectionFromKitti(const KittiObject& o) {
  EvalDetection d;
  d.box = BoxFromKitti(o);
  d.score = o.score.value_or(0.0);
  d.range_m = KittiRange(o);
  d.heading = RelativeHeadingFromForward(KittiForward(o.rotation_y));
  return d;
}

}  // namespace sparksim
