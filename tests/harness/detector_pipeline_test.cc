// The detector run on the harness's own labels
// (sim/harness/include/sparksim/harness/detector_pipeline.h): exact keypoints from labelled random
// frames give exact poses; the oracle presets and their YAML; the detections' files.
#include "sparksim/harness/detector_pipeline.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include <nlohmann/json.hpp>

#include "sparksim/core/file_util.h"
#include "sparksim/dataset/dataset.h"
#include "sparksim/detector/eval_input.h"
#include "sparksim/io/kitti_format.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/scene/random_frames.h"
#include "test_input_error.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

const std::string kSource = SPARKSIM_SOURCE_DIR;

const CarAsset& Car() {
  static const CarAsset car = LoadCarAsset(kSource + "/assets/eav24/eav24.glb");
  return car;
}

// 150 labels-only frames of scenarios/random_default.yaml at full resolution (mild barrel
// distortion), written once.
const std::vector<FrameLabels>& RandomLabels() {
  static const std::vector<FrameLabels> labels = [] {
    const auto source = LoadRandomFrames(kSource + "/scenarios/random_default.yaml",
                                         RandomFramesLoadOptions::ForCar(Car().dims));
    const fs::path out = fs::temp_directory_path() /
                         ("sparksim_detector_pipeline_test." + std::to_string(::getpid()));
    fs::remove_all(out);
    DatasetOptions o;
    o.out = out.string();
    o.num_frames = 150;
    o.seed = 21;
    o.formats = ParseDatasetFormats("yolo");
    o.labels_only = true;
    RunDataset(*source, "random_default.yaml", kSource + "/assets/eav24/eav24.glb", o);
    std::vector<FrameLabels> frames;
    for (int k = 0; k < o.num_frames; ++k) {
      frames.push_back(FrameLabelsFromJson(
          ReadFile((out / "gt" / (FrameName(k, o.num_frames) + ".json")).string())));
    }
    fs::remove_all(out);
    return frames;
  }();
  return labels;
}

DetectorPipelineOptions Options(const std::string& preset) {
  DetectorPipelineOptions o;
  o.detector = ParseDetectorSpec("oracle:" + preset);
  o.oracle = LoadOracleOptions(preset);
  o.car = CarModelFromAsset(Car());
  return o;
}

