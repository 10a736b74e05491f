#include "sparksim/detector/keypoint_accuracy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace sparksim {
namespace {

nlohmann::ordered_json Finite(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json BinJson(const KeypointAccuracyBin& b, bool with_range) {
  nlohmann::ordered_json j;
  if (with_range) j["range_m"] = {b.lo, b.hi};
  j["cars"] = b.cars;
  j["found"] = b.found;
  j["recall"] = b.recall();
  j["keypoint_error_px"] = {{"median", Finite(b.ErrorQuantile(0.5))},
                            {"mean", Finite(b.MeanError())},
                            {"p90", Finite(b.ErrorQuantile(0.9))},
                            {"count", b.errors_px.size()}};
  j["visibility_accuracy"] = b.vis_total > 0 ? Finite(b.vis_accuracy()) : nullptr;
  return j;
}

}  // namespace

double BoxIou(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  const double iw = std::min(a[2], b[2]) - std::max(a[0], b[0]);
  const double ih = std::min(a[3], b[3]) - std::max(a[1], b[1]);
  if (iw <= 0.0 || ih <= 0.0) return 0.0;
  const double inter = iw * ih;
  const double area_a = (a[2] - a[0]) * (a[3] - a[1]);
  const double area_b = (b[2] - b[0]) * (b[3] - b[1]);
  return inter / (area_a + area_b - inter);
}

void KeypointAccuracyOptions::Check() const {
  if (!(min_iou > 0.0 && min_iou <= 1.0)) {
    throw std::invalid_argument("KeypointAccuracyOptions::min_iou must be in (0, 1]");
  }
  if (!(t_vis >= 0.0 && t_vis <= 1.0)) {
    throw std::invalid_argument("KeypointAccuracyOptions::t_vis must be in [0, 1]");
  }
  for (std::size_t i = 0; i < bins.size(); ++i) {
    if (!(bins[i].first < bins[i].second) || (i > 0 && bins[i].first < bins[i - 1].second)) {
      throw std::invalid_argument(
          "KeypointAccuracyOptions::bins must be ascending, non-empty and non-overlapping");
    }
  }
}

double KeypointAccuracyBin::ErrorQuantile(double q) const {
  if (errors_px.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> e = errors_px;
  std::sort(e.begin(), e.end());
  const double pos = q * static_cast<double>(e.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(i + 1, e.size() - 1);
  return e[i] + (pos - static_cast<double>(i)) * (e[j] - e[i]);
}

double KeypointAccuracyBin::MeanError() const {
  if (errors_px.empty()) return std::numeric_limits<double>::quiet_NaN();
  return std::accumulate(errors_px.begin(), errors_px.end(), 0.0) /
         static_cast<double>(errors_px.size());
}

void KeypointAccuracyBin::Merge(const KeypointAccuracyBin& o) {
  cars += o.cars;
  found += o.found;
  errors_px.insert(errors_px.end(), o.errors_px.begin(), o.errors_px.end());
  vis_total += o.vis_total;
  vis_agree += o.vis_agree;
}

KeypointAccuracy::KeypointAccuracy(const KeypointAccuracyOptions& options) : options_(options) {
  options_.Check();
  for (const auto& [lo, hi] : options_.bins) {
    KeypointAccuracyBin b;
    b.lo = lo;
    b.hi = hi;
    bins.push_back(b);
  }
  overall.lo = 0.0;
  overall.hi = std::numeric_limits<double>::infinity();
}

void KeypointAccuracy::Add(const FrameLabels& labels,
                           const std::vector<KeypointDetection>& detections) {
  std::vector<const CarLabel*> cars;
  for (const CarLabel& c : labels.cars) {
    if (c.in_view && c.box2d[2] > c.box2d[0] && c.box2d[3] > c.box2d[1]) cars.push_back(&c);
  }
  std::vector<std::size_t> order(detections.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return detections[a].score > detections[b].score;
  });
  std::vector<int> match(cars.size(), -1);
  for (const std::size_t d : order) {
    int best = -1;
    double best_iou = options_.min_iou;
    for (std::size_t c = 0; c < cars.size(); ++c) {
      if (match[c] >= 0) continue;
      const double iou = BoxIou(cars[c]->box2d, detections[d].box);
      if (iou >= best_iou) {
        best_iou = iou;
        best = static_cast<int>(c);
      }
    }
    if (best >= 0) match[best] = static_cast<int>(d);
  }
  for (std::size_t c = 0; c < cars.size(); ++c) {
    KeypointAccuracyBin one;
    one.cars = 1;
    if (match[c] >= 0) {
      const KeypointDetection& det = detections[match[c]];
      one.found = 1;
      for (int k = 0; k < kNumKeypoints; ++k) {
        const KeypointLabel& truth = cars[c]->keypoints[k];
        if (truth.vis == kOutside) continue;
        if (truth.vis == kVisible) one.errors_px.push_back((det.keypoints[k].uv - truth.uv).norm());
        ++one.vis_total;
        one.vis_agree += (det.keypoints[k].vis_score >= options_.t_vis) == (truth.vis == kVisible);
      }
    }
    overall.Merge(one);
    for (KeypointAccuracyBin& b : bins) {
      if (cars[c]->distance_m >= b.lo && cars[c]->distance_m < b.hi) b.Merge(one);
    }
  }
}

void KeypointAccuracy::Merge(const KeypointAccuracy& other) {
  overall.Merge(other.overall);
  for (std::size_t i = 0; i < bins.size() && i < other.bins.size(); ++i)
    bins[i].Merge(other.bins[i]);
}

std::string KeypointAccuracy::ToJson() const {
  nlohmann::ordered_json j;
  j["min_iou"] = options_.min_iou;
  j["t_vis"] = options_.t_vis;
  j["overall"] = BinJson(overall, false);
  j["bins"] = nlohmann::ordered_json::array();
  for (const KeypointAccuracyBin& b : bins) j["bins"].push_back(BinJson(b, true));
  return j.dump(1);
}

std::string KeypointAccuracy::ToMarkdown() const {
  const KeypointAccuracy& a = *this;
  std::string md =
      "\n| range m | cars | found (2D IoU >= 0.5) | keypoint error px: median | mean | p90 | "
      "visibility agrees |\n|---|---|---|---|---|---|---|\n";
  const auto row = [&md](const std::string& name, const KeypointAccuracyBin& b) {
    char line[200];
    std::snprintf(line, sizeof(line), "| %s | %d | %.2f | %.2f | %.2f | %.2f | %.3f |\n",
                  name.c_str(), b.cars, b.recall(), b.ErrorQuantile(0.5), b.MeanError(),
                  b.ErrorQuantile(0.9), b.vis_accuracy());
    md += line;
  };
  row("all", a.overall);
  for (const KeypointAccuracyBin& b : a.bins) {
    if (b.cars == 0) continue;
    char name[40];
    std::snprintf(name, sizeof(name), "%g-%g", b.lo, b.hi);
    row(name, b);
  }
  return md;
}

}  // namespace sparksim
