#include "sparksim/detector/pnp.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "sparksim/detector/sqpnp.h"

namespace sparksim {
namespace {

constexpr std::array<std::pair<PnpMethod, std::string_view>, 4> kMethodNames = {{
    {PnpMethod::kSqpnp, "sqpnp"},
    {PnpMethod::kEpnp, "epnp"},
    {PnpMethod::kIterative, "iterative"},
    {PnpMethod::kRansac, "ransac"},
}};

Eigen::Isometry3d PoseFromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  Eigen::Matrix3d rotation;
  cv::cv2eigen(r, rotation);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return pose;
}

bool Finite(const cv::Mat& m) { return cv::checkRange(m); }

// Sum of squared reprojection errors in normalised coordinates.
double SquaredError(const std::vector<cv::Point3d>& object, const std::vector<cv::Point2d>& image,
                    const cv::Mat& rvec, const cv::Mat& tvec) {
  std::vector<cv::Point2d> projected;
  cv::projectPoints(object, rvec, tvec, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), projected);
  double sum = 0.0;
  for (std::size_t i = 0; i < image.size(); ++i) {
    const cv::Point2d d = projected[i] - image[i];
    sum += d.dot(d);
  }
  return std::isfinite(sum) ? sum : std::numeric_limits<double>::infinity();
}

// SQPnP (sparksim/detector/sqpnp.h) on normalised coordinates, into rvec and tvec.
bool SolveSqpnpInto(const std::vector<cv::Point3d>& object, const std::vector<cv::Point2d>& image,
                    cv::Mat& rvec, cv::Mat& tvec) {
  std::array<Eigen::Vector3d, kNumKeypoints> o;
  std::array<Eigen::Vector2d, kNumKeypoints> m;
  const int n = static_cast<int>(std::min<std::size_t>(object.size(), kNumKeypoints));
  for (int i = 0; i < n; ++i) {
    o[i] = Eigen::Vector3d(object[i].x, object[i].y, object[i].z);
    m[i] = Eigen::Vector2d(image[i].x, image[i].y);
  }
  const std::optional<SqpnpSolution> s = SolveSqpnpBest(o.data(), m.data(), n);
  if (!s) return false;
  cv::Mat r;
  cv::eigen2cv(s->rotation, r);
  cv::Rodrigues(r, rvec);
  tvec = (cv::Mat_<double>(3, 1) << s->translation.x(), s->translation.y(), s->translation.z());
  return true;
}

// With exactly 4 points, OpenCV 4.6's SQPnP and EPnP sometimes settle on a wrong pose (in
// 2,000 random frames, 2 of about 430 four-point cars: 9.7 px and 0.7 px RMSE on exact
// keypoints, 1 and 2 m off; for its SQPnP the cause is a nearest-rotation routine that halves
// the paper's starts, see sqpnp.h). For the methods that use OpenCV's solvers, AP3P also solves
// the 4 points (3 of them, the 4th picking among its solutions) and the pose that reprojects
// better is kept (pnp_test.cc has one such case).
void CheckFourPointPose(const std::vector<cv::Point3d>& object,
                        const std::vector<cv::Point2d>& image, cv::Mat& rvec, cv::Mat& tvec) {
  if (object.size() != 4) return;
  cv::Mat r, t;
  try {
    if (!cv::solvePnP(object, image, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), r, t, false,
                      cv::SOLVEPNP_AP3P)) {
      return;
    }
  } catch (const cv::Exception&) {
    return;
  }
  if (!Finite(r) || !Finite(t)) return;
  if (rvec.empty() || SquaredError(object, image, r, t) < SquaredError(object, image, rvec, tvec)) {
    rvec = r;
    tvec = t;
  }
}

}  // namespace

std::optional<PnpMethod> ParsePnpMethod(std::string_view name) {
  for (const auto& [method, n] : kMethodNames) {
    if (n == name) return method;
  }
  return std::nullopt;
}

