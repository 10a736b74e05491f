// labels.json writer and reader against the nlohmann implementation they replace: the same
// JSON tree (keys, order, nesting, value types and every double bit) for many random labels,
// exact round trips, the fast reader agreeing with the general nlohmann reader on valid,
// rearranged, mutated and truncated text, string escaping, and the error messages.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sparksim/geometry/labels.h"
#include "sparksim/io/labels_json.h"

namespace sparksim {
namespace {

using Json = nlohmann::ordered_json;

constexpr double kDeg = 180.0 / std::numbers::pi;

// The writer as it was (an nlohmann tree dumped with indentation 1): the reference.
Json ReferenceMatrix(const Eigen::Isometry3d& t) {
  Json m = Json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(t.matrix()(r, c));
  return m;
}

std::string ReferenceOccluderName(const KeypointLabel& k) {
  switch (k.occluder) {
    case Occluder::kNone:
      return "";
    case Occluder::kSelf:
      return "self";
    case Occluder::kCar:
      return "car:" + std::to_string(k.occluder_id);
    case Occluder::kTrack:
      return "track";
  }
  return "";
}

Json ReferenceBox(const std::array<double, 4>& b) { return Json::array({b[0], b[1], b[2], b[3]}); }

std::string ReferenceToJson(const FrameLabels& labels) {
  Json j;
  j["frame"] = labels.frame;
  j["time_s"] = labels.time_s;
  j["seed"] = labels.seed;
  j["scene"] = labels.scene;
  if (!labels.split.empty()) j["split"] = labels.split;
  j["visibility"] = VisibilityModelName(labels.visibility);
  const CameraIntrinsics& c = labels.camera;
  Json k = Json::array();
  const Eigen::Matrix3d km = c.K();
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) k.push_back(km(r, col));
  j["camera"] = {{"width", c.width}, {"height", c.height}, {"K", k}, {"dist", c.dist}};
  j["world_from_cam"] = ReferenceMatrix(labels.world_from_cam);
  j["vehicle_from_cam"] = ReferenceMatrix(labels.vehicle_from_cam);
  Json cars = Json::array();
  for (const CarLabel& car : labels.cars) {
    Json o;
    o["id"] = car.id;
    o["cam_from_car"] = ReferenceMatrix(car.cam_from_car);
    o["world_from_car"] = ReferenceMatrix(car.world_from_car);
    o["dims"] = {{"l", car.length}, {"w", car.width}, {"h", car.height}};
    Json kps = Json::array();
    Json depth = Json::array();
    Json occluders = Json::array();
    for (const KeypointLabel& kp : car.keypoints) {
      kps.push_back({kp.uv.x(), kp.uv.y(), kp.vis});
      depth.push_back(kp.depth_m);
      occluders.push_back(ReferenceOccluderName(kp));
    }
    o["keypoints"] = kps;
    o["keypoint_depth_m"] = depth;
    o["occluders"] = occluders;
    o["num_visible"] = car.num_visible;
    o["num_in_image"] = car.num_in_image;
    o["in_view"] = car.in_view;
    o["box2d"] = ReferenceBox(car.box2d);
    o["box2d_visible"] = car.box2d_visible ? ReferenceBox(*car.box2d_visible) : Json(nullptr);
    o["truncation"] = car.truncation;
    o["occlusion"] = car.occlusion;
    o["occlusion_from_pixels"] = car.occlusion_from_pixels;
    o["kitti_occluded"] = car.kitti_occluded;
    o["distance_m"] = car.distance_m;
    o["heading_deg"] = car.heading * kDeg;
    o["azimuth_deg"] = car.azimuth * kDeg;
    Json corners = Json::array();
    for (const Eigen::Vector3d& p : BoxCorners(car.length, car.width, car.height)) {
      const Eigen::Vector3d q = car.cam_from_car * p;
      corners.push_back({q.x(), q.y(), q.z()});
    }
    o["box3d_cam"] = corners;
    cars.push_back(o);
  }
  j["cars"] = cars;
  return j.dump(1);
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// Equal trees: same keys in the same order, same value types, doubles bit for bit.
::testing::AssertionResult SameTree(const Json& a, const Json& b, const std::string& path = "") {
  if (a.type() != b.type()) return ::testing::AssertionFailure() << path << ": types differ";
  if (a.is_object()) {
    if (a.size() != b.size()) return ::testing::AssertionFailure() << path << ": sizes differ";
    for (auto i = a.begin(), k = b.begin(); i != a.end(); ++i, ++k) {
      if (i.key() != k.key()) return ::testing::AssertionFailure() << path << ": " << i.key();
      auto r = SameTree(*i, *k, path + "." + i.key());
      if (!r) return r;
    }
  } else if (a.is_array()) {
    if (a.size() != b.size()) return ::testing::AssertionFailure() << path << ": sizes differ";
    for (std::size_t i = 0; i < a.size(); ++i) {
      auto r = SameTree(a[i], b[i], path + "[" + std::to_string(i) + "]");
      if (!r) return r;
    }
  } else if (a.is_number_float()) {
    if (!SameBits(a.get<double>(), b.get<double>()))
      return ::testing::AssertionFailure() << path << ": " << a.dump() << " vs " << b.dump();
  } else if (a != b) {
    return ::testing::AssertionFailure() << path << ": " << a.dump() << " vs " << b.dump();
  }
  return ::testing::AssertionSuccess();
}

bool SameMatrix(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return std::memcmp(a.data(), b.data(), 16 * sizeof(double)) == 0;
}

// Every field equal, doubles bit for bit; heading and azimuth only through degrees when
// `angles_via_degrees` (the file stores degrees).
::testing::AssertionResult SameLabels(const FrameLabels& a, const FrameLabels& b,
                                      bool angles_via_degrees = false) {
  auto fail = [](const std::string& what) { return ::testing::AssertionFailure() << what; };
  if (a.frame != b.frame || a.seed != b.seed || !SameBits(a.time_s, b.time_s)) return fail("frame");
  if (a.scene != b.scene || a.split != b.split) return fail("scene/split");
  const CameraIntrinsics &ca = a.camera, &cb = b.camera;
  if (ca.width != cb.width || ca.height != cb.height || !SameBits(ca.fx, cb.fx) ||
      !SameBits(ca.fy, cb.fy) || !SameBits(ca.cx, cb.cx) || !SameBits(ca.cy, cb.cy) ||
      ca.dist.size() != cb.dist.size()) {
    return fail("camera");
  }
  for (std::size_t i = 0; i < ca.dist.size(); ++i)
    if (!SameBits(ca.dist[i], cb.dist[i])) return fail("dist");
  if (!SameMatrix(a.world_from_cam, b.world_from_cam)) return fail("world_from_cam");
  if (!SameMatrix(a.vehicle_from_cam, b.vehicle_from_cam)) return fail("vehicle_from_cam");
  if (a.cars.size() != b.cars.size()) return fail("cars");
  for (std::size_t c = 0; c < a.cars.size(); ++c) {
    const CarLabel &x = a.cars[c], &y = b.cars[c];
    const std::string car = "car " + std::to_string(c) + ": ";
    if (x.id != y.id || !SameMatrix(x.cam_from_car, y.cam_from_car) ||
        !SameMatrix(x.world_from_car, y.world_from_car)) {
      return fail(car + "id/poses");
    }
    if (!SameBits(x.length, y.length) || !SameBits(x.width, y.width) ||
        !SameBits(x.height, y.height)) {
      return fail(car + "dims");
    }
    for (int k = 0; k < kNumKeypoints; ++k) {
      const KeypointLabel &p = x.keypoints[k], &q = y.keypoints[k];
      if (!SameBits(p.uv.x(), q.uv.x()) || !SameBits(p.uv.y(), q.uv.y()) || p.vis != q.vis ||
          p.occluder != q.occluder || p.occluder_id != q.occluder_id ||
          !SameBits(p.depth_m, q.depth_m)) {
        return fail(car + "keypoint " + std::to_string(k));
      }
    }
    if (x.num_visible != y.num_visible || x.num_in_image != y.num_in_image ||
        x.in_view != y.in_view || x.occlusion_from_pixels != y.occlusion_from_pixels ||
        x.kitti_occluded != y.kitti_occluded) {
      return fail(car + "counts/flags");
    }
    if (x.box2d_visible.has_value() != y.box2d_visible.has_value()) return fail(car + "box2dv");
    for (int k = 0; k < 4; ++k) {
      if (!SameBits(x.box2d[k], y.box2d[k]) ||
          (x.box2d_visible && !SameBits((*x.box2d_visible)[k], (*y.box2d_visible)[k]))) {
        return fail(car + "boxes");
      }
    }
    if (!SameBits(x.truncation, y.truncation) || !SameBits(x.occlusion, y.occlusion) ||
        !SameBits(x.distance_m, y.distance_m)) {
      return fail(car + "truncation/occlusion/distance");
    }
    const bool angles =
        angles_via_degrees ? SameBits(x.heading * kDeg, y.heading * kDeg) &&
                                 SameBits(x.azimuth * kDeg, y.azimuth * kDeg) &&
                                 std::abs(x.heading - y.heading) <= std::abs(y.heading) * 2.3e-16 &&
                                 std::abs(x.azimuth - y.azimuth) <= std::abs(y.azimuth) * 2.3e-16
                           : SameBits(x.heading, y.heading) && SameBits(x.azimuth, y.azimuth);
    if (!angles) return fail(car + "heading/azimuth");
  }
  return ::testing::AssertionSuccess();
}

// Finite doubles of every kind: any bit pattern, signed zeros, whole numbers, the edges of
// the fixed and exponent notations, tiny and huge magnitudes, ordinary values.
double AnyDouble(std::mt19937_64& rng) {
  static constexpr double kSpecial[] = {1e15,
                                        1e15 - 1,
                                        999999999999999.9,
                                        1e16,
                                        1e-4,
                                        1e-5,
                                        9.999999999999999e-5,
                                        0.00011,
                                        0.0002,
                                        5e-324,
                                        2.2250738585072014e-308,
                                        1.7976931348623157e308,
                                        1e21,
                                        1e23,
                                        123456789012345.67,
                                        1234567890123456.5,
                                        0.1,
                                        0.30000000000000004,
                                        1.0 / 3,
                                        9007199254740993.0,
                                        1e300};
  switch (rng() % 10) {
    case 0:
      for (;;) {
        const std::uint64_t bits = rng();
        double d;
        std::memcpy(&d, &bits, sizeof(d));
        if (std::isfinite(d)) return d;
      }
    case 1:
      return (rng() % 2) ? -0.0 : 0.0;
    case 2:
      return static_cast<double>(static_cast<std::int64_t>(rng() % 2000001) - 1000000);
    case 3:
      return std::ldexp(static_cast<double>(rng() >> 11), static_cast<int>(rng() % 200) - 100);
    case 4:
      return kSpecial[rng() % std::size(kSpecial)] * ((rng() % 2) ? -1.0 : 1.0);
    case 5:
      return std::pow(10.0, static_cast<double>(static_cast<int>(rng() % 60) - 30)) *
             std::uniform_real_distribution<double>(-10, 10)(rng);
    default:
      return std::uniform_real_distribution<double>(-2000, 2000)(rng);
  }
}

Eigen::Isometry3d AnyPose(std::mt19937_64& rng) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) t.matrix()(r, c) = AnyDouble(rng);
  return t;
}

