// Ultralytics YOLO-pose models exported to ONNX, run through OpenCV DNN: a keypoint source that
// turns an RGB image into KeypointDetection (sparksim/detector/keypoint_detection.h).
//
// Model. An Ultralytics pose export without NMS (e.g. `yolo export format=onnx opset=12`)
// trained on the 9-keypoint labels (kpt_shape [9, 3]): input `images` float32 (1, 3, H_in,
// W_in), RGB, 0..1 (square S x S for a default export, W_in x H_in for `imgsz=[H_in, W_in]`);
// one output (1, C, N) with C = 4 + nc + 9 * 3 channels per anchor and N anchors (8400 at
// S = 640, 18900 at S = 960, 3024 at 512 x 288). Per anchor the channels are
//   cx cy w h               box centre and size in network-input pixels
//   score_0 .. score_nc-1   class scores, already sigmoid-activated by the export
//   (x y vis) x 9           keypoints in network-input pixels, vis already sigmoid-activated
// The transposed layout (1, N, C) is accepted too. Layout rule (unambiguous): with the expected
// C = 4 + YoloPoseOptions::num_classes + 27, the output is channels-first when dims[1] == C
// (also when dims[2] == C as well, i.e. N == C), anchors-first when only dims[2] == C, and
// refused otherwise (the message reports the smaller axis as the channel count found, since
// Ultralytics exports have N >> C). The number of classes must be given (default 1, the car):
// any C >= 32 could be read as 9 keypoints with C - 31 classes, so without it a 17-keypoint COCO
// model (C = 56 = 4 + 1 + 17 * 3) would be taken for a 25-class 9-keypoint one.
//
// Pre-processing, as Ultralytics' predictor for an exported model (LetterBox with auto=False,
// center=True, scaleup=True in ultralytics/data/augment.py): scale by r = min(H_in/h, W_in/w)
// to round(w*r) x round(h*r) (round half to even, as Python's round) with cv::resize
// INTER_LINEAR, pad to W_in x H_in with 114 (left = round(dw - 0.1), top = round(dh - 0.1) for
// dw = (W_in - new_w)/2, dh = (H_in - new_h)/2; the remainder right and bottom), divide by 255,
// NCHW. An image of the input's own size passes unchanged. The harness's images
// are RGB already, so the channels are not swapped.
//
// Pixel conventions. Ours (docs/camera.md): pixel (0,0) is the CENTRE of the top-left pixel, the
// image spans [-0.5, W - 0.5) x [-0.5, H - 0.5). Ultralytics' coordinates, in the network input
// as in the labels, are corner-based: x_yolo = u + 0.5. cv::resize maps corner-based
// coordinates by a pure per-axis scale resized_width / W (resized_height / H), which differs
// slightly from r when round() moved the size, so the exact inverse is used per axis:
//   u = (x_net - pad_left) * W / resized_width  - 0.5
//   v = (y_net - pad_top)  * H / resized_height - 0.5
// (Ultralytics' scale_boxes divides both axes by the single gain r instead; the two differ only
// when round() changed a size, by at most 0.5 / resized_height relative, e.g. 1 px at the
// bottom edge of a 1280 x 721 image; they agree for 1920 x 1080 at 640 or 960.) Box corners
// (cx -+ w/2, cy -+ h/2) map the same way and are then clipped to [-0.5, W - 0.5] x
// [-0.5, H - 0.5]; keypoints are not clipped (a keypoint may lie outside the image).
//
// Decoding. Per anchor, score = max over the nc class channels, and the anchor is a car only
// when that maximum is the car's class channel (`class_index`; as Ultralytics' predict with
// classes=[class_index]: the best class, then the class filter); anchors with score >=
// confidence are kept (Ultralytics keeps > conf: they differ only for a score exactly at the
// threshold). Anchors with a non-finite value in any channel (box, class scores, keypoints) or
// a negative box size are skipped: a NaN or inf from the network never reaches pose
// estimation. The 30000 highest scores (Ultralytics' max_nms) go through class-agnostic NMS
// with cv::dnn::NMSBoxes on the network-input boxes (IoU > nms_iou suppresses, as
// torchvision.ops.nms); of equal scores the lower anchor index is visited first. At most
// max_detections survivors are returned, highest score first (ties: lower anchor index first),
// like Ultralytics' max_det: the limit applies after NMS (NMSBoxes' own top_k would cut the
// candidates before NMS, where duplicates still count). Scores and vis are passed on as the
// network gives them (not clamped).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "sparksim/detector/keypoint_detection.h"
#include "sparksim/detector/onnx_import.h"

