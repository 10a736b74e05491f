// The YOLO-pose writer against hand-built labels with known answers: exact text, the pixel
// convention (x = (u + 0.5) / W), `0 0 0` for keypoints outside, cars out of view, the parser's
// round trip and errors, and data.yaml.
#include "sparksim/io/yolo_format.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

namespace sparksim {
namespace {

CarLabel Car(int id, std::array<double, 4> box) {
  CarLabel car;
  car.id = id;
  car.in_view = true;
  car.box2d = box;
  return car;
}

void SetKeypoint(CarLabel& car, int k, double u, double v, int vis) {
  car.keypoints[k].uv = Eigen::Vector2d(u, v);
  car.keypoints[k].vis = vis;
}

// A 100 x 50 image: pixel (0,0) is centred at (0,0), so the image spans [-0.5, 99.5) x
// [-0.5, 49.5) and u = 49.5 is the image's middle (0.5 normalised).
FrameLabels HandBuilt() {
  FrameLabels labels;
  labels.camera.width = 100;
  labels.camera.height = 50;
  labels.camera.cx = 49.5;
  labels.camera.cy = 24.5;
  CarLabel a = Car(1, {9.5, 4.5, 29.5, 24.5});  // centre (19.5, 14.5) -> (0.2, 0.3)
  SetKeypoint(a, 0, 49.5, 24.5, kVisible);      // (0.5, 0.5)
  SetKeypoint(a, 1, -0.5, -0.5, kOccluded);     // the image's top-left corner: (0, 0)
  SetKeypoint(a, 2, 250.0, -30.0, kOutside);    // outside: 0 0 0 whatever its uv
  SetKeypoint(a, 3, 0.0, 0.0, kVisible);        // centre of pixel (0,0): (0.005, 0.01)
  SetKeypoint(a, 4, 99.0, 49.0, kVisible);      // centre of the last pixel: (0.995, 0.99)
  SetKeypoint(a, 5, 24.5, 12.0, kOccluded);     // (0.25, 0.25)
  SetKeypoint(a, 6, 10.0, 40.0, kVisible);      // (0.105, 0.81)
  SetKeypoint(a, 7, 7.0, 7.0, kOutside);
  SetKeypoint(a, 8, 66.1234564, 5.0, kVisible);  // 0.666234564 rounds to 0.666235
  labels.cars.push_back(a);
  CarLabel hidden = Car(2, {1, 1, 2, 2});  // not in view: no line
  hidden.in_view = false;
  SetKeypoint(hidden, 0, 5, 5, kVisible);
  labels.cars.push_back(hidden);
  CarLabel edge = Car(3, {-0.5, -0.5, 99.5, 49.5});  // the whole image
  labels.cars.push_back(edge);
  return labels;
}

TEST(YoloFormatTest, HandBuiltLabelsGiveTheExactText) {
  const std::string expected =
      "0 0.200000 0.300000 0.200000 0.400000 0.500000 0.500000 2 0.000000 0.000000 1 0 0 0 "
      "0.005000 0.010000 2 0.995000 0.990000 2 0.250000 0.250000 1 0.105000 0.810000 2 0 0 0 "
      "0.666235 0.110000 2\n"
      "0 0.500000 0.500000 1.000000 1.000000 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 "
      "0 0 0\n";
  EXPECT_EQ(YoloLabelText(HandBuilt()), expected);
}

TEST(YoloFormatTest, KeypointsOutsideAreZeroZeroZero) {
  const std::string text = YoloLabelText(HandBuilt());
  const std::vector<YoloLabel> parsed = ParseYoloLabelText(text);
  ASSERT_EQ(parsed.size(), 2u);  // car 2 is not in view
  EXPECT_EQ(parsed[0].keypoints[2], (YoloKeypoint{0.0, 0.0, 0}));
  EXPECT_EQ(parsed[0].keypoints[7], (YoloKeypoint{0.0, 0.0, 0}));
  for (const YoloKeypoint& k : parsed[1].keypoints) EXPECT_EQ(k, (YoloKeypoint{0.0, 0.0, 0}));
  // Written literally as "0 0 0": the third keypoint's triple follows the second's "1".
  EXPECT_NE(text.find(" 1 0 0 0 0.005000"), std::string::npos);
}

TEST(YoloFormatTest, NoCarInViewGivesAnEmptyFile) {
  FrameLabels labels = HandBuilt();
  for (CarLabel& car : labels.cars) car.in_view = false;
  EXPECT_EQ(YoloLabelText(labels), "");
  labels.cars.clear();
  EXPECT_EQ(YoloLabelText(labels), "");
  EXPECT_TRUE(ParseYoloLabelText("").empty());
  EXPECT_TRUE(ParseYoloLabelText("\n  \n").empty());
}

TEST(YoloFormatTest, RoundTripIsWithinOneMillionth) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  FrameLabels labels;  // 1920 x 1080
  const double w = labels.camera.width, h = labels.camera.height;
  for (int i = 0; i < 200; ++i) {
    double x1 = -0.5 + unit(rng) * w, x2 = -0.5 + unit(rng) * w;
    double y1 = -0.5 + unit(rng) * h, y2 = -0.5 + unit(rng) * h;
    CarLabel car =
        Car(i + 1, {std::min(x1, x2), std::min(y1, y2), std::max(x1, x2), std::max(y1, y2)});
    for (int k = 0; k < kNumKeypoints; ++k) {
      // u in [-0.5, w - 0.5): inside the image.
      SetKeypoint(car, k, -0.5 + unit(rng) * (w - 1e-9), -0.5 + unit(rng) * (h - 1e-9),
                  static_cast<int>(rng() % 3));
    }
    car.in_view = i % 5 != 0;
    labels.cars.push_back(car);
  }
  const std::vector<YoloLabel> parsed = ParseYoloLabelText(YoloLabelText(labels));
  std::size_t n = 0;
  double worst = 0.0;
  for (const CarLabel& car : labels.cars) {
    if (!car.in_view) continue;
    ASSERT_LT(n, parsed.size());
    const YoloLabel& p = parsed[n++];
    const YoloLabel exact = MakeYoloLabel(car, labels.camera.width, labels.camera.height);
    EXPECT_EQ(p.class_id, 0);
    const std::array<std::pair<double, double>, 4> box_pairs = {
        {{p.cx, exact.cx}, {p.cy, exact.cy}, {p.w, exact.w}, {p.h, exact.h}}};
    for (auto [a, b] : box_pairs) {
      EXPECT_NEAR(a, b, 1e-6);
      worst = std::max(worst, std::abs(a - b));
    }
    // Back to our pixel convention.
    EXPECT_NEAR((p.cx - p.w / 2) * w - 0.5, car.box2d[0], 1e-6 * w);
    EXPECT_NEAR((p.cy + p.h / 2) * h - 0.5, car.box2d[3], 1e-6 * h);
    for (int k = 0; k < kNumKeypoints; ++k) {
      const KeypointLabel& kp = car.keypoints[k];
      EXPECT_EQ(p.keypoints[k].v, kp.vis);
      if (kp.vis == kOutside) continue;
      EXPECT_NEAR(p.keypoints[k].x, (kp.uv.x() + 0.5) / w, 1e-6);
      EXPECT_NEAR(p.keypoints[k].y, (kp.uv.y() + 0.5) / h, 1e-6);
      worst = std::max(worst, std::abs(p.keypoints[k].x - exact.keypoints[k].x));
      EXPECT_NEAR(p.keypoints[k].x * w - 0.5, kp.uv.x(), 1e-6 * w);
      EXPECT_NEAR(p.keypoints[k].y * h - 0.5, kp.uv.y(), 1e-6 * h);
    }
  }
  EXPECT_EQ(n, parsed.size());
  EXPECT_LE(worst, 5e-7 + 1e-12);
}

TEST(YoloFormatTest, LabelsOutsideTheImageAreRefusedNotClamped) {
  FrameLabels labels = HandBuilt();
  labels.cars[0].keypoints[0].uv = Eigen::Vector2d(99.6, 10.0);  // visible but off the image
  EXPECT_THROW(YoloLabelText(labels), std::invalid_argument);
  labels = HandBuilt();
  labels.cars[2].box2d = {-0.6, 0, 10, 10};
  EXPECT_THROW(YoloLabelText(labels), std::invalid_argument);
  labels = HandBuilt();
  labels.cars[0].keypoints[3].vis = 3;
  EXPECT_THROW(YoloLabelText(labels), std::invalid_argument);
}

TEST(YoloFormatTest, ParserNamesTheBadLine) {
  const std::string good = YoloLabelText(HandBuilt());
  const auto message = [](const std::string& text) {
    try {
      ParseYoloLabelText(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(good + "0 0.5 0.5 0.1\n").find("line 3"), std::string::npos);
  EXPECT_NE(message(good + "\n0 0.5 0.5 0.1\n").find("line 4"), std::string::npos);
  std::string bad_vis = good.substr(0, good.find('\n'));
  bad_vis.back() = '3';  // the last keypoint's visibility
  EXPECT_NE(message(bad_vis).find("line 1"), std::string::npos);
  EXPECT_NE(message(bad_vis).find("rear_wing_right"), std::string::npos);
  std::string out_of_range = good;
  out_of_range.replace(out_of_range.find("0.200000"), 8, "1.200000");
  EXPECT_NE(message(out_of_range).find("outside [0, 1]"), std::string::npos);
  std::string not_a_number = good;
  not_a_number.replace(not_a_number.find("0.300000"), 8, "0.3x0000");
  EXPECT_NE(message(not_a_number).find("not a finite number"), std::string::npos);
  std::string fractional_class = good;
  fractional_class[0] = '1';
  EXPECT_EQ(ParseYoloLabelText(fractional_class)[0].class_id, 1);
  fractional_class.insert(1, ".5");
  EXPECT_NE(message(fractional_class).find("not an integer"), std::string::npos);
}

TEST(YoloFormatTest, FlipIndexMirrorsLeftAndRight) {
  const std::array<int, kNumKeypoints> expected = {1, 0, 3, 2, 4, 6, 5, 8, 7};
  EXPECT_EQ(YoloFlipIndex(), expected);
  for (int k = 0; k < kNumKeypoints; ++k) {
    std::string name(kKeypointNames[k]), mirror(kKeypointNames[YoloFlipIndex()[k]]);
    const std::array<std::pair<std::string, std::string>, 2> swaps = {
        {{"left", "right"}, {"right", "left"}}};
    for (const auto& [a, b] : swaps) {
      const auto at = name.find(a);
      if (at != std::string::npos) {
        name.replace(at, a.size(), b);
        break;
      }
    }
    EXPECT_EQ(name, mirror);
  }
}

TEST(YoloFormatTest, DataYamlHasTheUltralyticsKeys) {
  const std::string yaml = YoloDataYaml("/data/eav24 set", {"val", "train", "test"});
  EXPECT_EQ(yaml,
            "# sparksim YOLO-pose dataset (Ultralytics): 9 EAV24 keypoints\n"
            "path: \"/data/eav24 set\"\n"
            "train: images/train\n"
            "val: images/val\n"
            "test: images/test\n"
            "kpt_shape: [9, 3]\n"
            "flip_idx: [1, 0, 3, 2, 4, 6, 5, 8, 7]\n"
            "names:\n"
            "  0: racecar\n");
  const YAML::Node node = YAML::Load(yaml);
  EXPECT_EQ(node["path"].as<std::string>(), "/data/eav24 set");
  EXPECT_EQ(node["kpt_shape"].as<std::vector<int>>(), (std::vector<int>{9, 3}));
  const std::vector<int> flip = node["flip_idx"].as<std::vector<int>>();
  EXPECT_EQ(flip, (std::vector<int>(kKeypointFlipIndex.begin(), kKeypointFlipIndex.end())));
  EXPECT_EQ(flip, (std::vector<int>{1, 0, 3, 2, 4, 6, 5, 8, 7}));
  EXPECT_EQ(node["names"][0].as<std::string>(), "racecar");
  EXPECT_EQ(node["names"].size(), 1u);

  // Only the splits given; an empty root omits `path` (Ultralytics then uses the YAML's
  // directory); quotes and backslashes survive.
  const std::string two = YoloDataYaml("", {"train", "val"});
  EXPECT_EQ(two.find("path:"), std::string::npos);
  EXPECT_EQ(two.find("test:"), std::string::npos);
  EXPECT_EQ(YAML::Load(two)["val"].as<std::string>(), "images/val");
  EXPECT_EQ(YAML::Load(YoloDataYaml("/a \"b\"\\c: #d", {"train", "val"}))["path"].as<std::string>(),
            "/a \"b\"\\c: #d");
  // Ultralytics requires train and val.
  EXPECT_THROW(YoloDataYaml("/d", {"train"}), std::invalid_argument);
  EXPECT_THROW(YoloDataYaml("/d", {"train", "val", "valid"}), std::invalid_argument);
  EXPECT_THROW(YoloDataYaml("/d", {"train", "val", "val"}), std::invalid_argument);
}

}  // namespace
}  // namespace sparksim
