#include "sparksim/geometry/camera.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include <numbers>
#include <opencv2/core/utility.hpp>
#include <stdexcept>
#include <string>

namespace sparksim {
namespace {

// Radial factor g(r^2) and its derivative dg/d(r^2).
struct Radial {
  double g;
  double dg_dr2;
};

Radial RadialFactor(const std::array<double, 8>& k, double r2) {
  const double r4 = r2 * r2;
  const double r6 = r4 * r2;
  const double num = 1.0 + k[0] * r2 + k[1] * r4 + k[4] * r6;
  const double den = 1.0 + k[5] * r2 + k[6] * r4 + k[7] * r6;
  const double dnum = k[0] + 2.0 * k[1] * r2 + 3.0 * k[4] * r4;
  const double dden = k[5] + 2.0 * k[6] * r2 + 3.0 * k[7] * r4;
  const double inv_den = 1.0 / den;
  return {num * inv_den, (dnum * den - num * dden) * inv_den * inv_den};
}

// A closed interval, for enclosures of the distortion over a rectangle.
struct Interval {
  double lo, hi;
};
Interval operator+(Interval a, Interval b) { return {a.lo + b.lo, a.hi + b.hi}; }
Interval operator+(double k, Interval a) { return {k + a.lo, k + a.hi}; }
Interval operator*(double k, Interval a) {
  return k >= 0.0 ? Interval{k * a.lo, k * a.hi} : Interval{k * a.hi, k * a.lo};
}
Interval operator*(Interval a, Interval b) {
  const double p[] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  return {*std::min_element(p, p + 4), *std::max_element(p, p + 4)};
}
Interval Square(Interval a) {
  if (a.lo >= 0.0) return {a.lo * a.lo, a.hi * a.hi};
  if (a.hi <= 0.0) return {a.hi * a.hi, a.lo * a.lo};
  return {0.0, std::max(a.lo * a.lo, a.hi * a.hi)};
}
// 1 + r2 (a + r2 (b + r2 c)), Horner's rule (an enclosure on intervals).
Interval RadialPolynomial(Interval r2, double a, double b, double c) {
  return 1.0 + r2 * (a + r2 * (b + c * r2));
}

}  // namespace

void CameraIntrinsics::Check() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("camera: " + what); };
  if (width <= 0 || height <= 0) fail("width and height must be positive");
  if (width > kMaxImageSide || height > kMaxImageSide ||
      static_cast<double>(width) * height > kMaxImagePixels) {
    fail("an image of " + std::to_string(width) + " x " + std::to_string(height) +
         " pixels is beyond the limits (at most " + std::to_string(kMaxImageSide) +
         " pixels a side and " + std::to_string(kMaxImagePixels / 1000000) +
         " M pixels: a frame's buffers take about 60 bytes a pixel)");
  }
  if (!(fx > 0.0) || !(fy > 0.0) || !std::isfinite(fx) || !std::isfinite(fy)) {
    fail("fx and fy must be positive and finite");
  }
  if (!std::isfinite(cx) || !std::isfinite(cy)) fail("cx and cy must be finite");
  // A field of view of almost nothing, or of almost half the sphere, images no car.
  const double hfov = 2.0 * std::atan(0.5 * width / fx), vfov = 2.0 * std::atan(0.5 * height / fy);
  if (std::min(hfov, vfov) < kMinFovRad || std::max(hfov, vfov) > kMaxFovRad) {
    fail("fx and fy give a field of view of " + std::to_string(hfov * 180.0 / std::numbers::pi) +
         " x " + std::to_string(vfov * 180.0 / std::numbers::pi) +
         " deg; it must lie within 0.5-170 deg");
  }
  if (!(dist.empty() || dist.size() == 4 || dist.size() == 5 || dist.size() == 8)) {
    fail("distortion needs 0, 4, 5 or 8 coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got " +
         std::to_string(dist.size()));
  }
  for (double d : dist) {
    if (!std::isfinite(d)) fail("distortion coefficients must be finite");
  }
}

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

std::array<double, 8> CameraIntrinsics::Dist8() const {
  std::array<double, 8> k{};
  for (std::size_t i = 0; i < dist.size() && i < k.size(); ++i) k[i] = dist[i];
  return k;
}

