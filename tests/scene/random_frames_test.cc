#include "sparksim/scene/random_frames.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sparksim/asset/asset.h"
#include "sparksim/core/error.h"
#include "sparksim/render/labeler.h"
#include "sparksim/render/stage.h"
#include "test_input_error.h"

namespace sparksim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
const std::string kDefault = SPARKSIM_SOURCE_DIR "/scenarios/random_default.yaml";
const std::string kFixtures = SPARKSIM_SOURCE_DIR "/tests/fixtures/";
// Inline configurations resolve their paths against this (non-existent) file.
const std::string kInline = SPARKSIM_SOURCE_DIR "/tests/fixtures/inline_random.yaml";
const std::string kHeader =
    "scenes:\n"
    "  - {file: ../../scenes/yas_marina_straight.yaml}\n"
    "camera: ../../assets/cameras/eav24_front_left.yaml\n";

// The shipped configuration, loaded once.
const RandomFrames& Default() {
  static const std::unique_ptr<RandomFrames> frames = LoadRandomFrames(kDefault);
  return *frames;
}

void ExpectSamePlan(const FramePlan& a, const FramePlan& b) {
  EXPECT_EQ(a.frame, b.frame);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.scene, b.scene);
  EXPECT_EQ(a.ego.s, b.ego.s);
  EXPECT_EQ(a.ego.d, b.ego.d);
  EXPECT_EQ(a.ego.yaw, b.ego.yaw);
  ASSERT_EQ(a.cars.size(), b.cars.size());
  for (std::size_t i = 0; i < a.cars.size(); ++i) {
    EXPECT_EQ(a.cars[i].pose.s, b.cars[i].pose.s);
    EXPECT_EQ(a.cars[i].pose.d, b.cars[i].pose.d);
    EXPECT_EQ(a.cars[i].pose.yaw, b.cars[i].pose.yaw);
    EXPECT_EQ(a.cars[i].livery, b.cars[i].livery);
  }
  ASSERT_EQ(a.sun.has_value(), b.sun.has_value());
  if (a.sun) {
    EXPECT_EQ(a.sun->elevation, b.sun->elevation);
    EXPECT_EQ(a.sun->azimuth, b.sun->azimuth);
  }
  EXPECT_EQ(a.exposure, b.exposure);
  EXPECT_EQ(a.split, b.split);
}

// Circular difference of two angles, in [0, pi].
double AngleDiff(double a, double b) { return std::abs(std::remainder(a - b, kTwoPi)); }

TEST(RandomFrames, LoadsTheDefaultConfiguration) {
  const RandomFrames& frames = Default();
  EXPECT_EQ(frames.num_frames(), -1);
  ASSERT_EQ(frames.scenes().size(), 3u);
  EXPECT_EQ(frames.scenes()[0].name, "yas_marina_straight");
  EXPECT_EQ(frames.scenes()[1].name, "banked_oval");
  EXPECT_EQ(frames.scenes()[2].name, "esses");
  EXPECT_EQ(frames.camera().name, "eav24_front_left");
  const RandomFramesConfig& c = frames.config();
  EXPECT_EQ(c.cars_min, 1);
  EXPECT_EQ(c.cars_max, 4);
  EXPECT_EQ(c.range_m, (UniformRange{5.0, 120.0}));
  EXPECT_NEAR(c.heading.max, kTwoPi, 1e-15);
  EXPECT_EQ(c.liveries.size(), 9u);

  const nlohmann::ordered_json json = nlohmann::ordered_json::parse(frames.ConfigJson());
  EXPECT_EQ(json["type"], "random");
  ASSERT_EQ(json["scenes"].size(), 3u);
  EXPECT_EQ(json["scenes"][0]["file"], "../scenes/yas_marina_straight.yaml");
  EXPECT_EQ(json["scenes"][0]["name"], "yas_marina_straight");
  EXPECT_EQ(json["scenes"][0]["weight"], 2.0);
  EXPECT_EQ(json["scenes"][0]["fnv1a64"].get<std::string>().size(), 16u);
  EXPECT_EQ(json["camera"]["fx"], 1371.0);
  EXPECT_EQ(json["camera"]["vehicle_from_cam"][0][3], 0.62);
  EXPECT_NEAR(json["heading"]["max"].get<double>(), kTwoPi, 1e-15);
  EXPECT_NEAR(json["sun"]["elevation"]["min"].get<double>(), 15.0 * std::numbers::pi / 180, 1e-15);
  EXPECT_EQ(json["split"]["train"], 0.8);
  EXPECT_EQ(json["livery"][8]["name"], "#1a1a1a");
  // Canonical: the same text from a second load.
  EXPECT_EQ(LoadRandomFrames(kDefault)->ConfigJson(), frames.ConfigJson());
}