FrameLabels AnyLabels(std::mt19937_64& rng) {
  FrameLabels l;
  l.camera.width = static_cast<int>(rng() % 5000) + 1;
  l.camera.height = static_cast<int>(rng() % 5000) + 1;
  l.camera.fx = AnyDouble(rng);
  l.camera.fy = AnyDouble(rng);
  l.camera.cx = AnyDouble(rng);
  l.camera.cy = AnyDouble(rng);
  static constexpr int kDistSizes[] = {0, 4, 5, 8};
  l.camera.dist.resize(kDistSizes[rng() % 4]);
  for (double& d : l.camera.dist) d = AnyDouble(rng);
  l.world_from_cam = AnyPose(rng);
  l.vehicle_from_cam = AnyPose(rng);
  static constexpr std::uint64_t kSeeds[] = {0, 1, std::numeric_limits<std::uint64_t>::max()};
  l.seed = (rng() % 2) ? kSeeds[rng() % 3] : rng();
  static constexpr std::int64_t kFrames[] = {0, -1, std::numeric_limits<std::int64_t>::min(),
                                             std::numeric_limits<std::int64_t>::max()};
  l.frame = (rng() % 2) ? kFrames[rng() % 4] : static_cast<std::int64_t>(rng());
  l.time_s = AnyDouble(rng);
  static const char* const kNames[] = {
      "", "yas_marina_straight", "with \"quotes\" and \\backslashes\\ and /",
      "tab\tnewline\ncr\rbell\x07\x01\x1f del\x7f", "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x8f\x8e"};
  l.scene = kNames[rng() % 5];
  l.split = (rng() % 2) ? kNames[rng() % 5] : "";
  const int num_cars = static_cast<int>(rng() % 5);
  for (int c = 0; c < num_cars; ++c) {
    CarLabel car;
    car.id = (rng() % 4) ? c + 1 : static_cast<int>(rng());
    car.cam_from_car = AnyPose(rng);
    car.world_from_car = AnyPose(rng);
    car.length = AnyDouble(rng);
    car.width = AnyDouble(rng);
    car.height = AnyDouble(rng);
    for (KeypointLabel& kp : car.keypoints) {
      kp.uv = {AnyDouble(rng), AnyDouble(rng)};
      kp.vis = static_cast<int>(rng() % 3);
      kp.occluder = static_cast<Occluder>(rng() % 4);
      if (kp.occluder == Occluder::kCar)
        kp.occluder_id = (rng() % 4) ? static_cast<int>(rng() % 10) : static_cast<int>(rng());
      kp.depth_m = AnyDouble(rng);
    }
    car.num_visible = static_cast<int>(rng() % 10);
    car.num_in_image = (rng() % 4) ? static_cast<int>(rng() % 10) : static_cast<int>(rng());
    car.in_view = rng() % 2;
    car.box2d = {AnyDouble(rng), AnyDouble(rng), AnyDouble(rng), AnyDouble(rng)};
    if (rng() % 2) {
      car.box2d_visible =
          std::array<double, 4>{AnyDouble(rng), AnyDouble(rng), AnyDouble(rng), AnyDouble(rng)};
    }
    car.truncation = AnyDouble(rng);
    car.occlusion = AnyDouble(rng);
    car.occlusion_from_pixels = rng() % 2;
    car.kitti_occluded = static_cast<int>(rng() % 3);
    car.distance_m = AnyDouble(rng);
    // Angles whose degrees stay finite: ordinary, tiny, signed zeros.
    std::uniform_real_distribution<double> turn(0.0, 2.0 * std::numbers::pi);
    car.heading =
        (rng() % 4) ? turn(rng) : turn(rng) * std::pow(10.0, -static_cast<double>(rng() % 300));
    car.azimuth = (rng() % 5) ? turn(rng) - std::numbers::pi : ((rng() % 2) ? -0.0 : 0.0);
    l.cars.push_back(car);
  }
  return l;
}

