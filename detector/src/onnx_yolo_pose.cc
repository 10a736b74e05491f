#include "sparksim/detector/onnx_yolo_pose.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

namespace sparksim {
namespace {

constexpr int kValuesPerKeypoint = 3;  // x, y, vis
constexpr double kPadValue = 114.0;    // Ultralytics' letterbox grey
// Ultralytics' max_nms: the most candidates (highest scores) that enter NMS.
constexpr std::size_t kMaxNmsCandidates = 30000;

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double, std::milli>(to - from).count();
}

// An OpenCV exception's message without its trailing newline.
std::string OpenCvMessage(const cv::Exception& e) {
  std::string m = e.what();
  while (!m.empty() && std::isspace(static_cast<unsigned char>(m.back()))) m.pop_back();
  return m;
}

// "(1, 32, 8400)".
std::string ShapeText(const cv::Mat& m) {
  std::string s = "(";
  for (int d = 0; d < m.dims; ++d) s += (d ? ", " : "") + std::to_string(m.size[d]);
  return s + ")";
}

// What `count` channels would be, for the error message of a mismatched output.
std::string ChannelHint(int count, int num_classes) {
  const int kp_values = count - 4 - num_classes;
  std::string hint = std::to_string(count) + " channels";
  if (kp_values >= kValuesPerKeypoint && kp_values % kValuesPerKeypoint == 0) {
    const int keypoints = kp_values / kValuesPerKeypoint;
    hint += " = 4 box + " + std::to_string(num_classes) + " class + " + std::to_string(keypoints) +
            " keypoints x 3: a model with " + std::to_string(keypoints) + " keypoints";
    if (keypoints == 17) hint += " (COCO person pose?)";
  } else {
    hint += ", which is not 4 box + " + std::to_string(num_classes) +
            " class + a whole number of keypoints x 3";
  }
  const int other_classes = count - 4 - kValuesPerKeypoint * kNumKeypoints;
  if (other_classes >= 1 && other_classes != num_classes) {
    hint += "; or " + std::to_string(other_classes) + " classes of " +
            std::to_string(kNumKeypoints) + " keypoints (set YoloPoseOptions::num_classes)";
  }
  return hint;
}

// Output layout: channel count C, anchor count N, and which axis holds the channels.
struct Layout {
  int channels = 0;
  int anchors = 0;
  bool channels_first = true;
};

Layout OutputLayout(const cv::Mat& output, int num_classes) {
  const std::string what = "YOLO-pose output " + ShapeText(output) + ": ";
  if (output.empty()) throw std::invalid_argument("YOLO-pose output: empty tensor");
  if (output.type() != CV_32F) {
    throw std::invalid_argument(what + "expected float32 (CV_32F), got " +
                                cv::typeToString(output.type()));
  }
  if (output.dims != 3) {
    throw std::invalid_argument(what + "expected a 3-D tensor (1, C, N) or (1, N, C), got rank " +
                                std::to_string(output.dims));
  }
  if (output.size[0] != 1) {
    throw std::invalid_argument(what + "expected a batch of 1, got " +
                                std::to_string(output.size[0]));
  }
  const int expected = 4 + num_classes + kValuesPerKeypoint * kNumKeypoints;
  const int a = output.size[1], b = output.size[2];
  if (a == expected) return {expected, b, true};  // also a == b == expected: Ultralytics' layout
  if (b == expected) return {expected, a, false};
  // Ultralytics exports have N >> C: report the smaller axis as the channel count found.
  throw std::invalid_argument(
      what + "expected " + std::to_string(expected) + " channels = 4 box + " +
      std::to_string(num_classes) + " class + " + std::to_string(kNumKeypoints) +
      " keypoints x 3 along axis 1 or 2; found " + ChannelHint(std::min(a, b), num_classes));
}

// A candidate that passed the score threshold.
struct Candidate {
  int anchor = 0;
  float score = 0.0f;
};

// Full-image box: network corners mapped and clipped to [-0.5, W - 0.5] x [-0.5, H - 0.5].
std::array<double, 4> ImageBox(const Letterbox& lb, double cx, double cy, double w, double h) {
  const Eigen::Vector2d p1 = ImageFromNetwork(lb, {cx - 0.5 * w, cy - 0.5 * h});
  const Eigen::Vector2d p2 = ImageFromNetwork(lb, {cx + 0.5 * w, cy + 0.5 * h});
  const double x_max = lb.image_width - 0.5, y_max = lb.image_height - 0.5;
  return {std::clamp(p1.x(), -0.5, x_max), std::clamp(p1.y(), -0.5, y_max),
          std::clamp(p2.x(), -0.5, x_max), std::clamp(p2.y(), -0.5, y_max)};
}

}  // namespace