TEST(RandomFrames, PlansArePureFunctionsOfSeedAndFrame) {
  const RandomFrames& frames = Default();
  std::vector<FramePlan> forwards;
  for (int k = 0; k < 100; ++k) forwards.push_back(frames.Plan(k, 7));
  std::vector<FramePlan> backwards(100);
  for (int k = 99; k >= 0; --k) backwards[k] = frames.Plan(k, 7);
  const std::unique_ptr<RandomFrames> reloaded = LoadRandomFrames(kDefault);
  for (int k = 0; k < 100; ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(forwards[k].frame, k);
    ExpectSamePlan(forwards[k], backwards[k]);
    ExpectSamePlan(forwards[k], frames.Plan(k, 7));
    ExpectSamePlan(forwards[k], reloaded->Plan(k, 7));
    ExpectSamePlan(forwards[k], frames.Sample(k, 7).plan);
  }
  // Another seed gives other frames.
  int same_ego = 0;
  for (int k = 0; k < 100; ++k) same_ego += frames.Plan(k, 8).ego.s == forwards[k].ego.s;
  EXPECT_EQ(same_ego, 0);
}

struct LabelCheck {
  int placed = 0;
  int drawn = 0;
  double max_distance_error = 0.0;  // m
  double max_heading_error = 0.0;   // rad
};

