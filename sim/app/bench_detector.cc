// PnP latency per detection (ours beside a bare cv::solvePnP on the same keypoints) and the
// ONNX keypoint source's latency at 640 px input (the fixture) and of the shipped model.
//
// bench pnp: 2,304 detections of the EAV24 on a grid (range 5..120 m in 5 m steps, heading
// 0..345 deg in 15 deg steps, 4 lateral offsets), projected through the default camera (mild
// barrel distortion) with 0.5 px Gaussian noise on all 9 keypoints. Every detection is timed
// on its own (steady_clock around the call), single-threaded; the counters are the median and
// 99th percentile in microseconds, over all repetitions. The 2-core throughput run lifts the
// whole grid with tbb::parallel_for.
#include "bench_detector.h"

#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <numbers>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "sparksim/asset/asset.h"
#include "sparksim/detector/onnx_import.h"
#include "sparksim/detector/onnx_yolo_pose.h"
#include "sparksim/detector/pnp.h"
#include "sparksim/detector/sqpnp.h"
#include "sparksim/geometry/random.h"
#include "sparksim/harness/detector_config.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/io/image_io.h"

namespace sparksim {
namespace {

struct PnpData {
  CameraConfig cam;
  CarModel car;
  std::vector<KeypointDetection> detections;
  // The same keypoints for the bare call.
  std::vector<std::vector<cv::Point2d>> pixels;
  std::vector<cv::Point3d> object;
  cv::Mat k;
};

const PnpData& Data(const std::string& source_dir) {
  static const PnpData data = [&] {
    PnpData d;
    d.cam = LoadCameraYaml(source_dir + "/assets/cameras/eav24_front_left.yaml");
    d.car = CarModelFromAsset(LoadCarAsset(source_dir + "/assets/eav24/eav24.glb"));
    const Camera camera(d.cam.intrinsics);
    const Eigen::Isometry3d cam_from_vehicle = d.cam.vehicle_from_cam.inverse();
    CounterRng rng(1, 0, "bench/pnp");
    for (double range = 5.0; range <= 120.0; range += 5.0) {
      for (int heading = 0; heading < 360; heading += 15) {
        for (const double lateral : {-0.15, -0.05, 0.05, 0.15}) {
          Eigen::Isometry3d ego_from_car = Eigen::Isometry3d::Identity();
          ego_from_car.linear() =
              Eigen::AngleAxisd(heading * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ())
                  .toRotationMatrix();
          ego_from_car.translation() = Eigen::Vector3d(range, lateral * range, 0.0);
          KeypointDetection det;
          det.score = 0.9;
          std::vector<cv::Point2d> px;
          for (int i = 0; i < kNumKeypoints; ++i) {
            Eigen::Vector2d uv =
                camera.Project(cam_from_vehicle * ego_from_car * d.car.keypoints[i]).uv;
            uv += 0.5 * Eigen::Vector2d(rng.Normal(), rng.Normal());
            det.keypoints[i] = {uv, 1.0};
            px.emplace_back(uv.x(), uv.y());
          }
          d.detections.push_back(det);
          d.pixels.push_back(px);
        }
      }
    }
    for (const Eigen::Vector3d& p : d.car.keypoints) d.object.emplace_back(p.x(), p.y(), p.z());
    d.k = cv::Mat(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) d.k.at<double>(r, c) = d.cam.intrinsics.K()(r, c);
    return d;
  }();
  return data;
}

void ReportLatency(benchmark::State& state, std::vector<double>& us) {
  std::sort(us.begin(), us.end());
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[static_cast<std::size_t>(0.99 * (us.size() - 1))];
  state.counters["detections"] = static_cast<double>(us.size());
}

template <typename F>
void TimeEach(benchmark::State& state, std::size_t n, F&& f) {
  std::vector<double> us;
  for (auto _ : state) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto start = std::chrono::steady_clock::now();
      f(i);
      us.push_back(
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
              .count());
    }
  }
  ReportLatency(state, us);
}

void BM_Pnp(benchmark::State& state, std::string source_dir, PnpMethod method) {
  const PnpData& d = Data(source_dir);
  PnpOptions o;
  o.method = method;
  const PnpEstimator pnp(d.cam.intrinsics, d.cam.vehicle_from_cam, d.car, o);
  TimeEach(state, d.detections.size(), [&](std::size_t i) {
    PoseEstimate e = pnp.Estimate(d.detections[i]);
    benchmark::DoNotOptimize(e);
  });
}

