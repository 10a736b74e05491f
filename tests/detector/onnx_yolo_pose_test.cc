// ONNX YOLO-pose keypoint source: Ultralytics letterbox geometry, the pixel-convention mapping,
// the decoder on hand-built tensors (layouts, NMS, max_detections, non-finite values, errors),
// and the whole path through OpenCV DNN on the fixtures of tools/make_onnx_fixtures.py, whose
// anchor table (tests/fixtures/onnx/yolo_pose_fixture.json) the expectations are computed from
// with the hand formula below, independently of the decoder.
#include "sparksim/detector/onnx_yolo_pose.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sparksim {
namespace {

std::string FixturePath(const std::string& name) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/tests/fixtures/onnx/" + name;
}

// Whether `text` contains `part`, showing `text` when not.
::testing::AssertionResult Contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" lacks \"" << part << "\"";
}

// The message of the std::invalid_argument `f` throws ("" and a failure if it does not).
template <typename F>
std::string InvalidArgumentMessage(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::invalid_argument";
  return "";
}

// ---------------------------------------------------------------------------------------------
// Letterbox geometry and the pixel mapping.

TEST(OnnxYoloPose, LetterboxOf1920x1080At640And960) {
  const Letterbox a = ComputeLetterbox(1920, 1080, 640, 640);
  EXPECT_DOUBLE_EQ(a.gain, 1.0 / 3.0);
  EXPECT_EQ(a.resized_width, 640);
  EXPECT_EQ(a.resized_height, 360);
  EXPECT_EQ(a.pad_left, 0);
  EXPECT_EQ(a.pad_top, 140);
  EXPECT_EQ(a.input_width, 640);
  EXPECT_EQ(a.input_height, 640);
  EXPECT_EQ(a.image_width, 1920);
  EXPECT_EQ(a.image_height, 1080);

  const Letterbox b = ComputeLetterbox(1920, 1080, 960, 960);
  EXPECT_DOUBLE_EQ(b.gain, 0.5);
  EXPECT_EQ(b.resized_width, 960);
  EXPECT_EQ(b.resized_height, 540);
  EXPECT_EQ(b.pad_left, 0);
  EXPECT_EQ(b.pad_top, 210);
}

