#include "sparksim/harness/scenario_run.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "sparksim/asset/asset.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/dataset/dataset.h"
#include "sparksim/detector/eval_input.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/io/camera_io.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr double kDeg = 180.0 / std::numbers::pi;

std::string Format(const char* format, double value) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, value);
  return buf;
}

std::string BinName(double lo, double hi) {
  return Format("%g", lo) + "-" + (std::isinf(hi) ? std::string("inf") : Format("%g", hi)) + " m";
}

// The frames cut to the range bin [lo, hi) (SelectFrames: detections go with their car).
std::vector<EvalFrame> RangeSubset(const std::vector<EvalFrame>& frames, double lo, double hi) {
  return SelectFrames(
      frames, [&](const EvalGroundTruth& g) { return g.range_m >= lo && g.range_m < hi; },
      [&](const EvalDetection& d) { return d.range_m >= lo && d.range_m < hi; });
}

// The keypoint source's accuracy over the cars whose range is in [lo, hi).
KeypointAccuracyBin KeypointBin(const DetectRunResult& run, double lo, double hi, double t_vis) {
  KeypointAccuracyOptions o;
  o.t_vis = t_vis;
  o.bins = {{lo, hi}};
  KeypointAccuracy accuracy(o);
  for (std::size_t i = 0; i < run.labels.size(); ++i) accuracy.Add(run.labels[i], run.keypoints[i]);
  return accuracy.bins.front();
}

// The metrics of the per-bin tables of report.md.
constexpr std::string_view kBinColumns[] = {"ground_truth",
                                            "kitti_bev_ap_r40",
                                            "nuscenes_ap",
                                            "ate_m",
                                            "aoe_rad",
                                            "detection_rate",
                                            "median_depth_error_m",
                                            "median_lateral_error_m",
                                            "median_yaw_error_deg"};

std::string MetricsRow(const std::string& label, const EvalMetrics& m) {
  return "| " + label + " " + MetricCells({&m, nullptr}, kBinColumns) + "\n";
}

std::string CheckValue(const ExpectationCheck& c, double v) {
  return c.unit == "" ? Format("%.3f", v) : Format("%.3f", v) + " " + c.unit;
}

}  // namespace

void ScenarioRunOptions::Check() const {
  if (out.empty()) throw OptionError("out", "required");
  if (!(resolution_scale > 0.0 && resolution_scale <= 4.0)) {
    throw OptionError("resolution_scale", "must be in (0, 4]");
  }
  if (threads < 0) throw OptionError("threads", "must be >= 0");
  try {
    render.Check();
  } catch (const OptionError& e) {
    throw OptionError("render." + e.key(), e.message());
  }
}

std::vector<std::string> ScenarioFilesIn(const std::string& dir) {
  CheckInput(fs::is_directory(dir), dir, 0, "", "not a directory");
  std::vector<std::string> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() != ".yaml") continue;
    if (name.rfind("random", 0) == 0 || name.find("sweep") != std::string::npos ||
        name == "ablation.yaml") {
      continue;
    }
    files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  CheckInput(!files.empty(), dir, 0, "", "holds no scenario files");
  return files;
}