void YoloPoseOptions::Check() const {
  if (input_width < 32 || input_width % 32 != 0) {
    throw std::invalid_argument(
        "YoloPoseOptions::input_width must be a positive multiple of 32, got " +
        std::to_string(input_width));
  }
  if (input_height < 32 || input_height % 32 != 0) {
    throw std::invalid_argument(
        "YoloPoseOptions::input_height must be a positive multiple of 32, got " +
        std::to_string(input_height));
  }
  if (!(confidence >= 0.0 && confidence <= 1.0)) {
    throw std::invalid_argument("YoloPoseOptions::confidence must be in [0, 1], got " +
                                std::to_string(confidence));
  }
  if (!(nms_iou >= 0.0 && nms_iou <= 1.0)) {
    throw std::invalid_argument("YoloPoseOptions::nms_iou must be in [0, 1], got " +
                                std::to_string(nms_iou));
  }
  if (max_detections < 1) {
    throw std::invalid_argument("YoloPoseOptions::max_detections must be >= 1, got " +
                                std::to_string(max_detections));
  }
  if (num_classes < 1) {
    throw std::invalid_argument("YoloPoseOptions::num_classes must be >= 1, got " +
                                std::to_string(num_classes));
  }
  if (class_index < 0 || class_index >= num_classes) {
    throw std::invalid_argument("YoloPoseOptions::class_index must be in [0, num_classes = " +
                                std::to_string(num_classes) + "), got " +
                                std::to_string(class_index));
  }
}

namespace {

std::string ClassList(const std::vector<std::string>& names) {
  std::string list;
  for (std::size_t i = 0; i < names.size(); ++i) {
    list += (i ? ", " : "") + std::to_string(i) + " '" + names[i] + "'";
  }
  return list;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

int ClassIndexByName(const std::string& name_or_index, const std::vector<std::string>& names,
                     int num_classes) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name_or_index) return static_cast<int>(i);
  }
  for (std::size_t i = 0; i < names.size(); ++i) {  // then in any case
    if (Lower(names[i]) == Lower(name_or_index)) return static_cast<int>(i);
  }
  const bool number = !name_or_index.empty() && name_or_index.size() <= 6 &&
                      name_or_index.find_first_not_of("0123456789") == std::string::npos;
  if (number && std::stoi(name_or_index) < num_classes) return std::stoi(name_or_index);
  throw std::invalid_argument(
      "no class '" + name_or_index + "' in the model: " +
      (names.empty() ? "it has " + std::to_string(num_classes) + " classes (0 .. " +
                           std::to_string(num_classes - 1) + "), without names"
                     : "its classes are " + ClassList(names)));
}

namespace {

// Refuses a model that is not a 9-keypoint pose model by its metadata.
void CheckPoseMetadata(const UltralyticsMetadata& metadata) {
  if (!metadata.task.empty() && metadata.task != "pose") {
    throw std::invalid_argument("the model is a '" + metadata.task +
                                "' model by its metadata, not a pose model");
  }
  if (metadata.num_keypoints &&
      (*metadata.num_keypoints != kNumKeypoints || metadata.keypoint_dims.value_or(3) != 3)) {
    throw std::invalid_argument(
        "the model's kpt_shape is [" + std::to_string(*metadata.num_keypoints) + ", " +
        std::to_string(metadata.keypoint_dims.value_or(0)) + "]; SPARK's detector needs [9, 3]" +
        (*metadata.num_keypoints == 17 ? " (17 keypoints: a COCO person-pose model?)" : ""));
  }
}

}  // namespace

