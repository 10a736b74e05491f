#include "sparksim/coco_format.h"

#include <stdexcept>

#include "sparksim/geometry/keypoints.h"

namespace sparksim {
namespace {

using Json = nlohmann::ordered_json;

std::string CarName(std::int64_t image_id, const CarLabel& car) {
  return "COCO: image " + std::to_string(image_id) + ", car " + std::to_string(car.id);
}

}  // namespace

void CocoOptions::Check() const {
  if (keypoint_offset_px != 0.0 && keypoint_offset_px != 0.5) {
    throw std::invalid_argument("CocoOptions: keypoint_offset_px must be 0 or 0.5");
  }
}

CocoKeypointsWriter::CocoKeypointsWriter(const CocoOptions& options) : options_(options) {
  options_.Check();
}

void CocoKeypointsWriter::AddImage(std::int64_t image_id, const std::string& file_name,
                                   const FrameLabels& labels) {
  if (image_ids_.count(image_id)) {
    throw std::invalid_argument("COCO: image id " + std::to_string(image_id) + " added twice");
  }
  const double width = labels.camera.width, height = labels.camera.height;
  if (!(width > 0 && height > 0)) throw std::invalid_argument("COCO: image size must be positive");
  // Validate everything before adding anything, so a throw leaves the writer unchanged.
  Json annotations = Json::array();
  for (const CarLabel& car : labels.cars) {
    if (!car.in_view) continue;
    const auto& b = car.box2d;
    // Pixel-edge coordinates: the image spans [0, width] x [0, height].
    const double x = b[0] + 0.5, y = b[1] + 0.5, w = b[2] - b[0], h = b[3] - b[1];
    if (!(x >= 0.0 && y >= 0.0 && w >= 0.0 && h >= 0.0 && x + w <= width && y + h <= height)) {
      throw std::invalid_argument(CarName(image_id, car) + ": box outside the image");
    }
    Json keypoints = Json::array();
    int num_keypoints = 0;
    for (int k = 0; k < kNumKeypoints; ++k) {
      const KeypointLabel& kp = car.keypoints[k];
      if (kp.vis == kOutside) {
        for (int i = 0; i < 3; ++i) keypoints.push_back(0);
        continue;
      }
      if (kp.vis != kOccluded && kp.vis != kVisible) {
        throw std::invalid_argument(CarName(image_id, car) + ": keypoint " +
                                    std::string(kKeypointNames[k]) + " has visibility " +
                                    std::to_string(kp.vis));
      }
      const double u = kp.uv.x() + 0.5, v = kp.uv.y() + 0.5;  // edge coordinates
      if (!(u >= 0.0 && u <= width && v >= 0.0 && v <= height)) {
        throw std::invalid_argument(CarName(image_id, car) + ": keypoint " +
                                    std::string(kKeypointNames[k]) + " outside the image");
      }
      keypoints.push_back(kp.uv.x() + options_.keypoint_offset_px);
      keypoints.push_back(kp.uv.y() + options_.keypoint_offset_px);
      keypoints.push_back(kp.vis);
      ++num_keypoints;
    }
    Json a;
    a["id"] = 0;  // set below
    a["image_id"] = image_id;
    a["category_id"] = 1;
    a["bbox"] = Json::array({x, y, w, h});
    a["area"] = w * h;
    a["iscrowd"] = 0;
    a["keypoints"] = std::move(keypoints);
    a["num_keypoints"] = num_keypoints;
    annotations.push_back(std::move(a));
  }
  Json image;
  image["id"] = image_id;
  image["file_name"] = file_name;
  image["width"] = labels.camera.width;
  image["height"] = labels.camera.height;
  images_.push_back(std::move(image));
  image_ids_.insert(image_id);
  for (Json& a : annotations) {
    a["id"] = static_cast<std::int64_t>(annotations_.size()) + 1;
    annotations_.push_back(std::move(a));
  }
}

std::string CocoKeypointsWriter::ToJson(int indent) const {
  Json category;
  category["id"] = 1;
  category["name"] = "racecar";
  category["supercategory"] = "vehicle";
  Json names = Json::array();
  for (std::string_view name : kKeypointNames) names.push_back(std::string(name));
  category["keypoints"] = std::move(names);
  Json skeleton = Json::array();
  for (const auto& [a, b] : kKeypointSkeleton) skeleton.push_back(Json::array({a + 1, b + 1}));
  category["skeleton"] = std::move(skeleton);

  Json root;
  root["info"] = {{"description", "sparksim synthetic EAV24 racecar keypoints"},
                  {"version", "1.0"},
                  {"contributor", "sparksim"}};
  root["images"] = images_;
  root["annotations"] = annotations_;
  root["categories"] = Json::array({std::move(category)});
  return root.dump(indent);
}

}  // namespace sparksim
