// Scenario regression (`sparksim run`): a scripted scenario's frames are labelled (and
// rendered unless labels-only), the detector runs over them, the evaluator scores the
// detections against the labels, and the scenario's `expect:` block is checked.
//
//   OUT/frames/        the frames, as `sparksim dataset` writes them (gt/, images/ unless
//                      labels-only; YOLO labels)
//   OUT/detect/        the detections, as `sparksim detect` writes them
//   OUT/report.json    metrics overall and per bin, latency, every expectation with its value
//   OUT/report.md      the same as tables: the paper's Table layout, the range bins, the checks
//
// Metrics (sparksim/detector/evaluation.h) over every car in view of every frame. The
// expectations read: recall = the detection rate at the 2 m match threshold (ground truths
// matched by a detection within 2 m, greedy by score), ATE and AOE the nuScenes-style errors at
// 2 m. A range bin [min, max) is scored on the ground truths whose range lies in it and the
// detections that go with them (SelectFrames: the nearest ground truth within 2 m decides,
// else the detection's own estimated range). A limit on a bin without ground truth is not checked
// (reported "n/a"); an ATE or AOE limit fails when no detection matched. report.json and
// report.md carry the latency (wall-clock timings); everything else in them is a pure function
// of the scenario, the detector and the seed.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sparksim/detector/evaluation.h"
#include "sparksim/detector/keypoint_accuracy.h"
#include "sparksim/harness/detector_pipeline.h"
#include "sparksim/harness/metrics.h"
#include "sparksim/render/renderer.h"
#include "sparksim/scene/scenario.h"

namespace sparksim {

class Progress;

struct ScenarioRunOptions {
  std::string out;
  std::string asset = "assets/eav24/eav24.glb";
  // The detector; when `detector_from_scenario` the scenario's expect.detector replaces
  // detector.detector (and its oracle preset).
  DetectorPipelineOptions detector;
  bool detector_from_scenario = true;
  bool labels_only = false;       // no images, except for a network detector (it needs them)
  double resolution_scale = 1.0;  // rendered frames
  RenderOptions render;
  std::uint64_t seed = 0;
  int threads = 0;
  Progress* progress = nullptr;  // the frames made ("dataset"), then detected ("detect")

  void Check() const;  // OptionError naming the field
};

struct ScenarioReport {
  std::string scenario;
  std::string detector;
  std::int64_t frames = 0;
  std::string ground_truth_policy;  // GroundTruthPolicy::Describe()
  EvalMetrics overall;
  std::vector<EvalBin> bins;
  std::vector<std::pair<RangeLimits, EvalMetrics>> expect_bins;  // the expect: block's bins
  std::vector<ExpectationCheck> checks;
  DiscardCounts discarded;
  KeypointAccuracy keypoints;          // the keypoint source in 2D, by range
  double keypoint_ms_per_frame = 0.0;  // mean
  double pnp_us_per_detection = 0.0;   // mean
  bool passed = true;
};

// Runs one scenario file. Throws InputError on bad input (exit code 2).
ScenarioReport RunScenario(const std::string& scenario_path, const ScenarioRunOptions& options);

std::string ScenarioReportJson(const ScenarioReport& report);
std::string ScenarioReportMarkdown(const ScenarioReport& report);
// The readable pass/fail table printed by `sparksim run`.
std::string ScenarioReportTable(const ScenarioReport& report);
// JUnit XML of one or more scenario runs, as CI servers (GitLab, Jenkins, GitHub) read it: a
// testsuite per scenario, a testcase per expectation check (classname sparksim.<scenario>,
// name "<check> <bin>"), a failure carrying the measured value and the limit, a skipped case
// for a bin without ground truth.
std::string ScenarioReportsJUnit(const std::vector<ScenarioReport>& reports);

// One bin: its metrics plus dimension, lo and hi (null for an open end).
nlohmann::ordered_json EvalBinJson(const EvalBin& bin);

// The scenario files of a directory: every *.yaml except random dataset configurations
// (random_*.yaml) and sweeps (*sweep*.yaml, ablation.yaml), sorted.
std::vector<std::string> ScenarioFilesIn(const std::string& dir);

}  // namespace sparksim
