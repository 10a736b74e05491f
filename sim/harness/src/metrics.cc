#include "sparksim/harness/metrics.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

namespace sparksim {
namespace {

using Json = nlohmann::ordered_json;

constexpr double kDeg = 180.0 / std::numbers::pi;

const EvalMetrics& E(const BinScores& s) { return *s.eval; }

bool HasGroundTruth(const BinScores& s) { return E(s).num_ground_truth > 0; }
bool Matched(const BinScores& s) { return E(s).matched > 0; }
bool HasCarsInView(const BinScores& s) { return s.keypoints && s.keypoints->cars > 0; }
bool Always(const BinScores&) { return true; }
bool FiniteKeypointError(const BinScores& s) {
  return s.keypoints && std::isfinite(s.keypoints->ErrorQuantile(0.5));
}

// Rows.
Metric Column(std::string_view key, std::string_view column, std::string_view format,
              std::string_view line_format, double (*value)(const BinScores&),
              Json (*json)(const EvalMetrics&)) {
  Metric m;
  m.key = key;
  m.column = column;
  m.format = format;
  m.line_format = line_format;
  m.value = value;
  m.json = json;
  return m;
}

Metric JsonOnly(std::string_view key, Json (*json)(const EvalMetrics&)) {
  return Column(key, "", "", "", nullptr, json);
}

Metric Expected(Metric m, std::optional<double> Limits::*limit, std::string_view check,
                bool at_least, std::string_view unit, double check_scale,
                bool (*has_truth)(const BinScores&), bool (*measured)(const BinScores&)) {
  m.limit = limit;
  m.check = check;
  m.at_least = at_least;
  m.unit = unit;
  m.check_scale = check_scale;
  m.has_truth = has_truth;
  m.measured = measured;
  return m;
}

}  // namespace

const std::vector<Metric>& MetricTable() {
  static const std::vector<Metric> table = {
      Column(
          "ground_truth", "GT", "%.0f", "%.0f",
          [](const BinScores& s) { return double(E(s).num_ground_truth); },
          [](const EvalMetrics& m) { return Json(m.num_ground_truth); }),
      JsonOnly("detections", [](const EvalMetrics& m) { return Json(m.num_detections); }),
      Column(
          "kitti_bev_ap_r40", "KITTI AP%", "%.1f", "%.1f",
          [](const BinScores& s) { return E(s).kitti_bev_ap_r40; },
          [](const EvalMetrics& m) { return Json(m.kitti_bev_ap_r40); }),
      JsonOnly("kitti_bev_ap_r40_easy_moderate_hard",
               [](const EvalMetrics& m) { return Json(m.kitti_bev_ap_r40_difficulty); }),
      Column(
          "nuscenes_ap", "nuScenes AP%", "%.1f", "%.1f",
          [](const BinScores& s) { return E(s).nuscenes_ap; },
          [](const EvalMetrics& m) { return Json(m.nuscenes_ap); }),
      JsonOnly("nuscenes_ap_0.5_1_2_4m",
               [](const EvalMetrics& m) { return Json(m.nuscenes_ap_per_threshold); }),
      Expected(Column(
                   "ate_m", "ATE m", "%.3f", "%.3f", [](const BinScores& s) { return E(s).ate_m; },
                   [](const EvalMetrics& m) { return Json(m.ate_m); }),
               &Limits::max_ate_m, "ATE", false, "m", 1.0, HasGroundTruth, Matched),
      Expected(
          Column(
              "aoe_rad", "AOE rad", "%.3f", "%.4f", [](const BinScores& s) { return E(s).aoe_rad; },
              [](const EvalMetrics& m) { return Json(m.aoe_rad); }),
          &Limits::max_aoe, "AOE", false, "deg", kDeg, HasGroundTruth, Matched),
      Expected(Column(
                   "detection_rate", "det. rate", "%.2f", "%.3f",
                   [](const BinScores& s) { return E(s).detection_rate; },
                   [](const EvalMetrics& m) { return Json(m.detection_rate); }),
               &Limits::min_recall, "recall", true, "", 1.0, HasGroundTruth, Always),
      JsonOnly("matched", [](const EvalMetrics& m) { return Json(m.matched); }),
      Column(
          "median_depth_error_m", "depth err m", "%.3f", "%.3f",
          [](const BinScores& s) { return E(s).median_depth_error_m; },
          [](const EvalMetrics& m) { return Json(m.median_depth_error_m); }),
      Column(
          "median_lateral_error_m", "lateral err m", "%.3f", "%.3f",
          [](const BinScores& s) { return E(s).median_lateral_error_m; },
          [](const EvalMetrics& m) { return Json(m.median_lateral_error_m); }),
      Column(
          "median_yaw_error_deg", "yaw err deg", "%.2f", "%.2f",
          [](const BinScores& s) { return E(s).median_yaw_error_rad * kDeg; },
          [](const EvalMetrics& m) { return Json(m.median_yaw_error_rad * kDeg); }),
      // The keypoint source in 2D (KeypointAccuracy reports these in full).
      Expected(Column(
                   "found_2d", "found 2D", "%.2f", "%.3f",
                   [](const BinScores& s) { return s.keypoints->recall(); }, nullptr),
               &Limits::min_found_2d, "found 2D", true, "", 1.0, HasCarsInView, Always),
      Expected(Column(
                   "keypoint_error_px", "kp err px", "%.2f", "%.3f",
                   [](const BinScores& s) { return s.keypoints->ErrorQuantile(0.5); }, nullptr),
               &Limits::max_keypoint_error_px, "keypoint error", false, "px", 1.0, HasCarsInView,
               FiniteKeypointError),
  };
  return table;
}

const Metric& MetricNamed(std::string_view key) {
  for (const Metric& m : MetricTable()) {
    if (m.key == key) return m;
  }
  throw std::out_of_range("no metric '" + std::string(key) + "'");
}

Json EvalMetricsJson(const EvalMetrics& metrics) {
  Json j;
  for (const Metric& m : MetricTable()) {
    if (m.json) j[std::string(m.key)] = m.json(metrics);
  }
  return j;
}

std::string MetricText(const Metric& metric, const BinScores& scores, bool line) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), std::string(line ? metric.line_format : metric.format).c_str(),
                metric.value(scores));
  return buf;
}