TEST(LabelsJsonTest, WritesTheSameTreeAsTheNlohmannWriter) {
  std::mt19937_64 rng(20240611);
  for (int i = 0; i < 1500; ++i) {
    const FrameLabels labels = AnyLabels(rng);
    const std::string text = FrameLabelsToJson(labels);
    ASSERT_TRUE(SameTree(Json::parse(text), Json::parse(ReferenceToJson(labels)))) << i;
    EXPECT_EQ(text, FrameLabelsToJson(labels));  // deterministic
  }
}

TEST(LabelsJsonTest, LayoutIsNlohmannsDumpWithIndentOne) {
  FrameLabels labels;
  labels.frame = 12;
  labels.time_s = 0.6;
  labels.seed = 18446744073709551615u;
  labels.scene = "oval";
  labels.camera.dist = {-0.125, 1e-05, 0.0001, -0.0};
  labels.world_from_cam.translation() = Eigen::Vector3d(1.5e+20, 2.5e-7, -3.0);
  const std::string expected = R"({
 "frame": 12,
 "time_s": 0.6,
 "seed": 18446744073709551615,
 "scene": "oval",
 "visibility": "point",
 "camera": {
  "width": 1920,
  "height": 1080,
  "K": [
   1371.0,
   0.0,
   959.5,
   0.0,
   1371.0,
   539.5,
   0.0,
   0.0,
   1.0
  ],
  "dist": [
   -0.125,
   1e-05,
   0.0001,
   -0.0
  ]
 },
 "world_from_cam": [
  1.0,
  0.0,
  0.0,
  1.5e+20,
  0.0,
  1.0,
  0.0,
  2.5e-07,
  0.0,
  0.0,
  1.0,
  -3.0,
  0.0,
  0.0,
  0.0,
  1.0
 ],
 "vehicle_from_cam": [
  1.0,
  0.0,
  0.0,
  0.0,
  0.0,
  1.0,
  0.0,
  0.0,
  0.0,
  0.0,
  1.0,
  0.0,
  0.0,
  0.0,
  0.0,
  1.0
 ],
 "cars": []
})";
  EXPECT_EQ(FrameLabelsToJson(labels), expected);
  EXPECT_EQ(ReferenceToJson(labels), expected);
}