namespace sparksim {

struct YoloPoseOptions {
  int input_width = 640;     // W_in: network input width (letterbox target), px, multiple of 32
  int input_height = 640;    // H_in: network input height, px, multiple of 32
  double confidence = 0.25;  // minimum class score kept, [0, 1]
  double nms_iou = 0.7;      // class-agnostic NMS IoU threshold, [0, 1] (Ultralytics default)
  int max_detections = 300;  // most detections returned per image, >= 1
  int num_classes = 1;       // nc: class channels in the output (C = 4 + nc + 27), >= 1
  int class_index = 0;       // the car's class channel, [0, nc)
  bool layer_fusion = true;  // OpenCV's layer fusion (off only to check a model against it)
  OnnxImportOptions rewrites;  // how the model's graph is rewritten for OpenCV (onnx_import.h)
  // Throws std::invalid_argument naming the first offending field.
  void Check() const;
};

// `base` with what the model's metadata says (onnx_import.h): imgsz as the input size,
// the number of names as num_classes, and the class named "car" or "racecar" (any case; a
// sparksim YOLO-pose dataset names its class racecar) as class_index when there is one (else class 0 of a one-class model). Throws std::invalid_argument for a model
// that is not a 9-keypoint pose model by its metadata (task, kpt_shape), and for a multi-class
// model without a class named car (the caller must choose: see ClassIndexByName).
YoloPoseOptions YoloPoseOptionsFromMetadata(const UltralyticsMetadata& metadata,
                                            YoloPoseOptions base = {});

// The index of class `name_or_index` ("car", or a number) among `names` (a number may also be
// given without names, checked against num_classes). Throws std::invalid_argument listing the
// classes when there is no such class.
int ClassIndexByName(const std::string& name_or_index, const std::vector<std::string>& names,
                     int num_classes);

// Letterbox geometry of one image size and network input (see the header comment).
struct Letterbox {
  double gain = 1.0;                          // r = min(H_in / h, W_in / w)
  int pad_left = 0, pad_top = 0;              // px of 114 left of and above the image
  int resized_width = 0, resized_height = 0;  // round(w * r), round(h * r), each >= 1
  int input_width = 0, input_height = 0;      // W_in, H_in
  int image_width = 0, image_height = 0;      // W, H of the full image
};

// Ultralytics' LetterBox(auto=False, center=True, scaleup=True) for a W x H image and a
// W_in x H_in input. Throws std::invalid_argument for a non-positive size.
Letterbox ComputeLetterbox(int image_width, int image_height, int input_width, int input_height);

// The W_in x H_in CV_8UC3 network input before scaling to 0..1: `image_rgb` (CV_8UC3, the
// letterbox's size) resized with INTER_LINEAR and padded with 114. Throws std::invalid_argument for
// an image that is empty, not CV_8UC3 or not the letterbox's size.
cv::Mat LetterboxImage(const cv::Mat& image_rgb, const Letterbox& letterbox);

// A network-input point (corner-based) -> full-image pixels in our convention:
// ((x - pad_left) * W / resized_width - 0.5, (y - pad_top) * H / resized_height - 0.5).
Eigen::Vector2d ImageFromNetwork(const Letterbox& letterbox, const Eigen::Vector2d& xy_net);

// Decodes the raw output tensor (3-D CV_32F Mat (1, C, N) or (1, N, C), see the header comment)
// into detections in full-image pixels, highest score first. Throws std::invalid_argument for
// an empty Mat, a rank other than 3, a batch other than 1, a type other than CV_32F, or a
// channel count that is not 4 + num_classes + 9 * 3 along either axis (the message gives the
// count found and how many keypoints it would mean, e.g. "17 keypoints" for a COCO model), and
// for invalid options or an invalid letterbox (zero sizes).
std::vector<KeypointDetection> DecodeYoloPose(const cv::Mat& output, const Letterbox& letterbox,
                                              const YoloPoseOptions& options);

// A YOLO-pose ONNX model on OpenCV DNN's own CPU backend. One instance is not thread-safe (the
// network keeps state between forward passes); use one per thread.
class OnnxYoloPose {
 public:
  // Reads the model (ImportOnnxModel: metadata, the graph rewrites of options.rewrites) and
  // hands it to cv::dnn::readNetFromONNX. Throws std::invalid_argument naming the path when the
  // file does not exist, cannot be read by libonnx or OpenCV, when its metadata says it is not a
  // 9-keypoint pose model or names a number of classes other than options.num_classes, when its
  // input is fixed at a size other than the options', and for invalid options.
  explicit OnnxYoloPose(const std::string& model_path, const YoloPoseOptions& options = {});

  OnnxYoloPose(const OnnxYoloPose&) = delete;
  OnnxYoloPose& operator=(const OnnxYoloPose&) = delete;
  OnnxYoloPose(OnnxYoloPose&&) = default;
  OnnxYoloPose& operator=(OnnxYoloPose&&) = default;

  // Detects cars in `image_rgb` (CV_8UC3, RGB channel order, any size): letterbox, 0..1, NCHW,
  // forward, DecodeYoloPose. Throws std::invalid_argument for an empty or non-CV_8UC3 image
  // and for a wrong output shape (from the decoder); std::runtime_error naming the model when
  // OpenCV's forward pass fails (e.g. a fixed-size model run at another input size).
  std::vector<KeypointDetection> Detect(const cv::Mat& image_rgb);

  // The raw output tensor for `image_rgb` (letterbox and forward of Detect, no decode), a copy.
  cv::Mat Forward(const cv::Mat& image_rgb);

  // Wall time of the last Detect, ms: letterbox and blob (preprocess), forward (network),
  // decode including NMS (decode).
  struct Timing {
    double preprocess_ms = 0, network_ms = 0, decode_ms = 0;
  };
  const Timing& last_timing() const { return timing_; }
  const YoloPoseOptions& options() const { return options_; }
  const std::string& model_path() const { return model_path_; }
  // What was read from the file and changed in its graph.
  const OnnxImport& onnx_import() const { return import_; }

 private:
  // Letterbox, blob and forward; the output is a view of the network's buffer.
  cv::Mat RunNetwork(const cv::Mat& image_rgb, Letterbox* letterbox);

  std::string model_path_;
  YoloPoseOptions options_;
  OnnxImport import_;
  cv::dnn::Net net_;
  Timing timing_;
};

}  // namespace sparksim
