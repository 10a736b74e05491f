#include "eval_report.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "sparksim/core/file_util.h"
#include "sparksim/harness/metrics.h"
#include "sparksim/harness/scenario_run.h"

namespace sparksim {

void WriteEvalReport(const std::vector<EvalFrame>& frames, const std::string& ground_truth_policy,
                     const std::string& out,
                     const nlohmann::ordered_json& extra, const std::string& extra_md,
                     const std::vector<std::string>& skip_dimensions) {
  namespace fs = std::filesystem;
  using Json = nlohmann::ordered_json;
  const EvalMetrics overall = Evaluate(frames);
  Json j;
  j["frames"] = frames.size();
  j["ground_truth_policy"] = ground_truth_policy;
  j["overall"] = EvalMetricsJson(overall);
  Json bins = Json::array();
  constexpr std::string_view kColumns[] = {"ground_truth", "kitti_bev_ap_r40", "nuscenes_ap",
                                           "ate_m",        "aoe_rad",          "detection_rate"};
  std::string md = "Ground truth: " + ground_truth_policy + ".\n\n| bin " + MetricColumns(kColumns) +
                   "\n|---|---|---|---|---|---|---|\n";
  const auto row = [&md, &kColumns](const std::string& name, const EvalMetrics& m) {
    md += "| " + name + " " + MetricCells({&m, nullptr}, kColumns) + "\n";
  };
  row("overall", overall);
  for (const EvalBin& b : EvaluateBinned(frames)) {
    if (std::find(skip_dimensions.begin(), skip_dimensions.end(), b.dimension) !=
        skip_dimensions.end()) {
      continue;
    }
    bins.push_back(EvalBinJson(b));
    char name[64];
    std::snprintf(name, sizeof(name), "%s %g-%g", b.dimension.c_str(), b.lo, b.hi);
    row(name, b.metrics);
  }
  j["bins"] = bins;
  for (const auto& [key, value] : extra.items()) j[key] = value;
  WriteTextAtomically((fs::path(out) / "metrics.json").string(), j.dump(1) + "\n");
  WriteTextAtomically((fs::path(out) / "metrics.md").string(), md + extra_md);
  std::printf(
      "%zu frames, %d ground truths, %d detections: KITTI BEV AP R40 %.1f %%, nuScenes AP "
      "%.1f %%, ATE %.3f m, AOE %.4f rad (ground truth: %s) -> %s/metrics.json\n",
      frames.size(), overall.num_ground_truth, overall.num_detections, overall.kitti_bev_ap_r40,
      overall.nuscenes_ap, overall.ate_m, overall.aoe_rad, ground_truth_policy.c_str(), out.c_str());
}

}  // namespace sparksim
