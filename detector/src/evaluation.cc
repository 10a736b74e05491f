#include "sparksim/detector/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <tuple>
#include <vector>

namespace sparksim {
namespace {

// KITTI (kitti_object_eval_python/eval.py).
constexpr int kKittiSamplePoints = 41;        // N_SAMPLE_PTS
constexpr double kKittiNoDetection = -1.0e7;  // compute_statistics_jit's NO_DETECTION
struct DifficultyLimits {
  double min_height_px;
  int max_occlusion;
  double max_truncation;
};
// clean_data's MIN_HEIGHT, MAX_OCCLUSION, MAX_TRUNCATION for easy, moderate, hard.
constexpr std::array<DifficultyLimits, 3> kDifficultyLimits = {{
    {40.0, 0, 0.15},
    {25.0, 1, 0.30},
    {25.0, 2, 0.50},
}};

// nuScenes (detection/algo.py, detection/data_classes.py, detection/config.json).
constexpr int kRecallPoints = 101;  // DetectionMetricData.nelem
constexpr double kMinRecall = 0.1;
constexpr double kMinPrecision = 0.1;
// round(100 * min_recall) + 1: calc_ap and calc_tp leave out the bins up to min_recall.
constexpr int kFirstRecallIndex = 11;

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Boxes.

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

bool FiniteBox(const EvalBox& b) {
  return b.location.allFinite() && std::isfinite(b.length) && std::isfinite(b.width) &&
         std::isfinite(b.height) && std::isfinite(b.rotation_y);
}

bool FiniteDetection(const EvalDetection& d) { return FiniteBox(d.box) && std::isfinite(d.score); }

// (b - a) x (p - a): > 0 when p lies left of the directed line a -> b.
double Cross(const Vec2& a, const Vec2& b, const Vec2& p) {
  return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

// The BEV footprint's corners in (camera x, camera z), counter-clockwise (positive shoelace
// area), relative to (ox, oz). The devkit's rbbox_to_corners mapping:
// (x, z) + [[cos, sin], [-sin, cos]] (u, v), u along the length, v along the width.
std::array<Vec2, 4> BevCorners(const EvalBox& b, double ox, double oz) {
  const double c = std::cos(b.rotation_y);
  const double s = std::sin(b.rotation_y);
  const double cx = b.location.x() - ox;
  const double cz = b.location.z() - oz;
  const double hl = 0.5 * b.length;
  const double hw = 0.5 * b.width;
  const std::array<Vec2, 4> local = {{{-hl, -hw}, {hl, -hw}, {hl, hw}, {-hl, hw}}};
  std::array<Vec2, 4> corners;
  for (int i = 0; i < 4; ++i) {
    corners[i] = {c * local[i].x + s * local[i].y + cx, -s * local[i].x + c * local[i].y + cz};
  }
  return corners;
}

// Area of the intersection of two convex counter-clockwise quadrilaterals: Sutherland-Hodgman
// clipping of `subject` by each edge of `clip`, in double precision.
double ConvexIntersectionArea(const std::array<Vec2, 4>& subject, const std::array<Vec2, 4>& clip) {
  // Clipping a convex n-gon by a half-plane adds at most one vertex: 4 + 4 suffices, with room
  // for the repeated vertices that touching edges produce.
  constexpr int kMaxVertices = 32;
  std::array<Vec2, kMaxVertices> poly;
  std::array<Vec2, kMaxVertices> next;
  int n = 4;
  std::copy(subject.begin(), subject.end(), poly.begin());
  for (int e = 0; e < 4 && n > 0; ++e) {
    const Vec2& a = clip[e];
    const Vec2& b = clip[(e + 1) % 4];
    int m = 0;
    for (int i = 0; i < n && m + 2 <= kMaxVertices; ++i) {
      const Vec2& prev = poly[(i + n - 1) % n];
      const Vec2& cur = poly[i];
      const double dp = Cross(a, b, prev);
      const double dc = Cross(a, b, cur);
      const bool prev_in = dp >= 0.0;
      const bool cur_in = dc >= 0.0;
      if (prev_in != cur_in) {
        const double t = dp / (dp - dc);
        next[m++] = {prev.x + t * (cur.x - prev.x), prev.y + t * (cur.y - prev.y)};
      }
      if (cur_in) next[m++] = cur;
    }
    n = m;
    std::copy(next.begin(), next.begin() + m, poly.begin());
  }
  if (n < 3) return 0.0;
  double twice_area = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec2& p = poly[i];
    const Vec2& q = poly[(i + 1) % n];
    twice_area += p.x * q.y - q.x * p.y;
  }
  return std::max(0.0, 0.5 * twice_area);
}

double BevCentreDistance(const EvalBox& a, const EvalBox& b) {
  const double dx = b.location.x() - a.location.x();
  const double dz = b.location.z() - a.location.z();
  return std::sqrt(dx * dx + dz * dz);
}

// Python's float modulo (the result takes the sign of the divisor).
double PyMod(double a, double b) {
  double m = std::fmod(a, b);
  if (m != 0.0) {
    if ((b < 0.0) != (m < 0.0)) m += b;
  } else {
    m = std::copysign(0.0, b);
  }
  return m;
}

// nuScenes yaw_diff: |angle_diff(gt, est, 2 pi)|, the smallest angle between the two, [0, pi].
double YawError(double gt, double est) {
  constexpr double kPeriod = 2.0 * kPi;
  double diff = PyMod(gt - est + kPeriod / 2.0, kPeriod) - kPeriod / 2.0;
  if (diff > kPi) diff -= 2.0 * kPi;
  return std::abs(diff);
}

// numpy.median: the middle value, or the mean of the two middle values; 0 when empty.
double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  if (n % 2 == 1) return v[n / 2];
  return (v[n / 2 - 1] + v[n / 2]) / 2.0;
}

// ---------------------------------------------------------------------------------------------
// Frames with their finite detections.

struct FrameData {
  const EvalFrame* frame = nullptr;
  std::vector<int> dets;  // indices of the finite detections, in order
};

std::vector<FrameData> PrepareFrames(const std::vector<EvalFrame>& frames) {
  std::vector<FrameData> out(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    out[f].frame = &frames[f];
    const auto& dets = frames[f].detections;
    for (std::size_t k = 0; k < dets.size(); ++k) {
      if (FiniteDetection(dets[k])) out[f].dets.push_back(static_cast<int>(k));
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// KITTI BEV AP R40.

struct KittiFrame {
  const FrameData* data = nullptr;
  int num_gt = 0;         // the class's ground truths, then the neighbouring class's
  int num_class_gt = 0;   // the class's alone (the first num_class_gt)
  int num_det = 0;
  std::vector<double> overlap;  // [det * num_gt + gt], BEV IoU
  std::vector<double> score;    // per (finite) detection
  const EvalDetection& Det(int j) const { return data->frame->detections[data->dets[j]]; }
};

std::vector<KittiFrame> PrepareKitti(const std::vector<FrameData>& frames) {
  std::vector<KittiFrame> out(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    KittiFrame& k = out[f];
    k.data = &frames[f];
    std::vector<EvalGroundTruth> gts = frames[f].frame->ground_truth;
    k.num_class_gt = static_cast<int>(gts.size());
    const auto& neighbours = frames[f].frame->kitti_neighbours;
    gts.insert(gts.end(), neighbours.begin(), neighbours.end());
    k.num_gt = static_cast<int>(gts.size());
    k.num_det = static_cast<int>(frames[f].dets.size());
    k.overlap.assign(static_cast<std::size_t>(k.num_gt) * k.num_det, 0.0);
    k.score.resize(k.num_det);
    for (int j = 0; j < k.num_det; ++j) {
      const EvalDetection& det = k.Det(j);
      k.score[j] = det.score;
      for (int i = 0; i < k.num_gt; ++i) {
        k.overlap[static_cast<std::size_t>(j) * k.num_gt + i] = BevIou(det.box, gts[i].box);
      }
    }
  }
  return out;
}

// clean_data for one frame (one class): 0 = counted, 1 = ignored (a ground truth of the
// neighbouring class is always ignored: valid_class 0 in the devkit).
void CleanData(const KittiFrame& frame, KittiDifficulty difficulty, std::vector<int>& ignored_gt,
               std::vector<int>& ignored_det, int& num_valid_gt) {
  ignored_gt.assign(frame.num_gt, 1);
  std::fill(ignored_gt.begin(), ignored_gt.begin() + frame.num_class_gt, 0);
  ignored_det.assign(frame.num_det, 0);
  if (difficulty == KittiDifficulty::kNone) {
    num_valid_gt += frame.num_class_gt;
    return;
  }
  const DifficultyLimits& lim = kDifficultyLimits[static_cast<int>(difficulty) - 1];
  const auto& gts = frame.data->frame->ground_truth;
  for (int i = 0; i < frame.num_class_gt; ++i) {
    const EvalGroundTruth& g = gts[i];
    const bool ignore = g.occluded > lim.max_occlusion || g.truncation > lim.max_truncation ||
                        g.box.box2d_height_px <= lim.min_height_px;
    ignored_gt[i] = ignore ? 1 : 0;
    if (!ignore) ++num_valid_gt;
  }
  for (int j = 0; j < frame.num_det; ++j) {
    if (std::abs(frame.Det(j).box.box2d_height_px) < lim.min_height_px) ignored_det[j] = 1;
  }
}

struct KittiCounts {
  int tp = 0;
  int fp = 0;
  int fn = 0;
};

// compute_statistics_jit for metric "bev" (no AOS), with the C++ devkit's DontCare rule. compute_fp = false is the first
// pass (each ground truth takes the unassigned detection with the highest score among those
// with IoU > min_overlap; returns the true positives' scores in tp_scores); compute_fp = true
// counts TP, FP, FN among the detections with score >= thresh (each ground truth takes the
// unassigned detection with the largest overlap, preferring counted detections to ignored ones).
KittiCounts ComputeStatistics(const KittiFrame& frame, const std::vector<int>& ignored_gt,
                              const std::vector<int>& ignored_det, double min_overlap,
                              double thresh, bool compute_fp, std::vector<double>* tp_scores) {
  KittiCounts counts;
  std::vector<char> assigned(frame.num_det, 0);
  std::vector<char> below_threshold(frame.num_det, 0);
  if (compute_fp) {
    for (int j = 0; j < frame.num_det; ++j) below_threshold[j] = frame.score[j] < thresh;
  }
  for (int i = 0; i < frame.num_gt; ++i) {
    int det_idx = -1;
    double valid_detection = kKittiNoDetection;
    bool found = false;
    double max_overlap = 0.0;
    bool assigned_ignored_det = false;
    for (int j = 0; j < frame.num_det; ++j) {
      if (assigned[j] || below_threshold[j]) continue;
      const double overlap = frame.overlap[static_cast<std::size_t>(j) * frame.num_gt + i];
      const double score = frame.score[j];
      if (!compute_fp) {
        if (overlap > min_overlap && score > valid_detection) {
          det_idx = j;
          valid_detection = score;
          found = true;
        }
      } else if (overlap > min_overlap && (overlap > max_overlap || assigned_ignored_det) &&
                 ignored_det[j] == 0) {
        max_overlap = overlap;
        det_idx = j;
        found = true;
        assigned_ignored_det = false;
      } else if (overlap > min_overlap && !found && ignored_det[j] == 1) {
        det_idx = j;
        found = true;
        assigned_ignored_det = true;
      }
    }
    if (!found) {
      if (ignored_gt[i] == 0) ++counts.fn;
    } else if (ignored_gt[i] == 1 || ignored_det[det_idx] == 1) {
      assigned[det_idx] = 1;
    } else {
      ++counts.tp;
      if (tp_scores != nullptr) tp_scores->push_back(frame.score[det_idx]);
      assigned[det_idx] = 1;
    }
  }
  if (compute_fp) {
    for (int j = 0; j < frame.num_det; ++j) {
      if (!assigned[j] && ignored_det[j] == 0 && !below_threshold[j]) ++counts.fp;
    }
    // Unassigned detections on a DontCare region are not false positives (the devkit's nstuff:
    // boxoverlap criterion 0, intersection over the detection's 2D box, > min_overlap).
    for (const std::array<double, 4>& dc : frame.data->frame->kitti_dont_care) {
      for (int j = 0; j < frame.num_det; ++j) {
        if (assigned[j] || ignored_det[j] != 0 || below_threshold[j]) continue;
        const std::array<double, 4>& b = frame.Det(j).box.box2d;
        const double iw = std::min(b[2], dc[2]) - std::max(b[0], dc[0]);
        const double ih = std::min(b[3], dc[3]) - std::max(b[1], dc[1]);
        const double area = (b[2] - b[0]) * (b[3] - b[1]);
        if (iw <= 0.0 || ih <= 0.0 || area <= 0.0) continue;
        if (iw * ih / area > min_overlap) {
          assigned[j] = 1;
          --counts.fp;
        }
      }
    }
  }
  return counts;
}

// get_thresholds: the true positives' scores (descending) at recall steps of 1 / 40.
std::vector<double> GetThresholds(std::vector<double> scores, int num_gt) {
  std::sort(scores.begin(), scores.end(), std::greater<double>());
  std::vector<double> thresholds;
  double current_recall = 0.0;
  const std::size_t n = scores.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double l_recall = static_cast<double>(i + 1) / num_gt;
    const double r_recall = i + 1 < n ? static_cast<double>(i + 2) / num_gt : l_recall;
    if ((r_recall - current_recall) < (current_recall - l_recall) && i + 1 < n) continue;
    thresholds.push_back(scores[i]);
    current_recall += 1.0 / (kKittiSamplePoints - 1.0);
  }
  // At most 41 for any score list (the recall of the last one is <= 1); the devkit's arrays
  // have 41 slots.
  if (thresholds.size() > static_cast<std::size_t>(kKittiSamplePoints)) {
    thresholds.resize(kKittiSamplePoints);
  }
  return thresholds;
}

double KittiAp(const std::vector<KittiFrame>& frames, KittiDifficulty difficulty,
               double min_overlap) {
  std::vector<std::vector<int>> ignored_gt(frames.size());
  std::vector<std::vector<int>> ignored_det(frames.size());
  int num_valid_gt = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    CleanData(frames[f], difficulty, ignored_gt[f], ignored_det[f], num_valid_gt);
  }
  std::vector<double> tp_scores;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    ComputeStatistics(frames[f], ignored_gt[f], ignored_det[f], min_overlap, 0.0, false,
                      &tp_scores);
  }
  // No counted ground truth gives no true positive, hence no threshold and AP 0.
  if (tp_scores.empty() || num_valid_gt == 0) return 0.0;
  const std::vector<double> thresholds = GetThresholds(std::move(tp_scores), num_valid_gt);
  std::array<double, kKittiSamplePoints> precision{};
  for (std::size_t t = 0; t < thresholds.size(); ++t) {
    long tp = 0;
    long fp = 0;
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const KittiCounts c = ComputeStatistics(frames[f], ignored_gt[f], ignored_det[f], min_overlap,
                                              thresholds[t], true, nullptr);
      tp += c.tp;
      fp += c.fp;
    }
    // The devkit divides 0 by 0 here (NaN) when every detection above the threshold went to
    // an ignored ground truth; 0 keeps the mean finite.
    precision[t] = tp + fp > 0 ? static_cast<double>(tp) / static_cast<double>(tp + fp) : 0.0;
  }
  // Envelope: precision[i] = max(precision[i:]).
  for (int i = kKittiSamplePoints - 2; i >= 0; --i) {
    precision[i] = std::max(precision[i], precision[i + 1]);
  }
  // get_mAP_R40: sum(precision[1:41]) / 40 * 100.
  double sum = 0.0;
  for (int i = 1; i < kKittiSamplePoints; ++i) sum = sum + precision[i];
  return sum / (kKittiSamplePoints - 1) * 100.0;
}

