#include "sparksim/io/coco_format.h"

#include <algorithm>
#include <stdexcept>

#include "sparksim/core/json_writer.h"
#include "sparksim/geometry/keypoints.h"

namespace sparksim {
namespace {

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
  Add(Prepare(image_id, file_name, labels));
}

void CocoKeypointsWriter::Add(PreparedImage prepared) {
  const std::int64_t image_id = prepared.image.id;
  const bool in_order = images_.empty() || image_id > max_image_id_;
  if (!in_order) {
    if (image_ids_.empty()) {
      for (const PreparedImage& i : images_) image_ids_.insert(i.image.id);
    }
    if (image_ids_.count(image_id)) {
      throw std::invalid_argument("COCO: image id " + std::to_string(image_id) + " added twice");
    }
  }
  const std::size_t annotations = prepared.annotations.size();
  images_.push_back(std::move(prepared));  // first: a failure here leaves the writer as it was
  if (!image_ids_.empty()) image_ids_.insert(image_id);  // built (always so when out of order)
  max_image_id_ = std::max(max_image_id_, image_id);
  num_annotations_ += annotations;
}

CocoKeypointsWriter::PreparedImage CocoKeypointsWriter::Prepare(std::int64_t image_id,
                                                                const std::string& file_name,
                                                                const FrameLabels& labels) const {
  const double width = labels.camera.width, height = labels.camera.height;
  if (!(width > 0 && height > 0)) throw std::invalid_argument("COCO: image size must be positive");
  if (!IsValidUtf8(file_name)) throw std::invalid_argument("COCO: file name is not valid UTF-8");
  // Everything is checked before anything is added, so a throw leaves the writer unchanged.
  PreparedImage prepared;
  std::vector<Annotation>& annotations = prepared.annotations;
  for (const CarLabel& car : labels.cars) {
    if (!car.in_view) continue;
    const auto& b = car.box2d;
    // Pixel-edge coordinates: the image spans [0, width] x [0, height].
    const double x = b[0] + 0.5, y = b[1] + 0.5, w = b[2] - b[0], h = b[3] - b[1];
    if (!(x >= 0.0 && y >= 0.0 && w >= 0.0 && h >= 0.0 && x + w <= width && y + h <= height)) {
      throw std::invalid_argument(CarName(image_id, car) + ": box outside the image");
    }
    Annotation& a = annotations.emplace_back();
    a.image_id = image_id;
    a.bbox = {x, y, w, h};
    a.num_keypoints = 0;
    for (int k = 0; k < kNumKeypoints; ++k) {
      const KeypointLabel& kp = car.keypoints[k];
      a.vis[k] = kp.vis;
      a.uv[2 * k] = a.uv[2 * k + 1] = 0.0;
      if (kp.vis == kOutside) continue;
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
      a.uv[2 * k] = kp.uv.x() + options_.keypoint_offset_px;
      a.uv[2 * k + 1] = kp.uv.y() + options_.keypoint_offset_px;
      ++a.num_keypoints;
    }
  }
  prepared.image = {image_id, file_name, labels.camera.width, labels.camera.height};
  return prepared;
}

std::string CocoKeypointsWriter::ToJson(int indent) const {
  std::string text;
  WriteJson([&](std::string_view piece) { text += piece; }, indent);
  return text;
}

void CocoKeypointsWriter::WriteJson(const std::function<void(std::string_view)>& sink,
                                    int indent) const {
  CocoKeypointsStream stream(sink, indent);
  for (const PreparedImage& image : images_) stream.Add(image);
  stream.Finish();
}

namespace {

constexpr std::size_t kFlushBytes = 1 << 20;

}  // namespace

CocoKeypointsStream::CocoKeypointsStream(Sink sink, int indent)
    : sink_(std::move(sink)), w_(kFlushBytes + 8192, indent) {
  JsonWriter& w = w_;
  w.BeginObject();
  w.Key("info");
  w.BeginObject();
  w.Key("description");
  w.PlainString("sparksim synthetic EAV24 racecar keypoints");
  w.Key("version");
  w.PlainString("1.0");
  w.Key("contributor");
  w.PlainString("sparksim");
  w.EndObject();
  w.Key("categories");
  w.BeginArray();
  w.BeginObject();
  w.Key("id");
  w.Integer(1);
  w.Key("name");
  w.PlainString("racecar");
  w.Key("supercategory");
  w.PlainString("vehicle");
  w.Key("keypoints");
  w.BeginArray();
  for (std::string_view name : kKeypointNames) w.PlainString(name);
  w.EndArray();
  w.Key("skeleton");
  w.BeginArray();
  for (const auto& [a, b] : kKeypointSkeleton) {
    w.BeginArray();
    w.Integer(a + 1);
    w.Integer(b + 1);
    w.EndArray();
  }
  w.EndArray();
  w.EndObject();
  w.EndArray();
  w.Key("annotations");
  w.BeginArray();
}

void CocoKeypointsStream::Flush(std::size_t at_least) {
  if (w_.size() >= at_least) sink_(w_.Drain());
}

void CocoKeypointsStream::Add(const CocoKeypointsWriter::PreparedImage& image) {
  if (finished_) throw std::logic_error("CocoKeypointsStream: Add after Finish");
  JsonWriter& w = w_;
  for (const CocoKeypointsWriter::Annotation& a : image.annotations) {
    w.BeginObject();
    w.Key("id");
    w.Integer(next_id_++);
    w.Key("image_id");
    w.Integer(a.image_id);
    w.Key("category_id");
    w.Integer(1);
    w.Key("bbox");
    w.BeginArray();
    for (const double v : a.bbox) w.Double(v);
    w.EndArray();
    w.Key("area");
    w.Double(a.bbox[2] * a.bbox[3]);
    w.Key("iscrowd");
    w.Integer(0);
    w.Key("keypoints");
    w.BeginArray();
    for (int k = 0; k < kNumKeypoints; ++k) {
      if (a.vis[k] == kOutside) {  // 0, 0, 0
        for (int i = 0; i < 3; ++i) w.Integer(0);
        continue;
      }
      w.Double(a.uv[2 * k]);
      w.Double(a.uv[2 * k + 1]);
      w.Integer(a.vis[k]);
    }
    w.EndArray();
    w.Key("num_keypoints");
    w.Integer(a.num_keypoints);
    w.EndObject();
  }
  images_.push_back(image.image);
  Flush(kFlushBytes);
}

void CocoKeypointsStream::Finish() {
  if (finished_) throw std::logic_error("CocoKeypointsStream: Finish twice");
  finished_ = true;
  JsonWriter& w = w_;
  w.EndArray();
  w.Key("images");
  w.BeginArray();
  for (const CocoKeypointsWriter::Image& image : images_) {
    w.BeginObject();
    w.Key("id");
    w.Integer(image.id);
    w.Key("file_name");
    w.String(image.file_name);
    w.Key("width");
    w.Integer(image.width);
    w.Key("height");
    w.Integer(image.height);
    w.EndObject();
    Flush(kFlushBytes);
  }
  w.EndArray();
  w.EndObject();
  Flush(0);
}

}  // namespace sparksim
