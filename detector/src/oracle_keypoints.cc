#include "sparksim/detector/oracle_keypoints.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "sparksim/geometry/option_error.h"
#include "sparksim/geometry/random.h"

namespace sparksim {
namespace {

// Poisson(lambda) by inversion (lambda is small: false positives per frame).
int Poisson(CounterRng& rng, double lambda) {
  if (lambda <= 0.0) return 0;
  const double u = rng.Uniform();
  double p = std::exp(-lambda), cumulative = p;
  int k = 0;
  while (u > cumulative && k < 1000) {
    ++k;
    p *= lambda / k;
    cumulative += p;
  }
  return k;
}

Eigen::Vector2d ClampToImage(const Eigen::Vector2d& uv, const CameraIntrinsics& c) {
  const double eps = 1e-6;
  return {std::clamp(uv.x(), -0.5, c.width - 0.5 - eps),
          std::clamp(uv.y(), -0.5, c.height - 0.5 - eps)};
}

}  // namespace

void OracleOptions::Check() const {
  const auto non_negative = [](double v, const char* field) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      throw OptionError(field, "must be >= 0");
    }
  };
  const auto probability = [](double v, const char* field) {
    if (!(v >= 0.0 && v <= 1.0)) {
      throw OptionError(field, "must be in [0, 1]");
    }
  };
  non_negative(pixel_sigma_px, "pixel_sigma_px");
  non_negative(pixel_sigma_box_fraction, "pixel_sigma_box_fraction");
  non_negative(occluded_sigma_scale, "occluded_sigma_scale");
  non_negative(keypoint_scale_sigma, "keypoint_scale_sigma");
  probability(outlier_probability, "outlier_probability");
  non_negative(outlier_px, "outlier_px");
  non_negative(outlier_box_fraction, "outlier_box_fraction");
  probability(p_visible_reported_low, "p_visible_reported_low");
  probability(p_occluded_reported_high, "p_occluded_reported_high");
  if (!(vis_margin >= 0.0 && vis_margin < 0.5)) {
    throw OptionError("vis_margin", "must be in [0, 0.5)");
  }
  non_negative(min_box_height_px, "min_box_height_px");
  probability(miss_probability, "miss_probability");
  non_negative(score_half_height_px, "score_half_height_px");
  non_negative(score_sigma, "score_sigma");
  non_negative(box_sigma_fraction, "box_sigma_fraction");
  non_negative(false_positives_per_frame, "false_positives_per_frame");
  if (!(false_positive_max_score > 0.01 && false_positive_max_score <= 1.0)) {
    throw OptionError("false_positive_max_score", "must be in (0.01, 1]");
  }
}

OracleKeypoints::OracleKeypoints(const OracleOptions& options) : options_(options) {
  options_.Check();
}

std::vector<KeypointDetection> OracleKeypoints::Detect(const FrameLabels& labels,
                                                       std::uint64_t seed) const {
  const OracleOptions& o = options_;
  const CameraIntrinsics& cam = labels.camera;
  const std::uint64_t frame = static_cast<std::uint64_t>(labels.frame);
  const double lo_max = 0.5 - o.vis_margin, hi_min = 0.5 + o.vis_margin;
  std::vector<KeypointDetection> out;
  for (const CarLabel& car : labels.cars) {
    if (!car.in_view) continue;
    CounterRng rng(seed, frame, "oracle/car/" + std::to_string(car.id));
    const double h = car.box2d[3] - car.box2d[1];
    // Draw every value whether or not it is used, so one option does not shift the others.
    const bool missed = rng.Uniform() < o.miss_probability;
    if (h < o.min_box_height_px || missed) continue;
    KeypointDetection d;
    d.source_id = car.id;
    const double base_score = o.score_half_height_px > 0.0 ? h / (h + o.score_half_height_px) : 1.0;
    d.score = std::clamp(base_score + o.score_sigma * rng.Normal(), 0.01, 1.0);
    const double box_sigma = o.box_sigma_fraction * h;
    for (int e = 0; e < 4; ++e) d.box[e] = car.box2d[e] + box_sigma * rng.Normal();
    if (d.box[0] > d.box[2]) std::swap(d.box[0], d.box[2]);
    if (d.box[1] > d.box[3]) std::swap(d.box[1], d.box[3]);
    const double spread = 1.0 + o.keypoint_scale_sigma * rng.Normal();
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    int in_image = 0;
    for (const KeypointLabel& k : car.keypoints) {
      if (k.vis == kOutside) continue;
      centre += k.uv;
      ++in_image;
    }
    if (in_image > 0) centre /= in_image;
    const double sigma = o.pixel_sigma_px + o.pixel_sigma_box_fraction * h;
    const double outlier_length = o.outlier_px + o.outlier_box_fraction * h;
    for (int i = 0; i < kNumKeypoints; ++i) {
      const KeypointLabel& label = car.keypoints[i];
      DetectedKeypoint& k = d.keypoints[i];
      const double nx = rng.Normal(), ny = rng.Normal();
      const bool outlier = rng.Uniform() < o.outlier_probability;
      const double length = rng.Uniform(0.5, 1.0) * outlier_length;
      const double angle = rng.Uniform(0.0, 2.0 * std::numbers::pi);
      const bool flip = rng.Uniform() < (label.vis == kVisible ? o.p_visible_reported_low
                                                               : o.p_occluded_reported_high);
      const double u = rng.Uniform();
      const bool visible = label.vis == kVisible;
      const double scale = visible ? 1.0 : o.occluded_sigma_scale;
      k.uv = label.uv;
      if (outlier) {
        k.uv += length * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      } else {
        k.uv += scale * sigma * Eigen::Vector2d(nx, ny);
      }
      if (in_image > 0 && o.keypoint_scale_sigma > 0.0) k.uv = centre + spread * (k.uv - centre);
      if (label.vis == kOutside || !k.uv.allFinite()) k.uv = ClampToImage(k.uv, cam);
      const bool reported_visible = visible ? !flip : (label.vis == kOccluded && flip);
      if (o.vis_margin == 0.0 && o.p_visible_reported_low == 0.0 &&
          o.p_occluded_reported_high == 0.0) {
        k.vis_score = visible ? 1.0 : 0.0;  // exact visibility
      } else {
        k.vis_score = reported_visible ? hi_min + (1.0 - hi_min) * (1.0 - u) : lo_max * u;
      }
    }
    out.push_back(d);
  }

  CounterRng fp(seed, frame, "oracle/false_positives");
  const int n = Poisson(fp, o.false_positives_per_frame);
  for (int f = 0; f < n; ++f) {
    CounterRng rng(seed, frame, "oracle/false_positive/" + std::to_string(f));
    KeypointDetection d;
    const double h = rng.Uniform(20.0, 200.0), w = h * rng.Uniform(1.0, 4.0);
    const double x1 = rng.Uniform(-0.5, cam.width - 0.5 - w);
    const double y1 = rng.Uniform(-0.5, cam.height - 0.5 - h);
    d.box = {x1, y1, x1 + w, y1 + h};
    d.score = rng.Uniform(0.01, o.false_positive_max_score);
    for (DetectedKeypoint& k : d.keypoints) {
      k.uv = {x1 + w * rng.Uniform(), y1 + h * rng.Uniform()};
      k.vis_score = rng.Uniform();
    }
    out.push_back(d);
  }
  return out;
}

}  // namespace sparksim