YoloPoseOptions YoloPoseOptionsFromMetadata(const UltralyticsMetadata& metadata,
                                            YoloPoseOptions base) {
  CheckPoseMetadata(metadata);
  if (metadata.input_width) base.input_width = *metadata.input_width;
  if (metadata.input_height) base.input_height = *metadata.input_height;
  if (!metadata.names.empty()) {
    base.num_classes = static_cast<int>(metadata.names.size());
    base.class_index = -1;
    for (const char* wanted : {"car", "racecar"}) {  // car first
      for (std::size_t i = 0; i < metadata.names.size() && base.class_index < 0; ++i) {
        if (Lower(metadata.names[i]) == wanted) base.class_index = static_cast<int>(i);
      }
    }
    if (base.class_index < 0) {
      if (base.num_classes != 1) {
        throw std::invalid_argument("the model has " + std::to_string(base.num_classes) +
                                    " classes and none is named car (" +
                                    ClassList(metadata.names) + "): choose one with --class");
      }
      base.class_index = 0;
    }
  }
  return base;
}

Letterbox ComputeLetterbox(int image_width, int image_height, int input_width, int input_height) {
  if (image_width <= 0 || image_height <= 0 || input_width <= 0 || input_height <= 0) {
    throw std::invalid_argument("ComputeLetterbox: sizes must be positive, got image " +
                                std::to_string(image_width) + " x " + std::to_string(image_height) +
                                ", input " + std::to_string(input_width) + " x " +
                                std::to_string(input_height));
  }
  Letterbox lb;
  lb.input_width = input_width;
  lb.input_height = input_height;
  lb.image_width = image_width;
  lb.image_height = image_height;
  lb.gain = std::min(static_cast<double>(input_height) / image_height,
                     static_cast<double>(input_width) / image_width);
  // Python's round() rounds half to even, as std::nearbyint in the default rounding mode (e.g.
  // 1280 x 721 at 640: 721 * 0.5 = 360.5 -> 360). At least 1 px for extreme aspect ratios.
  lb.resized_width =
      std::clamp(static_cast<int>(std::nearbyint(image_width * lb.gain)), 1, input_width);
  lb.resized_height =
      std::clamp(static_cast<int>(std::nearbyint(image_height * lb.gain)), 1, input_height);
  const double dw = (input_width - lb.resized_width) / 2.0;
  const double dh = (input_height - lb.resized_height) / 2.0;
  lb.pad_left = static_cast<int>(std::nearbyint(dw - 0.1));
  lb.pad_top = static_cast<int>(std::nearbyint(dh - 0.1));
  return lb;
}

cv::Mat LetterboxImage(const cv::Mat& image_rgb, const Letterbox& letterbox) {
  if (image_rgb.empty()) throw std::invalid_argument("LetterboxImage: empty image");
  if (image_rgb.type() != CV_8UC3) {
    throw std::invalid_argument(
        "LetterboxImage: expected an 8-bit 3-channel image (CV_8UC3), got " +
        cv::typeToString(image_rgb.type()));
  }
  if (image_rgb.cols != letterbox.image_width || image_rgb.rows != letterbox.image_height) {
    throw std::invalid_argument("LetterboxImage: image is " + std::to_string(image_rgb.cols) +
                                " x " + std::to_string(image_rgb.rows) + ", the letterbox is for " +
                                std::to_string(letterbox.image_width) + " x " +
                                std::to_string(letterbox.image_height));
  }
  cv::Mat resized;
  const cv::Size size(letterbox.resized_width, letterbox.resized_height);
  if (image_rgb.size() == size) {
    resized = image_rgb;
  } else {
    cv::resize(image_rgb, resized, size, 0, 0, cv::INTER_LINEAR);
  }
  cv::Mat padded;
  cv::copyMakeBorder(resized, padded, letterbox.pad_top,
                     letterbox.input_height - letterbox.pad_top - size.height, letterbox.pad_left,
                     letterbox.input_width - letterbox.pad_left - size.width, cv::BORDER_CONSTANT,
                     cv::Scalar::all(kPadValue));
  return padded;
}