TEST(OnnxYoloPose, LetterboxOfARectangularInput) {
  // imgsz=[288, 512]: a 16:9 image fills it exactly; the gain is the smaller axis ratio.
  const Letterbox exact = ComputeLetterbox(1920, 1080, 512, 288);
  EXPECT_DOUBLE_EQ(exact.gain, 288.0 / 1080.0);
  EXPECT_EQ(exact.resized_width, 512);
  EXPECT_EQ(exact.resized_height, 288);
  EXPECT_EQ(exact.pad_left, 0);
  EXPECT_EQ(exact.pad_top, 0);
  EXPECT_EQ(exact.input_width, 512);
  EXPECT_EQ(exact.input_height, 288);
  // 4:3 into 16:9: height-bound, padded left and right.
  const Letterbox narrow = ComputeLetterbox(1440, 1080, 512, 288);
  EXPECT_EQ(narrow.resized_width, 384);
  EXPECT_EQ(narrow.resized_height, 288);
  EXPECT_EQ(narrow.pad_left, 64);
  EXPECT_EQ(narrow.pad_top, 0);
  // Wider than the input: width-bound, padded above and below (2:1 at 512 -> 256 rows).
  const Letterbox wide = ComputeLetterbox(2048, 1024, 512, 288);
  EXPECT_DOUBLE_EQ(wide.gain, 0.25);
  EXPECT_EQ(wide.resized_height, 256);
  EXPECT_EQ(wide.pad_top, 16);
  const cv::Mat padded = LetterboxImage(cv::Mat(1024, 2048, CV_8UC3, cv::Scalar(10, 20, 30)), wide);
  EXPECT_EQ(padded.cols, 512);
  EXPECT_EQ(padded.rows, 288);
  EXPECT_EQ(padded.at<cv::Vec3b>(0, 0), cv::Vec3b(114, 114, 114));
  EXPECT_EQ(padded.at<cv::Vec3b>(16, 0), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(padded.at<cv::Vec3b>(271, 511), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(padded.at<cv::Vec3b>(272, 511), cv::Vec3b(114, 114, 114));
  EXPECT_THROW(ComputeLetterbox(1920, 1080, 512, 0), std::invalid_argument);
}

TEST(OnnxYoloPose, LetterboxOfPortraitOddAndSmallImages) {
  const Letterbox portrait = ComputeLetterbox(1080, 1920, 640, 640);
  EXPECT_DOUBLE_EQ(portrait.gain, 1.0 / 3.0);
  EXPECT_EQ(portrait.resized_width, 360);
  EXPECT_EQ(portrait.resized_height, 640);
  EXPECT_EQ(portrait.pad_left, 140);
  EXPECT_EQ(portrait.pad_top, 0);

  // Odd padding: 1 px; round(0.5 - 0.1) = 0 above, the remaining 1 below.
  const Letterbox odd = ComputeLetterbox(1000, 999, 640, 640);
  EXPECT_EQ(odd.resized_width, 640);
  EXPECT_EQ(odd.resized_height, 639);  // round(639.36)
  EXPECT_EQ(odd.pad_top, 0);
  // 3 px of padding: round(1.5 - 0.1) = 1 above, 2 below.
  const Letterbox odd3 = ComputeLetterbox(640, 637, 640, 640);
  EXPECT_EQ(odd3.resized_height, 637);
  EXPECT_EQ(odd3.pad_top, 1);

  // Python's round() rounds half to even: 721 * 0.5 = 360.5 -> 360 (not 361).
  const Letterbox half = ComputeLetterbox(1280, 721, 640, 640);
  EXPECT_DOUBLE_EQ(half.gain, 0.5);
  EXPECT_EQ(half.resized_height, 360);
  EXPECT_EQ(half.pad_top, 140);

  // scaleup=True: a small image is enlarged.
  const Letterbox small = ComputeLetterbox(320, 180, 640, 640);
  EXPECT_DOUBLE_EQ(small.gain, 2.0);
  EXPECT_EQ(small.resized_width, 640);
  EXPECT_EQ(small.resized_height, 360);
  EXPECT_EQ(small.pad_top, 140);

  EXPECT_THROW(ComputeLetterbox(0, 1080, 640, 640), std::invalid_argument);
  EXPECT_THROW(ComputeLetterbox(1920, 1080, 0, 0), std::invalid_argument);
}

TEST(OnnxYoloPose, LetterboxImagePadsWith114) {
  const cv::Mat image(1080, 1920, CV_8UC3, cv::Scalar(200, 10, 50));
  const Letterbox lb = ComputeLetterbox(1920, 1080, 640, 640);
  const cv::Mat padded = LetterboxImage(image, lb);
  ASSERT_EQ(padded.type(), CV_8UC3);
  ASSERT_EQ(padded.rows, 640);
  ASSERT_EQ(padded.cols, 640);
  for (int row : {0, 139, 500, 639}) {
    EXPECT_EQ(padded.at<cv::Vec3b>(row, 320), cv::Vec3b(114, 114, 114)) << row;
  }
  for (int row : {140, 320, 499}) {
    EXPECT_EQ(padded.at<cv::Vec3b>(row, 0), cv::Vec3b(200, 10, 50)) << row;
    EXPECT_EQ(padded.at<cv::Vec3b>(row, 639), cv::Vec3b(200, 10, 50)) << row;
  }
  EXPECT_THROW(LetterboxImage(cv::Mat(), lb), std::invalid_argument);
  EXPECT_THROW(LetterboxImage(cv::Mat(1080, 1920, CV_8UC1), lb), std::invalid_argument);
  EXPECT_THROW(LetterboxImage(cv::Mat(100, 100, CV_8UC3), lb), std::invalid_argument);
}

TEST(OnnxYoloPose, ImageFromNetworkInvertsTheResizePerAxis) {
  // 1920 x 1080: the content spans network [0, 640] x [140, 500] (corners), i.e. our image
  // [-0.5, 1919.5] x [-0.5, 1079.5].
  const Letterbox lb = ComputeLetterbox(1920, 1080, 640, 640);
  EXPECT_TRUE(ImageFromNetwork(lb, {0, 140}).isApprox(Eigen::Vector2d(-0.5, -0.5)));
  EXPECT_TRUE(ImageFromNetwork(lb, {640, 500}).isApprox(Eigen::Vector2d(1919.5, 1079.5)));
  // The centre of network pixel (0, 140) (corner-based (0.5, 140.5)) is the centre of the
  // top-left 3 x 3 block: (1, 1) in our convention.
  EXPECT_TRUE(ImageFromNetwork(lb, {0.5, 140.5}).isApprox(Eigen::Vector2d(1.0, 1.0)));

  // 1280 x 721 -> 640 x 360: the vertical scale is 721/360, not 1/gain = 2.
  const Letterbox half = ComputeLetterbox(1280, 721, 640, 640);
  const Eigen::Vector2d p = ImageFromNetwork(half, {100.0, 500.0});
  EXPECT_DOUBLE_EQ(p.x(), 100.0 * 2.0 - 0.5);
  EXPECT_DOUBLE_EQ(p.y(), 360.0 * 721.0 / 360.0 - 0.5);  // the bottom edge: 720.5
}

// ---------------------------------------------------------------------------------------------
// The decoder on hand-built tensors.

constexpr int kNc1Channels = 4 + 1 + 27;

// A (1, C, N) channels-first tensor from (N, C) rows, or its (1, N, C) transpose.
cv::Mat Tensor(const std::vector<std::vector<float>>& rows, bool channels_first) {
  const int n = static_cast<int>(rows.size()), c = static_cast<int>(rows.at(0).size());
  const int shape[3] = {1, channels_first ? c : n, channels_first ? n : c};
  cv::Mat m(3, shape, CV_32F);
  float* p = m.ptr<float>();
  for (int a = 0; a < n; ++a) {
    for (int k = 0; k < c; ++k) (channels_first ? p[k * n + a] : p[a * c + k]) = rows[a][k];
  }
  return m;
}

// A row: box, class scores, then keypoints k at (x0 + 10 k, y0 + k) with vis = k / 8.
std::vector<float> Row(float cx, float cy, float w, float h, std::vector<float> class_scores,
                       float x0 = 100.0f, float y0 = 200.0f) {
  std::vector<float> row = {cx, cy, w, h};
  row.insert(row.end(), class_scores.begin(), class_scores.end());
  for (int k = 0; k < kNumKeypoints; ++k) {
    row.insert(row.end(), {x0 + 10.0f * k, y0 + k, k / 8.0f});
  }
  return row;
}

TEST(OnnxYoloPose, DecodesAHandBuiltTensorWithTheHandFormula) {
  // A letterbox given by hand: 1280 x 721 in 640: 640 x 360 at pad (0, 140); per axis
  // u = (x - 0) * 1280 / 640 - 0.5, v = (y - 140) * 721 / 360 - 0.5.
  Letterbox lb;
  lb.gain = 0.5;
  lb.pad_left = 0;
  lb.pad_top = 140;
  lb.resized_width = 640;
  lb.resized_height = 360;
  lb.input_width = 640;
  lb.input_height = 640;
  lb.image_width = 1280;
  lb.image_height = 721;
  auto u = [](double x) { return x * 2.0 - 0.5; };
  auto v = [](double y) { return (y - 140.0) * 721.0 / 360.0 - 0.5; };

  YoloPoseOptions options;
  options.num_classes = 2;
  options.class_index = 1;  // the car is class 1
  const std::vector<std::vector<float>> rows = {
      Row(300.0f, 300.0f, 40.0f, 20.0f, {0.1f, 0.5f}),                   // the car wins: 0.5
      Row(630.0f, 145.0f, 40.0f, 20.0f, {0.0f, 0.25f}, 600.0f, 100.0f),  // == confidence; clipped
      Row(100.0f, 400.0f, 40.0f, 20.0f, {0.2f, 0.24f}),                  // below 0.25
      Row(500.0f, 300.0f, 30.0f, 30.0f, {0.0f, 0.875f}),
      Row(200.0f, 200.0f, 30.0f, 30.0f, {0.9f, 0.3f}),  // best class is not the car: dropped
  };
  for (const bool channels_first : {true, false}) {
    SCOPED_TRACE(channels_first ? "channels first" : "anchors first");
    const cv::Mat tensor = Tensor(rows, channels_first);
    ASSERT_EQ(tensor.size[channels_first ? 1 : 2], 33);
    const std::vector<KeypointDetection> dets = DecodeYoloPose(tensor, lb, options);
    ASSERT_EQ(dets.size(), 3u);
    EXPECT_NEAR(dets[0].score, 0.875, 1e-7);
    EXPECT_NEAR(dets[1].score, 0.5, 1e-7);
    EXPECT_NEAR(dets[2].score, 0.25, 1e-7);  // score >= confidence is kept

    // Anchor 3 and anchor 0: box and keypoints by the hand formula.
    const std::array<double, 4> box3 = {u(485), v(285), u(515), v(315)};
    const std::array<double, 4> box0 = {u(280), v(290), u(320), v(310)};
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(dets[0].box[i], box3[i], 1e-9);
      EXPECT_NEAR(dets[1].box[i], box0[i], 1e-9);
    }
    for (int k = 0; k < kNumKeypoints; ++k) {
      EXPECT_NEAR(dets[1].keypoints[k].uv.x(), u(100.0 + 10.0 * k), 1e-9);
      EXPECT_NEAR(dets[1].keypoints[k].uv.y(), v(200.0 + k), 1e-9);
      EXPECT_NEAR(dets[1].keypoints[k].vis_score, k / 8.0, 1e-7);
      EXPECT_EQ(dets[1].source_id, 0);
    }
    // Anchor 1: box clipped to [-0.5, 1279.5] x [-0.5, 720.5]; keypoints are not clipped.
    EXPECT_DOUBLE_EQ(dets[2].box[0], u(610));
    EXPECT_DOUBLE_EQ(dets[2].box[1], -0.5);  // v(135) < -0.5
    EXPECT_DOUBLE_EQ(dets[2].box[2], 1279.5);
    EXPECT_DOUBLE_EQ(dets[2].box[3], v(155));
    EXPECT_NEAR(dets[2].keypoints[8].uv.x(), u(680.0), 1e-9);  // 1359.5, past the right edge
    EXPECT_NEAR(dets[2].keypoints[0].uv.y(), v(100.0), 1e-9);  // above the top edge
  }
}

TEST(OnnxYoloPose, NmsMergesDuplicatesAndMaxDetectionsAppliesAfterIt) {
  const Letterbox lb = ComputeLetterbox(640, 640, 640, 640);
  const std::vector<std::vector<float>> rows = {
      Row(100.0f, 100.0f, 50.0f, 50.0f, {0.75f}),
      Row(102.0f, 101.0f, 50.0f, 50.0f, {0.875f}),  // IoU 0.89 with anchor 0, higher score
      Row(300.0f, 300.0f, 50.0f, 50.0f, {0.5f}),
      Row(400.0f, 300.0f, 50.0f, 50.0f, {0.5f}),  // tie with anchor 2
      Row(300.0f, 350.0f, 50.0f, 50.0f, {0.5f}),  // IoU 0 with 2 (touching edges)
  };
  YoloPoseOptions options;
  std::vector<KeypointDetection> dets = DecodeYoloPose(Tensor(rows, true), lb, options);
  ASSERT_EQ(dets.size(), 4u);
  EXPECT_NEAR(dets[0].score, 0.875, 1e-7);
  EXPECT_NEAR(dets[0].box[0], 102.0 - 25.0 - 0.5, 1e-9);  // the higher score survives
  // Equal scores: anchor order 2, 3, 4.
  EXPECT_NEAR(dets[1].box[0], 275.0 - 0.5, 1e-9);
  EXPECT_NEAR(dets[2].box[0], 375.0 - 0.5, 1e-9);
  EXPECT_NEAR(dets[3].box[1], 325.0 - 0.5, 1e-9);

  // Two survivors although the duplicate ranks second among the candidates (NMSBoxes' top_k
  // would have cut it to [anchor 1, anchor 0] before NMS and returned one).
  options.max_detections = 2;
  dets = DecodeYoloPose(Tensor(rows, true), lb, options);
  ASSERT_EQ(dets.size(), 2u);
  EXPECT_NEAR(dets[0].score, 0.875, 1e-7);
  EXPECT_NEAR(dets[1].box[0], 275.0 - 0.5, 1e-9);

  // A looser IoU threshold keeps the duplicate.
  options.max_detections = 300;
  options.nms_iou = 0.95;
  EXPECT_EQ(DecodeYoloPose(Tensor(rows, true), lb, options).size(), 5u);
}

TEST(OnnxYoloPose, EqualScoresKeepTheAnchorOrder) {
  // 60 disjoint boxes, all scoring 0.5 but every fifth (0.625): many ties, enough to leave
  // std::sort's insertion-sort range.
  const Letterbox lb = ComputeLetterbox(640, 640, 640, 640);
  std::vector<std::vector<float>> rows;
  for (int i = 0; i < 60; ++i) {
    rows.push_back(Row(20.0f + 40.0f * (i % 15), 20.0f + 40.0f * (i / 15), 30.0f, 30.0f,
                       {i % 5 == 0 ? 0.625f : 0.5f}));
  }
  const std::vector<KeypointDetection> dets =
      DecodeYoloPose(Tensor(rows, false), lb, YoloPoseOptions{});
  ASSERT_EQ(dets.size(), 60u);
  std::vector<int> order;
  for (int i = 0; i < 60; i += 5) order.push_back(i);
  for (int i = 0; i < 60; ++i) {
    if (i % 5 != 0) order.push_back(i);
  }
  for (int r = 0; r < 60; ++r) {
    const int i = order[r];
    EXPECT_NEAR(dets[r].box[0], 5.0f + 40.0f * (i % 15) - 0.5, 1e-9) << r;
    EXPECT_NEAR(dets[r].box[1], 5.0f + 40.0f * (i / 15) - 0.5, 1e-9) << r;
  }
}

TEST(OnnxYoloPose, SkipsAnchorsWithNonFiniteValues) {
  const Letterbox lb = ComputeLetterbox(1920, 1080, 640, 640);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<std::vector<float>> rows;
  rows.push_back(Row(100, 200, 20, 20, {nan}));   // NaN score
  rows.push_back(Row(150, 200, 20, 20, {inf}));   // inf score
  rows.push_back(Row(inf, 200, 20, 20, {0.9f}));  // inf box
  rows.push_back(Row(250, nan, 20, 20, {0.9f}));  // NaN box
  rows.push_back(Row(300, 200, 20, 20, {0.9f}));  // NaN keypoint vis, below
  rows.back()[5 + 3 * 4 + 2] = nan;
  rows.push_back(Row(350, 200, 20, 20, {0.9f}));  // -inf keypoint x, below
  rows.back()[5 + 3 * 8] = -inf;
  rows.push_back(Row(400, 200, -20, 20, {0.9f}));   // negative width
  rows.push_back(Row(450, 200, 20, 20, {0.625f}));  // the only valid anchor
  for (const bool channels_first : {true, false}) {
    const std::vector<KeypointDetection> dets =
        DecodeYoloPose(Tensor(rows, channels_first), lb, YoloPoseOptions{});
    ASSERT_EQ(dets.size(), 1u);
    EXPECT_NEAR(dets[0].score, 0.625, 1e-7);
    EXPECT_NEAR(dets[0].box[0], 440.0 * 3.0 - 0.5, 1e-9);
    for (const double b : dets[0].box) EXPECT_TRUE(std::isfinite(b));
  }
  // All non-finite: nothing, no crash.
  cv::Mat all_nan(std::vector<int>{1, kNc1Channels, 50}, CV_32F, cv::Scalar(nan));
  EXPECT_TRUE(DecodeYoloPose(all_nan, lb, YoloPoseOptions{}).empty());
}

TEST(OnnxYoloPose, DecodeRefusesMalformedTensors) {
  const Letterbox lb = ComputeLetterbox(1920, 1080, 640, 640);
  const YoloPoseOptions options;
  EXPECT_TRUE(
      Contains(InvalidArgumentMessage([&] { DecodeYoloPose(cv::Mat(), lb, options); }), "empty"));
  EXPECT_TRUE(Contains(
      InvalidArgumentMessage([&] { DecodeYoloPose(cv::Mat(32, 100, CV_32F, 0.0f), lb, options); }),
      "rank 2"));
  EXPECT_TRUE(Contains(
      InvalidArgumentMessage([&] {
        DecodeYoloPose(cv::Mat(std::vector<int>{1, 1, 32, 100}, CV_32F, 0.0f), lb, options);
      }),
      "rank 4"));
  EXPECT_TRUE(
      Contains(InvalidArgumentMessage([&] {
                 DecodeYoloPose(cv::Mat(std::vector<int>{2, 32, 100}, CV_32F, 0.0f), lb, options);
               }),
               "batch of 1"));
  EXPECT_TRUE(
      Contains(InvalidArgumentMessage([&] {
                 DecodeYoloPose(cv::Mat(std::vector<int>{1, 32, 100}, CV_64F, 0.0), lb, options);
               }),
               "float32"));
  // 33 channels with one class: 28 keypoint values, not a multiple of 3; with 9 keypoints it
  // would be 2 classes.
  const std::string m33 = InvalidArgumentMessage([&] {
    DecodeYoloPose(cv::Mat(std::vector<int>{1, 33, 100}, CV_32F, 0.0f), lb, options);
  });
  EXPECT_TRUE(Contains(m33, "expected 32 channels"));
  EXPECT_TRUE(Contains(m33, "9 keypoints x 3"));
  EXPECT_TRUE(Contains(m33, "found 33 channels"));
  EXPECT_TRUE(Contains(m33, "2 classes"));
  // A COCO person-pose export, both layouts: 56 = 4 + 1 + 17 x 3.
  for (const auto& shape : {std::vector<int>{1, 56, 8400}, std::vector<int>{1, 8400, 56}}) {
    const std::string m =
        InvalidArgumentMessage([&] { DecodeYoloPose(cv::Mat(shape, CV_32F, 0.0f), lb, options); });
    EXPECT_TRUE(Contains(m, "found 56 channels"));
    EXPECT_TRUE(Contains(m, "17 keypoints"));
  }
  // Too few channels for anything.
  EXPECT_THROW(DecodeYoloPose(cv::Mat(std::vector<int>{1, 6, 8400}, CV_32F, 0.0f), lb, options),
               std::invalid_argument);
  // Invalid options.
  YoloPoseOptions bad;
  bad.num_classes = 0;
  EXPECT_THROW(DecodeYoloPose(cv::Mat(std::vector<int>{1, 32, 10}, CV_32F, 0.0f), lb, bad),
               std::invalid_argument);
}

TEST(OnnxYoloPose, OptionsCheckNamesTheField) {
  EXPECT_NO_THROW(YoloPoseOptions{}.Check());
  auto message = [](auto edit) {
    YoloPoseOptions o;
    edit(o);
    return InvalidArgumentMessage([&] { o.Check(); });
  };
  EXPECT_TRUE(Contains(message([](YoloPoseOptions& o) { o.input_width = 650; }), "input_width"));
  EXPECT_TRUE(Contains(message([](YoloPoseOptions& o) { o.input_width = 0; }), "input_width"));
  EXPECT_TRUE(Contains(message([](YoloPoseOptions& o) { o.input_height = 300; }), "input_height"));
  EXPECT_TRUE(Contains(message([](YoloPoseOptions& o) { o.confidence = 1.5; }), "confidence"));
  EXPECT_TRUE(
      Contains(message([](YoloPoseOptions& o) { o.confidence = std::nan(""); }), "confidence"));
  EXPECT_TRUE(Contains(message([](YoloPoseOptions& o) { o.nms_iou = -0.1; }), "nms_iou"));
  EXPECT_TRUE(
      Contains(message([](YoloPoseOptions& o) { o.max_detections = 0; }), "max_detections"));
  EXPECT_TRUE(Contains(message([](YoloPoseOptions& o) { o.num_classes = 0; }), "num_classes"));
  EXPECT_TRUE(Contains(message([](YoloPoseOptions& o) { o.class_index = 1; }), "class_index"));
  EXPECT_TRUE(Contains(message([](YoloPoseOptions& o) { o.class_index = -1; }), "class_index"));
  YoloPoseOptions o;
  o.input_height = 100;
  EXPECT_TRUE(Contains(
      InvalidArgumentMessage([&] { OnnxYoloPose model(FixturePath("yolo_pose_fixture.onnx"), o); }),
      "input_height"));
}

// ---------------------------------------------------------------------------------------------
// Through OpenCV DNN on the fixtures.

struct ExpectedDetection {
  std::string name;
  int anchor = 0;
  double score = 0.0;
  bool colour_dependent = false;
  std::array<double, 4> box = {0, 0, 0, 0};
  std::array<Eigen::Vector2d, kNumKeypoints> uv;
  std::array<double, kNumKeypoints> vis = {};
};

nlohmann::json FixtureTable() {
  std::ifstream in(FixturePath("yolo_pose_fixture.json"));
  EXPECT_TRUE(in.good()) << "run tools/make_onnx_fixtures.py from the repository root";
  return nlohmann::json::parse(in);
}

// The expected detections of the fixture for a uniform `rgb` image of 1920 x 1080 at S = 640,
// by hand: gain 1/3, content 640 x 360 at pad (0, 140), so u = 3 x - 0.5, v = 3 (y - 140) - 0.5;
// the network input's mean per channel is (360 c + 280 * 114) / 640 / 255.
std::vector<ExpectedDetection> ExpectedFor1920x1080(const nlohmann::json& table,
                                                    const cv::Vec3b& rgb) {
  constexpr double kConfidence = 0.25;
  auto u = [](double x) { return 3.0 * x - 0.5; };
  auto v = [](double y) { return 3.0 * (y - 140.0) - 0.5; };
  auto clip = [](double value, double max) { return std::clamp(value, -0.5, max); };
  double mean[3];
  for (int c = 0; c < 3; ++c) mean[c] = (360.0 * rgb[c] + 280.0 * 114.0) / 640.0 / 255.0;

  std::vector<ExpectedDetection> out;
  const nlohmann::json& anchors = table.at("anchors");
  for (int i = 0; i < static_cast<int>(anchors.size()); ++i) {
    const nlohmann::json& a = anchors[i];
    ExpectedDetection e;
    e.name = a.at("name");
    e.anchor = i;
    e.score = a.at("score_bias").get<double>();
    for (int c = 0; c < 3; ++c) {
      const double w = a.at("colour_weights")[c].get<double>();
      e.score += w * mean[c];
      e.colour_dependent = e.colour_dependent || w != 0.0;
    }
    // A duplicate is merged into its (higher-scoring, kept) anchor.
    if (e.score < kConfidence || !a.at("suppressed_by").is_null()) continue;
    const auto& b = a.at("box_cxcywh");
    const double cx = b[0], cy = b[1], w = b[2], h = b[3];
    e.box = {clip(u(cx - w / 2), 1919.5), clip(v(cy - h / 2), 1079.5), clip(u(cx + w / 2), 1919.5),
             clip(v(cy + h / 2), 1079.5)};
    for (int k = 0; k < kNumKeypoints; ++k) {
      const auto& kp = a.at("keypoints")[k];
      e.uv[k] = {u(kp[0].get<double>()), v(kp[1].get<double>())};
      e.vis[k] = kp[2].get<double>();
    }
    out.push_back(e);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& a, const auto& b) { return a.score > b.score; });
  return out;
}