// Labels `num_frames` frames of `frames` with the real labeler on the real stages (one per
// scene name, built on first use) and checks every placed car against its drawn targets: the
// label's distance_m and heading reproduce them, the car is in view, no footprints overlap,
// every car is on the road.
LabelCheck CheckLabels(const RandomFrames& frames, int num_frames, std::uint64_t seed,
                       std::map<std::string, std::unique_ptr<Stage>>& stages) {
  const RandomFramesConfig& c = frames.config();
  const CarAsset car = LoadCarAsset(SPARKSIM_SOURCE_DIR "/assets/eav24/eav24.glb");
  EXPECT_NEAR(car.dims.height, frames.options().car_height, 1e-6);
  EXPECT_NEAR(car.dims.length, frames.options().car_length, 1e-6);
  EXPECT_NEAR(car.dims.width, frames.options().car_width, 1e-6);
  const Labeler labeler(car);
  const Camera camera(frames.camera().intrinsics);
  LabelCheck out;
  for (int k = 0; k < num_frames; ++k) {
    SCOPED_TRACE(k);
    const RandomFrame sample = frames.Sample(k, seed);
    const FramePlan& plan = sample.plan;
    const Scene& scene = frames.scenes()[plan.scene];
    std::unique_ptr<Stage>& stage = stages[scene.name];
    if (!stage) stage = std::make_unique<Stage>(scene, car);
    const Track& track = stage->scene().track;

    EXPECT_GE(static_cast<int>(sample.cars.size()), c.cars_min);
    EXPECT_LE(static_cast<int>(sample.cars.size()), c.cars_max);
    EXPECT_GE(sample.ego_attempt, 1);
    EXPECT_LE(sample.ego_attempt, c.ego_max_attempts);
    std::vector<CarPlacement> placements;
    std::vector<Eigen::Isometry3d> poses = {
        stage->WorldFromCarOnTrack(plan.ego.s, plan.ego.d, plan.ego.yaw)};
    for (const PlannedCar& p : plan.cars) {
      placements.push_back({stage->WorldFromCarOnTrack(p.pose.s, p.pose.d, p.pose.yaw), p.livery});
      poses.push_back(placements.back().world_from_car);
    }
    stage->SetCars(placements);
    const Eigen::Isometry3d world_from_cam = poses[0] * frames.camera().vehicle_from_cam;
    const FrameLabels labels = labeler.Label(stage->world(), camera, world_from_cam);
    EXPECT_EQ(labels.cars.size(), plan.cars.size());
    if (labels.cars.size() != plan.cars.size()) continue;

    int next = 0;
    for (const SampledCar& s : sample.cars) {
      ++out.drawn;
      EXPECT_GE(s.range_m, c.range_m.min);
      EXPECT_LE(s.range_m, c.range_m.max);
      EXPECT_GE(s.heading, 0.0);
      EXPECT_LT(s.heading, kTwoPi);
      if (s.plan_index < 0) continue;
      ++out.placed;
      EXPECT_EQ(s.plan_index, next++);  // placed cars keep their draw order
      const CarLabel& label = labels.cars[s.plan_index];
      out.max_distance_error =
          std::max(out.max_distance_error, std::abs(label.distance_m - s.range_m));
      out.max_heading_error = std::max(out.max_heading_error, AngleDiff(label.heading, s.heading));
      EXPECT_NEAR(label.distance_m, s.range_m, 1e-6);
      EXPECT_LT(AngleDiff(label.heading, s.heading), 1e-9);
      EXPECT_EQ(plan.cars[s.plan_index].pose.d, s.lateral_m);
      EXPECT_TRUE(label.in_view);
      EXPECT_LT(label.truncation, 1.0);
    }
    EXPECT_EQ(next, static_cast<int>(plan.cars.size()));

    // No overlaps (the gap is min_gap_m, so a slightly smaller margin must still be clear).
    for (std::size_t i = 0; i < poses.size(); ++i) {
      for (std::size_t j = i + 1; j < poses.size(); ++j) {
        EXPECT_FALSE(FootprintsOverlap(poses[i], poses[j], car.dims.length, car.dims.width,
                                       0.5 * c.min_gap_m - 1e-6))
            << i << " " << j;
      }
    }
    // Every footprint corner on the road; open tracks' cars within [0, length].
    for (std::size_t i = 1; i < poses.size(); ++i) {
      for (const double x : {-0.5, 0.5}) {
        for (const double y : {-0.5, 0.5}) {
          const Eigen::Vector3d corner =
              poses[i] * Eigen::Vector3d(x * car.dims.length, y * car.dims.width, 0.0);
          EXPECT_LE(std::abs(track.ProjectToTrack(corner).d), track.half_width() + 1e-6);
        }
      }
      if (!track.closed()) {
        EXPECT_GE(plan.cars[i - 1].pose.s, 0.0);
        EXPECT_LE(plan.cars[i - 1].pose.s, track.length());
      }
    }
    EXPECT_LE(std::abs(plan.ego.d), track.half_width() - 0.5 * car.dims.width);
  }
  return out;
}

TEST(RandomFrames, LabelsReproduceTheDrawnTargets) {
  std::map<std::string, std::unique_ptr<Stage>> stages;
  const LabelCheck check = CheckLabels(Default(), 200, 2024, stages);
  EXPECT_EQ(stages.size(), 3u);  // every scene was used
  std::cout << "default: placed " << check.placed << " of " << check.drawn
            << " cars; max |distance_m - range| " << check.max_distance_error
            << " m, max |heading - drawn| " << check.max_heading_error << " rad\n";
  EXPECT_GT(check.placed, 0.99 * check.drawn);

  // A camera yawed, pitched and rolled on its mount, on the banked and the graded scene: the
  // heading is defined in the camera's ground frame, so it still matches exactly.
  const std::unique_ptr<RandomFrames> turned = LoadRandomFramesFromString(
      "scenes:\n"
      "  - {file: ../../scenes/banked_oval.yaml}\n"
      "  - {file: ../../scenes/esses.yaml}\n"
      "camera:\n"
      "  file: ../../assets/cameras/eav24_front_left.yaml\n"
      "  vehicle_from_cam: {translation: [0.2, -0.3, 1.1], yaw_deg: 25, pitch_deg: 6,\n"
      "                     roll_deg: -4}\n"
      "cars: {min: 2, max: 6}\n"
      "range_m: {min: 8, max: 80}\n"
      "heading_deg: {min: -180, max: 180}\n",
      kInline);
  const LabelCheck turned_check = CheckLabels(*turned, 100, 5, stages);
  std::cout << "turned camera: placed " << turned_check.placed << " of " << turned_check.drawn
            << " cars; max |distance_m - range| " << turned_check.max_distance_error
            << " m, max |heading - drawn| " << turned_check.max_heading_error << " rad\n";
  EXPECT_GT(turned_check.placed, 0.95 * turned_check.drawn);
  EXPECT_EQ(stages.size(), 3u);  // the stages were reused
}