std::string MetricColumns(std::span<const std::string_view> keys) {
  std::string out = "|";
  for (std::string_view key : keys) {
    out += ' ';
    out += MetricNamed(key).column;
    out += " |";
  }
  return out;
}

std::string MetricCells(const BinScores& scores, std::span<const std::string_view> keys,
                        bool line) {
  std::string out = "|";
  for (std::string_view key : keys) {
    out += ' ';
    out += MetricText(MetricNamed(key), scores, line);
    out += " |";
  }
  return out;
}

void AddChecks(const Limits& limits, const std::string& bin, const BinScores& scores,
               std::vector<ExpectationCheck>& checks) {
  for (const LimitField& field : LimitFields()) {
    const std::optional<double>& limit = limits.*field.member;
    if (!limit) continue;
    const Metric* metric = nullptr;
    for (const Metric& m : MetricTable()) {
      if (m.limit == field.member) metric = &m;
    }
    if (!metric) throw std::logic_error(std::string("no metric checks ") + field.yaml_key);
    ExpectationCheck c;
    c.what = metric->check;
    c.bin = bin;
    c.unit = metric->unit;
    c.at_least = metric->at_least;
    c.checked = metric->has_truth(scores);
    c.limit = *limit * metric->check_scale;
    // The value is reported even where nothing is checked (the evaluator's empty-bin value).
    const double value = metric->value(scores);
    c.value = value * metric->check_scale;
    if (c.checked) {
      c.passed = metric->measured(scores) && (metric->at_least ? value >= *limit : value <= *limit);
    }
    checks.push_back(c);
  }
}

}  // namespace sparksim
