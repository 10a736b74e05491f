#include "sparksim/detector/evaluation.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sparksim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTol = 1e-9;

// A car footprint in the BEV plane (camera x, z): length along x at rotation_y = 0.
EvalBox Box(double x, double z, double ry = 0.0, double length = 4.0, double width = 2.0) {
  EvalBox b;
  b.location = Eigen::Vector3d(x, 1.5, z);
  b.length = length;
  b.width = width;
  b.height = 1.5;
  b.rotation_y = ry;
  b.box2d_height_px = 50.0;  // counted by every KITTI difficulty
  return b;
}

EvalGroundTruth Gt(const EvalBox& box) {
  EvalGroundTruth g;
  g.box = box;
  g.range_m = std::hypot(box.location.x(), box.location.z());
  return g;
}

EvalDetection Det(const EvalBox& box, double score) {
  EvalDetection d;
  d.box = box;
  d.score = score;
  d.range_m = std::hypot(box.location.x(), box.location.z());
  return d;
}

// n ground truths, 10 a frame, 10 m apart (no two closer than any threshold), each detected
// exactly with a distinct, shuffled score in (0, 1) and a varied rotation.
std::vector<EvalFrame> PerfectFrames(int n) {
  std::vector<EvalFrame> frames;
  for (int k = 0; k < n; ++k) {
    if (k % 10 == 0) {
      frames.emplace_back();
      frames.back().name = "perfect_" + std::to_string(k / 10);
    }
    const EvalBox box = Box(-45.0 + 10.0 * (k % 10), 30.0, 0.1 * k);
    frames.back().ground_truth.push_back(Gt(box));
    frames.back().detections.push_back(Det(box, ((k * 37) % 101 + 1) / 102.0));
  }
  return frames;
}

// ---------------------------------------------------------------------------------------------

TEST(Evaluation, PerfectDetectionsScoreFull) {
  // 50 ground truths, all detected exactly. KITTI: 50 TP scores and 50 counted ground truths;
  // get_thresholds keeps a score when the current recall sample (m / 40) is nearer to the
  // next recall (i + 2) / 50 than ... i.e. m / 40 <= (i + 1.5) / 50: m = 0..39 at i <= 48,
  // plus the last score: 41 thresholds, precision 1 at each -> AP = 40 / 40 * 100 = 100.
  // nuScenes: precision 1 at every recall up to 1 -> AP = 90 * (1 - 0.1) / 90 / 0.9 = 100;
  // every error is 0 -> ATE = AOE = 0.
  const EvalMetrics m = Evaluate(PerfectFrames(50));
  EXPECT_EQ(m.num_ground_truth, 50);
  EXPECT_EQ(m.num_detections, 50);
  EXPECT_NEAR(m.kitti_bev_ap_r40, 100.0, kTol);
  for (const double ap : m.kitti_bev_ap_r40_difficulty) EXPECT_NEAR(ap, 100.0, kTol);
  for (const double ap : m.nuscenes_ap_per_threshold) EXPECT_NEAR(ap, 100.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap, 100.0, kTol);
  EXPECT_NEAR(m.ate_m, 0.0, kTol);
  EXPECT_NEAR(m.aoe_rad, 0.0, kTol);
  EXPECT_DOUBLE_EQ(m.detection_rate, 1.0);
  EXPECT_EQ(m.matched, 50);
  EXPECT_EQ(m.median_depth_error_m, 0.0);
  EXPECT_EQ(m.median_lateral_error_m, 0.0);
  EXPECT_EQ(m.median_yaw_error_rad, 0.0);
  EXPECT_EQ(m.num_skipped_detections, 0);
  EXPECT_EQ(m.num_invalid_ground_truth, 0);
}

TEST(Evaluation, KittiR40WithFewGroundTruthsFollowsTheDevkitThresholds) {
  // n perfect detections of n ground truths: while (i + 1.5) / n >= m / 40 every TP score
  // becomes a threshold, one recall sample apart. n = 5: 5 thresholds, precision[0..4] = 1,
  // the rest 0 -> AP = (precision[1] + ... + precision[4]) / 40 * 100 = 4 / 40 * 100 = 10.
  // n = 40: 40 thresholds -> 39 / 40 * 100 = 97.5. n = 41: m <= 39 at i <= 39 (41 m / 40 -
  // 1.5 <= 39), plus the last score: 41 thresholds -> 100.
  EXPECT_NEAR(KittiBevApR40(PerfectFrames(5), KittiDifficulty::kNone), 10.0, kTol);
  EXPECT_NEAR(KittiBevApR40(PerfectFrames(40), KittiDifficulty::kNone), 97.5, kTol);
  EXPECT_NEAR(KittiBevApR40(PerfectFrames(41), KittiDifficulty::kNone), 100.0, kTol);
  EXPECT_NEAR(KittiBevApR40(PerfectFrames(1), KittiDifficulty::kNone), 0.0, kTol);
}