// The one-line layout (a line of a JSON Lines pack) is the indented text without its line
// breaks and indentation, which is nlohmann's dump() of the same tree; it reads back the same.
TEST(LabelsJsonTest, OneLineLayoutIsTheIndentedTextCompacted) {
  std::mt19937_64 rng(99);
  for (int i = 0; i < 500; ++i) {
    const FrameLabels labels = AnyLabels(rng);
    const std::string indented = FrameLabelsToJson(labels);
    const std::string line = FrameLabelsToJson(labels, JsonLayout::kOneLine);
    ASSERT_EQ(line.find('\n'), std::string::npos) << i;
    ASSERT_TRUE(SameTree(Json::parse(line), Json::parse(indented))) << i;
    // Strip the layout from the indented text outside strings: the same bytes.
    std::string stripped;
    bool in_string = false;
    for (std::size_t c = 0; c < indented.size(); ++c) {
      const char ch = indented[c];
      if (in_string) {
        stripped += ch;
        if (ch == '\\') stripped += indented[++c];
        if (ch == '"') in_string = false;
        continue;
      }
      if (ch == '"') in_string = true;
      if (ch == '\n' || ch == ' ') continue;
      stripped += ch;
    }
    ASSERT_EQ(line, stripped) << i;
    ASSERT_TRUE(SameLabels(FrameLabelsFromJson(line), FrameLabelsFromJson(indented))) << i;
  }
  FrameLabels empty;
  empty.scene = "oval";
  EXPECT_EQ(FrameLabelsToJson(empty, JsonLayout::kOneLine),
            Json::parse(FrameLabelsToJson(empty)).dump());
}