TEST(RandomFrames, DistributionsFollowTheConfiguration) {
  const RandomFrames& frames = Default();
  const int n = 2000;
  double range_sum = 0.0, drawn_range_sum = 0.0;
  int placed = 0, drawn = 0, cars_drawn_sum = 0;
  std::map<std::string, int> splits;
  std::vector<int> scenes(frames.scenes().size(), 0);
  std::vector<int> heading_quadrant(4, 0);
  for (int k = 0; k < n; ++k) {
    const RandomFrame sample = frames.Sample(k, 1);
    ++splits[sample.plan.split];
    ++scenes[sample.plan.scene];
    cars_drawn_sum += static_cast<int>(sample.cars.size());
    for (const SampledCar& car : sample.cars) {
      ++drawn;
      drawn_range_sum += car.range_m;
      if (car.plan_index < 0) continue;
      ++placed;
      range_sum += car.range_m;
      ++heading_quadrant[std::min(3, static_cast<int>(car.heading / (0.5 * std::numbers::pi)))];
    }
    const Sun& sun = *sample.plan.sun;
    EXPECT_GE(sun.elevation, 15.0 * std::numbers::pi / 180 - 1e-12);
    EXPECT_LE(sun.elevation, 75.0 * std::numbers::pi / 180 + 1e-12);
    EXPECT_GE(sample.plan.exposure, 0.45);
    EXPECT_LT(sample.plan.exposure, 0.8);
  }
  const double mean_range = range_sum / placed;
  std::cout << "mean range: placed " << mean_range << " m, drawn " << drawn_range_sum / drawn
            << " m; dropped " << drawn - placed << " of " << drawn << "\n";
  EXPECT_NEAR(mean_range, 62.5, 2.0);
  EXPECT_NEAR(cars_drawn_sum / double(n), 2.5, 0.1);
  EXPECT_NEAR(splits["train"] / double(n), 0.8, 0.03);
  EXPECT_NEAR(splits["val"] / double(n), 0.1, 0.03);
  EXPECT_NEAR(splits["test"] / double(n), 0.1, 0.03);
  EXPECT_NEAR(scenes[0] / double(n), 0.5, 0.04);
  EXPECT_NEAR(scenes[1] / double(n), 0.25, 0.04);
  EXPECT_NEAR(scenes[2] / double(n), 0.25, 0.04);
  for (int q = 0; q < 4; ++q) EXPECT_NEAR(heading_quadrant[q] / double(placed), 0.25, 0.03) << q;
}

TEST(RandomFrames, FixedValuesAndNoCars) {
  const std::unique_ptr<RandomFrames> fixed = LoadRandomFramesFromString(
      kHeader + "cars: 1\nrange_m: 40\nheading_deg: 90\nsplit: {val: 1}\nlivery: []\n", kInline);
  for (int k = 0; k < 20; ++k) {
    const RandomFrame sample = fixed->Sample(k, 3);
    ASSERT_EQ(sample.cars.size(), 1u);
    EXPECT_EQ(sample.cars[0].range_m, 40.0);
    EXPECT_NEAR(sample.cars[0].heading, 0.5 * std::numbers::pi, 1e-15);
    EXPECT_EQ(sample.plan.split, "val");
    for (const PlannedCar& car : sample.plan.cars) EXPECT_FALSE(car.livery.has_value());
  }
  const std::unique_ptr<RandomFrames> empty =
      LoadRandomFramesFromString(kHeader + "cars: {min: 0, max: 0}\n", kInline);
  EXPECT_TRUE(empty->Plan(5, 1).cars.empty());
}