void BM_BareSolvePnp(benchmark::State& state, std::string source_dir) {
  const PnpData& d = Data(source_dir);
  TimeEach(state, d.pixels.size(), [&](std::size_t i) {
    cv::Mat rvec, tvec;
    cv::solvePnP(d.object, d.pixels[i], d.k, d.cam.intrinsics.dist, rvec, tvec, false,
                 cv::SOLVEPNP_SQPNP);
    benchmark::DoNotOptimize(rvec.data);
  });
}

// Our SQPnP solver alone on the exactly undistorted keypoints (what the estimator adds is the
// difference to pnp/sqpnp_per_detection).
void BM_SqpnpSolver(benchmark::State& state, std::string source_dir) {
  const PnpData& d = Data(source_dir);
  const Camera camera(d.cam.intrinsics);
  std::vector<std::array<Eigen::Vector2d, kNumKeypoints>> normalised(d.detections.size());
  for (std::size_t i = 0; i < d.detections.size(); ++i) {
    for (int k = 0; k < kNumKeypoints; ++k) {
      const Eigen::Vector2d& uv = d.detections[i].keypoints[k].uv;
      normalised[i][k] = camera.Undistort(uv.x(), uv.y()).xy;
    }
  }
  TimeEach(state, d.detections.size(), [&](std::size_t i) {
    std::optional<SqpnpSolution> s =
        SolveSqpnpBest(d.car.keypoints.data(), normalised[i].data(), kNumKeypoints);
    benchmark::DoNotOptimize(s);
  });
}

void BM_PnpThroughput(benchmark::State& state, std::string source_dir) {
  const PnpData& d = Data(source_dir);
  const PnpEstimator pnp(d.cam.intrinsics, d.cam.vehicle_from_cam, d.car);
  for (auto _ : state) {
    tbb::parallel_for(std::size_t{0}, d.detections.size(), [&](std::size_t i) {
      PoseEstimate e = pnp.Estimate(d.detections[i]);
      benchmark::DoNotOptimize(e);
    });
  }
  state.counters["detections_per_s"] = benchmark::Counter(
      static_cast<double>(d.detections.size() * state.iterations()), benchmark::Counter::kIsRate);
}

