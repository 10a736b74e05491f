#include "sparksim/io/kitti_format.h"

#include <algorithm>
#include <stdexcept>

#include "sparksim/geometry/option_error.h"

namespace sparksim {

void KittiOptions::Check() const {
  if (crop_width <= 0) throw OptionError("crop_width", "must be positive");
  if (crop_height <= 0) throw OptionError("crop_height", "must be positive");
  if (box != Box::kAmodal && box != Box::kMask && box != Box::kKeypoints) {
    throw OptionError("box", "unknown box");
  }
}

const char* KittiBoxName(KittiOptions::Box box) {
  switch (box) {
    case KittiOptions::Box::kAmodal:
      return "amodal";
    case KittiOptions::Box::kMask:
      return "mask";
    case KittiOptions::Box::kKeypoints:
      return "keypoints";
  }
  return "amodal";
}

KittiOptions::Box ParseKittiBox(const std::string& name) {
  for (const KittiOptions::Box box :
       {KittiOptions::Box::kAmodal, KittiOptions::Box::kMask, KittiOptions::Box::kKeypoints}) {
    if (name == KittiBoxName(box)) return box;
  }
  throw OptionError("box", "expected amodal, mask or keypoints, got '" + name + "'");
}

CameraIntrinsics KittiCamera(const CameraIntrinsics& camera, const KittiOptions& options) {
  options.Check();
  camera.Check();
  CameraIntrinsics kitti = camera;
  kitti.dist.clear();
  if (options.crop) {
    if (options.crop_width > camera.width || options.crop_height > camera.height) {
      throw std::invalid_argument("KITTI: crop " + std::to_string(options.crop_width) + "x" +
                                  std::to_string(options.crop_height) +
                                  " is larger than the image " + std::to_string(camera.width) +
                                  "x" + std::to_string(camera.height));
    }
    const int offset_x = (camera.width - options.crop_width) / 2;  // non-negative: floor
    const int offset_y = (camera.height - options.crop_height) / 2;
    kitti.width = options.crop_width;
    kitti.height = options.crop_height;
    kitti.cx = camera.cx - offset_x;
    kitti.cy = camera.cy - offset_y;
  }
  return kitti;
}

KittiObject MakeKittiObject(const CarLabel& car, KittiOptions::Box box) {
  KittiObject o = KittiObjectFromPose(car.cam_from_car, car.length, car.width, car.height);
  o.truncated = car.truncation;
  o.occluded = car.kitti_occluded;
  o.bbox = car.box2d;
  if (box == KittiOptions::Box::kMask && car.box2d_visible) {
    o.bbox = *car.box2d_visible;
  } else if (box == KittiOptions::Box::kKeypoints) {
    int n = 0;
    std::array<double, 4> b = {0, 0, 0, 0};
    for (const KeypointLabel& k : car.keypoints) {
      if (k.vis == kOutside) continue;
      if (n == 0) {
        b = {k.uv.x(), k.uv.y(), k.uv.x(), k.uv.y()};
      } else {
        b = {std::min(b[0], k.uv.x()), std::min(b[1], k.uv.y()), std::max(b[2], k.uv.x()),
             std::max(b[3], k.uv.y())};
      }
      ++n;
    }
    if (n >= 2) o.bbox = b;
  }
  return o;
}

std::string KittiLabelText(const FrameLabels& labels, KittiOptions::Box box) {
  for (double d : labels.camera.dist) {
    if (d != 0.0) {
      throw std::invalid_argument(
          "KITTI labels: the labels were made with a distorted camera; label with KittiCamera");
    }
  }
  std::string text;
  for (const CarLabel& car : labels.cars) {
    if (!car.in_view) continue;
    text += KittiObjectText(MakeKittiObject(car, box));
  }
  return text;
}

std::string KittiCalibText(const CameraIntrinsics& kitti_camera,
                           const Eigen::Isometry3d& cam_from_vehicle) {
  kitti_camera.Check();
  for (double d : kitti_camera.dist) {
    if (d != 0.0) {
      throw std::invalid_argument(
          "KITTI calib: the camera has distortion; KITTI cameras are rectified pinholes "
          "(use KittiCamera)");
    }
  }
  return KittiCalibText(kitti_camera.K(), cam_from_vehicle);
}

}  // namespace sparksim