// motion: the rates are drawn within their ranges (opponents' speed relative to the ego's),
// and the placements are those of the configuration without the key (new draw purposes).
TEST(RandomFrames, MotionDrawsRatesAndLeavesThePlacements) {
  const std::unique_ptr<RandomFrames> still = LoadRandomFramesFromString(kHeader, kInline);
  const std::unique_ptr<RandomFrames> moving = LoadRandomFramesFromString(
      kHeader +
          "motion:\n  ego_speed_mps: {min: 20, max: 80}\n  ego_yaw_rate_deg_s: {min: -30, max: "
          "30}\n"
          "  relative_speed_mps: {min: -15, max: 10}\n  lateral_speed_mps: 2\n",
      kInline);
  EXPECT_EQ(still->ConfigJson().find("motion"), std::string::npos);
  EXPECT_NE(moving->ConfigJson().find("\"motion\""), std::string::npos);
  int cars = 0;
  for (int k = 0; k < 50; ++k) {
    const FramePlan a = still->Plan(k, 4), b = moving->Plan(k, 4);
    EXPECT_TRUE(a.ego_rate.at_rest());
    EXPECT_EQ(a.ego.s, b.ego.s);
    ASSERT_EQ(a.cars.size(), b.cars.size());
    EXPECT_GE(b.ego_rate.s, 20.0);
    EXPECT_LT(b.ego_rate.s, 80.0);
    EXPECT_LE(std::abs(b.ego_rate.yaw), 30.0 * std::numbers::pi / 180.0);
    for (std::size_t i = 0; i < a.cars.size(); ++i) {
      EXPECT_EQ(a.cars[i].pose.s, b.cars[i].pose.s);
      EXPECT_TRUE(a.cars[i].rate.at_rest());
      const double relative = b.cars[i].rate.s - b.ego_rate.s;
      EXPECT_GE(relative, -15.0 - 1e-12);
      EXPECT_LT(relative, 10.0 + 1e-12);
      EXPECT_EQ(b.cars[i].rate.d, 2.0);
      ++cars;
    }
  }
  EXPECT_GT(cars, 50);
  ExpectInputError(
      [&] { LoadRandomFramesFromString(kHeader + "motion: {ego_speed_mps: -1}\n", kInline); },
      kInline, 4, "motion.ego_speed_mps");
}

// `night` makes about its probability's share of frames night frames, drawn on its own, so
// every other draw is as without the key.
TEST(RandomFrames, NightDrawsAShareOfFramesAndLeavesTheRest) {
  const std::unique_ptr<RandomFrames> day = LoadRandomFramesFromString(kHeader, kInline);
  const std::unique_ptr<RandomFrames> some =
      LoadRandomFramesFromString(kHeader + "night: {probability: 0.3}\n", kInline);
  const std::unique_ptr<RandomFrames> all =
      LoadRandomFramesFromString(kHeader + "night: {probability: 1}\n", kInline);
  EXPECT_EQ(day->ConfigJson().find("night"), std::string::npos);
  EXPECT_NE(some->ConfigJson().find("\"night\""), std::string::npos);
  int nights = 0;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    const FramePlan a = day->Plan(k, 4), b = some->Plan(k, 4);
    EXPECT_FALSE(a.night);
    EXPECT_TRUE(all->Plan(k, 4).night);
    nights += b.night;
    EXPECT_EQ(a.ego.s, b.ego.s);
    EXPECT_EQ(a.sun->elevation, b.sun->elevation);
    EXPECT_EQ(a.exposure, b.exposure);
    EXPECT_EQ(a.split, b.split);
    ASSERT_EQ(a.cars.size(), b.cars.size());
    for (std::size_t i = 0; i < a.cars.size(); ++i) EXPECT_EQ(a.cars[i].pose.s, b.cars[i].pose.s);
  }
  // Binomial(400, 0.3): 120 +- 9.2; 5 sigma.
  EXPECT_NEAR(nights, 0.3 * n, 46.0);
  ExpectInputError(
      [&] { LoadRandomFramesFromString(kHeader + "night: {probability: 1.5}\n", kInline); },
      kInline, 4, "night.probability");
}