Camera::Camera(const CameraIntrinsics& intrinsics) : intrinsics_(intrinsics) {
  intrinsics_.Check();
  k_ = intrinsics_.Dist8();
  rational_ = k_[5] != 0.0 || k_[6] != 0.0 || k_[7] != 0.0;
  valid_radius_ = ComputeValidRadius();
  // The smallest non-negative double whose rounded square root reaches the radius, by
  // bisection on the bits (ordered like the values): at most 64 steps for any radius, zero
  // and subnormal ones included.
  std::uint64_t lo = 0, hi = std::bit_cast<std::uint64_t>(std::numeric_limits<double>::infinity());
  while (lo < hi) {
    const std::uint64_t mid = lo + (hi - lo) / 2;
    if (std::sqrt(std::bit_cast<double>(mid)) >= valid_radius_) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  valid_r2_ = std::isnan(valid_radius_) ? 0.0 : std::bit_cast<double>(lo);
}

Eigen::Vector2d Camera::Distort(const Eigen::Vector2d& xy) const {
  const double x = xy.x();
  const double y = xy.y();
  const double r2 = x * x + y * y;
  double g;
  const double r6 = r2 * r2 * r2;
  if (!rational_ && std::isfinite(r6)) {
    // RadialFactor's, whose denominator is then exactly 1.
    const double r4 = r2 * r2;
    g = 1.0 + k_[0] * r2 + k_[1] * r4 + k_[4] * (r4 * r2);
  } else {
    g = RadialFactor(k_, r2).g;
  }
  const double a1 = 2.0 * x * y;
  const double a2 = r2 + 2.0 * x * x;
  const double a3 = r2 + 2.0 * y * y;
  return {x * g + k_[2] * a1 + k_[3] * a2, y * g + k_[2] * a3 + k_[3] * a1};
}

Eigen::Matrix2d Camera::DistortJacobian(const Eigen::Vector2d& xy) const {
  const double x = xy.x();
  const double y = xy.y();
  const Radial radial = RadialFactor(k_, x * x + y * y);
  const double g = radial.g;
  const double dg = radial.dg_dr2;
  const double p1 = k_[2];
  const double p2 = k_[3];
  Eigen::Matrix2d j;
  j(0, 0) = g + 2.0 * x * x * dg + 2.0 * p1 * y + 6.0 * p2 * x;
  j(0, 1) = 2.0 * x * y * dg + 2.0 * p1 * x + 2.0 * p2 * y;
  j(1, 0) = 2.0 * x * y * dg + 2.0 * p1 * x + 2.0 * p2 * y;
  j(1, 1) = g + 2.0 * y * y * dg + 6.0 * p1 * y + 2.0 * p2 * x;
  return j;
}

std::optional<Eigen::AlignedBox2d> Camera::BoundProjection(const Eigen::AlignedBox2d& xy,
                                                           double margin_px) const {
  const Interval x{xy.min().x(), xy.max().x()}, y{xy.min().y(), xy.max().y()};
  const Interval r2 = Square(x) + Square(y);
  // Strictly inside the valid disc (where Project flags in_model), with room for rounding.
  if (!(r2.hi * (1.0 + 1e-9) < valid_radius_ * valid_radius_)) return std::nullopt;
  const Interval num = RadialPolynomial(r2, k_[0], k_[1], k_[4]);
  const Interval den = RadialPolynomial(r2, k_[5], k_[6], k_[7]);
  if (!(den.lo > 0.0)) return std::nullopt;
  const Interval g = num * Interval{1.0 / den.hi, 1.0 / den.lo};
  const Interval xy2 = 2.0 * (x * y);
  const Interval dx = x * g + k_[2] * xy2 + k_[3] * (r2 + 2.0 * Square(x));
  const Interval dy = y * g + k_[2] * (r2 + 2.0 * Square(y)) + k_[3] * xy2;
  const double fx = intrinsics_.fx, fy = intrinsics_.fy;
  return Eigen::AlignedBox2d(Eigen::Vector2d(fx * dx.lo + intrinsics_.cx - margin_px,
                                             fy * dy.lo + intrinsics_.cy - margin_px),
                             Eigen::Vector2d(fx * dx.hi + intrinsics_.cx + margin_px,
                                             fy * dy.hi + intrinsics_.cy + margin_px));
}

Projection Camera::Project(const Eigen::Vector3d& point_in_cam) const {
  const double z = point_in_cam.z();
  const double inv_z = z != 0.0 ? 1.0 / z : 1.0;  // as cv::projectPoints
  const Eigen::Vector2d xy(point_in_cam.x() * inv_z, point_in_cam.y() * inv_z);
  const Eigen::Vector2d d = Distort(xy);
  Projection p;
  p.uv = {intrinsics_.fx * d.x() + intrinsics_.cx, intrinsics_.fy * d.y() + intrinsics_.cy};
  p.in_front = z > 0.0;
  p.in_model = xy.squaredNorm() < valid_r2_;
  return p;
}

UndistortResult Camera::Undistort(double u, double v) const {
  const Eigen::Vector2d m((u - intrinsics_.cx) / intrinsics_.fx,
                          (v - intrinsics_.cy) / intrinsics_.fy);
  // Residual in pixels, so the tolerance means the same for any focal length.
  const Eigen::Vector2d to_px(intrinsics_.fx, intrinsics_.fy);
  auto residual = [&](const Eigen::Vector2d& xy) {
    return (Distort(xy) - m).cwiseProduct(to_px).norm();
  };
  UndistortResult result;
  Eigen::Vector2d xy = m;
  double res = residual(xy);
  int it = 0;
  for (; it < kMaxUndistortIterations && res > kUndistortTolerancePx; ++it) {
    const Eigen::Matrix2d j = DistortJacobian(xy);
    const double det = j.determinant();
    if (!(std::abs(det) > 1e-12)) break;
    const Eigen::Vector2d step = j.inverse() * (m - Distort(xy));
    // Backtracking: accept the first step length that lowers the residual.
    double alpha = 1.0;
    bool improved = false;
    for (int halvings = 0; halvings < 30; ++halvings, alpha *= 0.5) {
      const Eigen::Vector2d candidate = xy + alpha * step;
      const double candidate_res = residual(candidate);
      if (candidate_res < res) {
        xy = candidate;
        res = candidate_res;
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  result.xy = xy;
  result.iterations = it;
  result.residual_px = res;
  result.valid = res <= kUndistortTolerancePx && xy.squaredNorm() < valid_r2_;  // as Project
  return result;
}

std::optional<Eigen::Vector3d> Camera::PixelRay(double u, double v) const {
  const UndistortResult r = Undistort(u, v);
  if (!r.valid) return std::nullopt;
  return Eigen::Vector3d(r.xy.x(), r.xy.y(), 1.0);
}

bool Camera::InImage(const Eigen::Vector2d& uv) const {
  return uv.x() >= -0.5 && uv.x() < intrinsics_.width - 0.5 && uv.y() >= -0.5 &&
         uv.y() < intrinsics_.height - 0.5;
}

double Camera::ComputeValidRadius() const {
  // Along each ray from the centre, the model is valid while |D| increases radially and the
  // Jacobian keeps a positive determinant. Scan far beyond the image (ten times the
  // normalised radius of its farthest corner), then bisect the first failure.
  const CameraIntrinsics& in = intrinsics_;
  double corner = 0.0;
  for (double u : {-0.5, in.width - 0.5}) {
    for (double v : {-0.5, in.height - 0.5}) {
      corner = std::max(corner, std::hypot((u - in.cx) / in.fx, (v - in.cy) / in.fy));
    }
  }
  const double r_scan = 10.0 * corner;
  constexpr int kDirections = 256;
  constexpr int kSteps = 4000;
  auto ok = [&](double r, double angle) {
    const Eigen::Vector2d dir(std::cos(angle), std::sin(angle));
    const Eigen::Vector2d xy = r * dir;
    const Eigen::Matrix2d j = DistortJacobian(xy);
    const Eigen::Vector2d d = Distort(xy);
    // d|D|/dr = (D / |D|) . (J dir); at r = 0, D = 0 and the radial growth is J dir . dir.
    const double radial_growth = r > 0.0 ? d.dot(j * dir) : dir.dot(j * dir);
    return j.determinant() > 0.0 && radial_growth > 0.0 && std::isfinite(d.x()) &&
           std::isfinite(d.y());
  };
  // Without tangential terms the model is symmetric about the centre: one direction stands
  // for all.
  const int directions = k_[2] == 0.0 && k_[3] == 0.0 ? 1 : kDirections;
  double radius = std::numeric_limits<double>::infinity();
  for (int a = 0; a < directions; ++a) {
    const double angle = 2.0 * std::numbers::pi * a / kDirections;
    if (!ok(0.0, angle)) return 0.0;
    double good = 0.0;
    for (int s = 1; s <= kSteps; ++s) {
      const double r = r_scan * s / kSteps;
      if (r >= radius) break;
      if (!ok(r, angle)) {
        double bad = r;
        for (int b = 0; b < 60; ++b) {
          const double mid = 0.5 * (good + bad);
          (ok(mid, angle) ? good : bad) = mid;
        }
        radius = std::min(radius, good);
        break;
      }
      good = r;
    }
  }
  return radius;
}

RayTable::RayTable(const Camera& camera) : width_(camera.width()), height_(camera.height()) {
  const int nu = width_ + 1;
  const int nv = height_ + 1;
  xy_.resize(static_cast<std::size_t>(nu) * nv);
  valid_.resize(xy_.size());
  // Each node is solved on its own (no warm start), so the table does not depend on the
  // order or the thread it is filled in; rows run in parallel.
  cv::parallel_for_(cv::Range(0, nv), [&](const cv::Range& rows) {
    for (int j = rows.start; j < rows.end; ++j) {
      for (int i = 0; i < nu; ++i) {
        const UndistortResult r = camera.Undistort(i - 0.5, j - 0.5);
        const std::size_t idx = static_cast<std::size_t>(j) * nu + i;
        xy_[idx] = r.xy.cast<float>();
        valid_[idx] = r.valid ? 1 : 0;
      }
    }
  });
}

bool RayTable::Interpolate(double u, double v, float& x, float& y) const {
  const double fu = u + 0.5;
  const double fv = v + 0.5;
  if (!(fu >= 0.0 && fv >= 0.0 && fu <= width_ && fv <= height_)) return false;
  const int i = std::min(static_cast<int>(fu), width_ - 1);
  const int j = std::min(static_cast<int>(fv), height_ - 1);
  const double a = fu - i;
  const double b = fv - j;
  const std::size_t i00 = static_cast<std::size_t>(j) * (width_ + 1) + i;
  const std::size_t i10 = i00 + 1;
  const std::size_t i01 = i00 + width_ + 1;
  const std::size_t i11 = i01 + 1;
  if (!(valid_[i00] && valid_[i10] && valid_[i01] && valid_[i11])) return false;
  const Eigen::Vector2f& p00 = xy_[i00];
  const Eigen::Vector2f& p10 = xy_[i10];
  const Eigen::Vector2f& p01 = xy_[i01];
  const Eigen::Vector2f& p11 = xy_[i11];
  // (1 - b) ((1 - a) p00 + a p10) + b ((1 - a) p01 + a p11), in double.
  const double x0 = (1.0 - a) * double(p00.x()) + a * double(p10.x());
  const double x1 = (1.0 - a) * double(p01.x()) + a * double(p11.x());
  const double y0 = (1.0 - a) * double(p00.y()) + a * double(p10.y());
  const double y1 = (1.0 - a) * double(p01.y()) + a * double(p11.y());
  x = static_cast<float>((1.0 - b) * x0 + b * x1);
  y = static_cast<float>((1.0 - b) * y0 + b * y1);
  return true;
}

std::optional<Eigen::Vector3f> RayTable::Ray(double u, double v) const {
  float x = 0.0f, y = 0.0f;
  if (!Interpolate(u, v, x, y)) return std::nullopt;
  return Eigen::Vector3f(x, y, 1.0f);
}

void RayTable::Rays(const float* u, const float* v, int n, float* x, float* y, bool* ok) const {
  for (int k = 0; k < n; ++k) {
    x[k] = y[k] = 0.0f;
    ok[k] = Interpolate(u[k], v[k], x[k], y[k]);
  }
}

double RayTable::valid_fraction() const {
  std::size_t n = 0;
  for (unsigned char v : valid_) n += v;
  return valid_.empty() ? 0.0 : static_cast<double>(n) / valid_.size();
}

CameraIntrinsics ScaleIntrinsics(const CameraIntrinsics& camera, double scale) {
  if (scale == 1.0) return camera;
  CameraIntrinsics in = camera;
  in.width = static_cast<int>(std::lround(in.width * scale));
  in.height = static_cast<int>(std::lround(in.height * scale));
  in.fx *= scale;
  in.fy *= scale;
  in.cx = (in.cx + 0.5) * scale - 0.5;  // pixel-centre convention
  in.cy = (in.cy + 0.5) * scale - 0.5;
  return in;
}

}  // namespace sparksim
