// The shipped keypoint model, assets/models/spark_tiny.onnx (tools/train_keypoints/), through
// OpenCV 4.6 DNN: its output on a rendered frame equals PyTorch's on the same pixels, which
// tools/train_keypoints/export.py wrote beside the frame (tests/fixtures/onnx/spark_tiny_*).
// A wrong graph rewrite (Identity nodes), a broadcast OpenCV mishandles, or a stale reference
// fails here.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sparksim/detector/onnx_yolo_pose.h"

namespace sparksim {
namespace {

constexpr int kWidth = 512, kHeight = 288;  // assets/models/spark_tiny.yaml
constexpr int kChannels = 32;
constexpr int kAnchors = (64 * 36) + (32 * 18) + (16 * 9);  // strides 8, 16, 32

std::string SourcePath(const std::string& relative) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/" + relative;
}

const std::string kModel = SourcePath("assets/models/spark_tiny.onnx");

cv::Mat ReferenceImageRgb() {
  const cv::Mat bgr = cv::imread(SourcePath("tests/fixtures/onnx/spark_tiny_input.png"));
  EXPECT_EQ(bgr.cols, kWidth);
  EXPECT_EQ(bgr.rows, kHeight);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

// PyTorch's output (1, 32, N) as a CV_32F Mat.
cv::Mat ReferenceOutput() {
  std::ifstream in(SourcePath("tests/fixtures/onnx/spark_tiny_reference.bin"), std::ios::binary);
  std::vector<float> values(static_cast<std::size_t>(kChannels) * kAnchors);
  in.read(reinterpret_cast<char*>(values.data()),
          static_cast<std::streamsize>(values.size() * sizeof(float)));
  EXPECT_EQ(in.gcount(), static_cast<std::streamsize>(values.size() * sizeof(float)));
  const int dims[] = {1, kChannels, kAnchors};
  return cv::Mat(3, dims, CV_32F, values.data()).clone();
}

TEST(SparkTiny, OpenCvOutputEqualsPyTorchOnARenderedFrame) {
  cv::dnn::Net net = cv::dnn::readNetFromONNX(kModel);
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setInput(cv::dnn::blobFromImage(ReferenceImageRgb(), 1.0 / 255.0, cv::Size(), cv::Scalar(),
                                      false, false, CV_32F));
  const cv::Mat out = net.forward();
  ASSERT_EQ(out.dims, 3);
  ASSERT_EQ(out.size[0], 1);
  ASSERT_EQ(out.size[1], kChannels);
  ASSERT_EQ(out.size[2], kAnchors);
  const cv::Mat ref = ReferenceOutput();
  const float* a = out.ptr<float>();
  const float* b = ref.ptr<float>();
  // Boxes and keypoints are in pixels (up to ~600), scores in 0..1: the tolerance is 1e-4
  // relative to max(1, |value|), i.e. 1e-4 absolute for scores and visibilities.
  double worst = 0.0, worst_score = 0.0;
  for (int c = 0; c < kChannels; ++c) {
    for (int n = 0; n < kAnchors; ++n) {
      const std::size_t i = static_cast<std::size_t>(c) * kAnchors + n;
      const double err = std::abs(a[i] - b[i]) / std::max(1.0, std::abs(static_cast<double>(b[i])));
      worst = std::max(worst, err);
      if (c == 4) worst_score = std::max(worst_score, std::abs(static_cast<double>(a[i] - b[i])));
    }
  }
  EXPECT_LE(worst, 1e-4);
  EXPECT_LE(worst_score, 1e-4);
  // The frame has a car the model finds: the reference is not an all-background output.
  double best = 0.0;
  for (int n = 0; n < kAnchors; ++n)
    best = std::max(best, static_cast<double>(b[4 * kAnchors + n]));
  EXPECT_GT(best, 0.5);
}

TEST(SparkTiny, DetectorDecodesTheReferenceAtTheSidecarInputSize) {
  YoloPoseOptions options;
  options.input_width = kWidth;
  options.input_height = kHeight;
  OnnxYoloPose model(kModel, options);
  const cv::Mat image = ReferenceImageRgb();
  const std::vector<KeypointDetection> found = model.Detect(image);
  // The image is the input's size: the letterbox is the identity and the detections are
  // PyTorch's, decoded.
  const std::vector<KeypointDetection> expected = DecodeYoloPose(
      ReferenceOutput(), ComputeLetterbox(kWidth, kHeight, kWidth, kHeight), options);
  ASSERT_FALSE(expected.empty());
  ASSERT_EQ(found.size(), expected.size());
  for (std::size_t d = 0; d < found.size(); ++d) {
    EXPECT_NEAR(found[d].score, expected[d].score, 1e-4);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(found[d].box[i], expected[d].box[i], 0.05);
    for (int k = 0; k < kNumKeypoints; ++k) {
      EXPECT_NEAR((found[d].keypoints[k].uv - expected[d].keypoints[k].uv).norm(), 0.0, 0.05);
      EXPECT_NEAR(found[d].keypoints[k].vis_score, expected[d].keypoints[k].vis_score, 1e-4);
    }
  }
}

}  // namespace
}  // namespace sparksim