// `appearance` draws each frame's shading model, turbidity and textures (with a seed of its
// own) at about their probabilities, and leaves every other draw.
TEST(RandomFrames, AppearanceIsDrawnPerFrameAndLeavesTheRest) {
  const std::unique_ptr<RandomFrames> plain = LoadRandomFramesFromString(kHeader, kInline);
  const std::unique_ptr<RandomFrames> varied = LoadRandomFramesFromString(
      kHeader + "appearance: {pbr: 0.5, turbidity: {min: 2.5, max: 5}, textures: 0.25}\n", kInline);
  EXPECT_EQ(plain->ConfigJson().find("appearance"), std::string::npos);
  EXPECT_NE(varied->ConfigJson().find("\"appearance\""), std::string::npos);
  int pbr = 0, textures = 0;
  std::set<std::uint64_t> seeds;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    const FramePlan a = plain->Plan(k, 4), b = varied->Plan(k, 4);
    EXPECT_FALSE(a.appearance.has_value());
    ASSERT_TRUE(b.appearance.has_value());
    pbr += b.appearance->pbr;
    textures += b.appearance->textures;
    seeds.insert(b.appearance->texture_seed);
    EXPECT_GE(b.appearance->turbidity, 2.5f);
    EXPECT_LE(b.appearance->turbidity, 5.0f);
    EXPECT_EQ(a.ego.s, b.ego.s);
    EXPECT_EQ(a.sun->azimuth, b.sun->azimuth);
    EXPECT_EQ(a.exposure, b.exposure);
    ASSERT_EQ(a.cars.size(), b.cars.size());
    for (std::size_t i = 0; i < a.cars.size(); ++i) EXPECT_EQ(a.cars[i].livery, b.cars[i].livery);
  }
  EXPECT_NEAR(pbr, 0.5 * n, 50.0);        // 5 sigma of Binomial(400, 0.5)
  EXPECT_NEAR(textures, 0.25 * n, 44.0);  // 5 sigma of Binomial(400, 0.25)
  EXPECT_GT(seeds.size(), static_cast<std::size_t>(n - 2));
  ExpectInputError([&] { LoadRandomFramesFromString(kHeader + "appearance: {pbr: 2}\n", kInline); },
                   kInline, 4, "appearance.pbr");
  ExpectInputError(
      [&] {
        LoadRandomFramesFromString(kHeader + "appearance: {turbidity: {min: 1, max: 3}}\n",
                                   kInline);
      },
      kInline, 4, "appearance.turbidity.min");
}

// `sensor` draws each frame's read noise, auto-exposure target and white-balance scales within
// their ranges (keys left out stay unset), leaves every other draw, and needs a camera with a
// sensor.
TEST(RandomFrames, SensorVariationIsDrawnPerFrame) {
  const std::string imx =
      "scenes:\n  - {file: ../../scenes/yas_marina_straight.yaml}\n"
      "camera: ../../assets/cameras/eav24_front_left_imx728.yaml\n";
  const std::unique_ptr<RandomFrames> plain = LoadRandomFramesFromString(imx, kInline);
  const std::unique_ptr<RandomFrames> varied =
      LoadRandomFramesFromString(imx +
                                     "sensor:\n  read_noise_e: {min: 1, max: 6}\n  "
                                     "white_balance_scale: {min: 0.9, max: 1.1}\n",
                                 kInline);
  // (The camera's record carries its sensor; the draws' ranges are the configuration's own.)
  EXPECT_EQ(plain->ConfigJson().find("\"read_noise_e\":{\"min\""), std::string::npos);
  EXPECT_NE(varied->ConfigJson().find("\"read_noise_e\":{\"min\""), std::string::npos);
  std::set<double> noises;
  for (int k = 0; k < 40; ++k) {
    const FramePlan a = plain->Plan(k, 3), b = varied->Plan(k, 3);
    ExpectSamePlan(a, b);
    EXPECT_EQ(a.sensor, SensorVariation{});
    ASSERT_TRUE(b.sensor.read_noise_e.has_value());
    EXPECT_GE(*b.sensor.read_noise_e, 1.0);
    EXPECT_LT(*b.sensor.read_noise_e, 6.0);
    EXPECT_FALSE(b.sensor.ae_target.has_value());
    for (double scale : b.sensor.white_balance_scale) {
      EXPECT_GE(scale, 0.9);
      EXPECT_LT(scale, 1.1);
    }
    noises.insert(*b.sensor.read_noise_e);
  }
  EXPECT_EQ(noises.size(), 40u);
  ExpectInputError(
      [&] { LoadRandomFramesFromString(kHeader + "sensor: {read_noise_e: 2}\n", kInline); },
      kInline, 4, "sensor");
  ExpectInputError(
      [&] {
        LoadRandomFramesFromString(imx + "sensor: {white_balance_scale: {min: 0.1}}\n", kInline);
      },
      kInline, 4, "sensor.white_balance_scale.min");
}

