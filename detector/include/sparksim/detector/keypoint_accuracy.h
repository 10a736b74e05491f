// 2D accuracy of a keypoint source against the labels, before PnP: which cars it found, how
// far its keypoints are from the exact projections, and whether its visibility agrees with the
// labels' occlusion flags. This is what a keypoint network is trained for, so it is reported
// beside the 3D metrics (`sparksim detect` summary.json, `sparksim run` reports).
//
// Matching, per frame: the cars in view (CarLabel::in_view with a non-empty amodal box2d) and
// the keypoint detections, greedily by detection score (ties: detection order), each detection
// to the unmatched car of highest 2D IoU (box2d against the detection's box) if that IoU is at
// least `min_iou`. For a matched car:
//   keypoint error = |uv detected - uv labelled|, px, over the keypoints the labels mark
//                    visible (vis 2), where the position is defined by the image
//   visibility     = (vis_score >= t_vis) == (vis == 2), over the keypoints inside the image
//                    (vis > 0)
// Cars are binned by their distance_m: the bin [lo, hi) holding it (cars outside every bin
// count only in `overall`).
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "sparksim/detector/keypoint_detection.h"
#include "sparksim/geometry/labels.h"

namespace sparksim {

// IoU of two boxes [x1, y1, x2, y2]; 0 when they do not overlap.
double BoxIou(const std::array<double, 4>& a, const std::array<double, 4>& b);

struct KeypointAccuracyOptions {
  double min_iou = 0.5;  // 2D IoU for a detection to count as finding a car, (0, 1]
  double t_vis = 0.5;    // visibility threshold the agreement is measured at, [0, 1]
  // Range bins [lo, hi), m, ascending and non-overlapping.
  std::vector<std::pair<double, double>> bins = {{0, 10},  {10, 20}, {20, 30},  {30, 40},
                                                 {40, 60}, {60, 80}, {80, 100}, {100, 125}};
  void Check() const;  // std::invalid_argument naming the field
};

struct KeypointAccuracyBin {
  double lo = 0.0, hi = 0.0;      // m
  int cars = 0;                   // in view
  int found = 0;                  // matched by a detection
  std::vector<double> errors_px;  // one per visible keypoint of a found car
  int vis_total = 0, vis_agree = 0;

  double recall() const { return cars > 0 ? static_cast<double>(found) / cars : 0.0; }
  double vis_accuracy() const {
    return vis_total > 0 ? static_cast<double>(vis_agree) / vis_total : 0.0;
  }
  // Quantile q in [0, 1] of errors_px (linear interpolation), NaN when empty.
  double ErrorQuantile(double q) const;
  double MeanError() const;  // NaN when empty
  void Merge(const KeypointAccuracyBin& other);
};

struct KeypointAccuracy {
  KeypointAccuracyBin overall;
  std::vector<KeypointAccuracyBin> bins;  // as KeypointAccuracyOptions::bins

  explicit KeypointAccuracy(const KeypointAccuracyOptions& options = {});
  // Adds one frame: its labels and the keypoint source's detections on it.
  void Add(const FrameLabels& labels, const std::vector<KeypointDetection>& detections);
  void Merge(const KeypointAccuracy& other);  // same options
  // {"overall": {...}, "bins": [{"range_m": [lo, hi], "cars", "found", "recall",
  //  "keypoint_error_px": {"median", "mean", "p90", "count"}, "visibility_accuracy"}]}
  std::string ToJson() const;
  // A markdown table: overall, then per bin.
  std::string ToMarkdown() const;

 private:
  KeypointAccuracyOptions options_;
};

}  // namespace sparksim
