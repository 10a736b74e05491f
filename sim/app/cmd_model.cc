// sparksim model check MODEL.onnx: what sparksim reads from a YOLO-pose ONNX export and changes
// in its graph for OpenCV 4.6 (detector/onnx_import.h), the options it resolves (sidecar, CLI,
// metadata), and a self-check: the model on a rendered frame with OpenCV's layer fusion on, as
// `detect` runs it, against the same model with fusion off. They must agree to float noise
// (1e-2 px in the network input on boxes and keypoints, 1e-3 in scores); a disagreement is a
// fusion bug like the one the attention rewrite works around, and exits 1.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "commands.h"
#include "frame_args.h"
#include "sparksim/core/data_dir.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/detector/onnx_import.h"
#include "sparksim/detector/onnx_yolo_pose.h"
#include "sparksim/harness/detector_config.h"
#include "sparksim/io/image_io.h"
#include "sparksim/render/frame.h"

namespace sparksim {
namespace {

constexpr double kCoordinateTolerance = 1e-2;  // network-input px
constexpr double kScoreTolerance = 1e-3;

struct ModelCheckArgs {
  std::string model;
  std::string image;  // empty: render the frame of --scenario/--frame
  FrameArgs frame;
  std::string input_size, class_name;
  std::string write_rewritten;
  bool no_safe_attention = false;
};

std::string Shape(const std::vector<std::int64_t>& s) {
  std::string out = "(";
  for (std::size_t i = 0; i < s.size(); ++i) {
    out += (i ? ", " : "") + (s[i] < 0 ? std::string("?") : std::to_string(s[i]));
  }
  return out + ")";
}

cv::Mat FrameImage(const ModelCheckArgs& a, std::string* what) {
  if (!a.image.empty()) {
    Image<std::uint8_t> img = ReadImageU8(a.image);
    CheckInput(img.channels == 3, a.image, 0, "--image", "must be an RGB image");
    *what = a.image;
    return cv::Mat(img.height, img.width, CV_8UC3, img.data.data()).clone();
  }
  FrameArgs frame_args = a.frame;
  if (frame_args.scenario.empty() && frame_args.random.empty() && frame_args.scene.empty()) {
    frame_args.scenario = FindData("scenarios/network_near.yaml");
  }
  FrameSelection selection(frame_args);
  const FramePipeline pipeline(selection.car(), selection.source().camera(), FrameOptions{});
  const std::int64_t k = selection.frames().front();
  const FrameSelection::Frame f = selection.Place(k, &pipeline);
  Frame frame;
  pipeline.Shoot(*f.stage, f.plan, f.placed, a.frame.seed, 0, frame);
  const Image<std::uint8_t>& rgb = frame.image.rgb;
  *what = "frame " + std::to_string(k) + " of " + selection.source_file() + " (rendered)";
  return cv::Mat(rgb.height, rgb.width, CV_8UC3, const_cast<std::uint8_t*>(rgb.data.data()))
      .clone();
}

int Check(const ModelCheckArgs& a) {
  OnnxImport imp;
  try {
    OnnxImportOptions rewrites;
    rewrites.safe_attention = !a.no_safe_attention;
    imp = ImportOnnxModel(a.model, rewrites);
  } catch (const std::invalid_argument& e) {
    throw InputError(a.model, 0, "model", e.what());
  }
  const UltralyticsMetadata& m = imp.metadata;
  std::ostringstream out;
  out << "model " << a.model << "\n"
      << "  producer " << imp.producer << ", IR " << imp.ir_version << ", opset " << imp.opset
      << "\n  input " << imp.input_name << " " << Shape(imp.input_shape) << ", output "
      << imp.output_name << " " << Shape(imp.output_shape) << "\n";
  out << "metadata" << (m.properties.empty() ? " (none)" : "") << "\n";
  if (!m.author.empty()) out << "  author " << m.author << ", version " << m.version << "\n";
  if (!m.task.empty()) out << "  task " << m.task << "\n";
  if (m.input_height) out << "  imgsz " << *m.input_height << " x " << *m.input_width << " (h x w)\n";
  if (m.num_keypoints) out << "  kpt_shape [" << *m.num_keypoints << ", " << *m.keypoint_dims << "]\n";
  if (m.stride) out << "  stride " << *m.stride << "\n";
  if (!m.names.empty()) {
    out << "  names";
    for (std::size_t i = 0; i < m.names.size(); ++i) out << " " << i << ":" << m.names[i];
    out << "\n";
  }
  out << "graph rewrites for OpenCV 4.6 (" << imp.nodes_before << " -> " << imp.nodes_after
      << " nodes)" << (imp.changes.empty() ? ": none" : "") << "\n";
  for (const std::string& c : imp.changes) out << "  " << c << "\n";
  std::cout << out.str() << std::flush;
  if (!a.write_rewritten.empty()) {
    WriteTextAtomically(a.write_rewritten, imp.bytes);
    std::cout << "  rewritten model written to " << a.write_rewritten << "\n";
  }

  YoloPoseOptions options =
      ResolveNetworkOptions(a.model, {a.input_size, std::nullopt, std::nullopt, a.class_name},
                            "--input-size");
  options.rewrites.safe_attention = !a.no_safe_attention;
  try {
    options.Check();
  } catch (const std::invalid_argument& e) {
    throw InputError(a.model, 0, "options",
                     std::string("as resolved from the command line, the sidecar and the "
                                 "model's metadata: ") +
                         e.what());
  }
  std::cout << "options\n  input " << options.input_width << " x " << options.input_height
            << ", " << options.num_classes << " class(es), car = class " << options.class_index
            << ", confidence " << options.confidence << ", NMS IoU " << options.nms_iou << "\n";

  std::unique_ptr<OnnxYoloPose> fused = LoadNetwork(a.model, options);
  options.layer_fusion = false;
  std::unique_ptr<OnnxYoloPose> plain = LoadNetwork(a.model, options);
  std::string what;
  const cv::Mat image = FrameImage(a, &what);
  cv::Mat y_fused, y_plain;
  std::vector<KeypointDetection> dets_fused, dets_plain;
  // Channels: 4 box, nc scores, 27 keypoint values (x, y, vis).
  const int channels = 4 + options.num_classes + 27;
  try {
    y_fused = fused->Forward(image);
    y_plain = plain->Forward(image);
    // The decoder checks the layout (and names what the output looks like otherwise).
    dets_fused = fused->Detect(image);
    dets_plain = plain->Detect(image);
  } catch (const std::exception& e) {
    throw InputError(a.model, 0, "model", e.what());
  }
  CheckInput(y_fused.dims == 3 && y_plain.dims == 3 && y_fused.total() == y_plain.total(),
             a.model, 0, "model", "the fused and unfused outputs differ in shape");
  const bool channels_first = y_fused.size[1] == channels;
  const int anchors = y_fused.size[channels_first ? 2 : 1];
  double coord = 0, score = 0;
  const float* p = y_fused.ptr<float>();
  const float* q = y_plain.ptr<float>();
  for (int c = 0; c < channels; ++c) {
    const bool is_score = (c >= 4 && c < 4 + options.num_classes) ||
                          (c >= 4 + options.num_classes && (c - 4 - options.num_classes) % 3 == 2);
    for (int n = 0; n < anchors; ++n) {
      const std::size_t i = channels_first ? static_cast<std::size_t>(c) * anchors + n
                                           : static_cast<std::size_t>(n) * channels + c;
      const double d = std::abs(static_cast<double>(p[i]) - q[i]);
      (is_score ? score : coord) = std::max(is_score ? score : coord, std::isnan(d) ? 1e9 : d);
    }
  }
  const bool ok = anchors > 0 && y_fused.total() == y_plain.total() &&
                  coord <= kCoordinateTolerance && score <= kScoreTolerance &&
                  dets_fused.size() == dets_plain.size();
  std::cout << "self-check on " << what << "\n  " << dets_fused.size() << " detections (fusion on), "
            << dets_plain.size() << " (fusion off); output max |difference|: " << coord
            << " px on boxes and keypoints (limit " << kCoordinateTolerance << "), " << score
            << " on scores (limit " << kScoreTolerance << ")\n  network " << std::fixed
            << std::setprecision(1) << fused->last_timing().network_ms << " ms (fusion on), "
            << plain->last_timing().network_ms << " ms (fusion off)\n"
            << (ok ? "PASS" : "FAIL: OpenCV's fused network disagrees with the unfused one") << "\n";
  return ok ? 0 : 1;
}

}  // namespace

void RegisterModelCommand(CLI::App& app, int& exit_code) {
  CLI::App* model = app.add_subcommand("model", "Inspect and check a YOLO-pose ONNX model");
  model->require_subcommand(1);
  auto a = std::make_shared<ModelCheckArgs>();
  CLI::App* cmd = model->add_subcommand(
      "check",
      "What is read from MODEL.onnx and changed for OpenCV, and the model with OpenCV's layer "
      "fusion against the same model without it on a rendered frame (exit 1 if they disagree)");
  cmd->add_option("model", a->model, "The ONNX model (e.g. `yolo export format=onnx`)")
      ->required();
  cmd->add_option("--image", a->image,
                  "Run on this RGB image instead of a rendered frame (default: frame 0 of "
                  "scenarios/network_near.yaml, or the frame the frame options give)");
  AddFrameOptions(*cmd, a->frame, /*multiple_frames=*/false);
  cmd->add_option("--input-size", a->input_size,
                  "Network input, S or WxH px (default: MODEL.yaml, else the model's imgsz)");
  cmd->add_option("--class", a->class_name, "The car's class, by name or index");
  cmd->add_option("--write-rewritten", a->write_rewritten,
                  "Also write the rewritten model that OpenCV is given to this file");
  cmd->add_flag("--no-safe-attention", a->no_safe_attention,
                "Leave YOLO11's attention product as exported, to see what the rewrite prevents");
  cmd->callback([a, &exit_code] { exit_code = Check(*a); });
}

}  // namespace sparksim
