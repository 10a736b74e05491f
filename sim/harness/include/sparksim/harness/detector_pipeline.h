// The SPARK chain on the harness's frames: keypoint source (oracle on the labels, or the ONNX
// network on the image) -> visibility filter -> PnP -> 3D detections. Used by `sparksim
// detect` (and the evaluation commands). Not thread-safe (the network is stateful): use one
// pipeline per thread.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>

#include <opencv2/core.hpp>

#include "sparksim/detector/annotation_noise.h"
#include "sparksim/detector/detection3d.h"
#include "sparksim/detector/evaluation.h"
#include "sparksim/detector/keypoint_accuracy.h"
#include "sparksim/detector/onnx_yolo_pose.h"
#include "sparksim/detector/oracle_keypoints.h"
#include "sparksim/detector/pnp.h"
#include "sparksim/geometry/labels.h"
#include "sparksim/harness/detector_config.h"

namespace sparksim {

class Progress;

// Deliberate detector bugs, for regression tests that must show the scenario suite catches
// them (`sparksim run --inject-fault`): PnP ignoring the lens distortion, a visibility filter
// that keeps the keypoints it should drop, and left/right keypoints swapped (a wrong keypoint
// order: every keypoint replaced by its mirror image, kKeypointFlipIndex), and for a network the
// image handed over in BGR instead of RGB order.
enum class DetectorFault {
  kNone,
  kIgnoreDistortion,
  kInvertedVisibility,
  kMirroredKeypoints,
  kSwappedChannels,
};
// "none" | "distortion" | "visibility" | "keypoint-order" | "channel-order"; nullopt otherwise.
std::optional<DetectorFault> ParseDetectorFault(const std::string& name);

struct DetectorPipelineOptions {
  DetectorSpec detector;
  OracleOptions oracle;     // for an oracle detector (LoadOracleOptions(detector.argument))
  YoloPoseOptions network;  // for an ONNX detector
  PnpOptions pnp;
  CarModel car;
  DetectorFault fault = DetectorFault::kNone;
};

class DetectorPipeline {
 public:
  // Loads the network for an ONNX detector. Throws std::invalid_argument on bad options or
  // model.
  explicit DetectorPipeline(const DetectorPipelineOptions& options);

  bool needs_image() const { return network_ != nullptr; }

  // Detections of one frame. `labels` gives the camera, its mount and (for the oracle) the
  // ground truth; `image_rgb` the camera image (8-bit RGB), required when needs_image().
  // `seed` seeds the oracle. Keypoint time (network or oracle) and PnP time of the call are
  // in last_keypoint_ms() / last_pnp_ms().
  FrameDetections Detect(const FrameLabels& labels, const cv::Mat* image_rgb, std::uint64_t seed);

  double last_keypoint_ms() const { return keypoint_ms_; }
  // The keypoint detections of the last call as PnP received them (after any injected fault).
  const std::vector<KeypointDetection>& last_keypoints() const { return keypoints_; }
  double last_pnp_ms() const { return pnp_ms_; }

 private:
  const PnpEstimator& Estimator(const FrameLabels& labels);

  DetectorPipelineOptions options_;
  std::optional<OracleKeypoints> oracle_;
  std::unique_ptr<OnnxYoloPose> network_;
  std::optional<PnpEstimator> estimator_;
  CameraIntrinsics estimator_camera_;
  Eigen::Isometry3d estimator_mount_ = Eigen::Isometry3d::Identity();
  double keypoint_ms_ = 0.0, pnp_ms_ = 0.0;
  std::vector<KeypointDetection> keypoints_;
};

// The detector over a directory of frames (sparksim/frame_dir.h), as `sparksim detect` runs
// it: per frame OUT/detections/NAME.json and OUT/kitti/NAME.txt, then OUT/summary.json (counts,
// settings, mean timings, and the keypoints' 2D accuracy by range: KeypointAccuracy at the
// pipeline's t_vis). Frames run in parallel for the oracle, one at a time for a network.
// Per-frame files are pure functions of the frames and the seed. Throws InputError on bad
// input (unreadable labels, a missing image for the network, an earlier run's detections in
// `out` without `force`).
struct DetectRunOptions {
  std::string frames_dir;
  std::string out;
  std::optional<std::uint64_t> seed;  // the oracle's seed; default: each frame's own
  int threads = 0;                    // 0: all cores
  bool force = false;                 // replace an earlier run's detections
  bool keep_results = false;          // return every frame's labels and detections
  Progress* progress = nullptr;       // counts the frames (task "detect"); null: none
  // The frames' labels as annotated (sparksim/detector/annotation_noise.h) before the
  // detector and the evaluation see them; exact (the default): as read. Seeded as the oracle.
  AnnotationOptions annotation;
};

struct DetectRunResult {
  std::int64_t frames = 0;
  int keypoint_detections = 0;
  int detections = 0;
  DiscardCounts discarded;
  double keypoint_ms = 0.0;                               // summed over frames
  double pnp_ms = 0.0;                                    // summed over frames
  KeypointAccuracy keypoint_accuracy;                     // the keypoint source against the labels
  std::vector<FrameLabels> labels;                        // keep_results only, in frame order
  // keep_results only: the labels of the dataset's rectified KITTI camera (kitti/gt) where the
  // frames have them, else empty; the evaluation's ground truth (EvalFramesOf), so that
  // `detect --eval` scores as `sparksim eval` on kitti/label_2 does.
  std::vector<std::optional<FrameLabels>> kitti_labels;
  std::vector<FrameDetections> frame_results;             // keep_results only
  std::vector<std::vector<KeypointDetection>> keypoints;  // keep_results only: PnP's input

  // Mean PnP time per keypoint detection, us.
  double pnp_us_per_detection() const { return 1e3 * pnp_ms / std::max(1, keypoint_detections); }
  // Mean keypoint time (network or oracle) per frame, ms.
  double keypoint_ms_per_frame() const {
    return keypoint_ms / std::max(1.0, static_cast<double>(frames));
  }
};

// The evaluator's frames of a run made with keep_results (EvalFrameFromLabels), named by
// frame number (FrameName); the ground truth from kitti_labels where there are any.
std::vector<EvalFrame> EvalFramesOf(const DetectRunResult& run);

DetectRunResult DetectFrames(const DetectorPipelineOptions& options, const DetectRunOptions& run);

}  // namespace sparksim
