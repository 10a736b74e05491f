#include "sparksim/coco_format.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <stdexcept>

#include "sparksim/geometry/json_writer.h"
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
  if (image_ids_.count(image_id)) {
    throw std::invalid_argument("COCO: image id " + std::to_string(image_id) + " added twice");
  }
  images_.push_back(std::move(prepared.image));
  image_ids_.insert(image_id);
  annotations_.insert(annotations_.end(), prepared.annotations.begin(), prepared.annotations.end());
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

void CocoKeypointsWriter::WriteAnnotation(JsonWriter& w, std::size_t index) const {
  const Annotation& a = annotations_[index];
  w.BeginObject();
  w.Key("id");
  w.Integer(index + 1);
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

std::string CocoKeypointsWriter::ToJson(int indent) const {
  std::string text;
  for (const std::string_view piece : ToJsonPieces(indent).views) text += piece;
  return text;
}

CocoKeypointsWriter::Pieces CocoKeypointsWriter::ToJsonPieces(int indent) const {
  // One-line files: the annotations (most of the file) are rendered in parallel, in chunks,
  // and stand between the text before and after them (split at a marker).
  constexpr std::size_t kChunk = 4096;
  const std::size_t chunks = (annotations_.size() + kChunk - 1) / kChunk;
  const bool in_chunks = indent < 0 && chunks > 1;
  constexpr std::string_view kMarker = "\x01";
  JsonWriter w(1024 + 100 * images_.size() + (in_chunks ? 0 : 640 * annotations_.size()), indent);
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
  w.Key("images");
  w.BeginArray();
  for (const Image& image : images_) {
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
  }
  w.EndArray();
  w.Key("annotations");
  w.BeginArray();
  std::vector<std::string> texts;
  if (in_chunks) {
    texts.resize(chunks);
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      JsonWriter chunk(600 * kChunk, -1);
      chunk.BeginArray();
      const std::size_t end = std::min(annotations_.size(), (c + 1) * kChunk);
      for (std::size_t i = c * kChunk; i < end; ++i) WriteAnnotation(chunk, i);
      chunk.EndArray();
      texts[c] = std::move(chunk).Finish();  // "[a,b]": written without its brackets
    });
    w.Raw(kMarker);
  } else {
    for (std::size_t i = 0; i < annotations_.size(); ++i) WriteAnnotation(w, i);
  }
  w.EndArray();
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
  w.EndObject();
  Pieces pieces;
  pieces.storage.reserve(chunks + 1);  // no reallocation: the views point into it
  pieces.storage.push_back(std::move(w).Finish());
  const std::string_view all = pieces.storage.front();
  if (!in_chunks) {
    pieces.views.push_back(all);
    return pieces;
  }
  const std::size_t at = all.find(kMarker);
  pieces.views.push_back(all.substr(0, at));
  for (std::size_t c = 0; c < chunks; ++c) {
    pieces.storage.push_back(std::move(texts[c]));
    const std::string_view t = pieces.storage.back();
    if (c > 0) pieces.views.push_back(",");
    pieces.views.push_back(t.substr(1, t.size() - 2));
  }
  pieces.views.push_back(all.substr(at + kMarker.size()));
  return pieces;
}

}  // namespace sparksim
