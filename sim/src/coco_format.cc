#include "sparksim/coco_format.h"

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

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

void CocoKeypointsWriter::WriteAnnotation(JsonWriter& w, const Annotation& a,
                                          std::size_t id) const {
  w.BeginObject();
  w.Key("id");
  w.Integer(id);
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
  WriteJson([&](std::string_view piece) { text += piece; }, indent);
  return text;
}

void CocoKeypointsWriter::WriteJson(const std::function<void(std::string_view)>& sink,
                                    int indent) const {
  // One-line files: the images and the annotations (most of the file) are rendered in chunks
  // of images, in parallel, and stand between the text around them (split at markers).
  constexpr std::size_t kChunk = 2048;  // images
  const std::size_t chunks = (images_.size() + kChunk - 1) / kChunk;
  const bool in_chunks = indent < 0 && chunks > 1;
  constexpr std::string_view kMarker = "\x01";
  const auto write_images = [&](JsonWriter& w, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const Image& image = images_[i].image;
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
  };
  const auto write_annotations = [&](JsonWriter& w, std::size_t begin, std::size_t end,
                                     std::size_t id) {
    for (std::size_t i = begin; i < end; ++i) {
      for (const Annotation& a : images_[i].annotations) WriteAnnotation(w, a, id++);
    }
  };
  JsonWriter w(1024 + (in_chunks ? 0 : 100 * images_.size() + 640 * num_annotations_), indent);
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
  if (in_chunks) {
    w.Raw(kMarker);
  } else {
    write_images(w, 0, images_.size());
  }
  w.EndArray();
  w.Key("annotations");
  w.BeginArray();
  if (in_chunks) {
    w.Raw(kMarker);
  } else {
    write_annotations(w, 0, images_.size(), 1);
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
  const std::string all = std::move(w).Finish();
  if (!in_chunks) {
    sink(all);
    return;
  }
  // first_id[c]: the id of chunk c's first annotation.
  std::vector<std::size_t> first_id(chunks + 1, 1);
  for (std::size_t c = 0; c < chunks; ++c) {
    first_id[c + 1] = first_id[c];
    const std::size_t end = std::min(images_.size(), (c + 1) * kChunk);
    for (std::size_t i = c * kChunk; i < end; ++i) first_id[c + 1] += images_[i].annotations.size();
  }
  // Chunks rendered in parallel, handed to the sink in order, "[a,b]" each written without its
  // brackets; a chunk of images without cars in view renders "[]" and adds nothing.
  const auto stream = [&](bool annotations) {
    std::size_t next = 0, delivered = 0;
    bool first = true;
    tbb::parallel_pipeline(
        static_cast<std::size_t>(2 * tbb::this_task_arena::max_concurrency()),
        tbb::make_filter<void, std::size_t>(tbb::filter_mode::serial_in_order,
                                            [&](tbb::flow_control& fc) -> std::size_t {
                                              if (next == chunks) fc.stop();
                                              return next++;
                                            }) &
            tbb::make_filter<std::size_t, std::string>(
                tbb::filter_mode::parallel,
                [&](std::size_t c) {
                  const std::size_t begin = c * kChunk;
                  const std::size_t end = std::min(images_.size(), begin + kChunk);
                  JsonWriter chunk(annotations ? 600 * (first_id[c + 1] - first_id[c]) + 16
                                               : 100 * (end - begin),
                                   -1);
                  chunk.BeginArray();
                  if (annotations) {
                    write_annotations(chunk, begin, end, first_id[c]);
                  } else {
                    write_images(chunk, begin, end);
                  }
                  chunk.EndArray();
                  return std::move(chunk).Finish();
                }) &
            tbb::make_filter<std::string, void>(tbb::filter_mode::serial_in_order,
                                                [&](const std::string& t) {
                                                  ++delivered;
                                                  if (t.size() == 2) return;
                                                  if (!first) sink(",");
                                                  first = false;
                                                  sink(std::string_view(t).substr(1, t.size() - 2));
                                                }));
    // A pipeline cancelled from outside (a failing task beside this one) returns early
    // without an exception: never hand on a truncated file as complete.
    if (delivered != chunks) throw std::runtime_error("COCO: writing was cancelled");
  };
  const std::size_t images_at = all.find(kMarker);
  const std::size_t annotations_at = all.find(kMarker, images_at + kMarker.size());
  const std::string_view text = all;
  sink(text.substr(0, images_at));
  stream(false);
  sink(text.substr(images_at + kMarker.size(), annotations_at - images_at - kMarker.size()));
  stream(true);
  sink(text.substr(annotations_at + kMarker.size()));
}

}  // namespace sparksim