// ---------------------------------------------------------------------------------------------
// nuScenes AP, ATE, AOE.

struct DetRef {
  int frame = 0;
  int det = 0;
  double score = 0.0;
};

// All finite detections by score, descending; of equal scores the later input first (later
// frame, then higher detection index), as the nuScenes devkit's accumulate ranks them: it sorts
// (score, input index) pairs ascending and reverses the list.
std::vector<DetRef> SortedDetections(const std::vector<FrameData>& frames) {
  std::vector<DetRef> refs;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    for (const int k : frames[f].dets) {
      refs.push_back({static_cast<int>(f), k, frames[f].frame->detections[k].score});
    }
  }
  std::sort(refs.begin(), refs.end(), [](const DetRef& a, const DetRef& b) {
    if (a.score != b.score) return a.score > b.score;
    return std::tie(a.frame, a.det) > std::tie(b.frame, b.det);
  });
  return refs;
}

struct NuscenesMatch {
  bool tp = false;
  double score = 0.0;
  const EvalBox* gt = nullptr;   // when tp
  const EvalBox* det = nullptr;  // always
};

// accumulate's matching: in score order, each detection takes the nearest untaken ground truth
// of its frame (first on ties) when that distance is < threshold; else it is a FP.
std::vector<NuscenesMatch> GreedyMatch(const std::vector<FrameData>& frames,
                                       const std::vector<DetRef>& sorted, double threshold) {
  std::vector<std::vector<char>> taken(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    taken[f].assign(frames[f].frame->ground_truth.size(), 0);
  }
  std::vector<NuscenesMatch> out;
  out.reserve(sorted.size());
  for (const DetRef& ref : sorted) {
    const EvalFrame& frame = *frames[ref.frame].frame;
    const EvalDetection& det = frame.detections[ref.det];
    double min_dist = std::numeric_limits<double>::infinity();
    int match = -1;
    for (std::size_t g = 0; g < frame.ground_truth.size(); ++g) {
      if (taken[ref.frame][g] || !FiniteBox(frame.ground_truth[g].box)) continue;
      const double d = BevCentreDistance(frame.ground_truth[g].box, det.box);
      if (d < min_dist) {
        min_dist = d;
        match = static_cast<int>(g);
      }
    }
    NuscenesMatch m;
    m.score = det.score;
    m.det = &det.box;
    if (match >= 0 && min_dist < threshold) {
      taken[ref.frame][match] = 1;
      m.tp = true;
      m.gt = &frame.ground_truth[match].box;
    }
    out.push_back(m);
  }
  return out;
}