std::optional<PnpOptions::RowTime> ParseRowTime(std::string_view name) {
  if (name == "off") return PnpOptions::RowTime::kOff;
  if (name == "rotation") return PnpOptions::RowTime::kRotation;
  if (name == "full") return PnpOptions::RowTime::kFull;
  return std::nullopt;
}

std::string_view RowTimeName(PnpOptions::RowTime row_time) {
  switch (row_time) {
    case PnpOptions::RowTime::kOff:
      return "off";
    case PnpOptions::RowTime::kRotation:
      return "rotation";
    case PnpOptions::RowTime::kFull:
      return "full";
  }
  return "off";
}

std::string_view PnpMethodName(PnpMethod method) {
  for (const auto& [m, n] : kMethodNames) {
    if (m == method) return n;
  }
  return "unknown";
}

void PnpOptions::Check() const {
  const auto fail = [](const std::string& why) {
    throw std::invalid_argument("PnpOptions: " + why);
  };
  if (PnpMethodName(method) == "unknown") fail("unknown method");
  if (!(t_vis >= 0.0 && t_vis <= 1.0)) fail("t_vis must be in [0, 1]");
  if (min_points < 4 || min_points > kNumKeypoints) fail("min_points must be in [4, 9]");
  if (!(ransac_reprojection_px > 0.0) || !std::isfinite(ransac_reprojection_px)) {
    fail("ransac_reprojection_px must be positive");
  }
  if (ransac_iterations <= 0) fail("ransac_iterations must be positive");
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
    fail("ransac_confidence must be in (0, 1)");
  }
  if (!std::isfinite(min_depth_m)) fail("min_depth_m must be finite");
  if (!(max_below_road_m >= 0.0)) fail("max_below_road_m must be >= 0 (inf: no check)");
  if (!(max_road_slope >= 0.0)) fail("max_road_slope must be >= 0");
  SubsetMask();
}

std::array<bool, kNumKeypoints> PnpOptions::SubsetMask() const {
  std::array<bool, kNumKeypoints> mask{};
  if (subset.empty()) {
    mask.fill(true);
    return mask;
  }
  for (const std::string& name : subset) {
    const std::optional<int> index = KeypointIndex(name);
    if (!index)
      throw std::invalid_argument("PnpOptions: unknown keypoint '" + name + "' in subset");
    if (mask[*index]) {
      throw std::invalid_argument("PnpOptions: keypoint '" + name + "' is twice in subset");
    }
    mask[*index] = true;
  }
  if (static_cast<int>(subset.size()) < min_points) {
    throw std::invalid_argument("PnpOptions: the subset has fewer keypoints than min_points");
  }
  return mask;
}

PnpEstimator::PnpEstimator(const CameraIntrinsics& camera,
                           const Eigen::Isometry3d& vehicle_from_cam, const CarModel& car,
                           const PnpOptions& options)
    : camera_(camera), vehicle_from_cam_(vehicle_from_cam), car_(car), options_(options) {
  options_.Check();
  car_.Check();
  if (!vehicle_from_cam.matrix().allFinite()) {
    throw std::invalid_argument("PnpEstimator: vehicle_from_cam must be finite");
  }
  mask_ = options_.SubsetMask();
}