TEST(RandomFrames, BadFixturesNameFileLineAndKey) {
  const std::string unknown = kFixtures + "bad_random_unknown_key.yaml";
  ExpectInputError([&] { LoadRandomFrames(unknown); }, unknown, 7, "sun.azimut_deg");
  const std::string min_max = kFixtures + "bad_random_min_gt_max.yaml";
  ExpectInputError([&] { LoadRandomFrames(min_max); }, min_max, 6, "range_m.min");
  const std::string split = kFixtures + "bad_random_split.yaml";
  ExpectInputError([&] { LoadRandomFrames(split); }, split, 6, "split");
  const std::string missing = kFixtures + "bad_random_missing_scene.yaml";
  ExpectInputError([&] { LoadRandomFrames(missing); }, missing, 4, "scenes[1].file");
}

TEST(RandomFrames, StrictChecks) {
  const auto load = [](const std::string& text) {
    return [text] { LoadRandomFramesFromString(text, kInline); };
  };
  ExpectInputError(load(kHeader + "cars: {min: 1, max: 9}\n"), kInline, 4, "cars.max");
  ExpectInputError(load(kHeader + "cars: {min: -1, max: 2}\n"), kInline, 4, "cars.min");
  ExpectInputError(load(kHeader + "cars: {min: 1.5, max: 2}\n"), kInline, 4, "cars.min");
  ExpectInputError(load(kHeader + "range_m: {min: 0, max: 2}\n"), kInline, 4, "range_m.min");
  ExpectInputError(load(kHeader + "exposure: {min: 0.9, max: 0.8}\n"), kInline, 4, "exposure.min");
  ExpectInputError(load(kHeader + "heading_deg: {min: -10, max: 360}\n"), kInline, 4,
                   "heading_deg.max");
  ExpectInputError(load(kHeader + "sun: {elevation_deg: {min: 0, max: 95}}\n"), kInline, 4,
                   "sun.elevation_deg.max");
  ExpectInputError(load(kHeader + "split: {train: 0.5, val: 0.5, test: 1e-8}\n"), kInline, 4,
                   "split");
  ExpectInputError(load(kHeader + "split: {train: 1.1, val: -0.1}\n"), kInline, 4, "split.val");
  ExpectInputError(load(kHeader + "livery: [red, mauve]\n"), kInline, 4, "livery");
  ExpectInputError(load(kHeader + "lateral_m: {min: 7, max: 9}\n"), kInline, 4, "lateral_m");
  ExpectInputError(load(kHeader + "ego: {d_m: -7}\n"), kInline, 4, "ego.d_m");
  ExpectInputError(load(kHeader + "max_attempts: 0\n"), kInline, 4, "max_attempts");
  ExpectInputError(load(kHeader + "min_gap_m: -1\n"), kInline, 4, "min_gap_m");
  ExpectInputError(load(kHeader + "range_m: {max: 1500}\n"), kInline, 2, "scenes[0].file");
  ExpectInputError(load("scenes:\n  - {file: ../../scenes/esses.yaml, weight: 0}\n"
                        "camera: ../../assets/cameras/eav24_front_left.yaml\n"),
                   kInline, 2, "scenes[0].weight");
  ExpectInputError(load("camera: ../../assets/cameras/eav24_front_left.yaml\n"), kInline, 1,
                   "scenes");
  ExpectInputError(load("scenes: []\ncamera: ../../assets/cameras/eav24_front_left.yaml\n"),
                   kInline, 1, "scenes");
  ExpectInputError(load("scenes:\n  - {file: ../../scenes/esses.yaml}\n"), kInline, 1, "camera");
  ExpectInputError(load(kHeader + "frobnicate: 1\n"), kInline, 4, "frobnicate");
  RandomFramesLoadOptions options;
  options.car_height = 0.0;
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace sparksim