ScenarioReport RunScenario(const std::string& path, const ScenarioRunOptions& options) {
  options.Check();
  const CarAsset car = LoadCarAsset(options.asset);
  const std::unique_ptr<Scenario> scenario =
      LoadScenario(path, ScenarioLoadOptions::ForCar(car.dims));

  DetectorPipelineOptions detector = options.detector;
  if (options.detector_from_scenario && scenario->expectations() &&
      !scenario->expectations()->detector.empty()) {
    try {
      detector.detector = ParseDetectorSpec(scenario->expectations()->detector, "expect.detector");
      if (detector.detector.kind == DetectorSpec::Kind::kOracle) {
        detector.detector.argument = ResolveOraclePreset(detector.detector.argument, path);
        detector.oracle = LoadOracleOptions(detector.detector.argument);
      } else {
        detector.detector.argument = ResolveRelativeTo(path, detector.detector.argument);
        detector.network = ResolveNetworkOptions(detector.detector.argument, {}, "expect.detector");
      }
    } catch (const InputError& e) {
      if (e.line() > 0) throw;  // an error inside the oracle file names that file
      throw InputError(path, scenario->expectations()->line, "expect.detector", e.what());
    }
  }

  // 1. The frames.
  const fs::path out(options.out);
  DatasetOptions frames;
  frames.out = (out / "frames").string();
  frames.num_frames = scenario->num_frames();
  frames.seed = options.seed;
  frames.formats.Add("yolo");
  // A network needs the images: its scenarios are rendered even in a labels-only suite.
  frames.labels_only = options.labels_only && detector.detector.kind != DetectorSpec::Kind::kOnnx;
  frames.resolution_scale = options.resolution_scale;
  frames.render = options.render;
  frames.existing = ExistingOutput::kForce;
  frames.threads = options.threads;
  frames.progress = options.progress;
  RunDataset(*scenario, path, options.asset, frames);

  // 2. The detections.
  DetectRunOptions run;
  run.frames_dir = frames.out;
  run.out = (out / "detect").string();
  run.threads = options.threads;
  run.force = true;
  run.keep_results = true;
  run.progress = options.progress;
  const DetectRunResult detections = DetectFrames(detector, run);

  // 3. The scores.
  GroundTruthPolicy policy;
  policy.min_visible = scenario->ground_truth_min_visible();
  const std::vector<EvalFrame> eval =
      ApplyGroundTruthPolicy(EvalFramesOf(detections), policy, EvalOptions{});
  ScenarioReport report;
  report.ground_truth_policy = policy.Describe();
  report.scenario = scenario->name();
  report.detector = detector.detector.Describe();
  report.frames = scenario->num_frames();
  report.overall = Evaluate(eval);
  report.bins = EvaluateBinned(eval);
  report.discarded = detections.discarded;
  report.keypoints = detections.keypoint_accuracy;
  report.keypoint_ms_per_frame = detections.keypoint_ms_per_frame();
  report.pnp_us_per_detection = detections.pnp_us_per_detection();
  if (scenario->expectations()) {
    const Expectations& e = *scenario->expectations();
    const double t_vis = detector.pnp.t_vis;
    AddChecks(e.overall, "overall", {&report.overall, &report.keypoints.overall}, report.checks);
    for (const RangeLimits& bin : e.range_bins) {
      const EvalMetrics m = Evaluate(RangeSubset(eval, bin.min_m, bin.max_m));
      report.expect_bins.emplace_back(bin, m);
      const KeypointAccuracyBin k = KeypointBin(detections, bin.min_m, bin.max_m, t_vis);
      AddChecks(bin.limits, BinName(bin.min_m, bin.max_m), {&m, &k}, report.checks);
    }
  }
  for (const ExpectationCheck& c : report.checks) report.passed = report.passed && c.passed;
  WriteTextAtomically((out / "report.json").string(), ScenarioReportJson(report));
  WriteTextAtomically((out / "report.md").string(), ScenarioReportMarkdown(report));
  return report;
}

nlohmann::ordered_json EvalBinJson(const EvalBin& b) {
  Json o = EvalMetricsJson(b.metrics);
  o["dimension"] = b.dimension;
  o["lo"] = b.lo;
  o["hi"] = std::isinf(b.hi) ? Json(nullptr) : Json(b.hi);
  return o;
}

std::string ScenarioReportJson(const ScenarioReport& r) {
  Json j;
  j["scenario"] = r.scenario;
  j["detector"] = r.detector;
  j["frames"] = r.frames;
  j["ground_truth_policy"] = r.ground_truth_policy;
  j["passed"] = r.passed;
  j["overall"] = EvalMetricsJson(r.overall);
  j["latency"] = {{"keypoints_ms_per_frame", r.keypoint_ms_per_frame},
                  {"pnp_us_per_detection", r.pnp_us_per_detection}};
  j["discarded"] = Json::parse(DiscardCountsToJson(r.discarded));
  j["keypoints"] = Json::parse(r.keypoints.ToJson());
  Json bins = Json::array();
  for (const EvalBin& b : r.bins) bins.push_back(EvalBinJson(b));
  j["bins"] = bins;
  Json checks = Json::array();
  for (const ExpectationCheck& c : r.checks) {
    checks.push_back({{"what", c.what},
                      {"bin", c.bin},
                      {"limit", c.limit},
                      {"value", c.value},
                      {"unit", c.unit},
                      {"checked", c.checked},
                      {"passed", c.passed}});
  }
  j["expectations"] = checks;
  return j.dump(1) + "\n";
}