std::vector<std::string> Names(const std::vector<ExpectedDetection>& expected) {
  std::vector<std::string> names;
  for (const auto& e : expected) names.push_back(e.name);
  return names;
}

void ExpectDetections(const std::vector<KeypointDetection>& dets,
                      const std::vector<ExpectedDetection>& expected) {
  ASSERT_EQ(dets.size(), expected.size());
  for (std::size_t i = 0; i < dets.size(); ++i) {
    const ExpectedDetection& e = expected[i];
    SCOPED_TRACE("detection " + std::to_string(i) + " (" + e.name + ")");
    // The colour scores go through OpenCV 4.6's GlobalAveragePool, a sequential float32 sum of
    // 640 x 640 values: 1.9e-3 off for a red image. Still far below what a wrong pad value
    // (0.098 for pad 0), no letterbox (0.34), no 0..1 scaling or swapped channels would give.
    EXPECT_NEAR(dets[i].score, e.score, e.colour_dependent ? 5e-3 : 1e-6);
    for (int j = 0; j < 4; ++j) EXPECT_NEAR(dets[i].box[j], e.box[j], 1e-3) << j;
    for (int k = 0; k < kNumKeypoints; ++k) {
      EXPECT_NEAR(dets[i].keypoints[k].uv.x(), e.uv[k].x(), 1e-3) << k;
      EXPECT_NEAR(dets[i].keypoints[k].uv.y(), e.uv[k].y(), 1e-3) << k;
      EXPECT_NEAR(dets[i].keypoints[k].vis_score, e.vis[k], 1e-6) << k;
    }
    if (i > 0) {
      EXPECT_GE(dets[i - 1].score, dets[i].score);
    }
  }
}

