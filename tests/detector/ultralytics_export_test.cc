// Stock Ultralytics YOLOv8-pose and YOLO11-pose exports (tests/fixtures/ultralytics/, written by
// tools/make_ultralytics_fixtures.py with Ultralytics 8.3.166: `yolo export format=onnx` at
// opset 12 and the default opset, 640, 960 and 384x640) load as they are, take their input size,
// classes and keypoint shape from their metadata, and decode to Ultralytics' own PyTorch
// predictions on rendered frames: boxes and keypoints within 0.05 px, scores within 1e-3.
// Without the attention rewrite, the YOLO11 exports run silently wrong in OpenCV 4.6.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sparksim/detector/onnx_import.h"
#include "sparksim/detector/onnx_yolo_pose.h"

namespace sparksim {
namespace {

constexpr double kPixelTolerance = 0.05;  // px, in the 1920 x 1080 frame
constexpr double kScoreTolerance = 1e-3;

std::string FixturePath(const std::string& name) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/tests/fixtures/ultralytics/" + name;
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  return nlohmann::json::parse(in);
}

cv::Mat FrameRgb(const std::string& name) {
  const cv::Mat bgr = cv::imread(FixturePath(name));
  EXPECT_FALSE(bgr.empty()) << name;
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

std::vector<std::string> FixtureModels() {
  std::vector<std::string> models;
  const nlohmann::json index = ReadJson(FixturePath("index.json"));
  for (const auto& f : index["fixtures"]) {
    models.push_back(f["model"].get<std::string>());
  }
  return models;
}

YoloPoseOptions OptionsOf(const std::string& model) {
  return YoloPoseOptionsFromMetadata(ReadOnnxMetadata(FixturePath(model)));
}

// Ultralytics' coordinates: corner-based pixels, clipped to [0, W] x [0, H] (its scale_coords).
double Clip(double x, double size) { return std::clamp(x, 0.0, size); }

struct Comparison {
  int matched = 0, reference = 0, ours = 0;
  double max_box_px = 0, max_keypoint_px = 0, max_score = 0, max_vis = 0;
};

// Each reference detection against ours, matched in order (both are sorted by score; equal
// scores can swap, so the match is the nearest box among ours of score within tolerance).
Comparison Compare(const nlohmann::json& reference, const std::vector<KeypointDetection>& ours,
                   int width, int height) {
  Comparison c;
  c.reference = static_cast<int>(reference.size());
  c.ours = static_cast<int>(ours.size());
  std::vector<bool> used(ours.size(), false);
  for (const auto& ref : reference) {
    const auto box = ref["box_xyxy"].get<std::vector<double>>();
    const double score = ref["score"].get<double>();
    int best = -1;
    double best_d = 1e9;
    for (std::size_t i = 0; i < ours.size(); ++i) {
      if (used[i] || std::abs(ours[i].score - score) > kScoreTolerance) continue;
      const auto& b = ours[i].box;
      double d = 0.0;
      for (int j = 0; j < 4; ++j) d = std::max(d, std::abs(b[j] + 0.5 - box[j]));
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(i);
      }
    }
    if (best < 0 || best_d > kPixelTolerance) continue;
    used[best] = true;
    ++c.matched;
    const KeypointDetection& d = ours[best];
    c.max_box_px = std::max(c.max_box_px, best_d);
    c.max_score = std::max(c.max_score, std::abs(d.score - score));
    const auto& kps = ref["keypoints"];
    for (int k = 0; k < kNumKeypoints; ++k) {
      const double x = Clip(d.keypoints[k].uv.x() + 0.5, width);
      const double y = Clip(d.keypoints[k].uv.y() + 0.5, height);
      c.max_keypoint_px = std::max({c.max_keypoint_px, std::abs(x - kps[k][0].get<double>()),
                                    std::abs(y - kps[k][1].get<double>())});
      c.max_vis = std::max(c.max_vis, std::abs(d.keypoints[k].vis_score - kps[k][2].get<double>()));
    }
  }
  return c;
}

class UltralyticsExport : public ::testing::TestWithParam<std::string> {};

TEST_P(UltralyticsExport, LoadsUnchangedAndDecodesAsUltralytics) {
  const std::string model = GetParam();
  const nlohmann::json ref = ReadJson(FixturePath(model.substr(0, model.size() - 5) + ".json"));
  const YoloPoseOptions options = OptionsOf(model);  // no user flag: all from the metadata
  const auto imgsz = ref["imgsz"];
  const int h = imgsz.is_array() ? imgsz[0].get<int>() : imgsz.get<int>();
  const int w = imgsz.is_array() ? imgsz[1].get<int>() : imgsz.get<int>();
  EXPECT_EQ(options.input_width, w);
  EXPECT_EQ(options.input_height, h);
  EXPECT_EQ(options.num_classes, 1);
  EXPECT_EQ(options.class_index, 0);
  OnnxYoloPose network(FixturePath(model), options);
  EXPECT_FALSE(network.onnx_import().changes.empty());  // a stock export needs the rewrites
  int total = 0;
  for (const auto& frame : ref["frames"]) {
    const cv::Mat rgb = FrameRgb(frame["image"].get<std::string>());
    const auto detections = network.Detect(rgb);
    const Comparison c = Compare(frame["detections"], detections, rgb.cols, rgb.rows);
    SCOPED_TRACE(model + " " + frame["image"].get<std::string>());
    EXPECT_GE(c.reference, 3);  // the fixture exercises the decode
    EXPECT_EQ(c.matched, c.reference);
    EXPECT_EQ(c.ours, c.reference);
    EXPECT_LE(c.max_box_px, kPixelTolerance);
    EXPECT_LE(c.max_keypoint_px, kPixelTolerance);
    EXPECT_LE(c.max_score, kScoreTolerance);
    EXPECT_LE(c.max_vis, kScoreTolerance);
    total += c.matched;
    std::cout << model << " " << frame["image"].get<std::string>() << ": " << c.matched << "/"
              << c.reference << " detections matched, max |d| box " << c.max_box_px
              << " px, keypoints " << c.max_keypoint_px << " px, score " << c.max_score
              << ", vis " << c.max_vis << "\n";
  }
  EXPECT_GE(total, 20);
}

TEST_P(UltralyticsExport, FusionOnAndOffAgree) {
  const std::string model = GetParam();
  YoloPoseOptions options = OptionsOf(model);
  OnnxYoloPose fused(FixturePath(model), options);
  options.layer_fusion = false;
  OnnxYoloPose plain(FixturePath(model), options);
  const cv::Mat rgb = FrameRgb("frame_0.png");
  const cv::Mat a = fused.Forward(rgb), b = plain.Forward(rgb);
  ASSERT_EQ(a.total(), b.total());
  EXPECT_LE(cv::norm(a, b, cv::NORM_INF), 0.01);
}

INSTANTIATE_TEST_SUITE_P(Fixtures, UltralyticsExport, ::testing::ValuesIn(FixtureModels()),
                         [](const auto& info) {
                           std::string name = info.param.substr(0, info.param.size() - 5);
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

// What the import does is needed: without it OpenCV 4.6 cannot read a stock export at all.
TEST(UltralyticsExportImport, OpenCvCannotReadAStockExportUnrewritten) {
  EXPECT_EQ(FixtureModels().size(), 8u);  // 2 architectures x 4 exports
  for (const std::string& model : FixtureModels()) {
    YoloPoseOptions options = OptionsOf(model);
    options.rewrites.rewrite = false;
    EXPECT_THROW(OnnxYoloPose(FixturePath(model), options), std::invalid_argument) << model;
  }
}

// YOLO11's C2PSA attention under OpenCV 4.6's fusion: without the rewrite the network loads,
// runs, and is wrong by far more than float noise, without an error.
TEST(UltralyticsExportImport, Yolo11WithoutTheAttentionRewriteRunsWrong) {
  int checked = 0;
  for (const std::string& model : FixtureModels()) {
    if (model.rfind("yolo11", 0) != 0) continue;
    YoloPoseOptions options = OptionsOf(model);
    OnnxYoloPose safe(FixturePath(model), options);
    options.rewrites.safe_attention = false;
    OnnxYoloPose unsafe(FixturePath(model), options);
    options.layer_fusion = false;
    OnnxYoloPose unsafe_unfused(FixturePath(model), options);
    const cv::Mat rgb = FrameRgb("frame_0.png");
    const cv::Mat good = safe.Forward(rgb);
    EXPECT_GT(cv::norm(unsafe.Forward(rgb), good, cv::NORM_INF), 10.0) << model;
    EXPECT_LE(cv::norm(unsafe_unfused.Forward(rgb), good, cv::NORM_INF), 0.01) << model;
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

TEST(UltralyticsExportImport, ReadsTheMetadataAndReportsTheRewrites) {
  const OnnxImport imp = ImportOnnxModel(FixturePath("yolo11t_pose_384x640_opset12.onnx"));
  EXPECT_EQ(imp.metadata.author, "Ultralytics");
  EXPECT_EQ(imp.metadata.version, "8.3.166");
  EXPECT_EQ(imp.metadata.task, "pose");
  EXPECT_EQ(imp.metadata.stride, 32);
  EXPECT_EQ(imp.metadata.input_height, 384);
  EXPECT_EQ(imp.metadata.input_width, 640);
  EXPECT_EQ(imp.metadata.num_keypoints, 9);
  EXPECT_EQ(imp.metadata.keypoint_dims, 3);
  EXPECT_EQ(imp.metadata.names, std::vector<std::string>{"car"});
  EXPECT_EQ(imp.opset, 12);
  EXPECT_EQ(imp.input_shape, (std::vector<std::int64_t>{1, 3, 384, 640}));
  EXPECT_EQ(imp.output_shape, (std::vector<std::int64_t>{1, 32, 48 * 80 + 24 * 40 + 12 * 20}));
  auto has = [&](const std::string& what) {
    return std::any_of(imp.changes.begin(), imp.changes.end(),
                       [&](const std::string& c) { return c.find(what) != std::string::npos; });
  };
  EXPECT_TRUE(has("Identity"));
  EXPECT_TRUE(has("folded"));
  EXPECT_TRUE(has("attention"));
  EXPECT_LT(imp.nodes_after, imp.nodes_before);
}

TEST(UltralyticsMetadata, ParsesUltralyticsLiteralsAndRefusesOthers) {
  const UltralyticsMetadata m = ParseUltralyticsMetadata(
      {{"imgsz", "[384, 640]"}, {"names", "{0: 'car', 1: \"truck\", 2: 'it\\'s'}"},
       {"kpt_shape", "[9, 3]"}, {"stride", "32"}, {"task", "pose"}, {"batch", "1"}});
  EXPECT_EQ(m.input_height, 384);
  EXPECT_EQ(m.input_width, 640);
  EXPECT_EQ(m.names, (std::vector<std::string>{"car", "truck", "it's"}));
  EXPECT_EQ(m.properties.at("batch"), "1");
  EXPECT_EQ(ParseUltralyticsMetadata({{"imgsz", "960"}}).input_width, 960);
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, std::string>>{{"imgsz", "[640, 640, 3]"},
                                                        {"imgsz", "[640, -1]"},
                                                        {"names", "{1: 'car'}"},
                                                        {"names", "{0: 'car'"},
                                                        {"kpt_shape", "[9]"},
                                                        {"stride", "x"}}) {
    try {
      ParseUltralyticsMetadata({{key, value}});
      ADD_FAILURE() << key << " = " << value << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + key + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(UltralyticsMetadata, OptionsFollowTheMetadataAndChooseTheCarClass) {
  UltralyticsMetadata m;
  m.task = "pose";
  m.num_keypoints = 9;
  m.keypoint_dims = 3;
  m.input_width = 960;
  m.input_height = 544;
  m.names = {"person", "Car", "truck"};
  YoloPoseOptions o = YoloPoseOptionsFromMetadata(m);
  EXPECT_EQ(o.input_width, 960);
  EXPECT_EQ(o.input_height, 544);
  EXPECT_EQ(o.num_classes, 3);
  EXPECT_EQ(o.class_index, 1);
  m.names = {"person", "truck", "racecar"};  // a sparksim dataset's class name
  EXPECT_EQ(YoloPoseOptionsFromMetadata(m).class_index, 2);
  m.names = {"person", "truck"};
  EXPECT_THROW(YoloPoseOptionsFromMetadata(m), std::invalid_argument);  // no car: say which
  EXPECT_EQ(ClassIndexByName("truck", m.names, 2), 1);
  EXPECT_EQ(ClassIndexByName("0", m.names, 2), 0);
  EXPECT_THROW(ClassIndexByName("car", m.names, 2), std::invalid_argument);
  EXPECT_THROW(ClassIndexByName("2", {}, 2), std::invalid_argument);
  m.names = {"car"};
  m.num_keypoints = 17;
  try {
    YoloPoseOptionsFromMetadata(m);
    ADD_FAILURE() << "a 17-keypoint model was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("COCO"), std::string::npos) << e.what();
  }
  m.num_keypoints = 9;
  m.task = "detect";
  EXPECT_THROW(YoloPoseOptionsFromMetadata(m), std::invalid_argument);
}

// A fixed-size export run at another size fails at construction with the sizes, not with a
// reshape error inside the forward pass.
TEST(UltralyticsExportImport, AFixedInputRefusesAnotherSizeUpFront) {
  YoloPoseOptions options = OptionsOf("yolov8t_pose_960.onnx");
  options.input_width = options.input_height = 640;
  try {
    OnnxYoloPose network(FixturePath("yolov8t_pose_960.onnx"), options);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fixed at 960 x 960"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sparksim