Eigen::Vector2d ImageFromNetwork(const Letterbox& letterbox, const Eigen::Vector2d& xy_net) {
  // Per-axis exact inverse of cv::resize's corner-based scale, then corner -> centre (-0.5).
  const double sx = static_cast<double>(letterbox.image_width) / letterbox.resized_width;
  const double sy = static_cast<double>(letterbox.image_height) / letterbox.resized_height;
  return {(xy_net.x() - letterbox.pad_left) * sx - 0.5,
          (xy_net.y() - letterbox.pad_top) * sy - 0.5};
}

std::vector<KeypointDetection> DecodeYoloPose(const cv::Mat& output, const Letterbox& letterbox,
                                              const YoloPoseOptions& options) {
  options.Check();
  if (letterbox.resized_width <= 0 || letterbox.resized_height <= 0 || letterbox.image_width <= 0 ||
      letterbox.image_height <= 0) {
    throw std::invalid_argument("DecodeYoloPose: invalid letterbox (use ComputeLetterbox)");
  }
  const Layout layout = OutputLayout(output, options.num_classes);
  const cv::Mat data_mat = output.isContinuous() ? output : output.clone();
  const float* data = data_mat.ptr<float>();
  const int nc = options.num_classes;
  const int n_anchors = layout.anchors;
  // Channel c of anchor n.
  auto value = [&](int c, int n) -> float {
    return layout.channels_first ? data[static_cast<std::size_t>(c) * n_anchors + n]
                                 : data[static_cast<std::size_t>(n) * layout.channels + c];
  };

  // Score threshold, then finite values and a non-negative size.
  std::vector<Candidate> candidates;
  for (int n = 0; n < n_anchors; ++n) {
    float score = -std::numeric_limits<float>::infinity();
    int best = 0;
    bool finite = true;
    for (int k = 0; k < nc; ++k) {
      const float s = value(4 + k, n);
      finite = finite && std::isfinite(s);
      if (s > score) {
        score = s;
        best = k;
      }
    }
    if (!finite || best != options.class_index || !(score >= options.confidence)) continue;
    for (int c = 0; c < layout.channels && finite; ++c) finite = std::isfinite(value(c, n));
    if (!finite || value(2, n) < 0.0f || value(3, n) < 0.0f) continue;
    candidates.push_back({n, score});
  }
  // Highest score first, ties in anchor order (the candidates are in anchor order); at most
  // Ultralytics' max_nms of them go into NMS.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  if (candidates.size() > kMaxNmsCandidates) candidates.resize(kMaxNmsCandidates);

  // Class-agnostic NMS on the network-input boxes. NMSBoxes asserts score_threshold >= 0 and
  // keeps scores > it (strictly), so it gets the threshold already applied above (>=) as rank
  // scores M, M-1, .., 1 (exact in float, M <= kMaxNmsCandidates) with threshold 0: it then visits
  // the candidates exactly in the order above. top_k = 0 (all): its top_k would cut the candidates
  // before NMS, max_detections cuts the survivors.
  std::vector<cv::Rect2d> boxes;
  std::vector<float> ranks;
  boxes.reserve(candidates.size());
  ranks.reserve(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const int n = candidates[i].anchor;
    const double cx = value(0, n), cy = value(1, n), w = value(2, n), h = value(3, n);
    boxes.emplace_back(cx - 0.5 * w, cy - 0.5 * h, w, h);
    ranks.push_back(static_cast<float>(candidates.size() - i));
  }
  std::vector<int> keep;
  if (!candidates.empty()) {
    cv::dnn::NMSBoxes(boxes, ranks, 0.0f, static_cast<float>(options.nms_iou), keep, 1.0f, 0);
  }
  std::sort(keep.begin(), keep.end());  // back to the order of `candidates`
  if (keep.size() > static_cast<std::size_t>(options.max_detections)) {
    keep.resize(options.max_detections);
  }

  std::vector<KeypointDetection> detections;
  detections.reserve(keep.size());
  for (const int i : keep) {
    const int n = candidates[i].anchor;
    KeypointDetection det;
    det.score = candidates[i].score;
    det.box = ImageBox(letterbox, value(0, n), value(1, n), value(2, n), value(3, n));
    for (int k = 0; k < kNumKeypoints; ++k) {
      const int c = 4 + nc + kValuesPerKeypoint * k;
      det.keypoints[k].uv = ImageFromNetwork(letterbox, {value(c, n), value(c + 1, n)});
      det.keypoints[k].vis_score = value(c + 2, n);
    }
    detections.push_back(det);
  }
  return detections;
}

