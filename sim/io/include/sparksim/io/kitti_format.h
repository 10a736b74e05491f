// KITTI object-detection labels (`label_2/<frame>.txt`) and calibration (`calib/<frame>.txt`)
// from FrameLabels: pure functions from labels to file text, and parsers for both.
//
// The KITTI camera. KITTI images are rectified pinhole images: a KITTI frame is re-rendered
// with KittiCamera(camera, options) (the same K, no distortion; optionally centre-cropped to
// KITTI's 1242 x 375) and labelled with that same camera, so the label text, the image and P2
// agree exactly. Crop: offset_x = floor((W - crop_width) / 2), offset_y = floor((H -
// crop_height) / 2) (integers, so pixel (i, j) of the crop is pixel (i + offset_x, j +
// offset_y) of the uncropped pinhole image), cx' = cx - offset_x, cy' = cy - offset_y.
//
// Pixels. KITTI's devkit gives boxes as "0-based" pixel coordinates and P2 projects to the
// same coordinates: integer values are pixel centres, the first pixel's centre is 0. That is
// our convention (pixel (0,0) is the centre of the top-left pixel), so every pixel value is
// written unchanged: P2 = K [I | 0] with our cx, cy, the box [x1, y1, x2, y2] as continuous
// coordinates in [-0.5, W - 0.5] (a box around pixels 10..20 fully covered runs 9.5..20.5).
//
//
// The line and calib formats themselves are in sparksim/detector/kitti_io.h.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sparksim/detector/kitti_io.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/labels.h"

namespace sparksim {

struct KittiOptions {
  // Centre-crop the rectified image to crop_width x crop_height (KITTI's 1242 x 375).
  bool crop = false;
  int crop_width = 1242;  // px, > 0
  int crop_height = 375;  // px, > 0
  // Which 2D box label_2 gets (see above).
  enum class Box { kAmodal, kMask, kKeypoints } box = Box::kAmodal;

  // OptionError naming the field when a value is out of range.
  void Check() const;
};

// "amodal", "mask", "keypoints" and back; ParseKittiBox throws OptionError("box", ...) for
// another name.
const char* KittiBoxName(KittiOptions::Box box);
KittiOptions::Box ParseKittiBox(const std::string& name);

// The rectified KITTI camera (see above). Throws std::invalid_argument when the crop is larger
// than the image.
CameraIntrinsics KittiCamera(const CameraIntrinsics& camera, const KittiOptions& options);

// label_2 text of labels made with the KITTI camera: one line per car with `in_view`, each
// ending in '\n'. Throws std::invalid_argument when labels.camera has distortion (labels of
// the original camera: the KITTI box would not reproject onto them).
std::string KittiLabelText(const FrameLabels& labels, KittiOptions::Box box);

// The values KittiLabelText writes for one car, unrounded.
KittiObject MakeKittiObject(const CarLabel& car, KittiOptions::Box box);

// calib text for the KITTI camera (no distortion: throws std::invalid_argument otherwise) and
// the camera's mount, cam_from_vehicle = vehicle_from_cam.inverse().
std::string KittiCalibText(const CameraIntrinsics& kitti_camera,
                           const Eigen::Isometry3d& cam_from_vehicle);

}  // namespace sparksim
