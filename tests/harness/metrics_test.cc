// The metric table: every expectation of the scenario format has its metric and each metric
// with a limit is one the format can express; the JSON and the tables read the rows; checks
// hold values to limits as the table says, with known answers.
#include "sparksim/harness/metrics.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <set>

#include <gtest/gtest.h>

namespace sparksim {
namespace {

TEST(MetricTableTest, EveryLimitHasItsMetricAndEveryKeyIsUnique) {
  std::set<std::string_view> keys;
  int with_limits = 0;
  for (const Metric& m : MetricTable()) {
    EXPECT_TRUE(keys.insert(m.key).second) << m.key;
    EXPECT_TRUE(m.value || m.json) << m.key;
    if (m.value) {
      EXPECT_FALSE(m.column.empty()) << m.key;
    }
    if (!m.limit) continue;
    ++with_limits;
    EXPECT_TRUE(m.value && m.has_truth && m.measured && !m.check.empty()) << m.key;
  }
  for (const LimitField& f : LimitFields()) {
    int metrics = 0;
    for (const Metric& m : MetricTable()) metrics += m.limit == f.member;
    EXPECT_EQ(metrics, 1) << f.yaml_key;
  }
  EXPECT_EQ(with_limits, static_cast<int>(LimitFields().size()));
}

TEST(MetricTableTest, JsonAndTablesReadTheRows) {
  EvalMetrics m;
  m.num_ground_truth = 12;
  m.num_detections = 11;
  m.kitti_bev_ap_r40 = 77.54;
  m.nuscenes_ap = 72.25;
  m.ate_m = 0.1234;
  m.aoe_rad = 0.01234;
  m.detection_rate = 0.917;
  m.median_yaw_error_rad = 0.5 * std::numbers::pi / 180.0;
  const nlohmann::ordered_json j = EvalMetricsJson(m);
  std::vector<std::string> json_keys;
  for (auto it = j.begin(); it != j.end(); ++it) json_keys.push_back(it.key());
  EXPECT_EQ(
      json_keys,
      (std::vector<std::string>{
          "ground_truth", "detections", "kitti_bev_ap_r40", "kitti_bev_ap_r40_easy_moderate_hard",
          "nuscenes_ap", "nuscenes_ap_0.5_1_2_4m", "ate_m", "aoe_rad", "detection_rate", "matched",
          "median_depth_error_m", "median_lateral_error_m", "median_yaw_error_deg"}));
  EXPECT_EQ(j["ground_truth"], 12);
  EXPECT_NEAR(j["median_yaw_error_deg"].get<double>(), 0.5, 1e-12);
  constexpr std::string_view keys[] = {"ground_truth", "kitti_bev_ap_r40", "aoe_rad",
                                       "detection_rate"};
  EXPECT_EQ(MetricColumns(keys), "| GT | KITTI AP% | AOE rad | det. rate |");
  EXPECT_EQ(MetricCells({&m, nullptr}, keys), "| 12 | 77.5 | 0.012 | 0.92 |");
  EXPECT_EQ(MetricCells({&m, nullptr}, keys, /*line=*/true), "| 12 | 77.5 | 0.0123 | 0.917 |");
}

TEST(MetricTableTest, ChecksHoldValuesToLimits) {
  EvalMetrics m;
  m.num_ground_truth = 10;
  m.matched = 8;
  m.detection_rate = 0.8;
  m.ate_m = 0.3;
  m.aoe_rad = 2.0 * std::numbers::pi / 180.0;
  KeypointAccuracyBin k;
  k.cars = 10;
  k.found = 9;
  k.errors_px = {1.0, 2.0, 3.0};
  Limits limits;
  limits.min_recall = 0.85;
  limits.max_ate_m = 0.5;
  limits.max_aoe = 3.0 * std::numbers::pi / 180.0;
  limits.min_found_2d = 0.9;
  limits.max_keypoint_error_px = 1.5;
  std::vector<ExpectationCheck> checks;
  AddChecks(limits, "overall", {&m, &k}, checks);
  ASSERT_EQ(checks.size(), 5u);
  EXPECT_EQ(checks[0].what, "recall");
  EXPECT_TRUE(checks[0].at_least);
  EXPECT_FALSE(checks[0].passed);  // 0.8 < 0.85
  EXPECT_EQ(checks[1].what, "ATE");
  EXPECT_TRUE(checks[1].passed);
  EXPECT_EQ(checks[2].what, "AOE");
  EXPECT_EQ(checks[2].unit, "deg");
  EXPECT_NEAR(checks[2].limit, 3.0, 1e-12);
  EXPECT_NEAR(checks[2].value, 2.0, 1e-12);
  EXPECT_TRUE(checks[2].passed);
  EXPECT_EQ(checks[3].what, "found 2D");
  EXPECT_TRUE(checks[3].passed);  // 0.9 >= 0.9
  EXPECT_EQ(checks[4].what, "keypoint error");
  EXPECT_EQ(checks[4].value, 2.0);
  EXPECT_FALSE(checks[4].passed);
  // No match: ATE and AOE fail (the evaluator's 1.0 is "not measured"); no truth: unchecked.
  m.matched = 0;
  checks.clear();
  AddChecks(limits, "overall", {&m, &k}, checks);
  EXPECT_FALSE(checks[1].passed);
  EXPECT_FALSE(checks[2].passed);
  EvalMetrics empty;
  KeypointAccuracyBin none;
  checks.clear();
  AddChecks(limits, "20-40 m", {&empty, &none}, checks);
  for (const ExpectationCheck& c : checks) {
    EXPECT_FALSE(c.checked) << c.what;
    EXPECT_TRUE(c.passed) << c.what;
  }
  EXPECT_EQ(checks[1].value, 1.0);  // the evaluator's value of an empty bin, reported
  EXPECT_TRUE(std::isnan(checks[4].value));
}

}  // namespace
}  // namespace sparksim
