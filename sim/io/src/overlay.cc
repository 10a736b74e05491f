#include "sparksim/io/overlay.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace sparksim {
namespace {

// Colours in the image's RGB channel order.
const cv::Scalar kVisibleColor(40, 230, 60);
const cv::Scalar kOccludedColor(255, 150, 20);
const cv::Scalar kBox3dColor(255, 60, 60);
const cv::Scalar kAmodalColor(0, 220, 255);
const cv::Scalar kVisibleBoxColor(255, 235, 0);
const cv::Scalar kSkeletonColor(235, 235, 235);

cv::Point ToPoint(const Eigen::Vector2d& p) {
  // Sub-pixel drawing with 4 fractional bits, pixel centres at integers.
  return cv::Point(static_cast<int>(std::lround(p.x() * 16)),
                   static_cast<int>(std::lround(p.y() * 16)));
}

}  // namespace

void OverlayOptions::Check() const {
  if (!(scale > 0.0)) throw std::invalid_argument("OverlayOptions: scale must be positive");
}

Image<std::uint8_t> DrawOverlay(const Image<std::uint8_t>& rgb, const FrameLabels& labels,
                                const OverlayOptions& options) {
  options.Check();
  if (rgb.channels != 3) throw std::invalid_argument("DrawOverlay: needs an RGB image");
  Image<std::uint8_t> out = rgb;
  cv::Mat canvas(out.height, out.width, CV_8UC3, out.data.data());
  const Camera camera(labels.camera);
  const int thin = std::max(1, static_cast<int>(std::lround(options.scale)));
  const int radius = std::max(2, static_cast<int>(std::lround(3 * options.scale)));
  constexpr int kShift = 4;
  for (const CarLabel& car : labels.cars) {
    if (!car.in_view) continue;
    if (options.box3d) {
      const auto corners = BoxCorners(car.length, car.width, car.height);
      constexpr int kEdges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                     {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
      for (const auto& e : kEdges) {
        // 16 pieces per edge, so the wireframe follows the lens distortion.
        std::vector<cv::Point> line;
        bool ok = true;
        for (int s = 0; s <= 16; ++s) {
          const Eigen::Vector3d p =
              car.cam_from_car * (corners[e[0]] + (corners[e[1]] - corners[e[0]]) * (s / 16.0));
          const Projection proj = camera.Project(p);
          if (!proj.in_front || !proj.in_model) {
            ok = false;
            break;
          }
          line.push_back(ToPoint(proj.uv));
        }
        if (ok) cv::polylines(canvas, line, false, kBox3dColor, thin, cv::LINE_AA, kShift);
      }
    }
    if (options.box2d) {
      const auto& b = car.box2d;
      cv::rectangle(canvas, ToPoint({b[0], b[1]}), ToPoint({b[2], b[3]}), kAmodalColor, thin,
                    cv::LINE_AA, kShift);
      if (car.box2d_visible) {
        const auto& v = *car.box2d_visible;
        cv::rectangle(canvas, ToPoint({v[0], v[1]}), ToPoint({v[2], v[3]}), kVisibleBoxColor, thin,
                      cv::LINE_AA, kShift);
      }
    }
    if (options.skeleton) {
      for (const auto& e : kKeypointSkeleton) {
        const KeypointLabel& a = car.keypoints[e[0]];
        const KeypointLabel& b = car.keypoints[e[1]];
        if (a.vis == kOutside || b.vis == kOutside) continue;
        cv::line(canvas, ToPoint(a.uv), ToPoint(b.uv), kSkeletonColor, thin, cv::LINE_AA, kShift);
      }
    }
    for (const KeypointLabel& kp : car.keypoints) {
      if (kp.vis == kOutside) continue;
      const cv::Scalar color = kp.vis == kVisible ? kVisibleColor : kOccludedColor;
      cv::circle(canvas, ToPoint(kp.uv), radius << kShift, color, cv::FILLED, cv::LINE_AA, kShift);
      cv::circle(canvas, ToPoint(kp.uv), radius << kShift, cv::Scalar(0, 0, 0), thin, cv::LINE_AA,
                 kShift);
    }
    if (options.text) {
      char text[64];
      std::snprintf(text, sizeof(text), "#%d %.1f m", car.id, car.distance_m);
      const cv::Point at(static_cast<int>(car.box2d[0]),
                         std::max(12, static_cast<int>(car.box2d[1]) - 4));
      cv::putText(canvas, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5 * options.scale, kAmodalColor,
                  thin, cv::LINE_AA);
    }
  }
  return out;
}

}  // namespace sparksim