namespace {

// Keypoint i of a rolling-shutter frame: its car-frame point, where it was seen (normalised
// undistorted coordinates) and the camera then, relative to the camera at the timestamp.
struct TimedPoint {
  Eigen::Vector3d object;
  Eigen::Vector2d image;
  Eigen::Isometry3d cam_at_from_cam;
};

// Refines cam_from_car (the pose at the timestamp) so that every point, projected from the
// camera at its own time, lands where it was seen: Gauss-Newton on the 2n normalised residuals
// over a left rotation increment and the translation, with Levenberg damping and numerical
// (central) derivatives. Returns false when the pose does not stay in front of the camera.
bool RefineTimed(const std::vector<TimedPoint>& points, Eigen::Isometry3d& cam_from_car) {
  const int n = static_cast<int>(points.size());
  const auto residuals = [&](const Eigen::Isometry3d& pose, Eigen::VectorXd& r) {
    r.resize(2 * n);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d q = points[i].cam_at_from_cam * (pose * points[i].object);
      if (!(q.z() > 1e-6)) return false;
      r.segment<2>(2 * i) = q.head<2>() / q.z() - points[i].image;
    }
    return true;
  };
  const auto moved = [](const Eigen::Isometry3d& pose, const Eigen::Matrix<double, 6, 1>& d) {
    Eigen::Isometry3d out = pose;
    const double angle = d.head<3>().norm();
    if (angle > 0.0) {
      out.linear() = Eigen::AngleAxisd(angle, d.head<3>() / angle).toRotationMatrix() * pose.linear();
    }
    out.translation() += d.tail<3>();
    return out;
  };
  Eigen::VectorXd r;
  if (!residuals(cam_from_car, r)) return false;
  double cost = r.squaredNorm(), lambda = 1e-3;
  for (int iteration = 0; iteration < 30; ++iteration) {
    Eigen::MatrixXd jacobian(2 * n, 6);
    for (int k = 0; k < 6; ++k) {
      const double h = k < 3 ? 1e-7 : 1e-7 * std::max(1.0, cam_from_car.translation().norm());
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d[k] = h;
      Eigen::VectorXd plus, minus;
      if (!residuals(moved(cam_from_car, d), plus) || !residuals(moved(cam_from_car, -d), minus)) {
        return false;
      }
      jacobian.col(k) = (plus - minus) / (2.0 * h);
    }
    const Eigen::Matrix<double, 6, 6> normal = jacobian.transpose() * jacobian;
    const Eigen::Matrix<double, 6, 1> gradient = jacobian.transpose() * r;
    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      Eigen::Matrix<double, 6, 6> damped = normal;
      damped.diagonal() *= 1.0 + lambda;
      const Eigen::Matrix<double, 6, 1> step = -damped.ldlt().solve(gradient);
      if (!step.allFinite()) return false;
      const Eigen::Isometry3d candidate = moved(cam_from_car, step);
      Eigen::VectorXd rc;
      if (residuals(candidate, rc) && rc.squaredNorm() < cost) {
        const double gain = cost - rc.squaredNorm();
        cam_from_car = candidate;
        r = rc;
        cost = rc.squaredNorm();
        lambda = std::max(lambda * 0.1, 1e-9);
        improved = true;
        if (gain < 1e-18 + 1e-12 * cost) return true;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) return true;  // at a minimum to rounding
  }
  return true;
}

}  // namespace

