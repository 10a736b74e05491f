// The command-line description of the detector, shared by `sparksim detect`, `run` and
// `sweep`:
//   --detector oracle[:PRESET|:FILE.yaml] | onnx:MODEL.onnx   --asset CAR
//   --pnp METHOD --t-vis T --subset all|paper|NAMES --min-points N --refine-lm
//   --ransac-px PX --ransac-iterations N --ransac-confidence C
//   --input-size S|WxH --confidence C --nms-iou IOU --class NAME|INDEX   (ONNX)
//   --inject-fault none|distortion|visibility|keypoint-order   (regression tests of the suite)
#pragma once

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "sparksim/harness/detector_pipeline.h"

namespace sparksim {

struct DetectorArgs {
  std::string detector = "oracle:exact";
  std::string asset = "assets/eav24/eav24.glb";
  std::string pnp = "sqpnp";
  double t_vis = 0.5;
  std::string subset;
  int min_points = 4;
  bool refine_lm = false;
  std::string row_time = "off";
  double ransac_px = 8.0;
  int ransac_iterations = 100;
  double ransac_confidence = 0.99;
  std::string input_size;            // empty: the model's sidecar, else 640
  std::optional<double> confidence;  // unset: the model's sidecar, else 0.25
  std::optional<double> nms_iou;     // unset: the model's sidecar, else 0.7
  std::string class_name;            // empty: the sidecar, else the class named car
  std::string fault = "none";
};

// Adds the options above to `cmd`, bound to `args` (which must outlive the parse).
void AddDetectorOptions(CLI::App& cmd, DetectorArgs& args);

// The pipeline options; loads the oracle preset and the car asset. Throws InputError naming
// the option on bad values.
DetectorPipelineOptions DetectorOptionsFromArgs(const DetectorArgs& args);

}  // namespace sparksim
