// Scripted scenarios: monotone keyframe interpolation with known answers, relative motion,
// closed-track wrap, the YAML format's errors (file, line, key), the plan-view footprint test,
// and the shipped scenarios: every frame finite, on the road and collision-free, and the
// occlusions they are meant to show present in their exact labels.
#include "sparksim/scene/scenario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sparksim/asset/asset.h"
#include "sparksim/core/error.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/render/labeler.h"
#include "sparksim/render/stage.h"
#include "test_input_error.h"

namespace sparksim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

const char* const kScenarioNames[] = {"approach_120m",  "side_by_side", "hairpin_turn",
                                      "wall_occlusion", "car_train",    "banked_pack"};

std::string SourcePath(const std::string& relative) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/" + relative;
}
std::string ScenarioPath(const std::string& name) {
  return SourcePath("scenarios/" + name + ".yaml");
}
std::string FixturePath(const std::string& name) { return SourcePath("tests/fixtures/" + name); }

// Inline scenarios resolve their paths as if they were fixtures.
std::unique_ptr<Scenario> FromText(const std::string& text,
                                   const ScenarioLoadOptions& options = {}) {
  return LoadScenarioFromString(text, FixturePath("inline_scenario.yaml"), options);
}

const std::string kYas =
    "scene: ../../scenes/yas_marina_straight.yaml\n"
    "camera: ../../assets/cameras/eav24_front_left.yaml\n";
const std::string kOval =
    "scene: ../../scenes/banked_oval.yaml\n"
    "camera: ../../assets/cameras/eav24_front_left.yaml\n";

Eigen::Isometry3d WorldFromCar(const Track& track, const CarOnTrack& car) {
  Eigen::Isometry3d pose = track.WorldFromTrack(car.s, car.d);
  pose.linear() = pose.linear() * Eigen::AngleAxisd(car.yaw, Eigen::Vector3d::UnitZ());
  return pose;
}

Eigen::Isometry3d PlanarPose(double x, double y, double yaw) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(x, y, 0.0);
  return pose;
}

// ---------------------------------------------------------------------------------------------
// Motion.

TEST(MotionTest, ReproducesKeyframesExactly) {
  const Motion m = KeyframedMotion({{0.0, 100.0, 0.5, 0.0},
                                    {0.7, 130.0, 1.5, 2 * kDeg},
                                    {2.0, 131.0, -3.0, -4 * kDeg},
                                    {2.5, 190.0, -3.0, 1 * kDeg},
                                    {6.0, 400.0, 2.0, 0.0}});
  for (const Keyframe& k : m.keyframes) {
    const CarOnTrack p = m.At(k.t);
    EXPECT_EQ(p.s, k.s) << "t = " << k.t;
    EXPECT_EQ(p.d, k.d) << "t = " << k.t;
    EXPECT_EQ(p.yaw, k.yaw) << "t = " << k.t;
  }
  // Outside the keyframes the end values hold.
  EXPECT_EQ(m.At(-1.0).s, 100.0);
  EXPECT_EQ(m.At(7.0).s, 400.0);
  EXPECT_EQ(m.At(7.0).d, 2.0);
}

TEST(MotionTest, KnownPchipValues) {
  // y = 0, 1, 4 at x = 0, 1, 2: interior slope 6 / (3/1 + 3/3) = 1.5 (weighted harmonic mean),
  // end slopes 0 (the three-point value 0) and 4; the Hermite cubics give these midpoints.
  const Motion m = KeyframedMotion({{0.0, 0.0}, {1.0, 1.0}, {2.0, 4.0}});
  EXPECT_NEAR(m.At(0.5).s, 0.3125, 1e-12);
  EXPECT_NEAR(m.At(1.5).s, 2.1875, 1e-12);
  // Two keyframes: linear.
  const Motion line = KeyframedMotion({{1.0, 10.0, 1.0, 0.0}, {3.0, 50.0, -1.0, 0.2}});
  for (double t = 1.0; t <= 3.0; t += 0.125) {
    EXPECT_NEAR(line.At(t).s, 10.0 + 20.0 * (t - 1.0), 1e-12);
    EXPECT_NEAR(line.At(t).d, 1.0 - (t - 1.0), 1e-12);
    EXPECT_NEAR(line.At(t).yaw, 0.1 * (t - 1.0), 1e-12);
  }
}

TEST(MotionTest, MonotoneBetweenIncreasingKeyframesAndNoOvershoot) {
  // Strongly varying speeds, a stop (equal s) and a lane change in d with a hold.
  const Motion m = KeyframedMotion({{0.0, 0.0, 0.0},
                                    {0.3, 30.0, 0.0},
                                    {1.0, 31.0, 3.0},
                                    {1.5, 31.0, 3.0},
                                    {2.0, 90.0, -2.0},
                                    {5.0, 95.0, -2.0},
                                    {5.2, 150.0, 4.0}});
  double prev_s = -1.0;
  for (int i = 0; i <= 52000; ++i) {
    const double t = i * 1e-4;
    const CarOnTrack p = m.At(t);
    EXPECT_GE(p.s, prev_s) << "s runs backwards at t = " << t;
    prev_s = p.s;
    // Between two keyframes, d stays within their values.
    std::size_t k = 0;
    while (k + 2 < m.keyframes.size() && m.keyframes[k + 1].t <= t) ++k;
    const double lo = std::min(m.keyframes[k].d, m.keyframes[k + 1].d);
    const double hi = std::max(m.keyframes[k].d, m.keyframes[k + 1].d);
    ASSERT_GE(p.d, lo - 1e-12) << "t = " << t;
    ASSERT_LE(p.d, hi + 1e-12) << "t = " << t;
  }
  // The stop holds exactly.
  EXPECT_EQ(m.At(1.25).s, 31.0);
  EXPECT_EQ(m.At(1.25).d, 3.0);
}