// DetectionMetricData on the 101-point recall grid.
struct MetricCurve {
  std::array<double, kRecallPoints> precision{};
  std::array<double, kRecallPoints> confidence{};
  std::array<double, kRecallPoints> trans_err{};
  std::array<double, kRecallPoints> orient_err{};
};

// DetectionMetricData.no_predictions(): precision and confidence 0, errors 1.
MetricCurve NoPredictions() {
  MetricCurve c;
  c.trans_err.fill(1.0);
  c.orient_err.fill(1.0);
  return c;
}

// np.interp(x, xp, fp, left, right) for a non-decreasing xp: xp[j] <= x < xp[j + 1] with j the
// last such index (numpy's binary_search_with_guess), the value at xp[j] when x equals it or j
// is the last point, else the line through (xp[j], fp[j]) and (xp[j + 1], fp[j + 1]).
double NpInterp(double x, const std::vector<double>& xp, const std::vector<double>& fp, double left,
                double right) {
  const std::size_t n = xp.size();
  if (std::isnan(x)) return x;
  if (x > xp[n - 1]) return right;
  if (x < xp[0]) return left;
  const std::size_t j =
      static_cast<std::size_t>(std::upper_bound(xp.begin(), xp.end(), x) - xp.begin()) - 1;
  if (j == n - 1 || xp[j] == x) return fp[j];
  const double slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]);
  double r = slope * (x - xp[j]) + fp[j];
  if (std::isnan(r)) {
    r = slope * (x - xp[j + 1]) + fp[j + 1];
    if (std::isnan(r) && fp[j] == fp[j + 1]) r = fp[j];
  }
  return r;
}