PoseEstimate PnpEstimator::Estimate(const KeypointDetection& detection,
                                    const CameraMotion& motion) const {
  PoseEstimate result;
  // Rows seen at different times, or the frame at another time than its timestamp.
  const bool timed = options_.row_time != PnpOptions::RowTime::kOff &&
                     (motion.row_time_offset_s != 0.0 || motion.row_time_per_row_s != 0.0);
  CameraMotion relative = motion;  // the camera's motion relative to the opponent, as modelled
  if (options_.row_time == PnpOptions::RowTime::kRotation) relative.velocity.setZero();
  // Per keypoint (label order), where it was seen and the camera then (timed only).
  std::array<TimedPoint, kNumKeypoints> timed_points;
  // 1. Visibility filter, subset, and exact undistortion.
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;  // normalised undistorted coordinates
  std::array<int, kNumKeypoints> index{};
  object.reserve(kNumKeypoints);
  image.reserve(kNumKeypoints);
  for (int i = 0; i < kNumKeypoints; ++i) {
    const DetectedKeypoint& k = detection.keypoints[i];
    if (!k.uv.allFinite() || !std::isfinite(k.vis_score)) {
      ++result.nonfinite_keypoints;
      continue;
    }
    if (!mask_[i] || k.vis_score < options_.t_vis) continue;
    const UndistortResult u = camera_.Undistort(k.uv.x(), k.uv.y());
    if (!u.valid) continue;
    index[image.size()] = i;
    const Eigen::Vector3d& p = car_.keypoints[i];
    object.emplace_back(p.x(), p.y(), p.z());
    if (!timed) {
      image.emplace_back(u.xy.x(), u.xy.y());
      continue;
    }
    // Seen at its row's time: its ray turned back into the camera at the timestamp for the
    // solvers' start (the camera's displacement is left to the refinement).
    const Eigen::Isometry3d cam_at_from_cam = relative.CamAtFromCam(relative.RowTime(k.uv.y()));
    timed_points[i] = {p, u.xy, cam_at_from_cam};
    const Eigen::Vector3d ray = cam_at_from_cam.linear().transpose() * u.xy.homogeneous();
    image.emplace_back(ray.x() / ray.z(), ray.y() / ray.z());
  }
  if (static_cast<int>(image.size()) < options_.min_points) {
    result.status = PoseStatus::kTooFewPoints;
    return result;
  }

  // 2. PnP on normalised coordinates.
  const cv::Mat k_identity = cv::Mat::eye(3, 3, CV_64F);
  const cv::Mat no_distortion;
  cv::Mat rvec, tvec;
  std::vector<bool> inlier(image.size(), true);
  bool ok = false;
  try {
    switch (options_.method) {
      case PnpMethod::kSqpnp:
        ok = SolveSqpnpInto(object, image, rvec, tvec);
        break;
      case PnpMethod::kEpnp:
        ok = cv::solvePnP(object, image, k_identity, no_distortion, rvec, tvec, false,
                          cv::SOLVEPNP_EPNP);
        break;
      case PnpMethod::kIterative:
        ok = SolveSqpnpInto(object, image, rvec, tvec) &&
             cv::solvePnP(object, image, k_identity, no_distortion, rvec, tvec, true,
                          cv::SOLVEPNP_ITERATIVE);
        break;
      case PnpMethod::kRansac: {
        std::vector<int> inliers;
        const double threshold = options_.ransac_reprojection_px / camera_.intrinsics().fx;
        ok = cv::solvePnPRansac(object, image, k_identity, no_distortion, rvec, tvec, false,
                                options_.ransac_iterations, static_cast<float>(threshold),
                                options_.ransac_confidence, inliers, cv::SOLVEPNP_SQPNP);
        if (ok && static_cast<int>(inliers.size()) < options_.min_points) {
          result.status = PoseStatus::kTooFewPoints;
          return result;
        }
        std::fill(inlier.begin(), inlier.end(), false);
        for (const int i : inliers) inlier[i] = true;
        if (ok && static_cast<int>(inliers.size()) < static_cast<int>(image.size())) {
          std::vector<cv::Point3d> o;
          std::vector<cv::Point2d> m;
          for (std::size_t i = 0; i < image.size(); ++i) {
            if (!inlier[i]) continue;
            o.push_back(object[i]);
            m.push_back(image[i]);
          }
          object.swap(o);
          image.swap(m);
          std::array<int, kNumKeypoints> kept{};
          int n = 0;
          for (std::size_t i = 0; i < inlier.size(); ++i) {
            if (inlier[i]) kept[n++] = index[i];
          }
          index = kept;
        }
        if (ok) {  // the final fit on the inliers with our SQPnP
          cv::Mat r, t;
          if (SolveSqpnpInto(object, image, r, t)) {
            rvec = r;
            tvec = t;
          }
        }
        break;
      }
    }
    if (!ok) {
      rvec.release();
      tvec.release();
    }
    // After OpenCV's solvers (not SQPnP's own); RANSAC's inliers are unknown when it failed.
    if (options_.method == PnpMethod::kEpnp || options_.method == PnpMethod::kIterative ||
        (ok && options_.method == PnpMethod::kRansac)) {
      CheckFourPointPose(object, image, rvec, tvec);
      ok = !rvec.empty();
    }
    if (ok && options_.refine_lm) {
      cv::solvePnPRefineLM(object, image, k_identity, no_distortion, rvec, tvec);
    }
  } catch (const cv::Exception&) {
    ok = false;  // degenerate configurations (e.g. collinear points)
  }
  if (!ok || rvec.empty() || tvec.empty() || !Finite(rvec) || !Finite(tvec)) {
    result.status = PoseStatus::kSolverFailed;
    return result;
  }

  // 3. Plausibility and the detection.
  Detection3D& d = result.detection;
  d.cam_from_car = PoseFromRvecTvec(rvec, tvec);
  d.num_points = static_cast<int>(image.size());
  if (timed) {
    std::vector<TimedPoint> used;  // the solver's points (RANSAC's inliers)
    for (int n = 0; n < d.num_points; ++n) used.push_back(timed_points[index[n]]);
    if (!RefineTimed(used, d.cam_from_car)) {
      result.status = PoseStatus::kSolverFailed;
      return result;
    }
  }
  double sum_sq = 0.0, min_depth = std::numeric_limits<double>::infinity();
  for (int n = 0; n < d.num_points; ++n) {
    const int i = index[n];
    d.used[i] = true;
    const Eigen::Vector3d p_cam = d.cam_from_car * car_.keypoints[i];
    min_depth = std::min(min_depth, p_cam.z());
    // Reprojected from the camera where it was when the keypoint's row saw it.
    const Eigen::Vector3d seen = timed ? timed_points[i].cam_at_from_cam * p_cam : p_cam;
    sum_sq += (camera_.Project(seen).uv - detection.keypoints[i].uv).squaredNorm();
  }
  if (!(min_depth > options_.min_depth_m)) {
    result.status = PoseStatus::kBehindCamera;
    return result;
  }
  d.reprojection_rmse_px = std::sqrt(sum_sq / d.num_points);
  const Eigen::Isometry3d ego_from_car = vehicle_from_cam_ * d.cam_from_car;
  d.position_ego = ego_from_car.translation();
  if (d.position_ego.z() <
      -(options_.max_below_road_m + options_.max_road_slope * d.position_ego.head<2>().norm())) {
    result.status = PoseStatus::kBelowRoad;
    return result;
  }
  const Eigen::Vector3d forward = ego_from_car.linear().col(0);
  d.yaw_ego = std::atan2(forward.y(), forward.x());
  if (d.yaw_ego == -std::numbers::pi) d.yaw_ego = std::numbers::pi;
  d.length = car_.length;
  d.width = car_.width;
  d.height = car_.height;
  d.distance_m = (d.cam_from_car * Eigen::Vector3d(0.0, 0.0, 0.5 * car_.height)).norm();
  d.score = detection.score;
  d.keypoints = detection;
  result.status = PoseStatus::kOk;
  return result;
}

FrameDetections PnpEstimator::EstimateAll(const std::vector<KeypointDetection>& detections,
                                          const CameraMotion& motion) const {
  FrameDetections out;
  for (const KeypointDetection& k : detections) {
    PoseEstimate e = Estimate(k, motion);
    out.discarded.nonfinite_keypoints += e.nonfinite_keypoints;
    switch (e.status) {
      case PoseStatus::kOk:
        out.detections.push_back(std::move(e.detection));
        break;
      case PoseStatus::kTooFewPoints:
        ++out.discarded.too_few_points;
        break;
      case PoseStatus::kSolverFailed:
        ++out.discarded.solver_failed;
        break;
      case PoseStatus::kBehindCamera:
        ++out.discarded.behind_camera;
        break;
      case PoseStatus::kBelowRoad:
        ++out.discarded.below_road;
        break;
    }
  }
  return out;
}

}  // namespace sparksim