double Wrap(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

TEST(DetectorPipeline, ExactKeypointsOfLabelledFramesGiveExactPoses) {
  DetectorPipeline pipeline(Options("exact"));
  int cars = 0, lifted = 0, too_few = 0;
  double worst_t = 0.0, worst_yaw = 0.0;
  for (const FrameLabels& labels : RandomLabels()) {
    ASSERT_FALSE(labels.vehicle_from_cam.isApprox(Eigen::Isometry3d::Identity()));
    const FrameDetections d = pipeline.Detect(labels, nullptr, labels.seed);
    int expected_too_few = 0, in_view = 0;
    for (const CarLabel& car : labels.cars) {
      if (!car.in_view) continue;
      ++in_view;
      expected_too_few += car.num_visible < 4;
    }
    EXPECT_EQ(d.discarded.too_few_points, expected_too_few) << "frame " << labels.frame;
    // Every car with 4 visible keypoints is lifted: none is implausible or unsolved.
    EXPECT_EQ(d.discarded.discarded(), d.discarded.too_few_points) << "frame " << labels.frame;
    EXPECT_EQ(static_cast<int>(d.detections.size()) + d.discarded.discarded(), in_view);
    for (const Detection3D& det : d.detections) {
      const CarLabel& car = labels.cars.at(det.keypoints.source_id - 1);
      ASSERT_EQ(car.id, det.keypoints.source_id);
      EXPECT_EQ(det.num_points, car.num_visible);
      const double t = (det.cam_from_car.translation() - car.cam_from_car.translation()).norm();
      const Eigen::Isometry3d ego_from_car = labels.vehicle_from_cam * car.cam_from_car;
      const double yaw = std::atan2(ego_from_car.linear()(1, 0), ego_from_car.linear()(0, 0));
      const double yaw_err = std::abs(Wrap(det.yaw_ego - yaw));
      EXPECT_LT(t, 0.01) << "frame " << labels.frame << " car " << car.id << " at "
                         << car.distance_m << " m";
      EXPECT_LT(yaw_err, 1e-3) << "frame " << labels.frame << " car " << car.id;
      EXPECT_LT((det.position_ego - ego_from_car.translation()).norm(), 0.01);
      worst_t = std::max(worst_t, t);
      worst_yaw = std::max(worst_yaw, yaw_err);
      ++lifted;
    }
    cars += in_view;
    too_few += expected_too_few;
  }
  EXPECT_GT(lifted, 200);
  std::printf(
      "%d cars in view, %d lifted (worst %.2g m, %.2g rad), %d with fewer than 4 "
      "visible keypoints\n",
      cars, lifted, worst_t, worst_yaw, too_few);
}

TEST(DetectorPipeline, OracleDetectionsAreAPureFunctionOfLabelsAndSeed) {
  DetectorPipeline a(Options("paper_like")), b(Options("paper_like"));
  for (int k = 0; k < 20; ++k) {
    const FrameLabels& labels = RandomLabels()[k];
    EXPECT_EQ(DetectionsToJson(a.Detect(labels, nullptr, 3)),
              DetectionsToJson(b.Detect(labels, nullptr, 3)));
  }
  // Another seed moves the noise.
  const FrameLabels& labels = RandomLabels()[0];
  EXPECT_NE(DetectionsToJson(a.Detect(labels, nullptr, 3)),
            DetectionsToJson(a.Detect(labels, nullptr, 4)));
}

TEST(DetectorPipeline, KittiDetectionLinesCarryTheScoreAndThePose) {
  DetectorPipeline pipeline(Options("paper_like"));
  int lines = 0;
  for (int k = 0; k < 30; ++k) {
    const FrameDetections d = pipeline.Detect(RandomLabels()[k], nullptr, 1);
    const std::vector<KittiObject> parsed = ParseKittiLabelText(KittiDetectionText(d.detections));
    ASSERT_EQ(parsed.size(), d.detections.size());
    for (std::size_t i = 0; i < parsed.size(); ++i) {
      const Detection3D& det = d.detections[i];
      ASSERT_TRUE(parsed[i].score.has_value());
      EXPECT_NEAR(*parsed[i].score, det.score, 5e-7);
      EXPECT_NEAR((parsed[i].location - det.cam_from_car.translation()).norm(), 0.0, 1e-5);
      EXPECT_NEAR(parsed[i].l, Car().dims.length, 5e-7);
      // rotation_y is the yaw of the car's forward axis about camera y.
      const Eigen::Vector3d f = det.cam_from_car.linear().col(0);
      EXPECT_NEAR(Wrap(parsed[i].rotation_y - std::atan2(-f.z(), f.x())), 0.0, 2e-6);
      ++lines;
    }
  }
  EXPECT_GT(lines, 20);
}

// The evaluator's inputs from KITTI lines agree with those from the labels: range and relative
// heading (for cars upright in the camera's frame, where KITTI's yaw-only box is exact).
TEST(DetectorPipeline, EvalInputsFromKittiLinesMatchTheLabels) {
  int compared = 0;
  for (const FrameLabels& labels : RandomLabels()) {
    const EvalFrame from_labels = EvalFrameFromLabels(labels, FrameDetections{});
    int i = 0;
    for (const CarLabel& car : labels.cars) {
      if (!car.in_view) continue;
      const EvalGroundTruth& g = from_labels.ground_truth[i++];
      const Eigen::Vector3d up = car.cam_from_car.linear().col(2);
      if (up.dot(-Eigen::Vector3d::UnitY()) < 0.99999) continue;
      const EvalGroundTruth k =
          EvalGroundTruthFromKitti(MakeKittiObject(car, KittiOptions::Box::kAmodal));
      EXPECT_NEAR(k.range_m, car.distance_m, 5e-3) << labels.frame;  // up within 4.5 mrad
      EXPECT_NEAR(Wrap(k.heading - car.heading), 0.0, 1e-3) << labels.frame;
      EXPECT_NEAR(Wrap(g.heading - car.heading), 0.0, 1e-12);
      EXPECT_NEAR(Wrap(k.box.rotation_y - g.box.rotation_y), 0.0, 1e-12);
      ++compared;
    }
  }
  EXPECT_GT(compared, 50);
}

TEST(DetectorPipeline, ThePresetsAreTheFilesInDetectorPresets) {
  const std::vector<std::string> names = OraclePresetNames();
  ASSERT_EQ(names, (std::vector<std::string>{"exact", "paper_like", "harsh"}));
  for (const std::string& name : names) {
    const std::string path = kSource + "/detector/presets/" + name + ".yaml";
    const OracleOptions embedded = LoadOracleOptions(name);
    const OracleOptions file = LoadOracleOptions(path);
    EXPECT_EQ(embedded.name, name);
    EXPECT_EQ(file.name, name);
    EXPECT_EQ(embedded.pixel_sigma_px, file.pixel_sigma_px) << name;
    EXPECT_EQ(embedded.keypoint_scale_sigma, file.keypoint_scale_sigma) << name;
    EXPECT_EQ(embedded.false_positives_per_frame, file.false_positives_per_frame) << name;
  }
  const OracleOptions exact = LoadOracleOptions("exact");
  EXPECT_EQ(exact.pixel_sigma_px, 0.0);
  EXPECT_EQ(exact.outlier_probability, 0.0);
  EXPECT_EQ(exact.p_visible_reported_low, 0.0);
  EXPECT_GT(LoadOracleOptions("harsh").pixel_sigma_px,
            LoadOracleOptions("paper_like").pixel_sigma_px);
}

// Of two unreadable labels files, the first in frame order is the one reported, whichever
// thread met its error first; the other frames' detections are whole files.
TEST(DetectorPipeline, TheFirstBadFrameInFrameOrderIsReported) {
  const fs::path dir =
      fs::temp_directory_path() / ("sparksim_detector_pipeline_bad." + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto source = LoadRandomFrames(kSource + "/scenarios/random_default.yaml",
                                       RandomFramesLoadOptions::ForCar(Car().dims));
  DatasetOptions o;
  o.out = (dir / "frames").string();
  o.num_frames = 40;
  o.seed = 3;
  o.formats = ParseDatasetFormats("yolo");
  o.labels_only = true;
  RunDataset(*source, "random_default.yaml", kSource + "/assets/eav24/eav24.glb", o);
  for (const char* frame : {"000015", "000022"}) {
    WriteTextAtomically((dir / "frames" / "gt" / (std::string(frame) + ".json")).string(), "{");
  }
  for (int run = 0; run < 4; ++run) {
    DetectRunOptions r;
    r.frames_dir = (dir / "frames").string();
    r.out = (dir / ("out" + std::to_string(run))).string();
    try {
      DetectFrames(Options("exact"), r);
      ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_NE(e.file().find("000015.json"), std::string::npos) << e.what();
    }
    for (const auto& entry : fs::recursive_directory_iterator(r.out)) {
      if (entry.is_regular_file() && entry.path().extension() == ".json") {
        EXPECT_NO_THROW(nlohmann::json::parse(ReadFile(entry.path().string()))) << entry.path();
      }
    }
  }
  fs::remove_all(dir);
}

TEST(DetectorPipeline, BadDetectorInputNamesFileLineAndKey) {
  ExpectInputError(
      [] { ParseOracleYaml("name: x\npixel_sigma_px: 1\npixel_noise: 2\n", "o.yaml"); }, "o.yaml",
      3, "pixel_noise");
  ExpectInputError([] { ParseOracleYaml("name: x\n\nmiss_probability: 1.5\n", "o.yaml"); },
                   "o.yaml", 3, "miss_probability", "[0, 1]");
  ExpectInputError([] { ParseOracleYaml("outlier_px: many\n", "o.yaml"); }, "o.yaml", 1,
                   "outlier_px");
  ExpectInputError([] { LoadOracleOptions("paper"); }, "", 0, "--detector", "paper_like");
  ExpectInputError([] { ParseDetectorSpec("yolo:m.onnx"); }, "", 0, "--detector");
  ExpectInputError([] { ParseDetectorSpec("onnx:"); }, "", 0, "--detector");
  EXPECT_EQ(ParseDetectorSpec("oracle").argument, "exact");
  EXPECT_EQ(ParseDetectorSpec("onnx:a/b.onnx").Describe(), "onnx:a/b.onnx");
  EXPECT_EQ(ParseKeypointSubset("paper", "--subset").size(), 5u);
  EXPECT_EQ(ParseKeypointSubset("top_camera,wheel_rear_left", "--subset").size(), 2u);
  ExpectInputError([] { ParseKeypointSubset("top_camera,hood", "--subset"); }, "", 0, "--subset",
                   "hood");
  // A missing model is bad input naming the file (exit code 2), not an internal error.
  DetectorPipelineOptions o = Options("exact");
  o.detector = ParseDetectorSpec("onnx:/nonexistent/model.onnx");
  try {
    DetectorPipeline p(o);
    ADD_FAILURE() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/model.onnx");
    EXPECT_EQ(e.key(), "detector");
  }
}

TEST(DetectorPipeline, ANetworkTakesItsInputAndThresholdsFromTheSidecarUnlessGiven) {
  const fs::path dir = fs::temp_directory_path() / ("sparksim_sidecar_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string model = (dir / "m.onnx").string();
  // No sidecar: Ultralytics' defaults.
  YoloPoseOptions o = ResolveNetworkOptions(model, {}, "--input-size");
  EXPECT_EQ(o.input_width, 640);
  EXPECT_EQ(o.input_height, 640);
  EXPECT_DOUBLE_EQ(o.confidence, 0.25);
  WriteTextAtomically((dir / "m.yaml").string(),
                      "# sidecar\ninput_width: 512\ninput_height: 288\nconfidence: 0.35\n");
  o = ResolveNetworkOptions(model, {}, "--input-size");
  EXPECT_EQ(o.input_width, 512);
  EXPECT_EQ(o.input_height, 288);
  EXPECT_DOUBLE_EQ(o.confidence, 0.35);
  EXPECT_DOUBLE_EQ(o.nms_iou, 0.7);  // not in the sidecar
  // The command line wins, field by field.
  o = ResolveNetworkOptions(model, {"640x384", std::nullopt, 0.5, ""}, "--input-size");
  EXPECT_EQ(o.input_width, 640);
  EXPECT_EQ(o.input_height, 384);
  EXPECT_DOUBLE_EQ(o.confidence, 0.35);
  EXPECT_DOUBLE_EQ(o.nms_iou, 0.5);
  EXPECT_EQ(ResolveNetworkOptions(model, {"320", std::nullopt, std::nullopt, ""}, "--input-size")
                .input_height,
            320);
  ExpectInputError(
      [&] {
        ResolveNetworkOptions(model, {"512by288", std::nullopt, std::nullopt, ""}, "--input-size");
      },
      "", 0, "--input-size", "WxH");
  // A bad sidecar names its file, line and key.
  WriteTextAtomically((dir / "m.yaml").string(),
                      "input_width: 512\ninput_height: 288\nconfidense: 0.3\n");
  ExpectInputError([&] { ResolveNetworkOptions(model, {}, "--input-size"); },
                   (dir / "m.yaml").string(), 3, "confidense");
  WriteTextAtomically((dir / "m.yaml").string(), "input_width: 500\ninput_height: 288\n");
  ExpectInputError([&] { ResolveNetworkOptions(model, {}, "--input-size"); },
                   (dir / "m.yaml").string(), 1, "input_width", "multiple of 32");
  fs::remove_all(dir);
}

// A stock export's metadata gives its input size and class; the sidecar overrides it, the
// command line overrides both; a class that the model does not have names its source.
TEST(DetectorPipeline, ANetworkTakesItsSizeAndClassFromTheModelsMetadataUnderTheSidecar) {
  const fs::path dir = fs::temp_directory_path() / ("sparksim_meta_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string model = (dir / "m.onnx").string();
  fs::copy_file(std::string(SPARKSIM_SOURCE_DIR) +
                    "/tests/fixtures/ultralytics/yolov8t_pose_384x640_opset12.onnx",
                model);
  YoloPoseOptions o = ResolveNetworkOptions(model, {}, "--input-size");
  EXPECT_EQ(o.input_width, 640);  // imgsz [384, 640]
  EXPECT_EQ(o.input_height, 384);
  EXPECT_EQ(o.num_classes, 1);
  EXPECT_EQ(o.class_index, 0);
  WriteTextAtomically((dir / "m.yaml").string(), "confidence: 0.4\nclass: car\n");
  o = ResolveNetworkOptions(model, {}, "--input-size");
  EXPECT_EQ(o.input_height, 384);  // the sidecar gives no size: the metadata's
  EXPECT_DOUBLE_EQ(o.confidence, 0.4);
  WriteTextAtomically((dir / "m.yaml").string(), "input_width: 960\ninput_height: 544\n");
  o = ResolveNetworkOptions(model, {}, "--input-size");
  EXPECT_EQ(o.input_width, 960);  // the sidecar's size wins over the metadata's imgsz
  EXPECT_EQ(o.input_height, 544);
  EXPECT_EQ(o.class_index, 0);  // the class still from the metadata's names
  WriteTextAtomically((dir / "m.yaml").string(), "confidence: 0.4\nclass: car\n");
  o = ResolveNetworkOptions(model, {"960", std::nullopt, std::nullopt, "0"}, "--input-size");
  EXPECT_EQ(o.input_width, 960);
  EXPECT_EQ(o.class_index, 0);
  ExpectInputError(
      [&] { ResolveNetworkOptions(model, {"", std::nullopt, std::nullopt, "truck"}, "-"); }, "",
      0, "--class", "no class 'truck'");
  WriteTextAtomically((dir / "m.yaml").string(), "input_width: 512\nclass: person\n");
  ExpectInputError([&] { ResolveNetworkOptions(model, {}, "--input-size"); },
                   (dir / "m.yaml").string(), 1, "input_width", "go together");
  WriteTextAtomically((dir / "m.yaml").string(), "class: person\n");
  ExpectInputError([&] { ResolveNetworkOptions(model, {}, "--input-size"); },
                   (dir / "m.yaml").string(), 1, "class", "no class 'person'");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sparksim
