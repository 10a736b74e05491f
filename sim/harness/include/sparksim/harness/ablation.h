// Ablations (`sparksim sweep ABLATION.yaml --out DIR`, recognised by its `rows` key): the
// paper's ablation rows on one synthetic test set. The frames come from a random dataset
// configuration (labels only); each row is a detector configuration run over all of them and
// scored with the evaluator (KITTI BEV AP R40, nuScenes AP, ATE, AOE, plus the detection
// rate and the mean PnP time per detection).
//
// YAML keys (unknown keys are errors with file, line and key):
//   name:     string                    default: the file stem
//   frames:   mapping, required
//     random: path, required            random dataset configuration (relative to this file)
//     count:  int > 0, required         frames 0 .. count-1
//     seed:   int                       default 1
//   rows:     list, required, each:
//     name:     string, required        the row's label
//     detector: string                  oracle[:PRESET|:FILE.yaml]   default oracle:paper_like
//     t_vis:    number in [0, 1]        default 0.5 (0: no visibility filter)
//     pnp:      sqpnp|epnp|iterative|ransac   default sqpnp
//     subset:   all|paper|names         default all
//     paper:    mapping                 the paper's row for comparison (optional):
//       {kitti_ap: %, nuscenes_ap: %, ate_m: m, aoe_rad: rad}
// Output: DIR/frames/ (the labels), DIR/<row>/ (detections), DIR/ablation.md, DIR/ablation.csv.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sparksim/detector/evaluation.h"

namespace sparksim {

class Progress;

struct AblationRowResult {
  std::string name;
  std::string detector;
  EvalMetrics metrics;
  double pnp_us_per_detection = 0.0;
  std::optional<std::array<double, 4>> paper;  // KITTI AP, nuScenes AP, ATE, AOE
};

struct AblationResult {
  std::string name;
  std::int64_t frames = 0;
  std::vector<AblationRowResult> rows;
};

// True when the YAML file has a top-level `rows` key (an ablation, not a grid sweep).
bool IsAblationFile(const std::string& path);

// Runs the ablation into `out`. Throws InputError on bad input. `progress` (null: none) counts
// the frames made ("<name>: dataset"), then each row's detections ("<name> <row>: detect").
AblationResult RunAblation(const std::string& path, const std::string& out,
                           const std::string& asset, int threads, Progress* progress = nullptr);

std::string AblationMarkdown(const AblationResult& result);
std::string AblationCsv(const AblationResult& result);

}  // namespace sparksim