const char* const kFixtures[] = {"yolo_pose_fixture.onnx", "yolo_pose_fixture_transposed.onnx"};

TEST(OnnxYoloPose, FixtureTableIsWhatTheTestsAssume) {
  const nlohmann::json table = FixtureTable();
  EXPECT_EQ(table.at("input_size"), 640);
  EXPECT_EQ(table.at("channels"), kNc1Channels);
  // Grey image: the colour anchors stay at 0.125, the duplicate is merged, "below" is dropped,
  // and the two 0.75 anchors keep their order.
  EXPECT_EQ(Names(ExpectedFor1920x1080(table, {114, 114, 114})),
            (std::vector<std::string>{"primary", "tie_a", "tie_b", "clipped"}));
}

TEST(OnnxYoloPose, DetectsTheFixtureInBothLayouts) {
  const nlohmann::json table = FixtureTable();
  const cv::Mat grey(1080, 1920, CV_8UC3, cv::Scalar(114, 114, 114));
  const std::vector<ExpectedDetection> expected = ExpectedFor1920x1080(table, {114, 114, 114});
  std::vector<std::vector<KeypointDetection>> results;
  for (const char* file : kFixtures) {
    SCOPED_TRACE(file);
    OnnxYoloPose model(FixturePath(file));
    EXPECT_EQ(model.options().input_width, 640);
    EXPECT_EQ(model.options().input_height, 640);
    const std::vector<KeypointDetection> dets = model.Detect(grey);
    ExpectDetections(dets, expected);
    // Exactly one survivor of the duplicated box: the higher score (0.875, not 0.8125).
    int near_primary = 0;
    for (const auto& d : dets) {
      if (std::abs(d.box[0] - expected[0].box[0]) < 20.0) ++near_primary;
      EXPECT_GT(std::abs(d.score - 0.8125), 1e-3);  // not the duplicate
      EXPECT_GT(std::abs(d.score - 0.1875), 1e-3);  // not the anchor below the threshold
    }
    EXPECT_EQ(near_primary, 1);
    results.push_back(dets);
  }
  // The two layouts decode to the same detections.
  ASSERT_EQ(results[0].size(), results[1].size());
  for (std::size_t i = 0; i < results[0].size(); ++i) {
    EXPECT_EQ(results[0][i].score, results[1][i].score);
    EXPECT_EQ(results[0][i].box, results[1][i].box);
  }
}

