#include "detector_args.h"

#include <stdexcept>

#include "sparksim/asset/asset.h"
#include "sparksim/core/data_dir.h"
#include "sparksim/core/error.h"

namespace sparksim {
namespace {

// Throws InputError for a std::invalid_argument of an options struct, naming `key`.
template <typename F>
void AsInput(const std::string& key, F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    throw InputError("", 0, key, e.what());
  }
}

}  // namespace

void AddDetectorOptions(CLI::App& cmd, DetectorArgs& a) {
  cmd.add_option("--detector", a.detector,
                 "oracle[:exact|paper_like|harsh|FILE.yaml] or onnx:MODEL.onnx")
      ->capture_default_str();
  cmd.add_option("--asset", a.asset, "Car asset (its keypoints and box)")->capture_default_str();
  cmd.add_option("--pnp", a.pnp, "PnP method: sqpnp, epnp, iterative, ransac")
      ->capture_default_str();
  cmd.add_option("--t-vis", a.t_vis, "Visibility threshold (0: no filter)")->capture_default_str();
  cmd.add_option("--subset", a.subset,
                 "Keypoints to use: all (default), paper (4 wheels + top camera), or names");
  cmd.add_option("--min-points", a.min_points, "Fewest keypoints for a pose")
      ->capture_default_str();
  cmd.add_flag("--refine-lm", a.refine_lm, "Levenberg-Marquardt refinement of the pose");
  cmd.add_option("--pnp-row-time", a.row_time,
                 "Row-time-aware PnP under a rolling shutter (labels.json camera_motion): off "
                 "(SPARK as published), rotation (the camera's turn over the rows' times), full "
                 "(its translation too: an opponent at rest)")
      ->check(CLI::IsMember({"off", "rotation", "full"}))
      ->capture_default_str();
  cmd.add_option("--ransac-px", a.ransac_px, "RANSAC inlier threshold, px")->capture_default_str();
  cmd.add_option("--ransac-iterations", a.ransac_iterations, "RANSAC iterations")
      ->capture_default_str();
  cmd.add_option("--ransac-confidence", a.ransac_confidence, "RANSAC confidence")
      ->capture_default_str();
  cmd.add_option("--input-size", a.input_size,
                 "ONNX: network input, S or WxH px (default: MODEL.yaml beside the model, else "
                 "the model's imgsz, else 640)");
  cmd.add_option("--confidence", a.confidence,
                 "ONNX: minimum detection score (default: MODEL.yaml, else 0.25)");
  cmd.add_option("--class", a.class_name,
                 "ONNX: the car's class in a multi-class model, by name or index (default: "
                 "MODEL.yaml's class, else the class named car)");
  cmd.add_option("--nms-iou", a.nms_iou, "ONNX: NMS IoU threshold (default: MODEL.yaml, else 0.7)");
  cmd.add_option(
         "--inject-fault", a.fault,
         "Test the tests: none, distortion (PnP ignores it), visibility (filter "
         "inverted), keypoint-order (left/right swapped), channel-order (BGR to the network)")
      ->capture_default_str();
}

DetectorPipelineOptions DetectorOptionsFromArgs(const DetectorArgs& a) {
  DetectorPipelineOptions o;
  o.detector = ParseDetectorSpec(a.detector);
  if (o.detector.kind == DetectorSpec::Kind::kOracle) {
    o.oracle = LoadOracleOptions(o.detector.argument);
  }
  const std::optional<PnpMethod> method = ParsePnpMethod(a.pnp);
  CheckInput(method.has_value(), "", 0, "--pnp",
             "'" + a.pnp + "' is not one of sqpnp, epnp, iterative, ransac");
  o.pnp.method = *method;
  o.pnp.t_vis = a.t_vis;
  o.pnp.subset = ParseKeypointSubset(a.subset, "--subset");
  o.pnp.min_points = a.min_points;
  o.pnp.refine_lm = a.refine_lm;
  o.pnp.row_time = *ParseRowTime(a.row_time);
  o.pnp.ransac_reprojection_px = a.ransac_px;
  o.pnp.ransac_iterations = a.ransac_iterations;
  o.pnp.ransac_confidence = a.ransac_confidence;
  AsInput("--pnp options", [&] { o.pnp.Check(); });
  if (o.detector.kind == DetectorSpec::Kind::kOnnx) {
    o.network = ResolveNetworkOptions(o.detector.argument, {a.input_size, a.confidence, a.nms_iou, a.class_name},
                                      "--input-size");
  }
  AsInput("--input-size/--confidence/--nms-iou", [&] { o.network.Check(); });
  const std::optional<DetectorFault> fault = ParseDetectorFault(a.fault);
  CheckInput(fault.has_value(), "", 0, "--inject-fault",
             "'" + a.fault +
                 "' is not one of none, distortion, visibility, keypoint-order, channel-order");
  o.fault = *fault;
  o.car = CarModelFromAsset(LoadCarAsset(FindData(a.asset)));
  return o;
}

}  // namespace sparksim
