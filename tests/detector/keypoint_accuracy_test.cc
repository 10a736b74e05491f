// KeypointAccuracy: matching by 2D IoU in score order, errors over visible keypoints only,
// visibility agreement over keypoints in the image, range bins.
#include "sparksim/detector/keypoint_accuracy.h"

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace sparksim {
namespace {

// A car at `distance` with box [x, y, x + 100, y + 50] and keypoint k at (x + 10 k, y + 20);
// keypoints 0-5 visible, 6-7 occluded, 8 outside the image.
CarLabel Car(double x, double y, double distance) {
  CarLabel c;
  c.in_view = true;
  c.box2d = {x, y, x + 100, y + 50};
  c.distance_m = distance;
  for (int k = 0; k < kNumKeypoints; ++k) {
    c.keypoints[k].uv = {x + 10 * k, y + 20};
    c.keypoints[k].vis = k < 6 ? kVisible : (k < 8 ? kOccluded : kOutside);
  }
  return c;
}

// A detection of `car` with every keypoint moved by (dx, 0) and vis_score 0.9 for 0-6 (so 6, an
// occluded keypoint, is called visible: one disagreement), 0.1 for 7 and 8.
KeypointDetection Detection(const CarLabel& car, double score, double dx, double box_dx = 0) {
  KeypointDetection d;
  d.score = score;
  d.box = {car.box2d[0] + box_dx, car.box2d[1], car.box2d[2] + box_dx, car.box2d[3]};
  for (int k = 0; k < kNumKeypoints; ++k) {
    d.keypoints[k].uv = car.keypoints[k].uv + Eigen::Vector2d(dx, 0);
    d.keypoints[k].vis_score = k < 7 ? 0.9 : 0.1;
  }
  return d;
}

TEST(KeypointAccuracy, ErrorsOverVisibleKeypointsAndVisibilityOverThoseInTheImage) {
  FrameLabels labels;
  labels.cars = {Car(0, 0, 15.0), Car(300, 0, 55.0)};
  KeypointAccuracy acc;
  acc.Add(labels, {Detection(labels.cars[0], 0.9, 3.0)});
  EXPECT_EQ(acc.overall.cars, 2);
  EXPECT_EQ(acc.overall.found, 1);
  ASSERT_EQ(acc.overall.errors_px.size(), 6u);  // keypoints 0-5
  EXPECT_DOUBLE_EQ(acc.overall.ErrorQuantile(0.5), 3.0);
  EXPECT_EQ(acc.overall.vis_total, 8);  // 0-7 (8 is outside)
  EXPECT_EQ(acc.overall.vis_agree, 7);  // 6 is occluded but scored 0.9
  EXPECT_EQ(acc.bins[1].cars, 1);       // [10, 20)
  EXPECT_EQ(acc.bins[1].found, 1);
  EXPECT_EQ(acc.bins[4].cars, 1);  // [40, 60)
  EXPECT_EQ(acc.bins[4].found, 0);
  EXPECT_TRUE(std::isnan(acc.bins[4].MeanError()));
  const nlohmann::json j = nlohmann::json::parse(acc.ToJson());
  EXPECT_EQ(j["bins"][4]["keypoint_error_px"]["median"], nullptr);
  EXPECT_DOUBLE_EQ(j["overall"]["recall"].get<double>(), 0.5);
}

TEST(KeypointAccuracy, HigherScoreMatchesFirstAndLowIouDoesNotMatch) {
  FrameLabels labels;
  labels.cars = {Car(0, 0, 25.0)};
  KeypointAccuracy acc;
  // Both overlap the car; the better-scored one (2 px off) takes it, the other is unmatched.
  acc.Add(labels, {Detection(labels.cars[0], 0.4, 7.0), Detection(labels.cars[0], 0.8, 2.0)});
  EXPECT_EQ(acc.overall.found, 1);
  EXPECT_DOUBLE_EQ(acc.overall.MeanError(), 2.0);
  // Box shifted by 60 of 100 px: IoU 40 / 160 = 0.25 < 0.5.
  KeypointAccuracy miss;
  miss.Add(labels, {Detection(labels.cars[0], 0.9, 0.0, 60.0)});
  EXPECT_EQ(miss.overall.found, 0);
  // Shifted by 30: IoU 70 / 130 = 0.54.
  KeypointAccuracy hit;
  hit.Add(labels, {Detection(labels.cars[0], 0.9, 0.0, 30.0)});
  EXPECT_EQ(hit.overall.found, 1);
}

TEST(KeypointAccuracy, CarsOutOfViewAreNotCountedAndOptionsAreChecked) {
  FrameLabels labels;
  labels.cars = {Car(0, 0, 5.0)};
  labels.cars[0].in_view = false;
  KeypointAccuracy acc;
  acc.Add(labels, {});
  EXPECT_EQ(acc.overall.cars, 0);
  KeypointAccuracyOptions o;
  o.bins = {{10, 20}, {15, 30}};
  EXPECT_THROW(KeypointAccuracy{o}, std::invalid_argument);
  o = {};
  o.min_iou = 0.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace sparksim
