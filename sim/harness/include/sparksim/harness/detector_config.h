// The detector as the command line and YAML describe it (`sparksim detect`, `run`, `sweep`):
//
//   --detector oracle[:PRESET | :FILE.yaml]   the oracle keypoint source; PRESET is one of the
//                                             built-in presets (exact, paper_like, harsh: the
//                                             files in detector/presets/, compiled into the
//                                             binary) or a YAML file with the same keys
//   --detector onnx:MODEL.onnx                an Ultralytics YOLO-pose ONNX export
//
// A network's settings, per field the first of: the command line (`--input-size S` (square)
// or `WxH`, `--confidence`, `--nms-iou`, `--class NAME|INDEX`), the model's sidecar MODEL.yaml
// beside MODEL.onnx when there is one, the model's own metadata (an Ultralytics export's imgsz
// and names: YoloPoseOptionsFromMetadata), YoloPoseOptions' defaults (640 x 640, one class, 0.25,
// 0.7). Sidecar keys, all optional: `input_width`, `input_height` (px, multiples of 32, both or
// neither), `confidence` and `nms_iou` ([0, 1]: the thresholds the model was tuned for), `class`
// (the car's class name or index); other keys are errors. A multi-class model needs the car's
// class from one of them unless a class is named car.
//
// Oracle YAML keys: `name` (string, default the file's stem) and every field of
// OracleOptions (sparksim/detector/oracle_keypoints.h) under its own name, all numbers with
// the defaults of an exact oracle. Unknown keys are errors naming file, line and key.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sparksim/asset/asset.h"
#include "sparksim/detector/annotation_noise.h"
#include "sparksim/detector/car_model.h"
#include "sparksim/detector/onnx_yolo_pose.h"
#include "sparksim/detector/oracle_keypoints.h"
#include "sparksim/detector/pnp.h"

namespace sparksim {

struct DetectorSpec {
  enum class Kind { kOracle, kOnnx } kind = Kind::kOracle;
  std::string argument;  // preset name, oracle YAML path, or model path
  // Canonical text, e.g. "oracle:paper_like", "onnx:models/m.onnx".
  std::string Describe() const;
};

// Parses the --detector value; throws InputError naming `key` on a bad value.
DetectorSpec ParseDetectorSpec(const std::string& text, const std::string& key = "--detector");

// The built-in preset names, in a fixed order.
std::vector<std::string> OraclePresetNames();
// A built-in preset by name, or a YAML file; throws InputError (file, line, key) otherwise.
OracleOptions LoadOracleOptions(const std::string& preset_or_path);
// An oracle preset name unchanged, or an oracle YAML path (it contains '/' or ".yaml")
// resolved against the directory of `referring_file` (scenario, sweep and ablation files name
// their noise models relative to themselves).
std::string ResolveOraclePreset(const std::string& preset_or_path,
                                const std::string& referring_file);
// Parses oracle YAML text; `name` stands for the file in messages.
OracleOptions ParseOracleYaml(const std::string& text, const std::string& name);

// Annotation-noise YAML (sparksim/detector/annotation_noise.h): an `annotation:` block with
// `name` (default the file's stem) and every field of AnnotationOptions under its own name, all
// numbers, default 0. Unknown keys are errors naming file, line and key.
//   --annotation PRESET | FILE.yaml   PRESET: exact (none) or paper (fitted to SPARK's
//                                     ground-truth row, detector/annotation/paper.yaml)
std::vector<std::string> AnnotationPresetNames();
AnnotationOptions LoadAnnotationOptions(const std::string& preset_or_path);
AnnotationOptions ParseAnnotationYaml(const std::string& text, const std::string& name);

// The network of `model_path`, loaded; InputError naming the model file when it is missing or
// OpenCV cannot run it (exit code 2, not an internal error).
std::unique_ptr<OnnxYoloPose> LoadNetwork(const std::string& model_path,
                                          const YoloPoseOptions& options);

// What the command line says about a network; unset fields come from the sidecar.
struct NetworkOverrides {
  std::string input_size;  // "S" or "WxH"; empty: not given
  std::optional<double> confidence, nms_iou;
  std::string class_name;  // the car's class name or index; empty: not given
};
// The options of the network `model_path` (above). Errors in `overrides` name `key`, errors in
// the sidecar its file, line and key.
YoloPoseOptions ResolveNetworkOptions(const std::string& model_path,
                                      const NetworkOverrides& overrides, const std::string& key);
// The sidecar of a model: MODEL.yaml for MODEL.onnx.
std::string NetworkSidecarPath(const std::string& model_path);

// The car model SPARK lifts with, from the car asset (its keypoints and box).
CarModel CarModelFromAsset(const CarAsset& asset);

// Parses a keypoint subset: "" (all), "paper" (kPaperKeypointSubset) or comma-separated
// keypoint names. Throws InputError naming `key`.
std::vector<std::string> ParseKeypointSubset(const std::string& text, const std::string& key);

}  // namespace sparksim