// np.linspace(0, 1, 101): i * 0.01, the last point exactly 1.
std::array<double, kRecallPoints> RecallGrid() {
  std::array<double, kRecallPoints> grid{};
  const double step = 1.0 / (kRecallPoints - 1);
  for (int i = 0; i < kRecallPoints; ++i) grid[i] = static_cast<double>(i) * step;
  grid[kRecallPoints - 1] = 1.0;
  return grid;
}

// cummean: the running mean (the errors here are always finite).
std::vector<double> CumMean(const std::vector<double>& x) {
  std::vector<double> out(x.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sum += x[i];
    out[i] = sum / static_cast<double>(i + 1);
  }
  return out;
}

// Resamples a TP error on the grid through the confidence: the running mean of the error in
// score order, interpolated at each grid confidence (np.interp over the reversed arrays).
std::array<double, kRecallPoints> ResampleError(
    const std::vector<double>& errors, const std::vector<double>& tp_conf,
    const std::array<double, kRecallPoints>& confidence) {
  std::vector<double> mean = CumMean(errors);
  std::vector<double> xp(tp_conf.rbegin(), tp_conf.rend());
  std::vector<double> fp(mean.rbegin(), mean.rend());
  std::array<double, kRecallPoints> out{};
  for (int i = 0; i < kRecallPoints; ++i) {
    out[i] = NpInterp(confidence[i], xp, fp, fp.front(), fp.back());
  }
  return out;
}