TEST(LabelsJsonTest, RoundTripsEveryDoubleBitForBit) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 1500; ++i) {
    const FrameLabels labels = AnyLabels(rng);
    const std::string text = FrameLabelsToJson(labels);
    const FrameLabels back = FrameLabelsFromJson(text);
    // The file stores degrees: the radians come back to within 1 ulp, their degrees exactly.
    ASSERT_TRUE(SameLabels(back, labels, /*angles_via_degrees=*/true)) << i;
    ASSERT_EQ(FrameLabelsToJson(back), text) << i;
    // The text the nlohmann writer produced reads back the same.
    ASSERT_TRUE(SameLabels(FrameLabelsFromJson(ReferenceToJson(labels)), back)) << i;
  }
}

TEST(LabelsJsonTest, AnglesComeBackThroughDegrees) {
  FrameLabels labels;
  labels.cars.resize(1);
  for (const double heading : {0.0, 0.1, 1.0, 3.0, 0.7853981633974483, 6.283185307179586}) {
    labels.cars[0].heading = heading;
    labels.cars[0].azimuth = -heading / 7;
    const FrameLabels back = FrameLabelsFromJson(FrameLabelsToJson(labels));
    EXPECT_TRUE(SameLabels(back, labels, /*angles_via_degrees=*/true)) << heading;
  }
  labels.cars[0].heading = 1.0;  // a unique preimage of its degrees
  EXPECT_EQ(FrameLabelsFromJson(FrameLabelsToJson(labels)).cars[0].heading, 1.0);
}