TEST(Evaluation, KnownPrecisionRecallGivesHandComputedAp) {
  // 10 ground truths; 10 detections by descending score: T T F T T T F T T T (8 exact TPs,
  // 2 FPs 50 m from everything, 2 ground truths missed).
  EvalFrame f;
  for (int k = 0; k < 10; ++k) f.ground_truth.push_back(Gt(Box(-45.0 + 10.0 * k, 30.0)));
  const std::string pattern = "TTFTTTFTTT";
  int next_gt = 0;
  for (int r = 0; r < 10; ++r) {
    const double score = 0.95 - 0.05 * r;
    if (pattern[r] == 'T') {
      f.detections.push_back(Det(f.ground_truth[next_gt++].box, score));
    } else {
      f.detections.push_back(Det(Box(-20.0 + 40.0 * r, 80.0), score));
    }
  }
  const EvalMetrics m = Evaluate({f});

  // KITTI: TP scores = ranks 1 2 4 5 6 8 9 10; num_gt = 10, so l_recall = (i + 1) / 10 is far
  // above the recall sample m / 40 and all 8 become thresholds. At the k-th threshold
  // (TP, FP above it): (1,0) (2,0) (3,1) (4,1) (5,1) (6,2) (7,2) (8,2): precision 1, 1, 3/4,
  // 4/5, 5/6, 3/4, 7/9, 4/5, then 0 for slots 8..40. Envelope max(p[i:]): 1, 1, 5/6, 5/6, 5/6,
  // 4/5, 4/5, 4/5, 0... AP = (1 + 3 * 5/6 + 3 * 4/5) / 40 * 100 = 5.9 / 40 * 100 = 14.75.
  EXPECT_NEAR(m.kitti_bev_ap_r40, 14.75, kTol);

  // nuScenes (the same at every threshold: the TPs are exact, the FPs 50 m away).
  // Cumulative precision 1, 1, 2/3, 3/4, 4/5, 5/6, 5/7, 6/8, 7/9, 8/10 at recall .1 .2 .2 .3
  // .4 .5 .5 .6 .7 .8. np.interp at r = i / 100 (the last index with recall <= r, so a repeated
  // recall takes the value after its FP): r in (.1, .2) -> 1; [.2, .3) from 2/3 to 3/4; [.3, .4)
  // from 3/4 to 4/5; [.4, .5) from 4/5 to 5/6; [.5, .6) from 5/7 to 3/4; [.6, .7) from 3/4 to
  // 7/9; [.7, .8) from 7/9 to 4/5; .8 -> 4/5; > .8 -> 0 (right = 0). Sum over i = 11..100 of
  // the interpolated precision (a decade from p0 to p1 sums to 10 p0 + 4.5 (p1 - p0)):
  //   9 * 1 + (20/3 + 4.5/12) + (7.5 + 4.5/20) + (8 + 4.5/30) + (50/7 + 4.5/28)
  //     + (7.5 + 4.5/36) + (70/9 + 4.5/45) + 0.8 = S,
  // 70 of them (i = 11..80) above 0.1: AP = (S - 7) / 90 / 0.9 = 0.5990495786792...
  const double s = 9.0 + (20.0 / 3.0 + 4.5 / 12.0) + (7.5 + 4.5 / 20.0) + (8.0 + 4.5 / 30.0) +
                   (50.0 / 7.0 + 4.5 / 28.0) + (7.5 + 4.5 / 36.0) + (70.0 / 9.0 + 4.5 / 45.0) + 0.8;
  const double expected = (s - 7.0) / 90.0 / 0.9 * 100.0;
  EXPECT_NEAR(expected, 59.90495786792083, 1e-9);
  for (const double ap : m.nuscenes_ap_per_threshold) EXPECT_NEAR(ap, expected, kTol);
  EXPECT_NEAR(m.nuscenes_ap, expected, kTol);
  EXPECT_NEAR(m.ate_m, 0.0, kTol);
  EXPECT_NEAR(m.aoe_rad, 0.0, kTol);
  EXPECT_DOUBLE_EQ(m.detection_rate, 0.8);
  EXPECT_EQ(m.matched, 8);
}

