#include "sparksim/harness/detector_pipeline.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/interrupt.h"
#include "sparksim/core/parallel.h"
#include "sparksim/core/progress.h"
#include "sparksim/dataset/dataset.h"
#include "sparksim/detector/eval_input.h"
#include "sparksim/io/frame_dir.h"
#include "sparksim/io/image_io.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

cv::Mat ReadRgb(const std::string& path) {
  Image<std::uint8_t> image = ReadImageU8(path);
  CheckInput(image.channels >= 3, path, 0, "", "the detector needs an RGB image");
  const cv::Mat wrapped(image.height, image.width, CV_8UC(image.channels), image.data.data());
  cv::Mat rgb;
  if (image.channels == 3) {
    rgb = wrapped.clone();
  } else {
    cv::cvtColor(wrapped, rgb, cv::COLOR_RGBA2RGB);  // drop alpha (4 channels)
  }
  return rgb;
}

// A std::invalid_argument from the detector's options or model, as bad input.
std::unique_ptr<DetectorPipeline> MakePipeline(const DetectorPipelineOptions& options) {
  try {
    return std::make_unique<DetectorPipeline>(options);
  } catch (const std::invalid_argument& e) {
    throw InputError("", 0, "--detector", e.what());
  }
}

}  // namespace

std::optional<DetectorFault> ParseDetectorFault(const std::string& name) {
  if (name == "none") return DetectorFault::kNone;
  if (name == "distortion") return DetectorFault::kIgnoreDistortion;
  if (name == "visibility") return DetectorFault::kInvertedVisibility;
  if (name == "keypoint-order") return DetectorFault::kMirroredKeypoints;
  if (name == "channel-order") return DetectorFault::kSwappedChannels;
  return std::nullopt;
}

DetectorPipeline::DetectorPipeline(const DetectorPipelineOptions& options) : options_(options) {
  options_.pnp.Check();
  options_.car.Check();
  if (options_.detector.kind == DetectorSpec::Kind::kOracle) {
    oracle_.emplace(options_.oracle);
  } else {
    network_ = LoadNetwork(options_.detector.argument, options_.network);
  }
}

const PnpEstimator& DetectorPipeline::Estimator(const FrameLabels& labels) {
  if (!estimator_ || !(estimator_camera_ == labels.camera) ||
      !estimator_mount_.isApprox(labels.vehicle_from_cam, 0.0)) {
    CameraIntrinsics camera = labels.camera;
    if (options_.fault == DetectorFault::kIgnoreDistortion) camera.dist.clear();
    estimator_.emplace(camera, labels.vehicle_from_cam, options_.car, options_.pnp);
    estimator_camera_ = labels.camera;
    estimator_mount_ = labels.vehicle_from_cam;
  }
  return *estimator_;
}

FrameDetections DetectorPipeline::Detect(const FrameLabels& labels, const cv::Mat* image_rgb,
                                         std::uint64_t seed) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<KeypointDetection> keypoints;
  if (oracle_) {
    keypoints = oracle_->Detect(labels, seed);
  } else {
    if (image_rgb == nullptr || image_rgb->empty()) {
      throw std::invalid_argument("the ONNX detector needs the frame's image (labels-only frame?)");
    }
    if (options_.fault == DetectorFault::kSwappedChannels) {
      cv::Mat bgr;
      cv::cvtColor(*image_rgb, bgr, cv::COLOR_RGB2BGR);
      keypoints = network_->Detect(bgr);
    } else {
      keypoints = network_->Detect(*image_rgb);
    }
  }
  keypoint_ms_ = MsSince(start);
  for (KeypointDetection& k : keypoints) {
    if (options_.fault == DetectorFault::kInvertedVisibility) {
      for (DetectedKeypoint& p : k.keypoints) p.vis_score = 1.0 - p.vis_score;
    } else if (options_.fault == DetectorFault::kMirroredKeypoints) {
      const auto original = k.keypoints;
      for (int i = 0; i < kNumKeypoints; ++i) k.keypoints[i] = original[kKeypointFlipIndex[i]];
    }
  }
  const PnpEstimator& estimator = Estimator(labels);  // built once per camera, not timed
  const auto pnp_start = std::chrono::steady_clock::now();
  FrameDetections out = estimator.EstimateAll(keypoints, labels.camera_motion);
  pnp_ms_ = MsSince(pnp_start);
  keypoints_ = std::move(keypoints);
  out.frame = labels.frame;
  out.seed = seed;
  out.detector = options_.detector.Describe();
  return out;
}

}  // namespace sparksim