// accumulate after the matching.
MetricCurve Accumulate(const std::vector<NuscenesMatch>& matches, int npos) {
  if (npos == 0) return NoPredictions();
  std::vector<double> prec;
  std::vector<double> rec;
  std::vector<double> conf;
  std::vector<double> tp_conf;
  std::vector<double> trans;
  std::vector<double> orient;
  double tp = 0.0;
  double fp = 0.0;
  for (const NuscenesMatch& m : matches) {
    if (m.tp) {
      tp += 1.0;
      tp_conf.push_back(m.score);
      trans.push_back(BevCentreDistance(*m.gt, *m.det));
      orient.push_back(YawError(m.gt->rotation_y, m.det->rotation_y));
    } else {
      fp += 1.0;
    }
    prec.push_back(tp / (fp + tp));
    rec.push_back(tp / static_cast<double>(npos));
    conf.push_back(m.score);
  }
  if (tp_conf.empty()) return NoPredictions();
  static const std::array<double, kRecallPoints> kGrid = RecallGrid();
  MetricCurve c;
  for (int i = 0; i < kRecallPoints; ++i) {
    c.precision[i] = NpInterp(kGrid[i], rec, prec, prec.front(), 0.0);
    c.confidence[i] = NpInterp(kGrid[i], rec, conf, conf.front(), 0.0);
  }
  c.trans_err = ResampleError(trans, tp_conf, c.confidence);
  c.orient_err = ResampleError(orient, tp_conf, c.confidence);
  return c;
}