TEST(Evaluation, BevIouMatchesAnalyticOverlaps) {
  // Two unit squares about one centre, one turned 45 deg: the overlap is the square less four
  // corner triangles with legs 1 - sqrt2/2, area 1 - 2 (1 - sqrt2/2)^2 = 2 sqrt2 - 2; union
  // 2 - (2 sqrt2 - 2) = 4 - 2 sqrt2; IoU = (sqrt2 - 1) / (2 - sqrt2) = 1 / sqrt2.
  const double sqrt2 = std::sqrt(2.0);
  EXPECT_NEAR(BevIou(Box(0, 0, 0, 1, 1), Box(0, 0, 45 * kDeg, 1, 1)), 1.0 / sqrt2, 1e-12);
  EXPECT_NEAR(BevIou(Box(70, 100, 0, 1, 1), Box(70, 100, 45 * kDeg, 1, 1)), 1.0 / sqrt2, 1e-12);
  EXPECT_NEAR(BevIou(Box(70, 100, 10 * kDeg, 1, 1), Box(70, 100, 55 * kDeg, 1, 1)), 1.0 / sqrt2,
              1e-12);

  // 4 x 2 boxes offset by 1 along the length: 3 x 2 = 6 over 8 + 8 - 6 = 10 -> 0.6; offset by
  // (1, 0.5): 3 x 1.5 = 4.5 over 16 - 4.5 = 11.5 -> 9 / 23.
  EXPECT_NEAR(BevIou(Box(0, 0), Box(1, 0)), 0.6, 1e-12);
  EXPECT_NEAR(BevIou(Box(0, 0), Box(1, 0.5)), 9.0 / 23.0, 1e-12);
  EXPECT_NEAR(BevIou(Box(30, 100), Box(31, 100.5)), 9.0 / 23.0, 1e-12);
  // Turned 90 deg about the same centre: a 2 x 2 overlap, 4 / (8 + 8 - 4) = 1 / 3.
  EXPECT_NEAR(BevIou(Box(0, 0), Box(0, 0, 90 * kDeg)), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(BevIou(Box(-40, 100), Box(-40, 100, 90 * kDeg)), 1.0 / 3.0, 1e-12);

  // Footprint convention: R_y(ry) maps the length axis (1, 0, 0) to (cos ry, 0, -sin ry), so
  // at 0.3 rad, 100 m out, a shift of 1 m along (cos, -sin) is along the length: 0.6 again.
  const double a = 0.3;
  EXPECT_NEAR(BevIou(Box(20, 100, a), Box(20 + std::cos(a), 100 - std::sin(a), a)), 0.6, 1e-12);
  // At 90 deg the length lies along z: a 1 m shift in z is along the length (0.6), and the box
  // is the unrotated 2 x 4 one.
  EXPECT_NEAR(BevIou(Box(0, 50, 90 * kDeg), Box(0, 51, 90 * kDeg)), 0.6, 1e-12);
  EXPECT_NEAR(BevIou(Box(0, 50, 90 * kDeg), Box(0, 50, 0, 2, 4)), 1.0, 1e-12);

  // Identical boxes: exactly 1; the same box a turn later: 1 to rounding.
  const EvalBox far = Box(30, 100, 0.7, 4.5, 1.9);
  EXPECT_EQ(BevIou(far, far), 1.0);
  EvalBox turned = far;
  turned.rotation_y += 2 * std::numbers::pi;
  EXPECT_NEAR(BevIou(far, turned), 1.0, 1e-12);
  // Symmetric.
  EXPECT_NEAR(BevIou(Box(0, 0, 0.2), Box(0.7, 0.3, 1.1)),
              BevIou(Box(0.7, 0.3, 1.1), Box(0, 0, 0.2)), 1e-14);
  // Disjoint, degenerate, non-finite: 0.
  EXPECT_EQ(BevIou(Box(0, 0), Box(4.5, 0)), 0.0);
  EXPECT_EQ(BevIou(Box(0, 0), Box(0, 0, 0, 4, 0)), 0.0);
  EXPECT_EQ(BevIou(Box(0, 0), Box(kNaN, 0)), 0.0);
  EXPECT_EQ(BevIou(Box(0, 0, kNaN), Box(0, 0)), 0.0);
}

// The 41 perfect ground truths of PerfectFrames(41) (AP 100 in every difficulty) plus a probe
// frame: one more ground truth that no detection matches counts as a miss (N = 42, 41 TPs:
// get_thresholds keeps m <= 38 at i <= 39 since 42 m / 40 - 1.5 <= 39, plus the last score:
// 40 thresholds, AP = 39 / 40 * 100 = 97.5), an ignored one leaves 100.
constexpr double kOneMiss = 97.5;

std::vector<EvalFrame> WithProbe(const EvalFrame& probe) {
  std::vector<EvalFrame> frames = PerfectFrames(41);
  frames.push_back(probe);
  return frames;
}

TEST(Evaluation, KittiIouOfExactly07IsNotAMatch) {
  // 4.25 x 2 boxes offset by 0.75 along the length: (3.5 x 2) / (8.5 + 8.5 - 7) = 7 / 10.
  EvalFrame probe;
  probe.ground_truth.push_back(Gt(Box(0, 30, 0, 4.25, 2)));
  probe.detections.push_back(Det(Box(0.75, 30, 0, 4.25, 2), 0.001));  // below every TP score
  ASSERT_EQ(BevIou(probe.detections[0].box, probe.ground_truth[0].box), 0.7);
  ASSERT_EQ(BevIou(probe.ground_truth[0].box, probe.detections[0].box), 0.7);
  // Not a match: a miss (the FP lies below every threshold) -> 97.5.
  EXPECT_NEAR(KittiBevApR40(WithProbe(probe), KittiDifficulty::kNone), kOneMiss, kTol);
  // With IoU 0.7 strictly above the threshold it is the 42nd TP: 41 thresholds -> 100.
  EvalOptions loose;
  loose.kitti_iou_threshold = 0.69;
  EXPECT_NEAR(KittiBevApR40(WithProbe(probe), KittiDifficulty::kNone, loose), 100.0, kTol);
  // Offset 0.74: 3.51 / 4.99 = 0.7034 > 0.7, a match.
  probe.detections[0].box.location.x() = 0.74;
  EXPECT_NEAR(KittiBevApR40(WithProbe(probe), KittiDifficulty::kNone), 100.0, kTol);
}

TEST(Evaluation, NuscenesDistanceExactlyAtAThresholdIsNotAMatch) {
  // One ground truth, one detection 0.5 m away (exact in binary): no match at 0.5 m (AP 0, no
  // TP), a single TP at 1, 2, 4 m (precision 1 at every recall: AP 100). Mean 75; ATE 0.5.
  EvalFrame f;
  f.ground_truth.push_back(Gt(Box(10, 30)));
  f.detections.push_back(Det(Box(10.5, 30), 0.8));
  EvalMetrics m = Evaluate({f});
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[0], 0.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[1], 100.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[2], 100.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[3], 100.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap, 75.0, kTol);
  EXPECT_NEAR(m.ate_m, 0.5, kTol);
  EXPECT_EQ(m.matched, 1);

  // 2 m away: a match at 4 m only -> AP 25; no TP at the 2 m TP threshold -> ATE = AOE = 1,
  // nothing matched.
  f.detections[0].box.location.x() = 12.0;
  m = Evaluate({f});
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[2], 0.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[3], 100.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap, 25.0, kTol);
  EXPECT_EQ(m.ate_m, 1.0);
  EXPECT_EQ(m.aoe_rad, 1.0);
  EXPECT_EQ(m.matched, 0);
  EXPECT_EQ(m.detection_rate, 0.0);
}

