// The evaluator: single-class 3D detection metrics as the paper's Table reports them, following
// the official devkits.
//
// Inputs are plain boxes per frame (EvalFrame): ground truth with the attributes the KITTI
// difficulty filters and the bins need, and scored detections. Boxes live in the camera frame
// (KITTI: bottom-centre location, dims h w l, rotation_y about camera y); the bird's-eye view is
// the camera x-z plane. The same boxes feed both metric families:
//
// KITTI BEV AP R40 (kitti_object_eval_python / the devkit's eval, metric "bev"):
//   - BEV box of a box: centre (x, z), size (l, w), angle rotation_y; corners
//     (x, z) + [[cos, sin], [-sin, cos]] (+-l/2, +-w/2), the devkit's rotate_iou convention
//     (which is the true footprint: R_y maps (a, 0, b) to (cos a + sin b, 0, -sin a + cos b));
//     IoU of the two rotated rectangles, a match needs IoU > 0.7 (strictly);
//   - difficulty filter (KittiDifficulty): ground truth is "ignored" (neither TP nor FN) when
//     occluded > max_occlusion, truncated > max_truncation or 2D box height <= min_height;
//     detections with 2D box height < min_height are ignored (neither TP nor FP); easy,
//     moderate, hard = (40 px, 0, 0.15), (25 px, 1, 0.30), (25 px, 2, 0.50); kNone filters
//     nothing (the default: most of a 120 m range is below KITTI's 25 px);
//   - matching per frame, for each ground truth in order the unassigned detection with the
//     highest score among those with IoU > 0.7 (the devkit's compute_statistics_jit, first
//     pass), giving the scores of the true positives; get_thresholds picks 41 score thresholds
//     from them at recall steps of 1/40; at each threshold the second pass counts TP, FP, FN
//     (each ground truth takes the unassigned detection above the threshold with the largest
//     overlap); precision = TP / (TP + FP), envelope precision[i] = max(precision[i:]), and
//     AP_R40 = 100 * mean of precision[1..40] (recall 0 excluded); the thresholds not reached
//     count as precision 0. As in the devkit, a set with fewer than 41 counted ground truths
//     cannot reach 100: n <= 40 perfect detections of n ground truths give (n - 1) / 40 * 100 %
//     (get_thresholds places one threshold per true positive, one sample point apart);
//   - a precision of 0 / 0 (every detection above a threshold went to an ignored ground truth;
//     NaN in the devkit) counts as 0; no DontCare regions (the simulator has none);
//   - the IoU is exact (double-precision convex clipping about the first box's centre), where
//     the devkit's rotate_iou works in float32; identical boxes give exactly 1, boxes with a
//     non-positive length or width give 0.
//
// nuScenes detection AP and TP errors (nuscenes-devkit detection/algo.py), with our distance:
//   - centre distance in the BEV plane (camera x-z, so the ego's ground plane for a level
//     camera); thresholds 0.5, 1, 2, 4 m, a match needs distance < threshold (strictly);
//   - all detections of all frames sorted by score (descending, stable); each takes the nearest
//     unmatched ground truth of its frame within the threshold (TP) or is a FP. Equal scores
//     keep frame order, then detection index (the devkit's sorted(...)[::-1] would take the
//     later one first);
//   - precision and recall (TP / number of ground truths) interpolated onto 101 recall points
//     (np.interp, right = 0) with no envelope; AP = mean over recall points > 0.1 of
//     max(precision - 0.1, 0) / 0.9; the reported AP is the mean over the four thresholds;
//   - ATE (BEV centre distance, m) and AOE (smallest yaw difference, rad, period 2 pi) at the
//     2 m threshold: the cumulative mean of each error in score order, resampled on the
//     recall grid through the confidence (as the devkit does), averaged from recall index 11
//     to the last index with a non-zero confidence; 1.0 when that range is empty (so scores
//     must be > 0: detections all scored 0 give ATE = AOE = 1, as in the devkit);
//   - no ground truth, or no true positive, is the devkit's no_predictions(): AP 0, ATE = AOE = 1;
//   - no class range cut (the devkit's 50 m for cars would drop most of a 120 m range).
//
// Invalid input: a detection with a non-finite location, size, rotation_y or score is left out
// of every metric and counted in num_skipped_detections; a ground truth with a non-finite box
// still counts (a miss no detection can match) and is counted in num_invalid_ground_truth.
// KittiBevApR40, Evaluate and EvaluateBinned call options.Check() (std::invalid_argument).
//
// Bins (EvaluateBinned): ground truth by its range (camera centre to box centre), relative
// heading and number of visible keypoints; a detection by the bin of the ground truth it lies
// nearest to within 2 m (SelectFrames), and one near no ground truth by its own estimated range
// or heading (in no keypoint bin), so a bin is scored like a smaller dataset. Per bin also: the
// detection rate (ground truths matched within 2 m), and the median depth (camera z), lateral
// (camera x) and yaw errors of those matches (0 when there are none). Headings outside [0, 2 pi)
// are wrapped into it; a NaN range or heading falls in no bin. Every bin is returned, empty ones
// too (zero ground truth: AP 0, ATE = AOE = 1, detection rate 0).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sparksim {

struct EvalBox {
  Eigen::Vector3d location = Eigen::Vector3d::Zero();  // bottom centre, camera frame, m
  double length = 0.0, width = 0.0, height = 0.0;      // m
  double rotation_y = 0.0;                             // rad, KITTI convention
  double box2d_height_px = 0.0;                        // 2D box height (difficulty filters)
  std::array<double, 4> box2d = {0, 0, 0, 0};          // x1 y1 x2 y2 image px (DontCare test)
};