// calc_ap: mean of max(precision - 0.1, 0) over the recall bins above 0.1, / 0.9.
double CalcAp(const MetricCurve& c) {
  double sum = 0.0;
  for (int i = kFirstRecallIndex; i < kRecallPoints; ++i) {
    sum += std::max(c.precision[i] - kMinPrecision, 0.0);
  }
  return sum / (kRecallPoints - kFirstRecallIndex) / (1.0 - kMinPrecision);
}

// DetectionMetricData.max_recall_ind: the last index with a non-zero confidence, else 0.
int MaxRecallIndex(const MetricCurve& c) {
  for (int i = kRecallPoints - 1; i >= 0; --i) {
    if (c.confidence[i] != 0.0) return i;
  }
  return 0;
}

// calc_tp: mean of the error from recall index 11 to max_recall_ind; 1 when that is empty.
double CalcTp(const MetricCurve& c, const std::array<double, kRecallPoints>& err) {
  const int last = MaxRecallIndex(c);
  if (last < kFirstRecallIndex) return 1.0;
  double sum = 0.0;
  for (int i = kFirstRecallIndex; i <= last; ++i) sum += err[i];
  return sum / (last - kFirstRecallIndex + 1);
}

static_assert(kFirstRecallIndex == static_cast<int>(100 * kMinRecall + 0.5) + 1);

// ---------------------------------------------------------------------------------------------
// Bins.

// Degrees in [0, 360) of a heading in radians (any value; NaN stays NaN).
double HeadingDegrees(double heading_rad) {
  double deg = std::fmod(heading_rad * 180.0 / kPi, 360.0);
  if (deg < 0.0) deg += 360.0;
  if (deg >= 360.0) deg -= 360.0;
  return deg;
}

bool InBin(double v, double lo, double hi) { return v >= lo && v < hi; }

}  // namespace

void EvalOptions::Check() const {
  const auto fail = [](const std::string& why) {
    throw std::invalid_argument("EvalOptions: " + why);
  };
  if (!(kitti_iou_threshold >= 0.0 && kitti_iou_threshold < 1.0)) {
    fail("kitti_iou_threshold must be in [0, 1)");
  }
  for (const double t : nuscenes_thresholds_m) {
    if (!(t > 0.0) || !std::isfinite(t)) {
      fail("nuscenes_thresholds_m must be finite and > 0");
    }
  }
  if (!(nuscenes_tp_threshold_m > 0.0) || !std::isfinite(nuscenes_tp_threshold_m)) {
    fail("nuscenes_tp_threshold_m must be finite and > 0");
  }
}

double BevIou(const EvalBox& a, const EvalBox& b) {
  if (!FiniteBox(a) || !FiniteBox(b)) return 0.0;
  if (!(a.length > 0.0 && a.width > 0.0 && b.length > 0.0 && b.width > 0.0)) return 0.0;
  const double area_a = a.length * a.width;
  const double area_b = b.length * b.width;
  if (a.location.x() == b.location.x() && a.location.z() == b.location.z() &&
      a.length == b.length && a.width == b.width && a.rotation_y == b.rotation_y) {
    return 1.0;
  }
  // Circumscribed circles apart: no overlap.
  const double reach = 0.5 * (std::hypot(a.length, a.width) + std::hypot(b.length, b.width));
  if (!(BevCentreDistance(a, b) <= reach)) return 0.0;
  // Relative to a's centre, so boxes 100 m out keep their precision.
  const double ox = a.location.x();
  const double oz = a.location.z();
  const double inter = ConvexIntersectionArea(BevCorners(a, ox, oz), BevCorners(b, ox, oz));
  const double uni = area_a + area_b - inter;
  if (!(uni > 0.0)) return 0.0;
  return std::clamp(inter / uni, 0.0, 1.0);
}

