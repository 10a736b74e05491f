// The COCO keypoints writer: counts and ids, the pixel-edge offset of boxes and keypoints,
// 0, 0, 0 for keypoints outside, the category's keypoint order and 1-based skeleton, and a
// deterministic file, read back with nlohmann::json.
#include "sparksim/io/coco_format.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sparksim/geometry/keypoints.h"

namespace sparksim {
namespace {

using Json = nlohmann::json;

CarLabel Car(int id, bool in_view, std::array<double, 4> box) {
  CarLabel car;
  car.id = id;
  car.in_view = in_view;
  car.box2d = box;
  return car;
}

FrameLabels TwoCarsAndOneOutOfView() {
  FrameLabels labels;
  labels.camera.width = 640;
  labels.camera.height = 480;
  CarLabel a = Car(1, true, {9.5, 19.5, 109.5, 69.5});
  a.keypoints[0].uv = {20.0, 30.0};
  a.keypoints[0].vis = kVisible;
  a.keypoints[4].uv = {-0.5, 479.25};
  a.keypoints[4].vis = kOccluded;
  a.keypoints[8].uv = {700.0, 10.0};  // outside: 0, 0, 0
  a.keypoints[8].vis = kOutside;
  CarLabel hidden = Car(2, false, {0, 0, 0, 0});
  CarLabel b = Car(3, true, {-0.5, -0.5, 639.5, 479.5});
  for (int k = 0; k < kNumKeypoints; ++k) {
    b.keypoints[k].uv = {10.0 * k, 5.0 * k};
    b.keypoints[k].vis = k % 2 ? kVisible : kOccluded;
  }
  labels.cars = {a, hidden, b};
  return labels;
}

TEST(CocoFormatTest, ImagesAnnotationsAndCategory) {
  CocoKeypointsWriter writer;
  writer.AddImage(7, "images/train/000007.png", TwoCarsAndOneOutOfView());
  FrameLabels empty;  // 1920 x 1080, no cars
  writer.AddImage(3, "images/train/000003.png", empty);
  writer.AddImage(12, "images/train/000012.png", TwoCarsAndOneOutOfView());
  EXPECT_EQ(writer.num_images(), 3);
  EXPECT_EQ(writer.num_annotations(), 4);

  const Json j = Json::parse(writer.ToJson());
  ASSERT_TRUE(j.is_object());
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  // nlohmann::json sorts keys; the writer's order is checked on the text below.
  EXPECT_EQ(keys, (std::vector<std::string>{"annotations", "categories", "images", "info"}));

  const Json& images = j["images"];
  ASSERT_EQ(images.size(), 3u);
  EXPECT_EQ(
      images[0],
      (Json{{"id", 7}, {"file_name", "images/train/000007.png"}, {"width", 640}, {"height", 480}}));
  EXPECT_EQ(images[1]["id"], 3);
  EXPECT_EQ(images[1]["width"], 1920);
  EXPECT_EQ(images[1]["height"], 1080);
  EXPECT_EQ(images[2]["id"], 12);

  const Json& annotations = j["annotations"];
  ASSERT_EQ(annotations.size(), 4u);
  const std::vector<std::int64_t> image_ids = {7, 7, 12, 12};
  for (std::size_t i = 0; i < annotations.size(); ++i) {
    const Json& a = annotations[i];
    EXPECT_EQ(a["id"], i + 1);  // sequential from 1 in insertion order
    EXPECT_EQ(a["image_id"], image_ids[i]);
    EXPECT_EQ(a["category_id"], 1);
    EXPECT_EQ(a["iscrowd"], 0);
    EXPECT_EQ(a["keypoints"].size(), 27u);
  }
  // Car 1: box [9.5, 19.5, 109.5, 69.5] -> x = 10, y = 20, w = 100, h = 50 (pixel edges).
  const Json& a = annotations[0];
  EXPECT_EQ(a["bbox"], (Json{10.0, 20.0, 100.0, 50.0}));
  EXPECT_DOUBLE_EQ(a["area"].get<double>(), 5000.0);
  EXPECT_EQ(a["num_keypoints"], 2);
  std::vector<double> expected(27, 0.0);
  expected[0] = 20.5, expected[1] = 30.5, expected[2] = 2;      // + 0.5 to pixel edges
  expected[12] = 0.0, expected[13] = 479.75, expected[14] = 1;  // the image's left edge
  EXPECT_EQ(a["keypoints"].get<std::vector<double>>(), expected);
  // Keypoints outside are integer zeros.
  for (int i = 24; i < 27; ++i) EXPECT_TRUE(a["keypoints"][i].is_number_integer());
  // Car 3: the whole image, every keypoint labelled.
  const Json& b = annotations[1];
  EXPECT_EQ(b["bbox"], (Json{0.0, 0.0, 640.0, 480.0}));
  EXPECT_EQ(b["num_keypoints"], 9);
  for (int k = 0; k < kNumKeypoints; ++k) {
    EXPECT_DOUBLE_EQ(b["keypoints"][3 * k].get<double>(), 10.0 * k + 0.5);
    EXPECT_DOUBLE_EQ(b["keypoints"][3 * k + 1].get<double>(), 5.0 * k + 0.5);
    EXPECT_EQ(b["keypoints"][3 * k + 2], k % 2 ? 2 : 1);
  }

  const Json& categories = j["categories"];
  ASSERT_EQ(categories.size(), 1u);
  const Json& c = categories[0];
  EXPECT_EQ(c["id"], 1);
  EXPECT_EQ(c["name"], "racecar");
  EXPECT_EQ(c["supercategory"], "vehicle");
  ASSERT_EQ(c["keypoints"].size(), static_cast<std::size_t>(kNumKeypoints));
  EXPECT_EQ(c["keypoints"][0], "wheel_front_left");
  EXPECT_EQ(c["keypoints"][8], "rear_wing_right");
  for (int k = 0; k < kNumKeypoints; ++k)
    EXPECT_EQ(c["keypoints"][k], std::string(kKeypointNames[k]));
  ASSERT_EQ(c["skeleton"].size(), kKeypointSkeleton.size());
  for (std::size_t i = 0; i < kKeypointSkeleton.size(); ++i) {
    EXPECT_EQ(c["skeleton"][i], (Json{kKeypointSkeleton[i][0] + 1, kKeypointSkeleton[i][1] + 1}));
    for (int e : c["skeleton"][i].get<std::vector<int>>()) {
      EXPECT_GE(e, 1);
      EXPECT_LE(e, kNumKeypoints);
    }
  }
  EXPECT_EQ(c["skeleton"][0], (Json{1, 2}));  // the front axle, 1-based
  EXPECT_TRUE(j["info"].contains("description"));
}

TEST(CocoFormatTest, OutputIsDeterministicWithAFixedKeyOrder) {
  const auto make = [] {
    CocoKeypointsWriter writer;
    writer.AddImage(1, "a.png", TwoCarsAndOneOutOfView());
    writer.AddImage(2, "b.png", TwoCarsAndOneOutOfView());
    return writer.ToJson();
  };
  const std::string text = make();
  EXPECT_EQ(text, make());
  EXPECT_LT(text.find("\"info\""), text.find("\"categories\""));
  EXPECT_LT(text.find("\"categories\""), text.find("\"annotations\""));
  EXPECT_LT(text.find("\"annotations\""), text.find("\"images\""));
  const std::size_t first = text.find("{\"id\":1,\"image_id\":1,\"category_id\":1,\"bbox\":");
  EXPECT_NE(first, std::string::npos) << text.substr(0, 400);
  EXPECT_NE(text.find("\"iscrowd\":0,\"keypoints\":["), std::string::npos);
  EXPECT_NE(text.find("{\"id\":1,\"file_name\":\"a.png\",\"width\":640,\"height\":480}"),
            std::string::npos);
  CocoKeypointsWriter writer;
  writer.AddImage(1, "a.png", TwoCarsAndOneOutOfView());
  writer.AddImage(2, "b.png", TwoCarsAndOneOutOfView());
  EXPECT_EQ(Json::parse(writer.ToJson(2)), Json::parse(text));  // indentation only
  // The text is nlohmann's own layout of the same tree, compact and indented.
  using Ordered = nlohmann::ordered_json;
  EXPECT_EQ(Ordered::parse(text).dump(), text);
  EXPECT_EQ(Ordered::parse(text).dump(2), writer.ToJson(2));
}

// A stream hands a large file on in pieces of about a megabyte as the images come: together
// they are the writer's file, ids consecutive, images without cars in view adding no stray
// comma. Adding after Finish is an error.
TEST(CocoFormatTest, StreamWritesTheWritersFileInPieces) {
  CocoKeypointsWriter writer;
  std::vector<std::string> pieces;
  std::size_t pieces_before_finish = 0;
  CocoKeypointsStream stream([&](std::string_view piece) { pieces.emplace_back(piece); });
  FrameLabels empty = TwoCarsAndOneOutOfView();
  empty.cars.clear();
  for (int i = 1; i <= 7000; ++i) {
    const bool without_cars = i > 2048 && i <= 2 * 2048;
    const CocoKeypointsWriter::PreparedImage image =
        writer.Prepare(i, "x.png", without_cars ? empty : TwoCarsAndOneOutOfView());
    stream.Add(image);
    writer.Add(image);
  }
  pieces_before_finish = pieces.size();
  stream.Finish();
  EXPECT_GE(pieces_before_finish, 2u);  // about 2.5 MB of annotations
  for (std::size_t i = 0; i + 1 < pieces_before_finish; ++i) {
    EXPECT_GE(pieces[i].size(), 1u << 20);
    EXPECT_LT(pieces[i].size(), (1u << 20) + 8192);
  }
  std::string streamed;
  for (const std::string& p : pieces) streamed += p;
  const std::string text = writer.ToJson();
  EXPECT_EQ(streamed, text);
  EXPECT_EQ(stream.num_images(), 7000);
  EXPECT_EQ(stream.num_annotations(), writer.num_annotations());
  ASSERT_EQ(writer.num_annotations(), 2 * (7000 - 2048));
  const Json j = Json::parse(text);
  EXPECT_EQ(j, Json::parse(writer.ToJson(2)));
  ASSERT_EQ(j["images"].size(), 7000u);
  for (std::size_t i = 0; i < j["images"].size(); ++i) ASSERT_EQ(j["images"][i]["id"], i + 1);
  ASSERT_EQ(j["annotations"].size(), static_cast<std::size_t>(writer.num_annotations()));
  for (std::size_t i = 0; i < j["annotations"].size(); ++i) {
    ASSERT_EQ(j["annotations"][i]["id"], i + 1);
    ASSERT_EQ(j["annotations"][i]["image_id"], i < 2 * 2048 ? i / 2 + 1 : i / 2 + 2049);
  }
  EXPECT_EQ(nlohmann::ordered_json::parse(text).dump(), text);
  EXPECT_THROW(stream.Add(writer.Prepare(7001, "y.png", empty)), std::logic_error);
  EXPECT_THROW(stream.Finish(), std::logic_error);
}

TEST(CocoFormatTest, EmptyWriterIsAValidFile) {
  const Json j = Json::parse(CocoKeypointsWriter().ToJson(2));
  EXPECT_TRUE(j["images"].is_array());
  EXPECT_TRUE(j["images"].empty());
  EXPECT_TRUE(j["annotations"].empty());
  EXPECT_EQ(j["categories"].size(), 1u);
}

TEST(CocoFormatTest, RepeatedImageIdsAndBadLabelsThrowWithoutSideEffects) {
  CocoKeypointsWriter writer;
  writer.AddImage(5, "a.png", TwoCarsAndOneOutOfView());
  EXPECT_THROW(writer.AddImage(5, "b.png", TwoCarsAndOneOutOfView()), std::invalid_argument);
  FrameLabels bad = TwoCarsAndOneOutOfView();
  bad.cars[2].keypoints[3].uv = {640.0, 10.0};  // visible but past the right edge
  EXPECT_THROW(writer.AddImage(6, "c.png", bad), std::invalid_argument);
  bad = TwoCarsAndOneOutOfView();
  bad.cars[0].box2d = {-1.0, 0, 10, 10};
  EXPECT_THROW(writer.AddImage(6, "c.png", bad), std::invalid_argument);
  EXPECT_EQ(writer.num_images(), 1);
  EXPECT_EQ(writer.num_annotations(), 2);
  writer.AddImage(6, "c.png", TwoCarsAndOneOutOfView());  // id 6 is still free
  EXPECT_EQ(Json::parse(writer.ToJson())["annotations"][2]["id"], 3);
  // Out of order: ids below the largest are checked against all of them.
  writer.AddImage(2, "d.png", TwoCarsAndOneOutOfView());
  EXPECT_THROW(writer.AddImage(5, "e.png", TwoCarsAndOneOutOfView()), std::invalid_argument);
  EXPECT_THROW(writer.AddImage(2, "e.png", TwoCarsAndOneOutOfView()), std::invalid_argument);
  writer.AddImage(9, "f.png", TwoCarsAndOneOutOfView());
  EXPECT_THROW(writer.AddImage(9, "g.png", TwoCarsAndOneOutOfView()), std::invalid_argument);
  writer.AddImage(3, "h.png", TwoCarsAndOneOutOfView());
  EXPECT_EQ(writer.num_images(), 5);
}

TEST(CocoFormatTest, Detectron2OffsetWritesPixelCentres) {
  CocoOptions options;
  options.keypoint_offset_px = 0.0;
  CocoKeypointsWriter writer(options);
  writer.AddImage(1, "a.png", TwoCarsAndOneOutOfView());
  const Json a = Json::parse(writer.ToJson())["annotations"][0];
  EXPECT_EQ(a["keypoints"][0], 20.0);
  EXPECT_EQ(a["keypoints"][1], 30.0);
  EXPECT_EQ(a["bbox"][0], 10.0);  // boxes stay in edge coordinates
  options.keypoint_offset_px = 0.25;
  EXPECT_THROW(CocoKeypointsWriter{options}, std::invalid_argument);
}

}  // namespace
}  // namespace sparksim
