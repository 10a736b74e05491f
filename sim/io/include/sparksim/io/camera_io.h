// Camera YAML: intrinsics, distortion, image size and the mount on the ego car.
//
// Keys (all optional unless marked; unknown keys are errors):
//   name:        string   camera name                                  default "camera"
//   width:       int, px  image width                                  default 1920
//   height:      int, px  image height                                 default 1080
//   fx, fy:      px       focal lengths; or give hfov_deg instead      default 1371
//   hfov_deg:    deg      horizontal field of view: fx = fy = (width/2) / tan(hfov/2)
//   cx, cy:      px       principal point                              default image centre
//                         ((width - 1)/2, (height - 1)/2: pixel (0,0) is a pixel centre)
//   distortion:  list     OpenCV k1 k2 p1 p2 [k3 [k4 k5 k6]] (0, 4, 5 or 8 values) default []
//   vehicle_from_cam:     the mount: maps camera-frame points into the ego vehicle frame
//     translation: [x, y, z] m, camera centre in the vehicle frame     default [0, 0, 0]
//     yaw_deg:     deg    optical axis left of straight ahead           default 0
//     pitch_deg:   deg    optical axis below the horizon               default 0
//     roll_deg:    deg    about the optical axis, clockwise seen from behind   default 0
//   shutter:              when each row gathers light (sparksim/geometry/shutter.h)
//     exposure_ms: ms     each row's integration time, 0 to 1000           default 0
//     readout_ms:  ms     first row's readout to the last's, top to bottom, 0 to 1000;
//                         0: a global shutter                             default 0
//     timestamp:   -      what the frame's time names: middle | readout_start |
//                         exposure_start                                  default middle
//   Both times 0 (the default) is an ideal still: every output as without the key.
//   sensor:               what the sensor and its ISP make of the light (sparksim/sensor):
//                         a preset name, ideal | imx728_like, or a mapping of `preset` (default
//                         ideal) and any SensorOptions field by its name to change on top of
//                         it (docs/camera.md, "Sensor"); ideal takes no other key  default ideal
// With all angles zero the camera looks straight ahead: camera z = vehicle x,
// camera x = -vehicle y, camera y = -vehicle z.
#pragma once

#include <string>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "sparksim/core/yaml_reader.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/shutter.h"
#include "sparksim/sensor/sensor_options.h"

namespace sparksim {

struct CameraConfig {
  std::string name = "camera";
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d vehicle_from_cam = Eigen::Isometry3d::Identity();
  Shutter shutter;  // still by default
  SensorOptions sensor;  // ideal by default
};

// Rotation of a camera looking straight ahead (see above), then yawed, pitched and rolled.
Eigen::Matrix3d VehicleFromCamRotation(double yaw, double pitch, double roll);

// Reads a camera from a mapping (used inline in scenario files too); does not call Finish().
CameraConfig ParseCamera(const YamlMap& map);
// Loads a camera YAML file strictly (every key must be known).
CameraConfig LoadCameraYaml(const std::string& path);

// A camera rig named by another file (a scenario, a random dataset configuration) under `key`:
// either the path of a camera YAML, or a mapping
//   file:              path of a camera YAML (required)
//   vehicle_from_cam:  a mount as above; replaces the file's mount
// Relative paths are resolved against the directory of the file that names them.
CameraConfig ParseCameraRig(const YamlMap& parent, const std::string& key);

// The camera as JSON (for configuration records): name, width, height, fx, fy, cx, cy, dist,
// vehicle_from_cam (4x4, rows), shutter {exposure_s, readout_s, timestamp} unless still, and
// sensor (every field) unless ideal.
nlohmann::ordered_json CameraConfigJson(const CameraConfig& camera);
nlohmann::ordered_json SensorOptionsJson(const SensorOptions& sensor);

}  // namespace sparksim