std::string ScenarioReportMarkdown(const ScenarioReport& r) {
  std::ostringstream md;
  md << "# " << r.scenario << ": " << (r.passed ? "passed" : "FAILED") << "\n\n";
  md << r.frames << " frames, detector `" << r.detector << "`; ground truth: "
     << r.ground_truth_policy << ".\n\n";
  md << "| Algorithm | KITTI AP% | nuScenes AP% | ATE | AOE | Latency (ms) |\n";
  md << "|---|---|---|---|---|---|\n";
  constexpr std::string_view kPaperColumns[] = {"kitti_bev_ap_r40", "nuscenes_ap", "ate_m",
                                                "aoe_rad"};
  md << "| " << r.detector << " " << MetricCells({&r.overall, nullptr}, kPaperColumns) << " "
     << Format("%.3f", r.keypoint_ms_per_frame) + " + " +
            Format("%.3f", r.pnp_us_per_detection / 1e3)
     << " |\n\n";
  md << "KITTI AP: BEV AP R40 at IoU 0.7, no difficulty filter (easy / moderate / hard: "
     << Format("%.1f", r.overall.kitti_bev_ap_r40_difficulty[0]) << " / "
     << Format("%.1f", r.overall.kitti_bev_ap_r40_difficulty[1]) << " / "
     << Format("%.1f", r.overall.kitti_bev_ap_r40_difficulty[2])
     << "). nuScenes AP: mean over 0.5, 1, 2, 4 m; ATE (m) and AOE (rad) at 2 m. Latency: "
        "keypoints per frame + PnP per detection.\n\n";
  std::string header = "| bin " + MetricColumns(kBinColumns) + "\n|---|";
  for (std::size_t i = 0; i < std::size(kBinColumns); ++i) header += "---|";
  header += "\n";
  md << "## By range\n\n" << header;
  for (const EvalBin& b : r.bins) {
    if (b.dimension == "range_m") md << MetricsRow(BinName(b.lo, b.hi), b.metrics);
  }
  md << "\n## By relative heading\n\n" << header;
  for (const EvalBin& b : r.bins) {
    if (b.dimension == "heading_deg") {
      md << MetricsRow(Format("%g", b.lo) + "-" + Format("%g", b.hi) + " deg", b.metrics);
    }
  }
  md << "\n## The keypoint source in 2D, by range\n" << r.keypoints.ToMarkdown();
  md << "\n## By visible keypoints\n\n" << header;
  for (const EvalBin& b : r.bins) {
    if (b.dimension == "visible_keypoints") md << MetricsRow(Format("%g", b.lo), b.metrics);
  }
  if (!r.checks.empty()) {
    md << "\n## Expectations\n\n| check | bin | limit | value | result |\n|---|---|---|---|---|\n";
    for (const ExpectationCheck& c : r.checks) {
      md << "| " << c.what << " | " << c.bin << " | " << (c.at_least ? ">= " : "<= ")
         << CheckValue(c, c.limit) << " | " << (c.checked ? CheckValue(c, c.value) : "n/a") << " | "
         << (c.checked ? (c.passed ? "pass" : "**FAIL**") : "not checked") << " |\n";
    }
  }
  return md.str();
}

std::string ScenarioReportTable(const ScenarioReport& r) {
  std::ostringstream t;
  const BinScores overall{&r.overall, nullptr};
  const auto value = [&](std::string_view key) {
    return MetricText(MetricNamed(key), overall, /*line=*/true);
  };
  t << r.scenario << " (" << r.frames << " frames, " << r.detector << "): KITTI AP "
    << value("kitti_bev_ap_r40") << ", nuScenes AP " << value("nuscenes_ap") << ", ATE "
    << value("ate_m") << " m, AOE " << value("aoe_rad") << " rad, recall "
    << value("detection_rate") << "\n";
  for (const ExpectationCheck& c : r.checks) {
    char line[160];
    std::snprintf(line, sizeof(line), "  %-4s  %-14s %-10s %s %-12s %-12s\n",
                  c.checked ? (c.passed ? "ok" : "FAIL") : "--", c.what.c_str(), c.bin.c_str(),
                  c.at_least ? ">=" : "<=", CheckValue(c, c.limit).c_str(),
                  c.checked ? CheckValue(c, c.value).c_str() : "n/a");
    t << line;
  }
  t << "  => " << (r.passed ? "passed" : "FAILED") << "\n";
  return t.str();
}

namespace {

std::string XmlEscaped(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

std::string ScenarioReportsJUnit(const std::vector<ScenarioReport>& reports) {
  int tests = 0, failures = 0, skipped = 0;
  std::ostringstream suites;
  for (const ScenarioReport& r : reports) {
    int suite_failures = 0, suite_skipped = 0;
    std::ostringstream cases;
    const std::string classname = XmlEscaped("sparksim." + r.scenario);
    for (const ExpectationCheck& c : r.checks) {
      cases << "    <testcase classname=\"" << classname << "\" name=\""
            << XmlEscaped(c.what + " " + c.bin) << "\">";
      if (!c.checked) {
        cases << "<skipped message=\"no ground truth in the bin\"/>";
        ++suite_skipped;
      } else if (!c.passed) {
        const std::string message = c.what + " " + c.bin + ": measured " + CheckValue(c, c.value) +
                                    ", limit " + (c.at_least ? ">= " : "<= ") +
                                    CheckValue(c, c.limit) + " (" + r.detector + ", " +
                                    std::to_string(r.frames) + " frames)";
        cases << "<failure type=\"expectation\" message=\"" << XmlEscaped(message) << "\"/>";
        ++suite_failures;
      }
      cases << "</testcase>\n";
    }
    if (r.checks.empty()) {  // a scenario without limits still ran
      cases << "    <testcase classname=\"" << classname << "\" name=\"runs\"></testcase>\n";
    }
    const int suite_tests = std::max<int>(1, static_cast<int>(r.checks.size()));
    suites << "  <testsuite name=\"" << XmlEscaped(r.scenario) << "\" tests=\"" << suite_tests
           << "\" failures=\"" << suite_failures << "\" skipped=\"" << suite_skipped << "\">\n"
           << cases.str() << "  </testsuite>\n";
    tests += suite_tests;
    failures += suite_failures;
    skipped += suite_skipped;
  }
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"sparksim run\" tests=\"" +
         std::to_string(tests) + "\" failures=\"" + std::to_string(failures) + "\" skipped=\"" +
         std::to_string(skipped) + "\">\n" + suites.str() + "</testsuites>\n";
}

}  // namespace sparksim