TEST(Evaluation, NuscenesMatchingIsGreedyByScore) {
  // One ground truth; A (score 0.9) 1.5 m off, B (score 0.5) 0.1 m off.
  EvalFrame f;
  f.ground_truth.push_back(Gt(Box(0, 20)));
  f.detections.push_back(Det(Box(1.5, 20), 0.9));  // A
  f.detections.push_back(Det(Box(0.1, 20), 0.5));  // B
  const EvalMetrics m = Evaluate({f});
  // 0.5 and 1 m: A is no match (FP), then B takes the ground truth: F T, precision 0, 1/2 at
  // recall 0, 1 -> interpolated p(r) = r / 2; AP = sum_{i=11..100} max(i / 200 - 0.1, 0) / 90
  // / 0.9 = (0.005 (5050 - 210) - 80 * 0.1) / 81 = 16.2 / 81 = 0.2.
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[0], 20.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[1], 20.0, kTol);
  // 2 and 4 m: A steals the ground truth from the closer B: T F, precision 1, 1/2 both at
  // recall 1 -> 1 below recall 1 and 1/2 at it: AP = (89 * 0.9 + 0.4) / 81 = 80.5 / 81.
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[2], 100.0 * 80.5 / 81.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[3], 100.0 * 80.5 / 81.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap, (20.0 + 20.0 + 2 * 100.0 * 80.5 / 81.0) / 4.0, kTol);
  // The TP errors are A's: 1.5 m.
  EXPECT_NEAR(m.ate_m, 1.5, kTol);
  EXPECT_NEAR(m.median_lateral_error_m, 1.5, kTol);
  EXPECT_EQ(m.matched, 1);
  EXPECT_DOUBLE_EQ(m.detection_rate, 1.0);
}

TEST(Evaluation, EqualScoresRankTheLaterInputFirstAsTheNuscenesDevkit) {
  // Frame 0's FP and frame 1's TP share score 0.5. The devkit sorts (score, index) ascending
  // and reverses, so the later input, frame 1's TP, comes first: T F, precision 1 below recall
  // 1 and 1/2 at it, AP = (89 * 0.9 + 0.4) / 81 = 80.5 / 81 at every threshold (input order
  // would give F T and 20 %).
  EvalFrame f0;
  f0.detections.push_back(Det(Box(0, 30), 0.5));
  EvalFrame f1;
  f1.ground_truth.push_back(Gt(Box(0, 30)));
  f1.detections.push_back(Det(Box(0, 30), 0.5));
  EXPECT_NEAR(Evaluate({f0, f1}).nuscenes_ap, 100.0 * 80.5 / 81.0, kTol);
  EXPECT_NEAR(Evaluate({f1, f0}).nuscenes_ap, 20.0, kTol);  // the FP is now the later one
  // Within a frame the higher index goes first: detection 1 (0.1 m off) takes the ground truth.
  EvalFrame f;
  f.ground_truth.push_back(Gt(Box(0, 20)));
  f.detections.push_back(Det(Box(1.5, 20), 0.5));
  f.detections.push_back(Det(Box(0.1, 20), 0.5));
  EXPECT_NEAR(Evaluate({f}).ate_m, 0.1, kTol);
}

// The KITTI devkit's class rules for cars: a detection matched to a Van (the neighbouring
// class) and an unmatched detection on a DontCare region are neither TP nor FP; a Van is never
// a miss; nuScenes ignores both.
TEST(Evaluation, KittiVansAndDontCareRegionsExcuseTheirDetections) {
  std::vector<EvalFrame> frames = PerfectFrames(50);  // KITTI AP 100 alone
  for (EvalFrame& f : frames) {
    const EvalBox van = Box(2.0, 60.0, 0.3, 5.0, 2.0);  // 30 m beyond the row of cars
    f.kitti_neighbours.push_back(Gt(van));
    f.detections.push_back(Det(van, 0.995));  // ranked first: as an FP it would cost the most
    EvalBox stray = Box(-30.0, 80.0);         // nothing there in BEV ...
    stray.box2d = {100, 100, 150, 140};       // ... but in the image inside a DontCare region
    f.kitti_dont_care.push_back({90, 95, 170, 150});
    f.detections.push_back(Det(stray, 0.99));
  }
  const EvalMetrics m = Evaluate(frames);
  EXPECT_NEAR(m.kitti_bev_ap_r40, 100.0, kTol);
  for (const double ap : m.kitti_bev_ap_r40_difficulty) EXPECT_NEAR(ap, 100.0, kTol);
  EXPECT_EQ(m.num_ground_truth, 50);  // the vans are not cars for nuScenes
  // Without the rules the 10 extra detections (2 in each of the 5 frames) are the top-ranked
  // false positives: precision 50 / 60 at every recall.
  std::vector<EvalFrame> plain = frames;
  for (EvalFrame& f : plain) {
    f.kitti_neighbours.clear();
    f.kitti_dont_care.clear();
  }
  EXPECT_NEAR(KittiBevApR40(plain, KittiDifficulty::kNone), 100.0 * 50.0 / 60.0, kTol);
  // A detection covering a DontCare region by less than the threshold (10 of its 50 px) is
  // still an FP; the vans stay excused: precision 50 / 55.
  for (EvalFrame& f : frames) f.kitti_dont_care = {{140, 95, 200, 150}};
  EXPECT_NEAR(KittiBevApR40(frames, KittiDifficulty::kNone), 100.0 * 50.0 / 55.0, kTol);
}