struct EvalGroundTruth {
  EvalBox box;
  double truncation = 0.0;  // 0..1
  int occluded = 0;         // KITTI level 0..3
  double range_m = 0.0;     // camera centre to the 3D box centre
  double heading = 0.0;     // relative heading, rad [0, 2 pi)
  int num_visible = 0;      // visible keypoints (vis == 2)
};

struct EvalDetection {
  EvalBox box;
  double score = 0.0;
  double range_m = 0.0;  // estimated, camera centre to the box centre
  double heading = 0.0;  // estimated relative heading, rad [0, 2 pi)
};

struct EvalFrame {
  std::string name;  // frame id, for reports
  std::vector<EvalGroundTruth> ground_truth;
  std::vector<EvalDetection> detections;
  // KITTI only, as its devkit: ground truths of the neighbouring class (a `Van` for cars), which
  // a detection may match without being a TP or an FP and which are never missed, and the
  // frame's `DontCare` regions (2D boxes): an unmatched detection covering one by more than the
  // IoU threshold (intersection over the detection's 2D box) is not an FP. nuScenes AP, ATE,
  // AOE and the bins use `ground_truth` alone.
  std::vector<EvalGroundTruth> kitti_neighbours;
  std::vector<std::array<double, 4>> kitti_dont_care;
};

enum class KittiDifficulty { kNone, kEasy, kModerate, kHard };

struct EvalOptions {
  double kitti_iou_threshold = 0.7;
  std::array<double, 4> nuscenes_thresholds_m = {0.5, 1.0, 2.0, 4.0};
  double nuscenes_tp_threshold_m = 2.0;  // ATE / AOE and the bins' matches
  void Check() const;                    // std::invalid_argument naming the field
};

struct EvalMetrics {
  int num_ground_truth = 0;
  int num_detections = 0;                                          // evaluated (finite) detections
  double kitti_bev_ap_r40 = 0.0;                                   // %, no difficulty filter
  std::array<double, 3> kitti_bev_ap_r40_difficulty = {0, 0, 0};   // %, easy, moderate, hard
  double nuscenes_ap = 0.0;                                        // %, mean over the thresholds
  std::array<double, 4> nuscenes_ap_per_threshold = {0, 0, 0, 0};  // %
  double ate_m = 1.0;
  double aoe_rad = 1.0;
  // Matches within nuscenes_tp_threshold_m (greedy by score, as above):
  double detection_rate = 0.0;          // matched ground truths / ground truths
  double median_depth_error_m = 0.0;    // |z_det - z_gt|, camera frame
  double median_lateral_error_m = 0.0;  // |x_det - x_gt|
  double median_yaw_error_rad = 0.0;
  int matched = 0;
  int num_skipped_detections = 0;    // non-finite detections, left out of every metric
  int num_invalid_ground_truth = 0;  // non-finite ground truths (counted, never matched)
};

// KITTI BEV AP R40 of the frames with the given difficulty filter, %.
double KittiBevApR40(const std::vector<EvalFrame>& frames, KittiDifficulty difficulty,
                     const EvalOptions& options = {});
// The rotated-rectangle IoU of two boxes' BEV footprints.
double BevIou(const EvalBox& a, const EvalBox& b);

EvalMetrics Evaluate(const std::vector<EvalFrame>& frames, const EvalOptions& options = {});

struct EvalBin {
  std::string dimension;      // "range_m", "heading_deg", "visible_keypoints"
  double lo = 0.0, hi = 0.0;  // [lo, hi)
  EvalMetrics metrics;
};

// Which ground-truth cars an evaluation counts (docs/results.md "Ground-truth policy").
// min_visible 0: every car in view, as the exact labels have them. min_visible N > 0: the cars
// with at least N visible keypoints, as a human-annotated set would have them (SPARK needs 4
// for PnP); the others count neither way, like KITTI's DontCare: a detection whose nearest
// ground truth within nuscenes_tp_threshold_m is one of them is dropped, and for KITTI they
// join `kitti_neighbours` (matched without a TP or an FP, never missed).
struct GroundTruthPolicy {
  int min_visible = 0;
  void Check() const;  // std::invalid_argument naming the field
  // "all cars in view" or "cars with at least N visible keypoints (the others DontCare)".
  std::string Describe() const;
  bool operator==(const GroundTruthPolicy&) const = default;
};
std::vector<EvalFrame> ApplyGroundTruthPolicy(const std::vector<EvalFrame>& frames,
                                              const GroundTruthPolicy& policy,
                                              const EvalOptions& options);

// The frames cut to a subset, for scoring a bin like a smaller dataset: the ground truths
// `keep_ground_truth` accepts; a detection goes with the nearest ground truth of its frame
// within nuscenes_tp_threshold_m (BEV centre distance, the first on ties) and is kept with
// it, and a detection near no ground truth is kept when `keep_unmatched_detection` accepts it
// (its own estimated range or heading). So a car near a bin edge is not split into a miss in
// one bin and a false positive in the next.
std::vector<EvalFrame> SelectFrames(
    const std::vector<EvalFrame>& frames,
    const std::function<bool(const EvalGroundTruth&)>& keep_ground_truth,
    const std::function<bool(const EvalDetection&)>& keep_unmatched_detection,
    const EvalOptions& options = {});

// Range bins [0, 20), [20, 40), ... [100, 120) (and [120, inf) when any box lies beyond),
// heading bins of 45 deg, visible-keypoint bins 0..9.
std::vector<EvalBin> EvaluateBinned(const std::vector<EvalFrame>& frames,
                                    const EvalOptions& options = {});

}  // namespace sparksim
