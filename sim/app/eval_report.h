// The metrics files of `sparksim eval` and `sparksim detect --eval`: OUT/metrics.json
// (overall and per bin, EvalMetricsJson / EvalBinJson) and OUT/metrics.md (a table), and the
// overall line on stdout.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sparksim/detector/evaluation.h"

namespace sparksim {

// `extra` is merged into metrics.json (e.g. the keypoints' 2D accuracy); `extra_md` is appended
// to metrics.md. Bins of a dimension in `skip_dimensions` are left out.
// `ground_truth_policy` says which ground truths `frames` counts (GroundTruthPolicy::Describe).
void WriteEvalReport(const std::vector<EvalFrame>& frames, const std::string& ground_truth_policy,
                     const std::string& out,
                     const nlohmann::ordered_json& extra, const std::string& extra_md,
                     const std::vector<std::string>& skip_dimensions);

}  // namespace sparksim
