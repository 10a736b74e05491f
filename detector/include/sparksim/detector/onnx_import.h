// Reading an ONNX model the way a SPARK user has it (a stock `yolo export format=onnx` of an
// Ultralytics YOLOv8/YOLO11 pose model) and rewriting its graph so that OpenCV 4.6's DNN module
// runs it, and runs it right. The rewritten model is handed to OpenCV as bytes; the file is never
// changed.
//
// Metadata. Ultralytics writes its settings into the model's metadata_props as Python literals:
//   imgsz "[640, 640]" ([height, width]), kpt_shape "[9, 3]", names "{0: 'car'}", stride "32",
//   task "pose", version "8.3.166", author "Ultralytics".
// ParseUltralyticsMetadata reads them; other entries are kept as text.
//
// Rewrites (each is counted in OnnxImport::changes), in this order:
//  1. Constant nodes become initializers, and Identity nodes of a constant become a copy of it
//     under the Identity's output name (OpenCV 4.6 fails on an Identity without a non-constant
//     input: "inputs.size() in function 'getMemoryShapes'"; the exporter emits them when two
//     biases are equal).
//  2. Constant folding to a fixed point: ONNX shape inference (libonnx), then every Shape of a
//     tensor with a static shape, and every Gather, Add, Sub, Mul, Div, Concat, Unsqueeze,
//     Squeeze, Cast, Slice, Reshape, Range, ConstantOfShape, Expand or Identity whose inputs
//     are all constants (results of at most 2^24 elements),
//     is replaced by its value. This removes the head's run-time `Shape -> Gather -> Add -> Div
//     -> Mul -> Slice` chains of torch.chunk (OpenCV: "parseBias: blob_0.size == blob_1.size").
//     Values are computed in double and rounded to the element type: exact for the integer shape
//     arithmetic (|v| < 2^53; INT64_MAX, Slice's "to the end", saturates back) and equal to
//     float32 arithmetic for one operation.
//  3. A constant operand of Add, Sub, Mul or Div that broadcasts along an axis other than the
//     channel axis (e.g. the keypoint decode's strides (1, N) times (1, 9, 2, N)) is expanded to
//     the output's full static shape; scalars, full-shape and per-channel (1, C, 1, ..) constants
//     are left as they are, since OpenCV handles them.
//  4. Split with its sizes as a constant second input (opset >= 13) gets them as the `split`
//     attribute, which is what OpenCV 4.6 reads (it splits evenly otherwise, and asserts). Not
//     valid ONNX at opset >= 13, so it comes after every step that runs shape inference.
//  5. Safe attention: `Mul(MatMul(a, b), s)` with a scalar constant s (C2PSA's `(q^T @ k) *
//     scale` in YOLO11) becomes `MatMul(Mul(a, s), b)`. OpenCV 4.6's layer fusion computes the
//     original form wrong without an error (boxes hundreds of pixels off); the rewritten one is
//     the same function up to float rounding and fuses correctly.
// Unused initializers are dropped at the end (those of subgraphs' nodes are kept).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sparksim {

// The settings an Ultralytics export carries in its metadata; unset when not written.
struct UltralyticsMetadata {
  std::map<std::string, std::string> properties;  // every metadata_props entry, as written
  std::string author;                             // "Ultralytics" for its exports
  std::string version;                            // the Ultralytics version that exported it
  std::string task;                               // "pose", "detect", ...
  std::optional<int> stride;                      // the largest stride, px
  std::optional<int> input_height, input_width;   // imgsz, px
  std::optional<int> num_keypoints, keypoint_dims;  // kpt_shape
  std::vector<std::string> names;                 // class names by index; empty: not given
};

// Reads the entries above from metadata_props. Throws std::invalid_argument naming the entry
// ("metadata 'imgsz': ...") for a value that is not the Python literal Ultralytics writes.
UltralyticsMetadata ParseUltralyticsMetadata(const std::map<std::string, std::string>& properties);

struct OnnxImportOptions {
  bool rewrite = true;         // false: the model's bytes as read (rewrites 1-5 all off)
  bool safe_attention = true;  // rewrite 5 (off only to show what it prevents)
};

// A model read and rewritten for OpenCV.
struct OnnxImport {
  std::string path;
  std::string bytes;  // the serialised model OpenCV is given
  UltralyticsMetadata metadata;
  std::int64_t ir_version = 0;
  std::int64_t opset = 0;  // of the default domain
  std::string producer;    // producer_name producer_version
  std::string input_name, output_name;  // the first graph input and output
  std::vector<std::int64_t> input_shape, output_shape;  // -1 for a dynamic dimension
  int nodes_before = 0, nodes_after = 0;
  std::vector<std::string> changes;  // "what: count", one per rewrite that changed something
};

// Reads `path` (an ONNX ModelProto), parses its metadata and applies the rewrites. Throws
// std::invalid_argument naming the file when it cannot be read or parsed, and for metadata that
// ParseUltralyticsMetadata refuses.
OnnxImport ImportOnnxModel(const std::string& path, const OnnxImportOptions& options = {});

// The metadata alone (the whole model is parsed; no rewrite). Same errors as ImportOnnxModel.
UltralyticsMetadata ReadOnnxMetadata(const std::string& path);

}  // namespace sparksim