OnnxYoloPose::OnnxYoloPose(const std::string& model_path, const YoloPoseOptions& options)
    : model_path_(model_path), options_(options) {
  options_.Check();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(model_path, ec)) {
    throw std::invalid_argument("OnnxYoloPose: model file not found: '" + model_path + "'");
  }
  import_ = ImportOnnxModel(model_path, options_.rewrites);
  const UltralyticsMetadata& meta = import_.metadata;
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument("OnnxYoloPose: '" + model_path + "': " + what);
  };
  try {
    CheckPoseMetadata(meta);
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
  if (!meta.names.empty() && static_cast<int>(meta.names.size()) != options_.num_classes) {
    fail("its metadata names " + std::to_string(meta.names.size()) + " classes, the options say " +
         std::to_string(options_.num_classes));
  }
  const std::vector<std::int64_t>& in = import_.input_shape;
  if (in.size() == 4 && in[2] > 0 && in[3] > 0 &&
      (in[2] != options_.input_height || in[3] != options_.input_width)) {
    fail("its input is fixed at " + std::to_string(in[3]) + " x " + std::to_string(in[2]) +
         " (width x height); it cannot run at " + std::to_string(options_.input_width) + " x " +
         std::to_string(options_.input_height));
  }
  try {
    net_ = cv::dnn::readNetFromONNX(import_.bytes.data(), import_.bytes.size());
  } catch (const cv::Exception& e) {
    fail("OpenCV cannot read the ONNX model" +
         std::string(options_.rewrites.rewrite ? " (after the import's rewrites)" : "") + ": " +
         OpenCvMessage(e));
  }
  if (net_.empty()) fail("OpenCV read an empty network");
  net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  net_.enableFusion(options_.layer_fusion);
}

cv::Mat OnnxYoloPose::RunNetwork(const cv::Mat& image_rgb, Letterbox* letterbox) {
  const Clock::time_point t0 = Clock::now();
  if (image_rgb.empty()) throw std::invalid_argument("OnnxYoloPose::Detect: empty image");
  if (image_rgb.type() != CV_8UC3) {
    throw std::invalid_argument(
        "OnnxYoloPose::Detect: expected an 8-bit 3-channel RGB image (CV_8UC3), got " +
        cv::typeToString(image_rgb.type()));
  }
  *letterbox =
      ComputeLetterbox(image_rgb.cols, image_rgb.rows, options_.input_width, options_.input_height);
  const cv::Mat padded = LetterboxImage(image_rgb, *letterbox);
  // 0..1 float32 NCHW, channels as they are (RGB).
  const cv::Mat blob = cv::dnn::blobFromImage(padded, 1.0 / 255.0, cv::Size(), cv::Scalar(),
                                              /*swapRB=*/false, /*crop=*/false, CV_32F);
  const Clock::time_point t1 = Clock::now();

  cv::Mat output;
  try {
    net_.setInput(blob);
    // forward() returns a view of the network's own buffer, valid until the next forward.
    output = net_.forward();
  } catch (const cv::Exception& e) {
    throw std::runtime_error("OnnxYoloPose: forward pass of '" + model_path_ + "' at input size " +
                             std::to_string(options_.input_width) + " x " +
                             std::to_string(options_.input_height) +
                             " failed: " + OpenCvMessage(e));
  }
  timing_ = {Ms(t0, t1), Ms(t1, Clock::now()), 0.0};
  return output;
}

std::vector<KeypointDetection> OnnxYoloPose::Detect(const cv::Mat& image_rgb) {
  timing_ = {};
  Letterbox letterbox;
  const cv::Mat output = RunNetwork(image_rgb, &letterbox);
  const Clock::time_point t2 = Clock::now();
  std::vector<KeypointDetection> detections = DecodeYoloPose(output, letterbox, options_);
  timing_.decode_ms = Ms(t2, Clock::now());
  return detections;
}

cv::Mat OnnxYoloPose::Forward(const cv::Mat& image_rgb) {
  Letterbox letterbox;
  return RunNetwork(image_rgb, &letterbox).clone();
}

}  // namespace sparksim