TEST(Evaluation, KittiSmallGroundTruthIsIgnoredForEasyOnly) {
  // A 30 px tall ground truth, missed: easy ignores it (30 <= 40: neither TP nor FN, N = 41);
  // moderate and hard count it (30 > 25): a miss.
  EvalFrame probe;
  probe.ground_truth.push_back(Gt(Box(0, 60)));
  probe.ground_truth[0].box.box2d_height_px = 30.0;
  const EvalMetrics m = Evaluate(WithProbe(probe));
  EXPECT_NEAR(m.kitti_bev_ap_r40_difficulty[0], 100.0, kTol);
  EXPECT_NEAR(m.kitti_bev_ap_r40_difficulty[1], kOneMiss, kTol);
  EXPECT_NEAR(m.kitti_bev_ap_r40_difficulty[2], kOneMiss, kTol);
  EXPECT_NEAR(m.kitti_bev_ap_r40, kOneMiss, kTol);
  // Detected by a 50 px detection with the top score: for easy the ignored ground truth takes
  // it, so it is no FP either (a lone FP at the top would give 41/42 * 100, see below).
  probe.detections.push_back(Det(probe.ground_truth[0].box, 0.9999));
  EXPECT_NEAR(KittiBevApR40(WithProbe(probe), KittiDifficulty::kEasy), 100.0, kTol);
  // 42 TPs of 42 for moderate: 41 thresholds -> 100.
  EXPECT_NEAR(KittiBevApR40(WithProbe(probe), KittiDifficulty::kModerate), 100.0, kTol);
}

TEST(Evaluation, KittiSmallDetectionIsIgnoredForModerateAndHard) {
  // A 20 px tall FP with the top score. kNone counts it: at each of the 41 thresholds FP = 1,
  // precision (k + 1) / (k + 2) rises, so the envelope is 41/42 everywhere: AP = 41/42 * 100.
  // Every difficulty ignores it (20 < 25 < 40): 100.
  EvalFrame probe;
  probe.detections.push_back(Det(Box(0, 60), 0.9999));
  probe.detections[0].box.box2d_height_px = 20.0;
  EvalMetrics m = Evaluate(WithProbe(probe));
  EXPECT_NEAR(m.kitti_bev_ap_r40, 100.0 * 41.0 / 42.0, kTol);
  for (const double ap : m.kitti_bev_ap_r40_difficulty) EXPECT_NEAR(ap, 100.0, kTol);

  // A counted (50 px) ground truth found only by that 20 px detection: for moderate the
  // detection is ignored, so it is no TP (nor, as in the devkit, a FN) while the ground truth
  // stays in N: 41 TPs of 42 -> 97.5. kNone: 42 TPs of 42 -> 100.
  probe.ground_truth.push_back(Gt(Box(0, 60)));
  m = Evaluate(WithProbe(probe));
  EXPECT_NEAR(m.kitti_bev_ap_r40, 100.0, kTol);
  EXPECT_NEAR(m.kitti_bev_ap_r40_difficulty[1], kOneMiss, kTol);
  EXPECT_NEAR(m.kitti_bev_ap_r40_difficulty[2], kOneMiss, kTol);

  // A 25 px detection is counted for moderate (25 < 25 is false): a TP -> 100; easy ignores
  // it (25 < 40): 97.5.
  probe.detections[0].box.box2d_height_px = 25.0;
  m = Evaluate(WithProbe(probe));
  EXPECT_NEAR(m.kitti_bev_ap_r40_difficulty[0], kOneMiss, kTol);
  EXPECT_NEAR(m.kitti_bev_ap_r40_difficulty[1], 100.0, kTol);
}

TEST(Evaluation, KittiOcclusionTruncationAndHeightLimits) {
  // A missed ground truth is counted (97.5) unless occluded > max, truncated > max or height
  // <= min for the difficulty: easy (40 px, 0, 0.15), moderate (25 px, 1, 0.30), hard (25 px,
  // 2, 0.50); ignored -> 100.
  struct Probe {
    int occluded;
    double truncation;
    double height_px;
    bool easy_counts, moderate_counts, hard_counts;
  };
  const Probe probes[] = {
      {0, 0.0, 50.0, true, true, true},     {1, 0.0, 50.0, false, true, true},
      {2, 0.0, 50.0, false, false, true},   {3, 0.0, 50.0, false, false, false},
      {0, 0.15, 50.0, true, true, true},    {0, 0.3, 50.0, false, true, true},
      {0, 0.31, 50.0, false, false, true},  {0, 0.5, 50.0, false, false, true},
      {0, 0.51, 50.0, false, false, false}, {0, 0.0, 40.0, false, true, true},
      {0, 0.0, 40.5, true, true, true},     {0, 0.0, 25.0, false, false, false},
  };
  for (const Probe& p : probes) {
    EvalFrame probe;
    probe.ground_truth.push_back(Gt(Box(0, 60)));
    probe.ground_truth[0].occluded = p.occluded;
    probe.ground_truth[0].truncation = p.truncation;
    probe.ground_truth[0].box.box2d_height_px = p.height_px;
    const EvalMetrics m = Evaluate(WithProbe(probe));
    SCOPED_TRACE("occluded " + std::to_string(p.occluded) + " truncation " +
                 std::to_string(p.truncation) + " height " + std::to_string(p.height_px));
    EXPECT_NEAR(m.kitti_bev_ap_r40, kOneMiss, kTol);  // kNone counts everything
    EXPECT_NEAR(m.kitti_bev_ap_r40_difficulty[0], p.easy_counts ? kOneMiss : 100.0, kTol);
    EXPECT_NEAR(m.kitti_bev_ap_r40_difficulty[1], p.moderate_counts ? kOneMiss : 100.0, kTol);
    EXPECT_NEAR(m.kitti_bev_ap_r40_difficulty[2], p.hard_counts ? kOneMiss : 100.0, kTol);
  }
}