// The fast reader gives up on anything but the writer's layout and hands over to nlohmann: a
// byte order mark (which nlohmann skips) forces the nlohmann reader on the same content.
const std::string kBom = "\xEF\xBB\xBF";

TEST(LabelsJsonTest, FastReaderAgreesWithTheNlohmannReader) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 500; ++i) {
    const FrameLabels labels = AnyLabels(rng);
    const std::string text = FrameLabelsToJson(labels);
    const FrameLabels fast = FrameLabelsFromJson(text);
    ASSERT_TRUE(SameLabels(FrameLabelsFromJson(kBom + text), fast)) << i;
    const Json tree = Json::parse(text);
    ASSERT_TRUE(SameLabels(FrameLabelsFromJson(tree.dump()), fast)) << i;   // compact
    ASSERT_TRUE(SameLabels(FrameLabelsFromJson(tree.dump(4)), fast)) << i;  // indented
    // Keys in another order (sorted) and an extra key: nlohmann's reader.
    nlohmann::json sorted = nlohmann::json::parse(text);
    sorted["extra"] = {1, 2, 3};
    ASSERT_TRUE(SameLabels(FrameLabelsFromJson(sorted.dump(1)), fast)) << i;
  }
}

TEST(LabelsJsonTest, MutatedTextIsRejectedOrReadLikeNlohmann) {
  std::mt19937_64 rng(13);
  const std::string alphabet = "0123456789.eE+-,:[]{}\"\\ \t\nntrueflsx\x01\x80";
  int rejected = 0;
  for (int i = 0; i < 3000; ++i) {
    std::mt19937_64 labels_rng(i / 100);
    std::string text = FrameLabelsToJson(AnyLabels(labels_rng));
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % text.size();
      switch (rng() % 3) {
        case 0:
          text[at] = alphabet[rng() % alphabet.size()];
          break;
        case 1:
          text.erase(at, 1);
          break;
        default:
          text.insert(at, 1, alphabet[rng() % alphabet.size()]);
      }
    }
    bool fast_ok = true, general_ok = true;
    FrameLabels fast, general;
    try {
      fast = FrameLabelsFromJson(text);
    } catch (const std::invalid_argument&) {
      fast_ok = false;
    }
    try {
      general = FrameLabelsFromJson(kBom + text);
    } catch (const std::invalid_argument&) {
      general_ok = false;
    }
    ASSERT_EQ(fast_ok, general_ok) << i << "\n" << text;
    if (fast_ok) {
      ASSERT_TRUE(SameLabels(fast, general)) << i << "\n" << text;
    } else {
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 1000);
  EXPECT_LT(rejected, 3000);
}

TEST(LabelsJsonTest, TruncatedTextIsRejected) {
  std::mt19937_64 rng(17);
  FrameLabels labels = AnyLabels(rng);
  while (labels.cars.empty()) labels = AnyLabels(rng);
  const std::string text = FrameLabelsToJson(labels);
  for (std::size_t n = 0; n + 1 < text.size(); n += 1 + n / 50) {
    EXPECT_THROW(FrameLabelsFromJson(text.substr(0, n)), std::invalid_argument) << n;
  }
  EXPECT_THROW(FrameLabelsFromJson(text + "x"), std::invalid_argument);
  EXPECT_THROW(FrameLabelsFromJson(text + "{}"), std::invalid_argument);
  EXPECT_NO_THROW(FrameLabelsFromJson(text + " \n"));
}