TEST(OnnxYoloPose, ColourAnchorsFollowTheRgbChannelOrderAndScaling) {
  const nlohmann::json table = FixtureTable();
  const cv::Vec3b red(255, 0, 0), blue(0, 0, 255);
  const std::vector<ExpectedDetection> expected_red = ExpectedFor1920x1080(table, red);
  const std::vector<ExpectedDetection> expected_blue = ExpectedFor1920x1080(table, blue);
  EXPECT_EQ(Names(expected_red),
            (std::vector<std::string>{"primary", "tie_a", "tie_b", "red", "clipped"}));
  EXPECT_EQ(Names(expected_blue),
            (std::vector<std::string>{"primary", "tie_a", "tie_b", "blue", "clipped"}));
  for (const char* file : kFixtures) {
    SCOPED_TRACE(file);
    OnnxYoloPose model(FixturePath(file));
    // The image is RGB: channel 0 is red.
    ExpectDetections(model.Detect(cv::Mat(1080, 1920, CV_8UC3, cv::Scalar(255, 0, 0))),
                     expected_red);
    ExpectDetections(model.Detect(cv::Mat(1080, 1920, CV_8UC3, cv::Scalar(0, 0, 255))),
                     expected_blue);
  }
}

TEST(OnnxYoloPose, DetectWithoutPaddingAndTiming) {
  // A 640 x 640 image is used as is: u = x - 0.5.
  OnnxYoloPose model(FixturePath("yolo_pose_fixture.onnx"));
  const std::vector<KeypointDetection> dets =
      model.Detect(cv::Mat(640, 640, CV_8UC3, cv::Scalar(114, 114, 114)));
  ASSERT_FALSE(dets.empty());
  EXPECT_NEAR(dets[0].score, 0.875, 1e-6);
  EXPECT_NEAR(dets[0].box[0], 270.0 - 0.5, 1e-4);
  EXPECT_NEAR(dets[0].box[3], 350.0 - 0.5, 1e-4);
  EXPECT_NEAR(dets[0].keypoints[0].uv.x(), 270.0 - 0.5, 1e-4);
  const OnnxYoloPose::Timing& t = model.last_timing();
  EXPECT_GE(t.preprocess_ms, 0.0);
  EXPECT_GT(t.network_ms, 0.0);
  EXPECT_GE(t.decode_ms, 0.0);
}

