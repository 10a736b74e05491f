// The command-line description of one frame, shared by `sparksim render` and
// `sparksim export-scene`: the scene, camera and car asset files, the ego pose in track
// coordinates and the opponents.
//
//   --ego s=M,d=M[,yaw_deg=D]                   default s=0,d=0
//   --car s=M,d=M[,yaw_deg=D][,livery=COLOUR]   repeatable; s is required; ids 1..N in order
// The camera is mounted on the ego car: world_from_cam = world_from_ego * vehicle_from_cam.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>

#include "sparksim/camera_io.h"
#include "sparksim/scene_export.h"
#include "sparksim/stage.h"

namespace sparksim {

struct FrameArgs {
  std::string scene;
  std::string camera = "assets/cameras/eav24_front_left.yaml";
  std::string asset = "assets/eav24/eav24.glb";
  std::string ego = "s=0,d=0";
  std::vector<std::string> cars;
};

// Adds --scene (required), --camera, --asset, --ego and --car to `cmd`, bound to `args`
// (which must outlive the parse).
void AddFrameOptions(CLI::App& cmd, FrameArgs& args);

// A frame ready to render or export.
struct Frame {
  CameraConfig camera;
  std::unique_ptr<Stage> stage;  // with `cars` set
  EgoOnTrack ego;
  Eigen::Isometry3d world_from_ego = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  std::vector<CarPlacement> cars;
};

// Loads the camera, scene and asset and places the ego car and the cars. Throws InputError
// on bad input (files, malformed --ego/--car values, a car off an open track).
Frame BuildFrame(const FrameArgs& args);

}  // namespace sparksim