TEST(LabelsJsonTest, ReadsHandWrittenVariants) {
  const std::string text = FrameLabelsToJson(FrameLabels{});
  Json j = Json::parse(text);
  j["time_s"] = 2;  // an integer where a double is written
  j["frame"] = -3;
  j.erase("scene");  // optional
  const FrameLabels labels = FrameLabelsFromJson(j.dump());
  EXPECT_EQ(labels.time_s, 2.0);
  EXPECT_EQ(labels.frame, -3);
  EXPECT_EQ(labels.scene, "");
  EXPECT_EQ(labels.split, "");
}

TEST(LabelsJsonTest, ErrorsNameTheKey) {
  const auto message = [](const std::string& text) -> std::string {
    try {
      FrameLabelsFromJson(text);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message("{\"frame\": 1}").find("'time_s'"), std::string::npos);
  EXPECT_NE(message("{").find("labels.json"), std::string::npos);
  FrameLabels labels;
  labels.cars.resize(1);
  Json j = Json::parse(FrameLabelsToJson(labels));
  j["cars"][0].erase("distance_m");
  EXPECT_NE(message(j.dump()).find("'distance_m'"), std::string::npos);
  j = Json::parse(FrameLabelsToJson(labels));
  j["cars"][0]["occluders"][3] = "car:";
  EXPECT_NE(message(j.dump()).find("occluder 'car:'"), std::string::npos);
  j["cars"][0]["occluders"][3] = "car:99999999999";
  EXPECT_NE(message(j.dump()).find("occluder 'car:99999999999'"), std::string::npos);
  j["cars"][0]["occluders"][3] = "wall";
  EXPECT_NE(message(j.dump()).find("occluder 'wall'"), std::string::npos);
  // Integers must be integers in range (fuzzing: a seed of 2.2e26 was converted with undefined
  // behaviour); the general reader is the one that sees such files.
  j = Json::parse(FrameLabelsToJson(labels));
  j["seed"] = 2.2e26;
  EXPECT_NE(message(j.dump()).find("'seed' must be an integer"), std::string::npos);
  j["seed"] = -1;
  EXPECT_NE(message(j.dump()).find("'seed' must be an integer"), std::string::npos);
  j = Json::parse(FrameLabelsToJson(labels));
  j["cars"][0]["id"] = 1e10;
  EXPECT_NE(message(j.dump()).find("'id' must be an integer"), std::string::npos);
  j["cars"][0]["id"] = 4294967296;
  EXPECT_NE(message(j.dump()).find("'id' must be an integer"), std::string::npos);
}

TEST(LabelsJsonTest, EscapesStringsLikeNlohmann) {
  FrameLabels labels;
  labels.scene = "q\"b\\s/\b\f\n\r\t\x01\x1f\x7f caf\xc3\xa9";
  labels.split = "train";
  const std::string text = FrameLabelsToJson(labels);
  EXPECT_NE(text.find(R"("scene": "q\"b\\s/\b\f\n\r\t\u0001\u001f)"), std::string::npos);
  EXPECT_EQ(text, ReferenceToJson(labels));
  const FrameLabels back = FrameLabelsFromJson(text);
  EXPECT_EQ(back.scene, labels.scene);
  EXPECT_EQ(back.split, "train");
  labels.scene = "bad \xc3";
  EXPECT_THROW(FrameLabelsToJson(labels), std::invalid_argument);
  labels.scene = "surrogate \xed\xa0\x80";
  EXPECT_THROW(FrameLabelsToJson(labels), std::invalid_argument);
}

TEST(LabelsJsonTest, NonFiniteValuesAreWrittenAsNullAndRejectedOnReading) {
  FrameLabels labels;
  labels.time_s = std::numeric_limits<double>::quiet_NaN();
  labels.camera.dist = {std::numeric_limits<double>::infinity()};
  const std::string text = FrameLabelsToJson(labels);
  EXPECT_TRUE(SameTree(Json::parse(text), Json::parse(ReferenceToJson(labels))));
  EXPECT_NE(text.find("\"time_s\": null"), std::string::npos);
  EXPECT_THROW(FrameLabelsFromJson(text), std::invalid_argument);
}

}  // namespace
}  // namespace sparksim
