// COCO keypoints annotations (one JSON file per split) from FrameLabels: a writer that
// collects images and produces the JSON text, and a stream that writes the same text as the
// images come (the dataset runner's: millions of images in bounded memory).
//
// {"info": {"description", "version", "contributor"},
//  "categories": [{"id": 1, "name": "racecar", "supercategory": "vehicle",
//                  "keypoints": [the 9 names in label order], "skeleton": [[a, b], ...]}],
//  "annotations": [{"id", "image_id", "category_id": 1, "bbox": [x, y, w, h], "area",
//                   "iscrowd": 0, "keypoints": [x0, y0, v0, ..., x8, y8, v8],
//                   "num_keypoints"}],                           one per car with `in_view`
//  "images": [{"id", "file_name", "width", "height"}]}          in AddImage order
//
// - The annotations come before the images so that a stream writes each image's annotations
//   when it comes and keeps only the small image entries to the end. COCO readers
//   (pycocotools, Ultralytics' converter, detectron2) look the four keys up by name.
// - Annotation ids run 1, 2, 3, ... over the whole file in insertion order (image order, then
//   label order); image ids are the caller's (unique, else AddImage throws).
// - bbox: the amodal box `CarLabel::box2d` in COCO's continuous pixel-EDGE coordinates (0 is
//   the left edge of the first pixel, as pycocotools' masks and detectron2 read boxes):
//   x = x1 + 0.5, y = y1 + 0.5, w = x2 - x1, h = y2 - y1 (our pixel (0,0) is the centre of the
//   top-left pixel). area = w * h (the box area; there are no masks).
// - keypoints: 27 numbers, (u + offset, v + offset, vis) per keypoint in label order, vis in
//   {0, 1, 2} (COCO: 0 not labelled, 1 labelled not visible, 2 visible); a keypoint with vis 0
//   is 0, 0, 0. offset = CocoOptions::keypoint_offset_px, 0.5 by default: the same edge
//   coordinates as the box (what Ultralytics' COCO converter assumes: convert_coco divides
//   keypoints and box alike by the image size, without a shift). COCO's evaluation (OKS) does
//   not care as long as truth and detections agree. Beware: detectron2 reads COCO keypoints as
//   pixel INDICES (integer = pixel centre: "keypoint coordinates are integers in [0, H-1 or
//   W-1]") and adds 0.5 on load, so for detectron2 set keypoint_offset_px = 0 (centre
//   coordinates), or its keypoints sit 0.5 px right of and below the truth.
// - num_keypoints: the number of keypoints with vis > 0 (COCO's evaluation ignores
//   annotations with 0).
// - skeleton: kKeypointSkeleton with 1-based keypoint indices (COCO's convention).
// - Deterministic: fixed key order, no dates; numbers are written with full double precision.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "sparksim/core/json_writer.h"
#include "sparksim/geometry/keypoints.h"
#include "sparksim/geometry/labels.h"

namespace sparksim {

struct CocoOptions {
  // Added to keypoint pixel coordinates: 0.5 writes pixel-edge coordinates (like the box), 0
  // pixel-centre coordinates (detectron2's reading). See above.
  double keypoint_offset_px = 0.5;

  // Throws std::invalid_argument unless keypoint_offset_px is 0 or 0.5.
  void Check() const;
};

class CocoKeypointsWriter {
 public:
  explicit CocoKeypointsWriter(const CocoOptions& options = {});

  // Adds an image of labels.camera's size and an annotation for each of its cars with
  // `in_view`. Throws std::invalid_argument on a repeated image_id, or labels whose boxes or
  // keypoints (vis > 0) lie outside the image.
  void AddImage(std::int64_t image_id, const std::string& file_name, const FrameLabels& labels);

  // AddImage in two steps: Prepare (checks and converts the labels; const, so images can be
  // prepared in parallel) and Add (in image order; throws on a repeated image_id).
  struct PreparedImage;
  PreparedImage Prepare(std::int64_t image_id, const std::string& file_name,
                        const FrameLabels& labels) const;
  void Add(PreparedImage image);

  int num_images() const { return static_cast<int>(images_.size()); }
  int num_annotations() const { return static_cast<int>(num_annotations_); }

  // The whole file in nlohmann's dump(indent) layout; indent < 0 writes it compactly. WriteJson
  // hands it to `sink` in pieces, in file order (CocoKeypointsStream).
  std::string ToJson(int indent = -1) const;
  void WriteJson(const std::function<void(std::string_view)>& sink, int indent = -1) const;

 private:
  friend class CocoKeypointsStream;
  struct Image {
    std::int64_t id;
    std::string file_name;
    int width, height;
  };
  struct Annotation {
    std::int64_t image_id;
    std::array<double, 4> bbox;                // x, y, w, h
    std::array<double, 2 * kNumKeypoints> uv;  // with the offset; unused for vis 0
    std::array<int, kNumKeypoints> vis;
    int num_keypoints;
  };

 public:
  struct PreparedImage {
    Image image;
    std::vector<Annotation> annotations;
  };

 private:
  CocoOptions options_;
  std::vector<PreparedImage> images_;  // annotation ids 1, 2, ... in this order
  std::size_t num_annotations_ = 0;
  // Ids added in increasing order are unique by construction; the set of them is built only
  // when an id comes out of order.
  std::int64_t max_image_id_ = 0;
  std::set<std::int64_t> image_ids_;
};

// The file of CocoKeypointsWriter written as the images come: each image's annotations go to
// `sink` when it is added (in pieces of about a megabyte), its entry in "images" at Finish.
// Memory: the image entries (id, file name, size). Image ids are the caller's and are not
// checked here (the dataset runner's are frame + 1, increasing).
class CocoKeypointsStream {
 public:
  using Sink = std::function<void(std::string_view)>;
  // Hands the text before the first annotation to `sink`; indent as in ToJson.
  explicit CocoKeypointsStream(Sink sink, int indent = -1);
  void Add(const CocoKeypointsWriter::PreparedImage& image);
  // The rest of the file. Add or Finish after Finish throws std::logic_error.
  void Finish();
  std::int64_t num_images() const { return static_cast<std::int64_t>(images_.size()); }
  std::int64_t num_annotations() const { return next_id_ - 1; }

 private:
  void Flush(std::size_t at_least);

  Sink sink_;
  JsonWriter w_;
  std::vector<CocoKeypointsWriter::Image> images_;
  std::int64_t next_id_ = 1;
  bool finished_ = false;
};

}  // namespace sparksim