TEST(Evaluation, AteAndAoeFollowCalcTp) {
  // 4 ground truths (yaw 0.2); by score: TP 0.9 (0.3 m, 0.1 rad off), TP 0.8 (0.6 m, 0.2 rad),
  // FP 0.75 (far), TP 0.7 (0.9 m, 0.3 rad); the 4th ground truth is missed.
  EvalFrame f;
  for (int k = 0; k < 4; ++k) f.ground_truth.push_back(Gt(Box(-15.0 + 10.0 * k, 30.0, 0.2)));
  f.detections.push_back(Det(Box(-15, 30.3, 0.3), 0.9));
  f.detections.push_back(Det(Box(-5, 30.6, 0.4), 0.8));
  f.detections.push_back(Det(Box(0, 80), 0.75));
  f.detections.push_back(Det(Box(5, 30.9, 0.5), 0.7));
  const EvalMetrics m = Evaluate({f});
  // At 2 m: recall .25 .5 .5 .75, confidence .9 .8 .75 .7. On the grid (right = 0):
  //   conf = .9 for i <= 25; .9 - (r - .25) * .4 for 26..49; .75 at 50 (the value after the
  //   FP); .75 - (r - .5) * .2 for 51..74; .7 at 75; 0 above -> max_recall_ind = 75.
  // Running mean of the translation error in TP order: .3, .45, .6 at confidence .9, .8, .7;
  // interpolated at each grid confidence (left .6 below .7, right .3 above .9):
  //   i 11..25: .3 (15 values, sum 4.5);
  //   i 26..49: .3 + .6 (r - .25) (sum 24 * .3 + .6 * 3.0 = 9.0);
  //   i 50: conf .75 -> .6 - 1.5 * .05 = .525;
  //   i 51..74: .525 + .3 (r - .5) (sum 24 * .525 + .3 * 3.0 = 13.5);
  //   i 75: conf .7 -> .6.
  // ATE = mean over i = 11..75 = (4.5 + 9.0 + .525 + 13.5 + .6) / 65 = 28.125 / 65.
  EXPECT_NEAR(m.ate_m, 28.125 / 65.0, kTol);
  // The orientation errors are a third of those: AOE = 9.375 / 65.
  EXPECT_NEAR(m.aoe_rad, 9.375 / 65.0, kTol);
  // AP at 1, 2, 4 m: precision 1, 1, 2/3, 3/4 at recall .25 .5 .5 .75 -> 1 up to i = 49, 2/3 at
  // 50, 2/3 + (i - 50) / 300 for 51..74, 3/4 at 75, 0 above: sum of max(p - .1, 0) =
  // 39 * .9 + (2/3 - .1) + (24 (2/3 - .1) + 1) + .65 = 50.91666..., AP = that / 81.
  const double ap_near =
      (39 * 0.9 + (2.0 / 3.0 - 0.1) + (24 * (2.0 / 3.0 - 0.1) + 1.0) + 0.65) / 81.0 * 100.0;
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[1], ap_near, kTol);
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[2], ap_near, kTol);
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[3], ap_near, kTol);
  // At 0.5 m only the 0.3 m detection matches: T F F F, precision 1, 1/2, 1/3, 1/4 all at
  // recall .25 -> 1 for i < 25, 1/4 at 25, 0 above: (14 * .9 + .15) / 81.
  EXPECT_NEAR(m.nuscenes_ap_per_threshold[0], (14 * 0.9 + 0.15) / 81.0 * 100.0, kTol);
  // The 2 m matches: depth errors .3 .6 .9 (median .6), lateral 0, yaw .1 .2 .3 (median .2).
  EXPECT_EQ(m.matched, 3);
  EXPECT_DOUBLE_EQ(m.detection_rate, 0.75);
  EXPECT_NEAR(m.median_depth_error_m, 0.6, kTol);
  EXPECT_NEAR(m.median_lateral_error_m, 0.0, kTol);
  EXPECT_NEAR(m.median_yaw_error_rad, 0.2, kTol);
}

TEST(Evaluation, AoeUsesTheSmallestAngle) {
  // 359 deg against 1 deg is 2 deg apart, not 358; so are -179 and 179 deg. A single exact-
  // position TP: the error is the same at every recall, AOE = 2 deg.
  const double pairs[][2] = {{359.0, 1.0}, {1.0, 359.0}, {-179.0, 179.0}, {181.0, -181.0}};
  for (const auto& p : pairs) {
    EvalFrame f;
    f.ground_truth.push_back(Gt(Box(0, 30, p[0] * kDeg)));
    f.detections.push_back(Det(Box(0, 30, p[1] * kDeg), 0.9));
    const EvalMetrics m = Evaluate({f});
    EXPECT_NEAR(m.aoe_rad, 2.0 * kDeg, 1e-12) << p[0] << " vs " << p[1];
    EXPECT_NEAR(m.median_yaw_error_rad, 2.0 * kDeg, 1e-12);
    EXPECT_NEAR(m.ate_m, 0.0, 1e-12);
  }
}

const EvalBin& FindBin(const std::vector<EvalBin>& bins, const std::string& dimension, double lo) {
  for (const EvalBin& b : bins) {
    if (b.dimension == dimension && b.lo == lo) return b;
  }
  ADD_FAILURE() << "no bin " << dimension << " " << lo;
  return bins.front();
}

