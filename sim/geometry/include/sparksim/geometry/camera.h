// The camera model shared by the renderer, the labeler and the detector: an OpenCV pinhole
// with OpenCV distortion (k1, k2, p1, p2[, k3[, k4, k5, k6]]).
//
// Frames and pixels (DESIGN.md): camera x right, y down, z forward; pixel (0,0) is the centre
// of the top-left pixel, so the image covers u in [-0.5, width - 0.5) and v in
// [-0.5, height - 0.5).
//
// Forward model, exactly cv::projectPoints with rvec = tvec = 0: for a point (X, Y, Z),
//   x = X/Z, y = Y/Z, r^2 = x^2 + y^2,
//   g = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6),
//   x_d = x g + 2 p1 x y + p2 (r^2 + 2 x^2),   y_d = y g + p1 (r^2 + 2 y^2) + 2 p2 x y,
//   u = fx x_d + cx,   v = fy y_d + cy.
// Like OpenCV, a point with Z = 0 is divided by 1 and a point behind the camera is still
// projected; Projection::in_front tells them apart.
//
// Inverse: Undistort() solves D(x, y) = ((u - cx)/fx, (v - cy)/fy) by damped Newton
// iterations with the analytic Jacobian, converged when the residual is below
// Camera::kUndistortTolerancePx. The distortion polynomial is only a lens model inside the
// region where it stays monotonic (one ray per pixel): valid_radius() is the largest
// undistorted radius r = |(x, y)| up to which det(dD/dx) > 0 and |D| grows along every ray
// from the centre. Pixels without a preimage in that disc are reported invalid, never given a
// silently wrong ray, and projections of points beyond it are flagged.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

namespace sparksim {

// Bounds of a camera that Check() enforces: a side, the pixels of an image, and the field of
// view in either direction.
inline constexpr int kMaxImageSide = 16384;
inline constexpr std::int64_t kMaxImagePixels = 40'000'000;
inline constexpr double kMinFovRad = 0.5 * 3.14159265358979323846 / 180.0;
inline constexpr double kMaxFovRad = 170.0 * 3.14159265358979323846 / 180.0;

struct CameraIntrinsics {
  int width = 1920;    // px
  int height = 1080;   // px
  double fx = 1371.0;  // px (70 deg horizontal field of view at 1920 px)
  double fy = 1371.0;  // px
  double cx = 959.5;   // px, principal point (image centre with pixel-centre convention)
  double cy = 539.5;   // px
  // OpenCV order k1, k2, p1, p2, k3, k4, k5, k6: 0, 4, 5 or 8 entries.
  std::vector<double> dist;

  // Throws std::invalid_argument when a value is out of range.
  void Check() const;
  Eigen::Matrix3d K() const;
  // The 8 coefficients, missing ones zero.
  std::array<double, 8> Dist8() const;

  bool operator==(const CameraIntrinsics&) const = default;
};

// The camera scaled by `scale` (image size rounded, focal lengths and principal point scaled,
// the pixel-centre convention kept); `scale` 1 returns it unchanged.
CameraIntrinsics ScaleIntrinsics(const CameraIntrinsics& camera, double scale);

struct Projection {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // pixels, as cv::projectPoints
  bool in_front = false;                         // Z > 0
  bool in_model = false;                         // undistorted radius below Camera::valid_radius()
};

struct UndistortResult {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // undistorted normalised coordinates
  bool valid = false;                            // converged and inside the valid disc
  int iterations = 0;
  double residual_px = 0.0;  // |D(xy) - m| in pixels at exit
};

class Camera {
 public:
  static constexpr double kUndistortTolerancePx = 1e-9;
  static constexpr int kMaxUndistortIterations = 50;

  // Checks the intrinsics and computes the valid region.
  explicit Camera(const CameraIntrinsics& intrinsics);

  const CameraIntrinsics& intrinsics() const { return intrinsics_; }
  int width() const { return intrinsics_.width; }
  int height() const { return intrinsics_.height; }

  Projection Project(const Eigen::Vector3d& point_in_cam) const;

  // Normalised undistorted -> normalised distorted coordinates, and its Jacobian.
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy) const;
  Eigen::Matrix2d DistortJacobian(const Eigen::Vector2d& xy) const;

  UndistortResult Undistort(double u, double v) const;
  // Direction (x, y, 1) of the ray through pixel (u, v) in the camera frame (z = 1, so a ray
  // parameter is depth along the optical axis), or nullopt outside the valid region.
  std::optional<Eigen::Vector3d> PixelRay(double u, double v) const;

  // Largest undistorted normalised radius of the valid region (infinity for a pinhole
  // without a fold).
  double valid_radius() const { return valid_radius_; }

  // A pixel box holding the projection of every point whose normalised coordinates
  // (X/Z, Y/Z) lie in the rectangle `xy` (interval arithmetic on the model, then widened by
  // `margin_px`, which also covers rounding), or nullopt when the rectangle reaches the edge of
  // the valid region. Loose by the spread of the distortion factor over the rectangle.
  std::optional<Eigen::AlignedBox2d> BoundProjection(const Eigen::AlignedBox2d& xy,
                                                     double margin_px) const;

  // True when (u, v) lies on the image: -0.5 <= u < width - 0.5, -0.5 <= v < height - 0.5.
  bool InImage(const Eigen::Vector2d& uv) const;

 private:
  double ComputeValidRadius() const;

  CameraIntrinsics intrinsics_;
  std::array<double, 8> k_{};
  bool rational_ = false;  // k4, k5 or k6 non-zero: the radial factor has a denominator
  double valid_radius_ = std::numeric_limits<double>::infinity();
  // The smallest r2 whose rounded square root reaches valid_radius_: |xy| < valid_radius_
  // exactly when |xy|^2 < this (sqrt rounds monotonically), without the square root.
  double valid_r2_ = std::numeric_limits<double>::infinity();
};

// Per-pixel ray table for the renderer: the exact inverse at every pixel corner
// (u, v) = (i - 0.5, j - 0.5), i in [0, width], j in [0, height], bilinearly interpolated in
// between. The interpolation error is second order in the pixel size: below 3e-4 px of
// reprojection error for strong barrel distortion, 2e-3 px for the rational model tested in
// camera_test.cc.
class RayTable {
 public:
  explicit RayTable(const Camera& camera);

  // Ray direction (x, y, 1) at image position (u, v) inside the image, or nullopt where any
  // of the four surrounding corners lies outside the valid region.
  std::optional<Eigen::Vector3f> Ray(double u, double v) const;
  // Ray() at n positions at once (the renderer's packets): (x[k], y[k], 1) where ok[k], the
  // same values as Ray(u[k], v[k]).
  void Rays(const float* u, const float* v, int n, float* x, float* y, bool* ok) const;
  // Fraction of the pixel corners with a valid ray.
  double valid_fraction() const;
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  // The bilinear interpolation of the corner table at (u, v); false outside the valid region.
  bool Interpolate(double u, double v, float& x, float& y) const;

  int width_ = 0;
  int height_ = 0;
  std::vector<Eigen::Vector2f>
      xy_;  // float: 16 MB at 1080p  // (width + 1) x (height + 1), row-major
  std::vector<unsigned char> valid_;
};

}  // namespace sparksim