namespace sparksim {

std::vector<EvalFrame> EvalFramesOf(const DetectRunResult& run) {
  std::vector<EvalFrame> frames;
  frames.reserve(run.labels.size());
  for (std::size_t i = 0; i < run.labels.size(); ++i) {
    const bool rectified = i < run.kitti_labels.size() && run.kitti_labels[i].has_value();
    frames.push_back(EvalFrameFromLabels(rectified ? *run.kitti_labels[i] : run.labels[i],
                                         run.frame_results[i]));
    frames.back().name = FrameName(run.labels[i].frame, run.frames);
  }
  return frames;
}

namespace {

// The output directory of a detect run: its summary.json names the detector and the PnP.
bool IsDetectOutput(const fs::path& out) {
  try {
    const nlohmann::json summary = nlohmann::json::parse(ReadFile((out / "summary.json").string()));
    return summary.is_object() && summary.contains("detector") && summary.contains("pnp");
  } catch (const std::exception&) {
    return false;
  }
}

// An output directory is never an input directory, nor one that holds it.
void CheckOutsideInput(const std::string& out, const std::string& input) {
  const auto normal = [](const std::string& p) {
    std::error_code ec;
    fs::path n = fs::weakly_canonical(fs::absolute(p), ec).lexically_normal();
    return n.has_filename() ? n : n.parent_path();  // "dir/" is dir
  };
  const fs::path o = normal(out), i = normal(input);
  const auto [end, rest] = std::mismatch(o.begin(), o.end(), i.begin(), i.end());
  CheckInput(end != o.end(), out, 0, "--out",
             o == i ? "is the input directory: choose another one"
                    : "holds the input directory " + input + ": choose another one");
}

}  // namespace

DetectRunResult DetectFrames(const DetectorPipelineOptions& options, const DetectRunOptions& run) {
  CheckInput(!run.out.empty(), "", 0, "--out", "required");
  std::vector<FrameFiles> frames = FindFrames(run.frames_dir);
  const fs::path out(run.out);
  CheckOutsideInput(run.out, run.frames_dir);
  if (fs::exists(out / "detections") && !fs::is_empty(out / "detections")) {
    CheckInput(run.force, run.out, 0, "--out",
               "holds detections of an earlier run; give --force to replace them");
    CheckInput(IsDetectOutput(out), run.out, 0, "--out",
               "holds a detections/ folder but no summary.json of a detect run: --force replaces "
               "only a detect run's output (it would delete detections/, keypoints2d/ and kitti/ "
               "there)");
    fs::remove_all(out / "detections");
    fs::remove_all(out / "keypoints2d");
    fs::remove_all(out / "kitti");
    fs::remove(out / "summary.json");
  }

  // One pipeline per thread; a network runs on one thread (OpenCV parallelises inside).
  std::unique_ptr<DetectorPipeline> first = MakePipeline(options);
  const bool sequential = first->needs_image();
  std::optional<tbb::global_control> limit;
  if (run.threads > 0 || sequential) {
    limit.emplace(tbb::global_control::max_allowed_parallelism, sequential ? 1 : run.threads);
  }
  tbb::enumerable_thread_specific<std::unique_ptr<DetectorPipeline>> pipelines;
  struct PerFrame {
    int keypoint_detections = 0;
    int detections = 0;
    DiscardCounts discarded;
    double keypoint_ms = 0.0, pnp_ms = 0.0;
    KeypointAccuracy accuracy;
  };
  KeypointAccuracyOptions accuracy_options;
  accuracy_options.t_vis = options.pnp.t_vis;
  PerFrame empty;
  empty.accuracy = KeypointAccuracy(accuracy_options);
  std::vector<PerFrame> per_frame(frames.size(), empty);
  DetectRunResult result;
  if (run.keep_results) {
    result.labels.resize(frames.size());
    result.kitti_labels.resize(frames.size());
    result.frame_results.resize(frames.size());
    result.keypoints.resize(frames.size());
  }
  // Each frame to its end, whatever another frame's error (parallel.h: a network's inference
  // runs OpenCV loops on TBB, and a cancelled loop returns without an error, which would write
  // a frame's detections from a cut-short pass); the first error in frame order is raised.
  const auto detect_frame = [&](std::size_t i) {
    ThrowIfInterrupted();
    std::unique_ptr<DetectorPipeline>& pipeline = pipelines.local();
    if (!pipeline) pipeline = first ? std::move(first) : MakePipeline(options);
    FrameFiles& f = frames[i];
    const auto read_labels = [&](const FrameFiles& files) {
      FrameLabels l = ReadFrameLabels(files);
      const std::uint64_t seed = run.seed.value_or(l.seed);
      return AnnotateLabels(std::move(l), run.annotation, seed);  // as read when exact
    };
    FrameLabels labels = read_labels(f);
    if (f.image_path.empty() && !labels.split.empty()) {
      f.image_path = DatasetImagePath(run.frames_dir, labels.split, f.name);
    }
    cv::Mat rgb;
    if (pipeline->needs_image()) {
      CheckInput(!f.image_path.empty(), f.labels_path, 0, "",
                 "the ONNX detector needs the frame's image and there is none (labels only?)");
      rgb = ReadRgb(f.image_path);
    }
    const std::uint64_t seed = run.seed.value_or(labels.seed);
    FrameDetections d;
    try {
      d = pipeline->Detect(labels, rgb.empty() ? nullptr : &rgb, seed);
    } catch (const std::exception& e) {  // e.g. a model whose output has the wrong shape
      throw InputError(f.image_path.empty() ? f.labels_path : f.image_path, 0, "--detector",
                       options.detector.Describe() + ": " + e.what());
    }
    const std::string name = f.name.empty() ? "frame" : f.name;
    WriteTextAtomically((out / "detections" / (name + ".json")).string(), DetectionsToJson(d));
    WriteTextAtomically((out / "keypoints2d" / (name + ".json")).string(),
                        KeypointDetectionsToJson(d.frame, d.detector, pipeline->last_keypoints()));
    WriteTextAtomically((out / "kitti" / (name + ".txt")).string(),
                        KittiDetectionText(d.detections));
    PerFrame& r = per_frame[i];
    r.detections = static_cast<int>(d.detections.size());
    r.discarded = d.discarded;
    r.keypoint_detections = r.detections + d.discarded.discarded();
    r.keypoint_ms = pipeline->last_keypoint_ms();
    r.pnp_ms = pipeline->last_pnp_ms();
    r.accuracy.Add(labels, pipeline->last_keypoints());
    if (run.keep_results) {
      // A dataset's rectified KITTI labels: kitti/gt/ beside gt/, the same file or pack line.
      const fs::path gt_dir = fs::path(run.frames_dir) / "gt";
      const fs::path labels_path(f.labels_path);
      if (labels_path.parent_path() == gt_dir) {
        FrameFiles kitti = f;
        kitti.labels_path = (fs::path(run.frames_dir) / "kitti" / "gt" / labels_path.filename()).string();
        if (fs::is_regular_file(kitti.labels_path)) result.kitti_labels[i] = read_labels(kitti);
      }
      result.labels[i] = std::move(labels);
      result.frame_results[i] = std::move(d);
      result.keypoints[i] = pipeline->last_keypoints();
    }
  };
  {
    const ProgressTask progress(run.progress, "detect", static_cast<std::int64_t>(frames.size()));
    RethrowFirst(ParallelForEachIndex(frames.size(), [&](std::size_t i) {
      detect_frame(i);
      progress.Add();
    }));
  }

  result.frames = static_cast<std::int64_t>(frames.size());
  result.keypoint_accuracy = KeypointAccuracy(accuracy_options);
  for (const PerFrame& r : per_frame) {
    result.keypoint_accuracy.Merge(r.accuracy);
    result.keypoint_detections += r.keypoint_detections;
    result.detections += r.detections;
    result.discarded += r.discarded;
    result.keypoint_ms += r.keypoint_ms;
    result.pnp_ms += r.pnp_ms;
  }
  nlohmann::ordered_json s;
  s["frames"] = result.frames;
  s["detector"] = options.detector.Describe();
  if (!run.annotation.exact()) s["annotation"] = run.annotation.name;
  s["pnp"] = {{"method", PnpMethodName(options.pnp.method)},
              {"t_vis", options.pnp.t_vis},
              {"subset", options.pnp.subset},
              {"min_points", options.pnp.min_points},
              {"refine_lm", options.pnp.refine_lm}};
  if (options.pnp.row_time != PnpOptions::RowTime::kOff) {
    s["pnp"]["row_time"] = RowTimeName(options.pnp.row_time);
  }
  s["keypoint_detections"] = result.keypoint_detections;
  s["detections"] = result.detections;
  s["discarded"] = nlohmann::ordered_json::parse(DiscardCountsToJson(result.discarded));
  const double n = std::max<double>(1.0, static_cast<double>(frames.size()));
  s["mean_keypoint_ms_per_frame"] = result.keypoint_ms_per_frame();
  s["mean_pnp_ms_per_frame"] = result.pnp_ms / n;
  s["keypoints"] = nlohmann::ordered_json::parse(result.keypoint_accuracy.ToJson());
  WriteTextAtomically((out / "summary.json").string(), s.dump(1) + "\n");
  return result;
}

}  // namespace sparksim