TEST(Evaluation, EvaluateBinnedPutsBoxesInTheirBins) {
  EvalFrame f;
  f.name = "a";
  auto gt = [&](const EvalBox& box, double range, double heading_deg, int visible) {
    EvalGroundTruth g = Gt(box);
    g.range_m = range;
    g.heading = heading_deg * kDeg;
    g.num_visible = visible;
    f.ground_truth.push_back(g);
  };
  auto det = [&](const EvalBox& box, double score, double range, double heading_deg) {
    EvalDetection d = Det(box, score);
    d.range_m = range;
    d.heading = heading_deg * kDeg;
    f.detections.push_back(d);
  };
  gt(Box(0, 10), 10, 10, 9);         // g0
  gt(Box(10, 37.7), 39, 100, 3);     // g1
  gt(Box(20, 128), 130, 350, 0);     // g2: beyond 120 m
  gt(Box(-10, 50), 51, -22.5, 5);    // g3: heading wraps to 337.5 deg
  det(Box(0, 10), 0.9, 10, 10);      // d0 = g0
  det(Box(10, 38.2), 0.8, 41, 170);  // d1: 0.5 m from g1: binned with g1, not by its own
                                     // estimated range and heading
  det(Box(-30, 70), 0.7, 76, 200);   // d2: 28 m from the nearest ground truth
  EvalFrame empty;
  empty.name = "empty";
  const std::vector<EvalBin> bins = EvaluateBinned({f, empty});
  // 7 range bins (g2 lies beyond 120 m), 8 heading bins, 10 keypoint bins.
  ASSERT_EQ(bins.size(), 7u + 8u + 10u);

  // Range.
  const EvalBin& r0 = FindBin(bins, "range_m", 0);
  EXPECT_EQ(r0.hi, 20.0);
  EXPECT_EQ(r0.metrics.num_ground_truth, 1);
  EXPECT_EQ(r0.metrics.num_detections, 1);
  EXPECT_NEAR(r0.metrics.nuscenes_ap, 100.0, kTol);
  EXPECT_DOUBLE_EQ(r0.metrics.detection_rate, 1.0);
  const EvalBin& r20 = FindBin(bins, "range_m", 20);  // g1 and d1 (estimated at 41 m)
  EXPECT_EQ(r20.metrics.num_ground_truth, 1);
  EXPECT_EQ(r20.metrics.num_detections, 1);
  EXPECT_EQ(r20.metrics.matched, 1);
  EXPECT_NEAR(r20.metrics.ate_m, 0.5, 1e-9);
  EXPECT_EQ(r20.metrics.detection_rate, 1.0);
  const EvalBin& r40 = FindBin(bins, "range_m", 40);  // g3 alone: a miss
  EXPECT_EQ(r40.metrics.num_ground_truth, 1);
  EXPECT_EQ(r40.metrics.num_detections, 0);
  EXPECT_EQ(r40.metrics.matched, 0);
  EXPECT_EQ(FindBin(bins, "range_m", 60).metrics.num_detections, 1);  // d2
  EXPECT_EQ(FindBin(bins, "range_m", 60).metrics.num_ground_truth, 0);
  for (const double lo : {80.0, 100.0}) {
    const EvalMetrics& e = FindBin(bins, "range_m", lo).metrics;
    EXPECT_EQ(e.num_ground_truth + e.num_detections, 0);
    EXPECT_EQ(e.nuscenes_ap, 0.0);
    EXPECT_EQ(e.kitti_bev_ap_r40, 0.0);
    EXPECT_EQ(e.ate_m, 1.0);
    EXPECT_EQ(e.aoe_rad, 1.0);
  }
  const EvalBin& r120 = FindBin(bins, "range_m", 120);
  EXPECT_TRUE(std::isinf(r120.hi));
  EXPECT_EQ(r120.metrics.num_ground_truth, 1);

  // Heading (45 deg bins): g0 d0 | - | g1 d1 | - | d2 (by its own heading) | - | - | g2 g3.
  const int gts[8] = {1, 0, 1, 0, 0, 0, 0, 2};
  const int dets[8] = {1, 0, 1, 0, 1, 0, 0, 0};
  for (int b = 0; b < 8; ++b) {
    const EvalBin& h = FindBin(bins, "heading_deg", 45.0 * b);
    EXPECT_EQ(h.hi, 45.0 * b + 45.0);
    EXPECT_EQ(h.metrics.num_ground_truth, gts[b]) << b;
    EXPECT_EQ(h.metrics.num_detections, dets[b]) << b;
  }

  // Visible keypoints: g2 in 0, g1 + d1 in 3 (d1 is 0.5 m from g1: a TP), g3 in 5, g0 + d0 in
  // 9; d2 has no ground truth within 2 m and is in none.
  int total_dets = 0;
  for (int v = 0; v <= 9; ++v) {
    const EvalBin& k = FindBin(bins, "visible_keypoints", v);
    EXPECT_EQ(k.hi, v + 1.0);
    total_dets += k.metrics.num_detections;
    const int expected_gt = (v == 0 || v == 3 || v == 5 || v == 9) ? 1 : 0;
    EXPECT_EQ(k.metrics.num_ground_truth, expected_gt) << v;
  }
  EXPECT_EQ(total_dets, 2);
  const EvalMetrics& k3 = FindBin(bins, "visible_keypoints", 3).metrics;
  EXPECT_EQ(k3.num_detections, 1);
  EXPECT_EQ(k3.matched, 1);
  EXPECT_NEAR(k3.ate_m, 0.5, 1e-9);
  EXPECT_NEAR(k3.median_depth_error_m, 0.5, 1e-9);
}

TEST(Evaluation, EvaluateBinnedWithoutBoxesGivesEmptyBins) {
  // Nothing beyond 120 m: 6 range bins; every bin has zero ground truth: AP 0, ATE = AOE = 1.
  for (const auto& frames : {std::vector<EvalFrame>{}, std::vector<EvalFrame>(3)}) {
    const std::vector<EvalBin> bins = EvaluateBinned(frames);
    ASSERT_EQ(bins.size(), 6u + 8u + 10u);
    EXPECT_EQ(bins[5].lo, 100.0);
    EXPECT_EQ(bins[5].hi, 120.0);
    for (const EvalBin& b : bins) {
      EXPECT_EQ(b.metrics.num_ground_truth, 0);
      EXPECT_EQ(b.metrics.kitti_bev_ap_r40, 0.0);
      EXPECT_EQ(b.metrics.nuscenes_ap, 0.0);
      EXPECT_EQ(b.metrics.ate_m, 1.0);
      EXPECT_EQ(b.metrics.aoe_rad, 1.0);
      EXPECT_EQ(b.metrics.detection_rate, 0.0);
    }
  }
}