TEST(OnnxYoloPose, Refuses17KeypointModel) {
  OnnxYoloPose model(FixturePath("yolo_pose_17kp.onnx"));
  const std::string m = InvalidArgumentMessage(
      [&] { model.Detect(cv::Mat(1080, 1920, CV_8UC3, cv::Scalar(114, 114, 114))); });
  EXPECT_TRUE(Contains(m, "17 keypoints"));
  EXPECT_TRUE(Contains(m, "9 keypoints x 3"));
  EXPECT_TRUE(Contains(m, "(1, 56, 64)"));
}

TEST(OnnxYoloPose, MissingOrUnreadableModelNamesThePath) {
  const std::string missing = "/nonexistent/dir/model_does_not_exist.onnx";
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { OnnxYoloPose model(missing); }), missing));
  const std::string directory = FixturePath("");
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { OnnxYoloPose model(directory); }), directory));
  // Not an ONNX file: OpenCV's parse error, rethrown with the path.
  const std::string json = FixturePath("yolo_pose_fixture.json");
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { OnnxYoloPose model(json); }), json));
}

TEST(OnnxYoloPose, DetectRefusesBadImages) {
  OnnxYoloPose model(FixturePath("yolo_pose_fixture.onnx"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { model.Detect(cv::Mat()); }), "empty"));
  EXPECT_TRUE(Contains(InvalidArgumentMessage([&] { model.Detect(cv::Mat(100, 100, CV_8UC1)); }),
                       "CV_8UC3"));
  EXPECT_THROW(model.Detect(cv::Mat(100, 100, CV_32FC3)), std::invalid_argument);
  EXPECT_THROW(model.Detect(cv::Mat(100, 100, CV_8UC4)), std::invalid_argument);
}

}  // namespace
}  // namespace sparksim
