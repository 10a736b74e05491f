// The metrics of a run, one row each, and how every report names, prints and checks them:
// report.json and report.md of `sparksim run` and its summary, the metrics of `sparksim eval`
// and `detect --eval`, the ablation's table and CSV, and the scenario expectations' checks all
// read this table.
//
// Adding a metric is one row of MetricTable() (metrics.cc). An expectation on a metric is the
// row's `limit`: a field of the scenario format's Limits (sparksim/scene/scenario.h), whose YAML
// key, bounds and units are one line of the scenario parser's limit table.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "sparksim/detector/evaluation.h"
#include "sparksim/detector/keypoint_accuracy.h"
#include "sparksim/scene/scenario.h"

namespace sparksim {

// What a bin of a run scored: the 3D metrics and, where it was measured, the keypoint source's
// 2D accuracy.
struct BinScores {
  const EvalMetrics* eval = nullptr;
  const KeypointAccuracyBin* keypoints = nullptr;
};

struct Metric {
  std::string_view key;          // JSON key and CSV column: "kitti_bev_ap_r40"
  std::string_view column;       // Markdown column: "KITTI AP%"
  std::string_view format;       // a table cell, printf: "%.1f"
  std::string_view line_format;  // in one-line summaries
  // Its value in reports (tables, CSV, summaries); null for the JSON-only rows.
  double (*value)(const BinScores&) = nullptr;
  // Its value in EvalMetricsJson (an EvalMetrics field); null for the keypoint rows.
  nlohmann::ordered_json (*json)(const EvalMetrics&) = nullptr;

  // The expectation on it, when the scenario format has one:
  std::optional<double> Limits::*limit = nullptr;
  std::string_view check;    // the check's name: "recall"
  bool at_least = false;     // a lower limit
  std::string_view unit;     // of the check's value and limit: "", "m", "deg", "px"
  double check_scale = 1.0;  // value and limit as reported (AOE: rad to deg)
  // The bin has ground truth for it (else the check is "not checked"), and a value to hold
  // to the limit (else the check fails: an ATE of no match is not an error of 1 m).
  bool (*has_truth)(const BinScores&) = nullptr;
  bool (*measured)(const BinScores&) = nullptr;
};

// Every metric, in the order of EvalMetricsJson.
const std::vector<Metric>& MetricTable();
// The row of `key`; std::out_of_range when there is none.
const Metric& MetricNamed(std::string_view key);

// Every EvalMetrics field as JSON (report.json, metrics.json), in table order.
nlohmann::ordered_json EvalMetricsJson(const EvalMetrics& metrics);

// Markdown: "| <col> | <col> |" of the metrics `keys` (no leading label column, no newline)
// and a row's cells in the same layout (in the one-line formats with `line`).
std::string MetricColumns(std::span<const std::string_view> keys);
std::string MetricCells(const BinScores& scores, std::span<const std::string_view> keys,
                        bool line = false);
// A metric's value as text, in its table or its one-line format.
std::string MetricText(const Metric& metric, const BinScores& scores, bool line = false);

// One expectation checked on a bin.
struct ExpectationCheck {
  std::string what;  // the metric's check name: "recall", "ATE", "AOE", "found 2D", ...
  std::string bin;   // "overall" or "20-40 m"
  double limit = 0.0;
  double value = 0.0;
  bool checked = false;  // false: no ground truth in the bin
  bool passed = true;
  std::string unit;       // "", "m", "deg", "px"
  bool at_least = false;  // a lower limit (recall, found 2D) rather than an upper one
};

// The checks of every limit set in `limits` on a bin, in the order of the Limits fields.
void AddChecks(const Limits& limits, const std::string& bin, const BinScores& scores,
               std::vector<ExpectationCheck>& checks);

}  // namespace sparksim