TEST(MotionTest, IsContinuouslyDifferentiable) {
  const Motion m = KeyframedMotion({{0.0, 0.0}, {1.0, 40.0}, {2.0, 60.0}, {4.0, 150.0}});
  for (const double t : {1.0, 2.0}) {
    const double h = 1e-6;
    const double left = (m.At(t).s - m.At(t - h).s) / h;
    const double right = (m.At(t + h).s - m.At(t).s) / h;
    EXPECT_NEAR(left, right, 1e-3) << "t = " << t;
  }
}

TEST(MotionTest, ConstantSpeedIsExact) {
  const Motion m = ConstantSpeedMotion(100.0, -1.5, 60.0, 3 * kDeg);
  for (int k = 0; k <= 200; ++k) {
    const double t = k / 20.0;
    const CarOnTrack p = m.At(t);
    EXPECT_EQ(p.s, 100.0 + 60.0 * t);
    EXPECT_EQ(p.d, -1.5);
    EXPECT_EQ(p.yaw, 3 * kDeg);
  }
}

// The rates a frame plan carries are the interpolation's derivative: against central
// differences of At everywhere inside the keyframes, the slope of a two-keyframe line, the
// speed of a constant-speed motion, zero where the end values are held.
TEST(MotionTest, RatesAreTheDerivativeOfThePath) {
  const Motion m = KeyframedMotion({{0.0, 0.0, 0.5, 0.0},
                                    {1.0, 40.0, -1.0, 0.1},
                                    {2.0, 60.0, -1.0, -0.2},
                                    {4.0, 150.0, 2.0, 0.0}});
  for (double t = 0.013; t < 4.0; t += 0.0917) {
    const double h = 1e-6;
    const CarOnTrack a = m.At(t - h), b = m.At(t + h);
    const CarOnTrackRate r = m.RateAt(t);
    EXPECT_NEAR(r.s, (b.s - a.s) / (2 * h), 1e-5 * (1 + std::abs(r.s))) << t;
    EXPECT_NEAR(r.d, (b.d - a.d) / (2 * h), 1e-5) << t;
    EXPECT_NEAR(r.yaw, (b.yaw - a.yaw) / (2 * h), 1e-5) << t;
  }
  const CarOnTrackRate held = m.RateAt(5.0);
  EXPECT_TRUE(held.at_rest());
  EXPECT_TRUE(m.RateAt(-1.0).at_rest());
  const CarOnTrackRate line =
      KeyframedMotion({{1.0, 10.0, 1.0, 0.0}, {3.0, 50.0, -1.0, 0.2}}).RateAt(2.2);
  EXPECT_DOUBLE_EQ(line.s, 20.0);
  EXPECT_DOUBLE_EQ(line.d, -1.0);
  EXPECT_DOUBLE_EQ(line.yaw, 0.1);
  const CarOnTrackRate constant = ConstantSpeedMotion(100.0, -1.5, 60.0, 3 * kDeg).RateAt(7.0);
  EXPECT_EQ(constant.s, 60.0);
  EXPECT_EQ(constant.d, 0.0);
  EXPECT_EQ(constant.yaw, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Scenario loading and plans.

TEST(ScenarioTest, FrameCountAndTimes) {
  auto sc = FromText(kYas + "duration_s: 6\nego: {s: 100, speed_mps: 50}\n");
  EXPECT_EQ(sc->rate_hz(), 20.0);
  EXPECT_EQ(sc->num_frames(), 121);  // t = 0, 0.05, ..., 6
  EXPECT_EQ(sc->FrameTime(120), 6.0);
  EXPECT_EQ(sc->name(), "inline_scenario");
  // The last frame lies at or before the duration.
  sc = FromText(kYas + "rate_hz: 45\nduration_s: 1.0\nego: {s: 100}\n");
  EXPECT_EQ(sc->num_frames(), 46);
  sc = FromText(kYas + "rate_hz: 20\nduration_s: 0.99\nego: {s: 100}\n");
  EXPECT_EQ(sc->num_frames(), 20);
  EXPECT_LE(sc->FrameTime(sc->num_frames() - 1), 0.99);
  // A product just below an integer through rounding still counts the frame at duration_s.
  sc = FromText(kYas + "rate_hz: 3\nduration_s: 0.3333333333333333\nego: {s: 100}\n");
  EXPECT_EQ(sc->num_frames(), 2);
  EXPECT_THROW(sc->Plan(2, 0), std::out_of_range);
  EXPECT_THROW(sc->Plan(-1, 0), std::out_of_range);
}

TEST(ScenarioTest, PlanFollowsMotionsAndIgnoresSeed) {
  auto sc = FromText(kYas +
                     "duration_s: 2\n"
                     "exposure: 0.8\n"
                     "sun: {elevation_deg: 20}\n"
                     "ego: {s: 100, d: -2, speed_mps: 50, yaw_deg: 1}\n"
                     "opponents:\n"
                     "  - name: red\n"
                     "    livery: red\n"
                     "    keyframes: [{t: 0, s: 150, d: 1}, {t: 1, s: 180, d: 2, yaw_deg: -3},"
                     " {t: 2, s: 200}]\n");
  ASSERT_EQ(sc->opponents().size(), 1u);
  const FramePlan plan = sc->Plan(20, 12345);
  EXPECT_EQ(plan.frame, 20);
  EXPECT_EQ(plan.time_s, 1.0);
  EXPECT_EQ(plan.scene, 0);
  EXPECT_EQ(plan.split, "test");
  EXPECT_EQ(plan.ego.s, 150.0);
  EXPECT_EQ(plan.ego.d, -2.0);
  EXPECT_NEAR(plan.ego.yaw, 1 * kDeg, 1e-15);
  ASSERT_EQ(plan.cars.size(), 1u);
  EXPECT_EQ(plan.cars[0].pose.s, 180.0);
  EXPECT_EQ(plan.cars[0].pose.d, 2.0);
  EXPECT_NEAR(plan.cars[0].pose.yaw, -3 * kDeg, 1e-15);
  ASSERT_TRUE(plan.cars[0].livery.has_value());
  EXPECT_TRUE(plan.cars[0].livery->isApprox(ParseColor("red")));
  EXPECT_EQ(plan.exposure, 0.8);
  ASSERT_TRUE(plan.sun.has_value());
  EXPECT_NEAR(plan.sun->elevation, 20 * kDeg, 1e-15);
  EXPECT_NEAR(plan.sun->azimuth, 215 * kDeg, 1e-12);  // the scene's
  EXPECT_EQ(plan.sun->intensity, sc->scenes()[0].sun.intensity);
  // The seed does not matter.
  const FramePlan other = sc->Plan(20, 99);
  EXPECT_EQ(other.cars[0].pose.s, plan.cars[0].pose.s);
  EXPECT_EQ(other.ego.s, plan.ego.s);

  // Without overrides: no sun, the default exposure, the asset's livery.
  sc = FromText(kYas + "duration_s: 1\nego: {s: 100}\nopponents: [{s: 130}]\n");
  EXPECT_FALSE(sc->Plan(0, 0).sun.has_value());
  EXPECT_EQ(sc->Plan(0, 0).exposure, FramePlan{}.exposure);
  EXPECT_FALSE(sc->Plan(0, 0).cars[0].livery.has_value());
  EXPECT_EQ(sc->opponents()[0].name, "car1");
}

TEST(ScenarioTest, RelativeToEgoAddsTheEgosPosition) {
  auto sc = FromText(kYas +
                     "duration_s: 4\n"
                     "ego:\n"
                     "  keyframes: [{t: 0, s: 100, d: -3}, {t: 2, s: 190, d: 1},"
                     " {t: 4, s: 300, d: 2, yaw_deg: 2}]\n"
                     "opponents:\n"
                     "  - {relative_to: ego, s: 20, d: 1.5, speed_mps: -2, yaw_deg: 4}\n"
                     "  - relative_to: ego\n"
                     "    keyframes: [{t: 0, s: -15, d: -3}, {t: 4, s: 15, d: -2.5}]\n");
  ASSERT_EQ(sc->opponents().size(), 2u);
  EXPECT_TRUE(sc->opponents()[0].relative_to_ego);
  for (std::int64_t k = 0; k < sc->num_frames(); ++k) {
    const double t = sc->FrameTime(k);
    const FramePlan plan = sc->Plan(k, 0);
    const CarOnTrack ego = sc->ego().At(t);
    EXPECT_EQ(plan.ego.s, ego.s);
    EXPECT_DOUBLE_EQ(plan.cars[0].pose.s, ego.s + 20.0 - 2.0 * t) << "t = " << t;
    EXPECT_DOUBLE_EQ(plan.cars[0].pose.d, ego.d + 1.5) << "t = " << t;
    EXPECT_DOUBLE_EQ(plan.cars[0].pose.yaw, 4 * kDeg) << "yaw is not an offset";
    EXPECT_NEAR(plan.cars[1].pose.s, ego.s - 15.0 + 7.5 * t, 1e-9) << "t = " << t;
    EXPECT_NEAR(plan.cars[1].pose.d, ego.d - 3.0 + 0.125 * t, 1e-9) << "t = " << t;
    // Rates: the ego's own, and the ego's plus the offsets' for cars relative to it.
    const CarOnTrackRate ego_rate = sc->ego().RateAt(t);
    EXPECT_EQ(plan.ego_rate.s, ego_rate.s);
    EXPECT_DOUBLE_EQ(plan.cars[0].rate.s, ego_rate.s - 2.0) << "t = " << t;
    EXPECT_DOUBLE_EQ(plan.cars[0].rate.d, ego_rate.d) << "t = " << t;
    EXPECT_EQ(plan.cars[0].rate.yaw, 0.0) << "yaw is not an offset";
    if (t < 4.0) {  // at the last keyframe the held end begins: no rate
      EXPECT_NEAR(plan.cars[1].rate.s, ego_rate.s + 7.5, 1e-9) << "t = " << t;
      EXPECT_NEAR(plan.cars[1].rate.d, ego_rate.d + 0.125, 1e-9) << "t = " << t;
    } else {
      EXPECT_EQ(plan.cars[1].rate.s, ego_rate.s);
    }
    EXPECT_TRUE(plan.window.still());
  }
}

TEST(ScenarioTest, ClosedTrackWrapsS) {
  auto sc = FromText(kOval +
                     "duration_s: 3\n"
                     "ego: {s: 2000, speed_mps: 60}\n"
                     "opponents:\n"
                     "  - {relative_to: ego, s: 40, d: 2}\n"
                     "  - {s: 2050, d: -3, speed_mps: 70}\n");
  const double length = sc->scenes()[0].track.length();
  ASSERT_NEAR(length, 800.0 + 400.0 * kPi, 1e-6);
  for (std::int64_t k = 0; k < sc->num_frames(); ++k) {
    const double t = sc->FrameTime(k);
    const FramePlan plan = sc->Plan(k, 0);
    EXPECT_GE(plan.ego.s, 0.0);
    EXPECT_LT(plan.ego.s, length);
    EXPECT_NEAR(plan.ego.s, std::fmod(2000.0 + 60.0 * t, length), 1e-9);
    EXPECT_NEAR(plan.cars[0].pose.s, std::fmod(2040.0 + 60.0 * t, length), 1e-9);
    EXPECT_NEAR(plan.cars[1].pose.s, std::fmod(2050.0 + 70.0 * t, length), 1e-9);
  }
  // At the end all three have wrapped past s = 0.
  const FramePlan last = sc->Plan(sc->num_frames() - 1, 0);
  EXPECT_LT(last.ego.s, 200.0);
  EXPECT_LT(last.cars[0].pose.s, 200.0);
}

TEST(ScenarioTest, ConfigJsonIsCanonicalAndInSiUnits) {
  const std::string text = kYas +
                           "name: json_check\n"
                           "description: checks the JSON\n"
                           "duration_s: 2\n"
                           "ego: {s: 100, speed_mps: 50}\n"
                           "opponents:\n"
                           "  - {name: a, livery: blue, keyframes: [{t: 0, s: 150, yaw_deg: 90},"
                           " {t: 2, s: 250}]}\n"
                           "expect:\n"
                           "  detector: oracle:paper_like\n"
                           "  max_aoe_deg: 10\n"
                           "  range_bins: [{range_m: [0, 40], min_recall: 0.9}]\n";
  const auto a = FromText(text);
  const auto b = FromText(text);
  EXPECT_EQ(a->ConfigJson(), b->ConfigJson());
  const nlohmann::json j = nlohmann::json::parse(a->ConfigJson());
  EXPECT_EQ(j["name"], "json_check");
  EXPECT_EQ(j["scene"]["path"], "../../scenes/yas_marina_straight.yaml");
  EXPECT_EQ(j["scene"]["name"], "yas_marina_straight");
  EXPECT_EQ(j["camera"]["width"], 1920);
  EXPECT_EQ(j["num_frames"], 41);
  EXPECT_EQ(j["ego"]["motion"]["speed"], 50.0);
  EXPECT_NEAR(j["opponents"][0]["motion"]["keyframes"][0]["yaw"].get<double>(), 0.5 * kPi, 1e-12);
  EXPECT_EQ(j["opponents"][0]["id"], 1);
  EXPECT_EQ(j["opponents"][0]["relative_to"], "track");
  EXPECT_EQ(j["expect"]["detector"], "oracle:paper_like");
  EXPECT_NEAR(j["expect"]["overall"]["max_aoe"].get<double>(), 10 * kDeg, 1e-12);
  EXPECT_EQ(j["expect"]["range_bins"][0]["range_m"][1], 40.0);
  // A different scenario gives a different configuration.
  const auto c = FromText(text + "exposure: 0.7\n");
  EXPECT_NE(a->ConfigJson(), c->ConfigJson());
}

TEST(ScenarioTest, ExpectationsAreRead) {
  auto sc = FromText(kYas +
                     "duration_s: 1\nego: {s: 100}\n"
                     "expect:\n"
                     "  min_recall: 0.9\n"
                     "  max_ate_m: 1.5\n"
                     "  range_bins:\n"
                     "    - {range_m: [0, 40], min_recall: 0.95, max_ate_m: 0.5, max_aoe_deg: 5}\n"
                     "    - {range_m: [40, 120], max_aoe_deg: 15}\n");
  ASSERT_TRUE(sc->expectations().has_value());
  const Expectations& e = *sc->expectations();
  EXPECT_EQ(e.detector, "");
  EXPECT_EQ(e.line, 5);
  EXPECT_EQ(e.overall.min_recall, 0.9);
  EXPECT_EQ(e.overall.max_ate_m, 1.5);
  EXPECT_FALSE(e.overall.max_aoe.has_value());
  ASSERT_EQ(e.range_bins.size(), 2u);
  EXPECT_EQ(e.range_bins[0].min_m, 0.0);
  EXPECT_EQ(e.range_bins[0].max_m, 40.0);
  EXPECT_NEAR(*e.range_bins[0].limits.max_aoe, 5 * kDeg, 1e-15);
  EXPECT_FALSE(e.range_bins[1].limits.min_recall.has_value());
  EXPECT_FALSE(FromText(kYas + "duration_s: 1\nego: {s: 100}\n")->expectations().has_value());
}

TEST(ScenarioTest, MinGapOptionWidensTheFootprints) {
  const std::string text = kYas + "duration_s: 1\nego: {s: 100}\nopponents: [{s: 108}]\n";
  EXPECT_NO_THROW(FromText(text));  // 8 m apart, 2.767 m between the bumpers
  ScenarioLoadOptions options;
  options.min_gap_m = 3.0;
  EXPECT_THROW(FromText(text, options), InputError);
  options.min_gap_m = -1.0;
  EXPECT_THROW(FromText(text, options), std::invalid_argument);
}

struct BadFixture {
  const char* file;
  int line;
  const char* key;
  const char* fragment;
};

class ScenarioBadFixtureTest : public testing::TestWithParam<BadFixture> {};

TEST_P(ScenarioBadFixtureTest, NamesFileLineAndKey) {
  const BadFixture& f = GetParam();
  const std::string path = FixturePath(f.file);
  ExpectInputError([&] { LoadScenario(path); }, path, f.line, f.key, f.fragment);
}

INSTANTIATE_TEST_SUITE_P(
    ScenarioFixtures, ScenarioBadFixtureTest,
    testing::Values(
        BadFixture{"bad_scenario_unknown_key.yaml", 9, "opponents[0].speed_mp", "unknown key"},
        BadFixture{"bad_scenario_keyframe_order.yaml", 12, "opponents[1].keyframes[2].t",
                   "increase strictly"},
        BadFixture{"bad_scenario_overlap.yaml", 8, "opponents[1]", "at t = 0 s"},
        BadFixture{"bad_scenario_missing_scene.yaml", 3, "scene", "no_such_scene.yaml"},
        BadFixture{"bad_scenario_short_keyframes.yaml", 12, "opponents[0].keyframes[2].t",
                   "last frame at t = 5 s"},
        BadFixture{"bad_scenario_off_track.yaml", 7, "opponents[0]", "off the open track"},
        BadFixture{"bad_scenario_range_bin.yaml", 10, "expect.range_bins[1].range_m",
                   "min must be below max"}),
    [](const testing::TestParamInfo<BadFixture>& info) {
      std::string name = info.param.file;
      name = name.substr(std::string("bad_scenario_").size());
      return name.substr(0, name.find('.'));
    });

TEST(ScenarioTest, InlineErrors) {
  const std::string file = FixturePath("inline_scenario.yaml");
  auto expect = [&](const std::string& text, int line, const std::string& key) {
    ExpectInputError([&] { FromText(text); }, file, line, key);
  };
  expect(kYas + "ego: {s: 100}\n", 1, "duration_s");
  expect(kYas + "duration_s: 1\n", 1, "ego");
  expect(kYas + "duration_s: -1\nego: {s: 100}\n", 3, "duration_s");
  expect(kYas + "duration_s: 1\nrate_hz: 0\nego: {s: 100}\n", 4, "rate_hz");
  expect("scene: ../../scenes/yas_marina_straight.yaml\nduration_s: 1\nego: {s: 100}\n", 1,
         "camera");
  expect(
      "scene: ../../scenes/yas_marina_straight.yaml\ncamera: nope.yaml\nduration_s: 1\n"
      "ego: {s: 100}\n",
      2, "camera");
  expect(kYas + "duration_s: 1\nego: {d: 1}\n", 4, "ego.s");
  expect(kYas + "duration_s: 1\nego: {s: 100, keyframes: [{t: 0, s: 100}]}\n", 4, "ego.s");
  expect(kYas + "duration_s: 1\nego:\n  keyframes: [{t: 0.5, s: 100}, {t: 1, s: 110}]\n", 5,
         "ego.keyframes[0].t");
  expect(kYas + "duration_s: 1\nego:\n  keyframes: []\n", 5, "ego.keyframes");
  expect(kYas + "duration_s: 1\nego: {s: 100, d: 8}\n", 4, "ego");  // beyond the 7.5 m edge
  expect(kYas + "duration_s: 1\nego: {s: 100, speed_mps: -1}\n", 4, "ego.speed_mps");
  expect(kYas + "duration_s: 1\nego: {s: 100}\nopponents:\n  - {s: 150, livery: nope}\n", 6,
         "opponents[0].livery");
  expect(kYas + "duration_s: 1\nego: {s: 100}\nopponents:\n  - {s: 150, livery: }\n", 6,
         "opponents[0].livery");
  expect(kYas + "duration_s: 1\nego: {s: 100}\nopponents:\n  - {s: 150, relative_to: car}\n", 6,
         "opponents[0].relative_to");
  expect(kYas +
             "duration_s: 1\nego: {s: 100}\nopponents:\n  - {s: 150, name: a}\n"
             "  - {s: 180, name: a}\n",
         7, "opponents[1].name");
  expect(kYas + "duration_s: 1\nego: {s: 100, name: me}\n", 4, "ego.name");
  expect(kYas + "duration_s: 1\nego: {s: 100}\nexpect: {min_recall: 1.5}\n", 5,
         "expect.min_recall");
  expect(kYas + "duration_s: 1\nego: {s: 100}\nexpect: {max_ate_m: 0}\n", 5, "expect.max_ate_m");
  expect(kYas + "duration_s: 1\nego: {s: 100}\nsun: {elevation_deg: 100}\n", 5,
         "sun.elevation_deg");
  expect(kYas + "duration_s: 1\nego: {s: 100}\nexposure: 0\n", 5, "exposure");
  // A car on the road but half inside a wall that stands at the road's edge: named with the
  // barrier's side; yawed across the road it reaches the wall sooner.
  const std::string kWall =
      "scene: wall_at_edge.yaml\ncamera: ../../assets/cameras/eav24_front_left.yaml\n";
  EXPECT_NO_THROW(FromText(kWall + "duration_s: 1\nego: {s: 100, d: 4.0}\n"));
  ExpectInputError([&] { FromText(kWall + "duration_s: 1\nego: {s: 100, d: 4.5}\n"); }, file, 4,
                   "ego", "0.45 m into the barrier on the left");
  ExpectInputError(
      [&] {
        FromText(kWall +
                 "duration_s: 1\nego: {s: 100}\nopponents:\n  - {s: 150, d: -3, yaw_deg: 90}\n");
      },
      file, 6, "opponents[0]", "into the barrier on the right");
  // Overlap in the middle of the run: the later car is named with the time.
  ExpectInputError(
      [&] {
        FromText(kYas +
                 "duration_s: 2\nego: {s: 100, speed_mps: 50}\n"
                 "opponents:\n  - {s: 130, speed_mps: 30}\n");
      },
      file, 6, "opponents[0]", "at t = 1.");
}

// ---------------------------------------------------------------------------------------------
// Footprints.

TEST(FootprintTest, SideBySide) {
  const double l = 5.233, w = 1.9;
  const Eigen::Isometry3d a = PlanarPose(0.0, 0.0, 0.0);
  EXPECT_TRUE(FootprintsOverlap(a, PlanarPose(0.0, 1.9, 0.0), l, w));  // touching counts
  EXPECT_FALSE(FootprintsOverlap(a, PlanarPose(0.0, 2.0, 0.0), l, w));
  EXPECT_TRUE(FootprintsOverlap(a, PlanarPose(0.0, 2.0, 0.0), l, w, 0.06));  // 2 x margin
  EXPECT_TRUE(FootprintsOverlap(a, PlanarPose(5.2, 0.0, 0.0), l, w));
  EXPECT_FALSE(FootprintsOverlap(a, PlanarPose(5.3, 0.0, 0.0), l, w));
  // Symmetric.
  EXPECT_TRUE(FootprintsOverlap(PlanarPose(0.0, 1.9, 0.0), a, l, w));
  EXPECT_FALSE(FootprintsOverlap(PlanarPose(0.0, 2.0, 0.0), a, l, w));
}

TEST(FootprintTest, RotatedNinetyDegrees) {
  const double l = 5.233, w = 1.9;
  const Eigen::Isometry3d a = PlanarPose(0.0, 0.0, 0.0);
  // b across a's nose: half length of a plus half width of b = 2.6165 + 0.95 = 3.5665.
  EXPECT_TRUE(FootprintsOverlap(a, PlanarPose(3.5, 0.0, 0.5 * kPi), l, w));
  EXPECT_FALSE(FootprintsOverlap(a, PlanarPose(3.6, 0.0, 0.5 * kPi), l, w));
  // b beside a, pointing sideways: half width of a plus half length of b = 3.5665.
  EXPECT_TRUE(FootprintsOverlap(a, PlanarPose(0.0, 3.5, 0.5 * kPi), l, w));
  EXPECT_FALSE(FootprintsOverlap(a, PlanarPose(0.0, 3.6, 0.5 * kPi), l, w));
  // Both rotated by 90 deg: the side-by-side case turned.
  EXPECT_TRUE(
      FootprintsOverlap(PlanarPose(0.0, 0.0, 0.5 * kPi), PlanarPose(1.9, 0.0, 0.5 * kPi), l, w));
  EXPECT_FALSE(
      FootprintsOverlap(PlanarPose(0.0, 0.0, 0.5 * kPi), PlanarPose(2.0, 0.0, 0.5 * kPi), l, w));
  // 45 deg: b's width axis separates them at (-2.5, 2.5), where the bounding circles still
  // overlap: 2.5 sqrt(2) = 3.536 > 0.95 + (2.6165 + 0.95) / sqrt(2) = 3.472.
  EXPECT_FALSE(FootprintsOverlap(a, PlanarPose(-2.5, 2.5, 0.25 * kPi), l, w));
  EXPECT_TRUE(FootprintsOverlap(a, PlanarPose(-2.4, 2.4, 0.25 * kPi), l, w));
}

TEST(FootprintTest, AgreesWithPointSampling) {
  // Dense sampling of one footprint against the other rectangle, at many poses.
  const double l = 5.233, w = 1.9;
  auto inside = [&](const Eigen::Isometry3d& pose, const Eigen::Vector2d& p) {
    const Eigen::Vector3d local = pose.inverse() * Eigen::Vector3d(p.x(), p.y(), 0.0);
    return std::abs(local.x()) <= 0.5 * l && std::abs(local.y()) <= 0.5 * w;
  };
  const Eigen::Isometry3d a = PlanarPose(0.0, 0.0, 0.0);
  int checked = 0;
  for (double x = -6.0; x <= 6.0; x += 0.7) {
    for (double y = -4.0; y <= 4.0; y += 0.45) {
      for (double yaw = 0.0; yaw < kPi; yaw += 0.3) {
        const Eigen::Isometry3d b = PlanarPose(x, y, yaw);
        bool sampled = false;
        for (double u = -0.5 * l; u <= 0.5 * l + 1e-9 && !sampled; u += l / 60) {
          for (double v = -0.5 * w; v <= 0.5 * w + 1e-9 && !sampled; v += w / 24) {
            const Eigen::Vector3d p = b * Eigen::Vector3d(u, v, 0.0);
            sampled = inside(a, p.head<2>());
          }
        }
        const bool sat = FootprintsOverlap(a, b, l, w);
        if (sampled) {
          EXPECT_TRUE(sat) << x << " " << y << " " << yaw;
        }
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

// ---------------------------------------------------------------------------------------------
// Shipped scenarios.

const Scenario& Shipped(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Scenario>> scenarios;
  if (!scenarios.count(name)) scenarios[name] = LoadScenario(ScenarioPath(name));
  return *scenarios.at(name);
}

class ShippedScenarioTest : public testing::TestWithParam<const char*> {};

TEST_P(ShippedScenarioTest, EveryFrameIsFiniteOnTheRoadAndCollisionFree) {
  const Scenario& sc = Shipped(GetParam());
  EXPECT_EQ(sc.name(), GetParam());
  EXPECT_FALSE(sc.description().empty());
  EXPECT_GT(sc.num_frames(), 20);
  EXPECT_FALSE(sc.opponents().empty());
  ASSERT_EQ(sc.scenes().size(), 1u);
  ASSERT_TRUE(sc.expectations().has_value());
  EXPECT_FALSE(sc.expectations()->range_bins.empty());
  const Track& track = sc.scenes()[0].track;
  const Camera camera(sc.camera().intrinsics);
  std::vector<int> frames_in_view(sc.opponents().size(), 0);
  for (std::int64_t k = 0; k < sc.num_frames(); ++k) {
    const FramePlan plan = sc.Plan(k, 0);
    ASSERT_EQ(plan.cars.size(), sc.opponents().size());
    std::vector<CarOnTrack> poses = {plan.ego};
    for (const PlannedCar& car : plan.cars) poses.push_back(car.pose);
    std::vector<Eigen::Isometry3d> world_from_car;
    for (const CarOnTrack& p : poses) {
      ASSERT_TRUE(std::isfinite(p.s) && std::isfinite(p.d) && std::isfinite(p.yaw)) << k;
      EXPECT_GE(p.s, 0.0) << "frame " << k;
      EXPECT_LE(p.s, track.length()) << "frame " << k;
      EXPECT_LE(std::abs(p.d), track.half_width()) << "frame " << k;
      world_from_car.push_back(WorldFromCar(track, p));
      ASSERT_TRUE(world_from_car.back().matrix().allFinite());
    }
    for (std::size_t j = 1; j < poses.size(); ++j) {
      for (std::size_t i = 0; i < j; ++i) {
        EXPECT_FALSE(FootprintsOverlap(world_from_car[i], world_from_car[j], 5.233, 1.9))
            << "frame " << k << ": cars " << i << " and " << j;
      }
    }
    // Opponent centres (half height) in front of the camera and inside the image.
    const Eigen::Isometry3d cam_from_world =
        (world_from_car[0] * sc.camera().vehicle_from_cam).inverse();
    for (std::size_t i = 0; i < plan.cars.size(); ++i) {
      const Eigen::Vector3d centre = world_from_car[i + 1] * Eigen::Vector3d(0, 0, 0.48);
      const Projection p = camera.Project(cam_from_world * centre);
      if (p.in_front && p.uv.x() >= 0 && p.uv.x() < camera.width() && p.uv.y() >= 0 &&
          p.uv.y() < camera.height()) {
        ++frames_in_view[i];
      }
    }
  }
  for (std::size_t i = 0; i < frames_in_view.size(); ++i) {
    EXPECT_GT(frames_in_view[i], sc.num_frames() / 2)
        << sc.opponents()[i].name << " is in view in only " << frames_in_view[i] << " of "
        << sc.num_frames() << " frames";
  }
  // The configuration is JSON.
  EXPECT_TRUE(nlohmann::json::accept(sc.ConfigJson()));
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ShippedScenarioTest, testing::ValuesIn(kScenarioNames),
                         [](const testing::TestParamInfo<const char*>& info) {
                           return std::string(info.param);
                         });

// Exact labels of every frame of a shipped scenario (no image).
std::vector<FrameLabels> LabelAllFrames(const Scenario& sc) {
  static const CarAsset car = LoadCarAsset(SourcePath("assets/eav24/eav24.glb"));
  Stage stage(sc.scenes()[0], car);
  const Camera camera(sc.camera().intrinsics);
  const Labeler labeler(stage.car());
  std::vector<FrameLabels> out;
  for (std::int64_t k = 0; k < sc.num_frames(); ++k) {
    const FramePlan plan = sc.Plan(k, 0);
    std::vector<CarPlacement> cars;
    for (const PlannedCar& c : plan.cars) {
      cars.push_back({stage.WorldFromCarOnTrack(c.pose.s, c.pose.d, c.pose.yaw), c.livery});
    }
    stage.SetCars(cars);
    const Eigen::Isometry3d world_from_cam =
        stage.WorldFromCarOnTrack(plan.ego.s, plan.ego.d, plan.ego.yaw) *
        sc.camera().vehicle_from_cam;
    out.push_back(labeler.Label(stage.world(), camera, world_from_cam));
  }
  return out;
}

// A one-line summary per frame and car: keypoint visibilities (0/1/2, with the occluder of
// each hidden one: s self, t track, a, b, c, ... cars 1, 2, 3, ...) and the distance.
std::string Summary(const CarLabel& car) {
  std::string out;
  for (const KeypointLabel& kp : car.keypoints) {
    if (kp.vis == kOccluded) {
      out += kp.occluder == Occluder::kTrack  ? 't'
             : kp.occluder == Occluder::kSelf ? 's'
                                              : static_cast<char>('a' + kp.occluder_id - 1);
    } else {
      out += static_cast<char>('0' + kp.vis);
    }
  }
  return out + " " + std::to_string(static_cast<int>(std::round(car.distance_m))) + "m";
}

TEST(ScenarioVisibilityTest, WallOcclusionHidesAndShowsTheOpponent) {
  const std::vector<FrameLabels> frames = LabelAllFrames(Shipped("wall_occlusion"));
  int hidden_by_track = 0, visible = 0;
  int first_hidden = -1, last_hidden = -1, visible_after = 0, visible_before = 0;
  std::string summary;  // printed on failure
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const CarLabel& car = frames[k].cars.at(0);
    summary += "frame " + std::to_string(k) + ": " + Summary(car) + "\n";
    bool all_track = true;
    for (const KeypointLabel& kp : car.keypoints) {
      all_track &= kp.vis == kOccluded && kp.occluder == Occluder::kTrack;
    }
    if (all_track) {
      ++hidden_by_track;
      if (first_hidden < 0) first_hidden = static_cast<int>(k);
      last_hidden = static_cast<int>(k);
    }
    if (car.num_visible >= 4) {
      ++visible;
      if (first_hidden < 0) ++visible_before;
      if (first_hidden >= 0 && static_cast<int>(k) > first_hidden) ++visible_after;
    }
  }
  EXPECT_GE(hidden_by_track, 10) << summary;
  EXPECT_GE(visible_before, 10) << summary;
  EXPECT_GE(visible_after, 10) << "the opponent does not reappear\n" << summary;
  EXPECT_GT(visible, static_cast<int>(frames.size()) / 2) << summary;
  EXPECT_GT(last_hidden, first_hidden) << summary;
}

TEST(ScenarioVisibilityTest, CarTrainOccludesItself) {
  const std::vector<FrameLabels> frames = LabelAllFrames(Shipped("car_train"));
  std::set<int> occluded_cars, occluders;
  std::string summary;  // printed on failure
  for (const FrameLabels& f : frames) {
    for (const CarLabel& car : f.cars) {
      summary += std::to_string(car.id) + ": " + Summary(car) + (car.id == 3 ? "\n" : " | ");
      for (const KeypointLabel& kp : car.keypoints) {
        if (kp.vis == kOccluded && kp.occluder == Occluder::kCar) {
          occluded_cars.insert(car.id);
          occluders.insert(kp.occluder_id);
        }
      }
    }
  }
  // The second and third cars are partly hidden by the cars in front of them.
  EXPECT_TRUE(occluded_cars.count(2)) << summary;
  EXPECT_TRUE(occluded_cars.count(3)) << summary;
  EXPECT_TRUE(occluders.count(1)) << summary;
  EXPECT_TRUE(occluders.count(2)) << summary;
  // The first car is never hidden by another car.
  EXPECT_FALSE(occluded_cars.count(1)) << summary;
}

}  // namespace
}  // namespace sparksim