double KittiBevApR40(const std::vector<EvalFrame>& frames, KittiDifficulty difficulty,
                     const EvalOptions& options) {
  options.Check();
  const std::vector<FrameData> data = PrepareFrames(frames);
  const std::vector<KittiFrame> kitti = PrepareKitti(data);
  return KittiAp(kitti, difficulty, options.kitti_iou_threshold);
}

EvalMetrics Evaluate(const std::vector<EvalFrame>& frames, const EvalOptions& options) {
  options.Check();
  EvalMetrics m;
  const std::vector<FrameData> data = PrepareFrames(frames);
  for (const FrameData& f : data) {
    m.num_ground_truth += static_cast<int>(f.frame->ground_truth.size());
    m.num_detections += static_cast<int>(f.dets.size());
    m.num_skipped_detections += static_cast<int>(f.frame->detections.size() - f.dets.size());
    for (const EvalGroundTruth& g : f.frame->ground_truth) {
      if (!FiniteBox(g.box)) ++m.num_invalid_ground_truth;
    }
  }

  const std::vector<KittiFrame> kitti = PrepareKitti(data);
  m.kitti_bev_ap_r40 = KittiAp(kitti, KittiDifficulty::kNone, options.kitti_iou_threshold);
  const std::array<KittiDifficulty, 3> difficulties = {
      KittiDifficulty::kEasy, KittiDifficulty::kModerate, KittiDifficulty::kHard};
  for (int d = 0; d < 3; ++d) {
    m.kitti_bev_ap_r40_difficulty[d] = KittiAp(kitti, difficulties[d], options.kitti_iou_threshold);
  }

  const std::vector<DetRef> sorted = SortedDetections(data);
  double ap_sum = 0.0;
  for (std::size_t t = 0; t < options.nuscenes_thresholds_m.size(); ++t) {
    const MetricCurve curve =
        Accumulate(GreedyMatch(data, sorted, options.nuscenes_thresholds_m[t]), m.num_ground_truth);
    m.nuscenes_ap_per_threshold[t] = 100.0 * CalcAp(curve);
    ap_sum += m.nuscenes_ap_per_threshold[t];
  }
  m.nuscenes_ap = ap_sum / static_cast<double>(options.nuscenes_thresholds_m.size());

  const std::vector<NuscenesMatch> tp_matches =
      GreedyMatch(data, sorted, options.nuscenes_tp_threshold_m);
  const MetricCurve tp_curve = Accumulate(tp_matches, m.num_ground_truth);
  m.ate_m = CalcTp(tp_curve, tp_curve.trans_err);
  m.aoe_rad = CalcTp(tp_curve, tp_curve.orient_err);

  std::vector<double> depth;
  std::vector<double> lateral;
  std::vector<double> yaw;
  for (const NuscenesMatch& match : tp_matches) {
    if (!match.tp) continue;
    depth.push_back(std::abs(match.det->location.z() - match.gt->location.z()));
    lateral.push_back(std::abs(match.det->location.x() - match.gt->location.x()));
    yaw.push_back(YawError(match.gt->rotation_y, match.det->rotation_y));
  }
  m.matched = static_cast<int>(depth.size());
  m.detection_rate = m.num_ground_truth > 0
                         ? static_cast<double>(m.matched) / static_cast<double>(m.num_ground_truth)
                         : 0.0;
  m.median_depth_error_m = Median(std::move(depth));
  m.median_lateral_error_m = Median(std::move(lateral));
  m.median_yaw_error_rad = Median(std::move(yaw));
  return m;
}

