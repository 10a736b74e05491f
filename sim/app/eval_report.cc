#include "eval_report.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "sparksim/core/file_util.h"
#include "sparksim/harness/scenario_run.h"

namespace sparksim {

void WriteEvalReport(const std::vector<EvalFrame>& frames, const std::string& out,
                     const nlohmann::ordered_json& extra, const std::string& extra_md,
                     const std::vector<std::string>& skip_dimensions) {
  namespace fs = std::filesystem;
  using Json = nlohmann::ordered_json;
  const EvalMetrics overall = Evaluate(frames);
  Json j;
  j["frames"] = frames.size();
  j["overall"] = EvalMetricsJson(overall);
  Json bins = Json::array();
  std::string md =
      "| bin | GT | KITTI AP% | nuScenes AP% | ATE m | AOE rad | det. rate |\n"
      "|---|---|---|---|---|---|---|\n";
  const auto row = [&md](const std::string& name, const EvalMetrics& m) {
    char line[200];
    std::snprintf(line, sizeof(line), "| %s | %d | %.1f | %.1f | %.3f | %.3f | %.2f |\n",
                  name.c_str(), m.num_ground_truth, m.kitti_bev_ap_r40, m.nuscenes_ap, m.ate_m,
                  m.aoe_rad, m.detection_rate);
    md += line;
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
      "%.1f %%, ATE %.3f m, AOE %.4f rad -> %s/metrics.json\n",
      frames.size(), overall.num_ground_truth, overall.num_detections, overall.kitti_bev_ap_r40,
      overall.nuscenes_ap, overall.ate_m, overall.aoe_rad, out.c_str());
}

}  // namespace sparksim