// `net` on `image` (1920 x 1080 RGB): per-stage times as counters.
void TimeNetwork(benchmark::State& state, OnnxYoloPose& net, const cv::Mat& image) {
  double pre = 0, network = 0, decode = 0;
  for (auto _ : state) {
    std::vector<KeypointDetection> d = net.Detect(image);
    benchmark::DoNotOptimize(d);
    pre += net.last_timing().preprocess_ms;
    network += net.last_timing().network_ms;
    decode += net.last_timing().decode_ms;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["preprocess_ms"] = pre / n;
  state.counters["network_ms"] = network / n;
  state.counters["decode_nms_ms"] = decode / n;
}

void BM_OnnxFixture(benchmark::State& state, std::string source_dir) {
  OnnxYoloPose net(source_dir + "/tests/fixtures/onnx/yolo_pose_fixture.onnx");
  cv::Mat image(1080, 1920, CV_8UC3, cv::Scalar(200, 60, 40));
  cv::randu(image, cv::Scalar(0, 0, 0), cv::Scalar(255, 255, 255));
  TimeNetwork(state, net, image);
}

// The shipped model (512 x 288 input, its sidecar's thresholds) on a rendered frame scaled to
// 1920 x 1080, the camera's size.
void BM_ShippedModel(benchmark::State& state, std::string source_dir) {
  YoloPoseOptions options;
  options.input_width = 512;
  options.input_height = 288;
  options.confidence = 0.35;
  options.nms_iou = 0.4;
  OnnxYoloPose net(source_dir + "/assets/models/spark_tiny.onnx", options);
  Image<std::uint8_t> frame =
      ReadImageU8(source_dir + "/tests/fixtures/onnx/spark_tiny_input.png");  // RGB
  const cv::Mat small(frame.height, frame.width, CV_8UC3, frame.data.data());
  cv::Mat image;
  cv::resize(small, image, cv::Size(1920, 1080), 0, 0, cv::INTER_LINEAR);
  TimeNetwork(state, net, image);
}

// A stock Ultralytics export (its options from its metadata) on a rendered 1920 x 1080 frame,
// then PnP on every detection: per-stage times as counters (letterbox + blob, forward, decode +
// NMS, PnP of all the frame's detections).
void BM_StockExport(benchmark::State& state, std::string source_dir, std::string model) {
  OnnxYoloPose net(model, YoloPoseOptionsFromMetadata(ReadOnnxMetadata(model)));
  Image<std::uint8_t> frame = ReadImageU8(source_dir + "/tests/fixtures/ultralytics/frame_0.png");
  const cv::Mat image(frame.height, frame.width, CV_8UC3, frame.data.data());
  const PnpData& d = Data(source_dir);
  const PnpEstimator pnp(d.cam.intrinsics, d.cam.vehicle_from_cam, d.car, PnpOptions{});
  double pre = 0, network = 0, decode = 0, pnp_ms = 0, detections = 0;
  for (auto _ : state) {
    std::vector<KeypointDetection> dets = net.Detect(image);
    const auto start = std::chrono::steady_clock::now();
    for (const KeypointDetection& det : dets) {
      PoseEstimate e = pnp.Estimate(det);
      benchmark::DoNotOptimize(e);
    }
    pnp_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                  .count();
    pre += net.last_timing().preprocess_ms;
    network += net.last_timing().network_ms;
    decode += net.last_timing().decode_ms;
    detections += static_cast<double>(dets.size());
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["preprocess_ms"] = pre / n;
  state.counters["network_ms"] = network / n;
  state.counters["decode_nms_ms"] = decode / n;
  state.counters["pnp_ms"] = pnp_ms / n;
  state.counters["detections"] = detections / n;
}

// The .onnx files of `dir`, sorted (none when it does not exist).
std::vector<std::string> OnnxFiles(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".onnx") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

void RegisterPnpBenchmarks(const std::string& source_dir) {
  benchmark::RegisterBenchmark("pnp/sqpnp_per_detection", BM_Pnp, source_dir, PnpMethod::kSqpnp)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(20);
  benchmark::RegisterBenchmark("pnp/bare_cv_solvePnP_sqpnp", BM_BareSolvePnp, source_dir)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(20);
  benchmark::RegisterBenchmark("pnp/sqpnp_solver_alone", BM_SqpnpSolver, source_dir)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(20);
  benchmark::RegisterBenchmark("pnp/epnp_per_detection", BM_Pnp, source_dir, PnpMethod::kEpnp)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(20);
  benchmark::RegisterBenchmark("pnp/ransac_per_detection", BM_Pnp, source_dir, PnpMethod::kRansac)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(5);
  benchmark::RegisterBenchmark("pnp/sqpnp_throughput_all_cores", BM_PnpThroughput, source_dir)
      ->Unit(benchmark::kMillisecond)
      ->MinTime(2.0)
      ->UseRealTime();
}

void RegisterDetectorBenchmarks(const std::string& source_dir, const std::string& models_dir) {
  benchmark::RegisterBenchmark("detector/onnx_fixture_640", BM_OnnxFixture, source_dir)
      ->Unit(benchmark::kMillisecond)
      ->MinTime(2.0)
      ->UseRealTime();
  benchmark::RegisterBenchmark("detector/spark_tiny_512x288", BM_ShippedModel, source_dir)
      ->Unit(benchmark::kMillisecond)
      ->MinTime(2.0)
      ->UseRealTime();
  // The shipped YOLO11-pose network, the committed tiny fixtures' architectures, then every
  // model of --models (e.g. the
  // full-size exports of `./run ultralytics-fixtures --full-size DIR`).
  std::vector<std::string> models = {source_dir + "/assets/models/yolo11t_pose_spark.onnx"};
  for (const std::string& f : OnnxFiles(source_dir + "/tests/fixtures/ultralytics")) {
    if (f.find("_opset12") == std::string::npos) models.push_back(f);
  }
  if (!models_dir.empty()) {
    const std::vector<std::string> extra = OnnxFiles(models_dir);
    models.insert(models.end(), extra.begin(), extra.end());
  }
  for (const std::string& m : models) {
    benchmark::RegisterBenchmark(("detector/" + std::filesystem::path(m).stem().string()).c_str(),
                                 BM_StockExport, source_dir, m)
        ->Unit(benchmark::kMillisecond)
        ->MinTime(2.0)
        ->UseRealTime();
  }
}

}  // namespace sparksim