std::vector<EvalFrame> SelectFrames(
    const std::vector<EvalFrame>& frames,
    const std::function<bool(const EvalGroundTruth&)>& keep_ground_truth,
    const std::function<bool(const EvalDetection&)>& keep_unmatched_detection,
    const EvalOptions& options) {
  options.Check();
  std::vector<EvalFrame> sub(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const EvalFrame& frame = frames[f];
    sub[f].name = frame.name;
    for (const EvalGroundTruth& g : frame.ground_truth) {
      if (keep_ground_truth(g)) sub[f].ground_truth.push_back(g);
    }
    for (const EvalDetection& det : frame.detections) {
      // The nearest ground truth within the match threshold (the first on ties) decides.
      const EvalGroundTruth* nearest = nullptr;
      double best = options.nuscenes_tp_threshold_m;
      if (FiniteDetection(det)) {
        for (const EvalGroundTruth& g : frame.ground_truth) {
          if (!FiniteBox(g.box)) continue;
          const double d = BevCentreDistance(g.box, det.box);
          if (d < best) {
            best = d;
            nearest = &g;
          }
        }
      }
      if (nearest ? keep_ground_truth(*nearest) : keep_unmatched_detection(det)) {
        sub[f].detections.push_back(det);
      }
    }
  }
  return sub;
}

void GroundTruthPolicy::Check() const {
  if (min_visible < 0 || min_visible > 9) {
    throw std::invalid_argument("ground-truth policy: min_visible must be in 0..9");
  }
}

std::string GroundTruthPolicy::Describe() const {
  if (min_visible == 0) return "all cars in view";
  return "cars with at least " + std::to_string(min_visible) +
         " visible keypoints (the others DontCare)";
}

std::vector<EvalFrame> ApplyGroundTruthPolicy(const std::vector<EvalFrame>& frames,
                                              const GroundTruthPolicy& policy,
                                              const EvalOptions& options) {
  policy.Check();
  if (policy.min_visible == 0) return frames;
  const auto counted = [&](const EvalGroundTruth& g) {
    return g.num_visible >= policy.min_visible;
  };
  std::vector<EvalFrame> out =
      SelectFrames(frames, counted, [](const EvalDetection&) { return true; }, options);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    out[f].kitti_neighbours = frames[f].kitti_neighbours;
    out[f].kitti_dont_care = frames[f].kitti_dont_care;
    for (const EvalGroundTruth& g : frames[f].ground_truth) {
      if (!counted(g)) out[f].kitti_neighbours.push_back(g);
    }
  }
  return out;
}

std::vector<EvalBin> EvaluateBinned(const std::vector<EvalFrame>& frames,
                                    const EvalOptions& options) {
  options.Check();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<EvalBin> bins;
  const auto score_bin = [&](const std::string& dimension, double lo, double hi,
                             const std::function<bool(const EvalGroundTruth&)>& keep_gt,
                             const std::function<bool(const EvalDetection&)>& keep_det) {
    EvalBin bin;
    bin.dimension = dimension;
    bin.lo = lo;
    bin.hi = hi;
    bin.metrics = Evaluate(SelectFrames(frames, keep_gt, keep_det, options), options);
    bins.push_back(std::move(bin));
  };

  // Range, 20 m bins; [120, inf) only when some box lies there.
  bool beyond = false;
  for (const EvalFrame& f : frames) {
    for (const EvalGroundTruth& g : f.ground_truth) beyond = beyond || g.range_m >= 120.0;
    for (const EvalDetection& d : f.detections) beyond = beyond || d.range_m >= 120.0;
  }
  const int num_range_bins = beyond ? 7 : 6;
  for (int b = 0; b < num_range_bins; ++b) {
    const double lo = 20.0 * b;
    const double hi = b < 6 ? lo + 20.0 : kInf;
    score_bin(
        "range_m", lo, hi, [&](const EvalGroundTruth& g) { return InBin(g.range_m, lo, hi); },
        [&](const EvalDetection& d) { return InBin(d.range_m, lo, hi); });
  }

  // Heading, 45 deg bins.
  for (int b = 0; b < 8; ++b) {
    const double lo = 45.0 * b;
    const double hi = lo + 45.0;
    score_bin(
        "heading_deg", lo, hi,
        [&](const EvalGroundTruth& g) { return InBin(HeadingDegrees(g.heading), lo, hi); },
        [&](const EvalDetection& d) { return InBin(HeadingDegrees(d.heading), lo, hi); });
  }

  // Visible keypoints 0..9: a detection matching no ground truth belongs to no bin.
  for (int v = 0; v <= 9; ++v) {
    score_bin(
        "visible_keypoints", v, v + 1, [&](const EvalGroundTruth& g) { return g.num_visible == v; },
        [](const EvalDetection&) { return false; });
  }
  return bins;
}

}  // namespace sparksim