TEST(Evaluation, NoDetectionsOrNoGroundTruthDoNotCrash) {
  const auto expect_empty_scores = [](const EvalMetrics& m) {
    EXPECT_EQ(m.kitti_bev_ap_r40, 0.0);
    for (const double ap : m.kitti_bev_ap_r40_difficulty) EXPECT_EQ(ap, 0.0);
    for (const double ap : m.nuscenes_ap_per_threshold) EXPECT_EQ(ap, 0.0);
    EXPECT_EQ(m.nuscenes_ap, 0.0);
    EXPECT_EQ(m.ate_m, 1.0);
    EXPECT_EQ(m.aoe_rad, 1.0);
    EXPECT_EQ(m.detection_rate, 0.0);
    EXPECT_EQ(m.matched, 0);
  };
  expect_empty_scores(Evaluate({}));
  expect_empty_scores(Evaluate(std::vector<EvalFrame>(2)));

  std::vector<EvalFrame> gt_only = PerfectFrames(3);
  for (EvalFrame& f : gt_only) f.detections.clear();
  EvalMetrics m = Evaluate(gt_only);
  expect_empty_scores(m);
  EXPECT_EQ(m.num_ground_truth, 3);

  std::vector<EvalFrame> det_only = PerfectFrames(3);
  for (EvalFrame& f : det_only) f.ground_truth.clear();
  m = Evaluate(det_only);
  expect_empty_scores(m);
  EXPECT_EQ(m.num_detections, 3);
  EXPECT_EQ(KittiBevApR40(det_only, KittiDifficulty::kModerate), 0.0);
}

TEST(Evaluation, NonFiniteDetectionsAreSkippedAndCounted) {
  // Three broken detections with top scores would be FPs; skipped, the set stays perfect.
  std::vector<EvalFrame> frames = PerfectFrames(50);
  frames[0].detections.push_back(Det(Box(kNaN, 30), 0.9999));
  frames[1].detections.push_back(Det(Box(-45, 30, 0.0), kNaN));
  EvalDetection inf_size = Det(Box(5, 40), 0.9998);
  inf_size.box.length = std::numeric_limits<double>::infinity();
  frames[2].detections.push_back(inf_size);
  const EvalMetrics m = Evaluate(frames);
  EXPECT_EQ(m.num_detections, 50);
  EXPECT_EQ(m.num_skipped_detections, 3);
  EXPECT_NEAR(m.kitti_bev_ap_r40, 100.0, kTol);
  EXPECT_NEAR(m.nuscenes_ap, 100.0, kTol);
  EXPECT_NEAR(m.ate_m, 0.0, kTol);
  EXPECT_EQ(m.matched, 50);
  const std::vector<EvalBin> bins = EvaluateBinned(frames);
  EXPECT_EQ(bins.size(), 24u);
}

TEST(Evaluation, NonFiniteGroundTruthCountsAsAMiss) {
  // 50 perfect detections and a 51st ground truth at NaN: KITTI 50 TPs of 51 -> 40 thresholds
  // (51 m / 40 - 1.5 <= 48 for m <= 38, plus the last): 97.5. nuScenes: precision 1 up to
  // recall 50/51 = 0.9804, 0 at r = .99 and 1: (88 * 0.9) / 81 = 97.78 %. Detection rate 50/51.
  std::vector<EvalFrame> frames = PerfectFrames(50);
  frames[0].ground_truth.push_back(Gt(Box(kNaN, 30)));
  const EvalMetrics m = Evaluate(frames);
  EXPECT_EQ(m.num_ground_truth, 51);
  EXPECT_EQ(m.num_invalid_ground_truth, 1);
  EXPECT_NEAR(m.kitti_bev_ap_r40, 97.5, kTol);
  for (const double ap : m.nuscenes_ap_per_threshold) EXPECT_NEAR(ap, 88 * 0.9 / 81 * 100, kTol);
  EXPECT_NEAR(m.ate_m, 0.0, kTol);
  EXPECT_DOUBLE_EQ(m.detection_rate, 50.0 / 51.0);
}

TEST(Evaluation, OptionsCheckNamesTheField) {
  const auto message = [](const EvalOptions& o) -> std::string {
    try {
      o.Check();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(EvalOptions{}), "");
  EvalOptions o;
  o.kitti_iou_threshold = 1.0;
  EXPECT_NE(message(o).find("kitti_iou_threshold"), std::string::npos);
  o = {};
  o.kitti_iou_threshold = kNaN;
  EXPECT_NE(message(o).find("kitti_iou_threshold"), std::string::npos);
  o = {};
  o.nuscenes_thresholds_m[2] = 0.0;
  EXPECT_NE(message(o).find("nuscenes_thresholds_m"), std::string::npos);
  o = {};
  o.nuscenes_tp_threshold_m = -1.0;
  EXPECT_NE(message(o).find("nuscenes_tp_threshold_m"), std::string::npos);
  EXPECT_THROW(Evaluate({}, o), std::invalid_argument);
  EXPECT_THROW(EvaluateBinned({}, o), std::invalid_argument);
  EXPECT_THROW(KittiBevApR40({}, KittiDifficulty::kNone, o), std::invalid_argument);
}

}  // namespace
}  // namespace sparksim
