// Ultralytics YOLO-pose labels and data.yaml from FrameLabels: pure functions from labels to
// file text (the dataset runner writes the files).
//
// Label file (one per image, `labels/<split>/<stem>.txt` beside `images/<split>/<stem>.<ext>`;
// Ultralytics finds it by replacing the last `/images/` of the image path with `/labels/` and
// the extension with `.txt`). One line per car with `in_view`, in label order, nothing else:
//
//   0 cx cy w h x0 y0 v0 x1 y1 v1 ... x8 y8 v8
//
// - `0`: the class (one class, `racecar`).
// - `cx cy w h`: the amodal box `CarLabel::box2d` (clipped to the image), centre and size.
// - `xk yk vk`: keypoint k in label order (keypoints.h), vk in {0, 1, 2} (labels.h
//   Visibility); a keypoint with vk = 0 is written `0 0 0` (the Ultralytics convention: its
//   coordinates mean nothing and are masked out of the loss).
// - Coordinates are normalised by the image size, over the pixel EDGES: Ultralytics' 0 and 1
//   are the left (top) edge of the first pixel and the right (bottom) edge of the last one.
//   Our pixel (0,0) is the CENTRE of the top-left pixel and the image spans [-0.5, W - 0.5),
//   so  x = (u + 0.5) / W,  y = (v + 0.5) / H,  w = (x2 - x1) / W,  h = (y2 - y1) / H.
// - Numbers have 6 fixed decimals (Ultralytics' habit), so the round-trip error is at most
//   5e-7 of the image size (1e-3 px at 1920 px); visibilities and the class are integers.
// - A car with no keypoint in the image still gets a line (all keypoints `0 0 0`); a frame
//   without cars in view gives an empty text (Ultralytics counts the image as background).
//
// Nothing is clamped: every written coordinate lies in [0, 1] by construction (boxes are
// clipped to the image and keypoints with v > 0 lie inside it, labels.h). Labels breaking
// that (a hand-edited labels.json) make YoloLabelText throw std::invalid_argument naming the
// car, rather than writing a file Ultralytics would reject or silently clip.
//
// Ultralytics' loader (ultralytics/data/utils.py `verify_image_label`, read for this
// writer): a pose label row must have exactly 5 + nkpt * ndim columns (5 + 9 * 3 = 32 here),
// every coordinate must lie in [-0.01, 1.01], the class below the number of names; duplicate
// rows are dropped with a warning. `kpt_shape` must be [nkpt, 2 or 3]; a non-empty `flip_idx`
// must have nkpt entries (ultralytics/data/augment.py), without it horizontal flips are
// disabled.
//
// data.yaml path resolution (ultralytics/data/utils.py `check_det_dataset`, current main):
//   root = `path` if given, else the directory of the YAML file; a relative root that does not
//   exist relative to the CURRENT WORKING DIRECTORY is taken relative to Ultralytics'
//   `datasets_dir` setting (older releases, before ultralytics PR #20607 of 2025, always took a
//   relative `path` relative to `datasets_dir`). It is never relative to the YAML file.
//   `train`/`val`/`test` are then `root / value`. Both `train` and `val` are required (a
//   SyntaxError otherwise), and `names` (or `nc`).
// Hence YoloDataYaml writes the root as given, and callers should pass an absolute path; or
// an empty root, which omits `path` so that current Ultralytics uses the YAML file's own
// directory (a relocatable dataset; releases older than that fallback resolve it against
// `datasets_dir`, so an absolute root is the portable choice).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "sparksim/geometry/keypoints.h"
#include "sparksim/geometry/labels.h"

namespace sparksim {

// One label row, normalised coordinates as written (see above).
struct YoloKeypoint {
  double x = 0.0;
  double y = 0.0;
  int v = kOutside;

  bool operator==(const YoloKeypoint&) const = default;
};

struct YoloLabel {
  int class_id = 0;
  double cx = 0.0, cy = 0.0, w = 0.0, h = 0.0;
  std::array<YoloKeypoint, kNumKeypoints> keypoints;

  bool operator==(const YoloLabel&) const = default;
};

// The row of one car in an image of `width` x `height`, unrounded. Throws
// std::invalid_argument when a coordinate would fall outside [0, 1] (see above).
YoloLabel MakeYoloLabel(const CarLabel& car, int width, int height);

// The label file text: one line per car with `in_view`, each ending in '\n'.
std::string YoloLabelText(const FrameLabels& labels);

// Parses label file text (blank lines are skipped). Strict, for validation: each row must have
// exactly 32 numbers, an integer class >= 0, coordinates finite in [0, 1] and integer
// visibilities in {0, 1, 2}. Throws std::invalid_argument naming the 1-based line.
std::vector<YoloLabel> ParseYoloLabelText(const std::string& text);

// Ultralytics' `flip_idx`, from kKeypointFlipIndex: [1, 0, 3, 2, 4, 6, 5, 8, 7].
std::array<int, kNumKeypoints> YoloFlipIndex();

// data.yaml text:
//   path: "<root>"           (omitted when root is empty: the YAML's directory, see above)
//   train: images/train      (one line per split given, in the order train, val, test)
//   val: images/val
//   test: images/test
//   kpt_shape: [9, 3]
//   flip_idx: [1, 0, 3, 2, 4, 6, 5, 8, 7]
//   names:
//     0: racecar
// `root` is written as a double-quoted YAML string (any path is safe). `splits` may hold
// "train", "val" and "test" (each at most once, any order); Ultralytics requires both train
// and val, so a list without them throws std::invalid_argument, as does any other name.
std::string YoloDataYaml(const std::string& root, const std::vector<std::string>& splits);

}  // namespace sparksim
