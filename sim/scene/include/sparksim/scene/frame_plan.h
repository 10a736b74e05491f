// What one frame shows, before anything is rendered: which scene, where the ego car (and so
// the camera) and the opponents stand in track coordinates and how they move over the frame's
// time window, their liveries, the sun and the exposure. Scripted scenarios (scenario.h) and
// random datasets (random_frames.h) both produce FramePlans; the frame pipeline
// (sparksim/render/frame.h) turns one into labels and images.
//
// Time. A frame has a timestamp (time_s) and a window [start_s, end_s] around it, in seconds
// relative to the timestamp, over which the camera integrates light and reads its rows out.
// Over the window each car moves at constant rates in track coordinates (s, d, yaw): a car
// at (s, d, yaw) with rates (ds, dd, dyaw) stands at (s + ds t, d + dd t, yaw + dyaw t) at
// time t, on the track's surface. A zero window (the default) is a still: nothing moves.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sparksim/core/yaml_reader.h"
#include "sparksim/geometry/labels.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/scene/track.h"

namespace sparksim {

// A car in track coordinates: s along, d across (left positive), yaw relative to the
// direction of travel (rad, counter-clockwise seen from above). Its pose is
// Stage::WorldFromCarOnTrack(s, d, yaw).
struct CarOnTrack {
  double s = 0.0;
  double d = 0.0;
  double yaw = 0.0;
};

// Rates of a CarOnTrack's coordinates: ds/dt (m/s along the track), dd/dt (m/s across, left
// positive) and dyaw/dt (rad/s).
struct CarOnTrackRate {
  double s = 0.0;
  double d = 0.0;
  double yaw = 0.0;

  bool at_rest() const { return s == 0.0 && d == 0.0 && yaw == 0.0; }
};

// The pose at time t (relative to the timestamp) of a car at `pose` moving at `rate`.
CarOnTrack CarOnTrackAt(const CarOnTrack& pose, const CarOnTrackRate& rate, double t);

// The frame's time window relative to its timestamp, seconds: start_s <= 0 <= end_s.
struct TimeWindow {
  double start_s = 0.0;
  double end_s = 0.0;

  bool still() const { return start_s == end_s; }
  void Check() const;  // std::invalid_argument unless finite with start_s <= 0 <= end_s
};

struct PlannedCar {
  CarOnTrack pose;                        // at the frame's timestamp
  std::optional<Eigen::Vector3f> livery;  // linear RGB; unset: the asset's own colour
  CarOnTrackRate rate;                    // its motion over the window
};

// The look a random frame draws (random_frames.h, `appearance`) in place of its scene's.
struct Appearance {
  bool pbr = false;                // physically based, under Preetham's sky (Sky::pbr, preetham)
  float turbidity = 3.0f;          // Sky::turbidity
  bool textures = false;           // Surfaces::textures
  std::uint64_t texture_seed = 0;  // Surfaces::seed

  bool operator==(const Appearance&) const = default;
};

struct FramePlan {
  std::int64_t frame = 0;                // index in the source (scenario frame or dataset frame)
  double time_s = 0.0;                   // scenario time; random datasets: 0
  int scene = 0;                         // index into FrameSource::scenes()
  CarOnTrack ego;                        // the camera car, at the timestamp
  CarOnTrackRate ego_rate;               // its motion over the window
  std::vector<PlannedCar> cars;          // the opponents, ids 1..N in this order
  TimeWindow window;                     // exposure and readout around the timestamp; zero: a still
  std::optional<Sun> sun;                // replaces the scene's sun when set
  bool night = false;                    // at night under the scene's floodlights (Scene::night)
  std::optional<Appearance> appearance;  // replaces the scene's shading, sky and textures
  double exposure = 0.6;                 // RenderOptions::exposure
  std::string split = "test";            // train | val | test
  SensorVariation sensor;  // this frame's changes to the camera's sensor (if not ideal)
};

// A source of frames: a scripted scenario or a random dataset configuration.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The scenes the plans refer to by index (loaded, validated).
  virtual const std::vector<Scene>& scenes() const = 0;
  // The camera (intrinsics and the mount on the ego car).
  virtual const CameraConfig& camera() const = 0;
  // Number of frames; random sources have no end and return -1.
  virtual std::int64_t num_frames() const = 0;
  // Frame `frame` (0-based). A pure function of (source, seed, frame): it must not depend on
  // the order frames are asked for, the thread, or the shard.
  virtual FramePlan Plan(std::int64_t frame, std::uint64_t seed) const = 0;
  // The configuration as canonical JSON text, for the manifest and to check that a resumed or
  // sharded run uses the same configuration.
  virtual std::string ConfigJson() const = 0;
  // The visibility model its labels use (the configuration's `visibility:` key).
  VisibilityModel visibility() const { return visibility_; }

 protected:
  VisibilityModel visibility_ = VisibilityModel::kPoint;
};

// The optional `visibility:` key of a frame source's YAML (point or feature; point when
// absent); InputError naming the file, line and key otherwise.
VisibilityModel ParseVisibilityModel(const YamlMap& root);

// Plan-view overlap of two cars' footprints (length x width rectangles centred on the
// vehicle-frame origin, oriented by the poses' x axes projected on the world x-y plane),
// each grown by `margin` m on every side: a separating-axis test.
bool FootprintsOverlap(const Eigen::Isometry3d& world_from_a, const Eigen::Isometry3d& world_from_b,
                       double length, double width, double margin = 0.0);

}  // namespace sparksim
