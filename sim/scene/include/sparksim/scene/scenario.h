// Scripted scenarios: one scene, one camera rig, the ego car's and the opponents' motion over
// time in track coordinates (s, d, yaw; track.h), and the expectations a regression run checks.
// A Scenario is a FrameSource (frame_plan.h): frame k shows the cars at t = k / rate_hz.
//
// Conventions (DESIGN.md): metres, seconds, radians inside; degrees only in YAML keys named
// `*_deg`. yaw is relative to the track's direction of travel at the car's s (0: driving
// along the track), counter-clockwise seen from above; it is never wrapped, so a spin through
// 360 deg interpolates as one.
//
// YAML keys. Every key is optional unless marked required; an unknown or unused key is an
// error naming file, line and key (InputError, exit code 2). Relative paths are resolved
// against the directory of the scenario file.
//
//   name:          string           scenario name                      default: file stem
//   description:   string           free text                          default ""
//   scene:         path, required   scene YAML (scenes/), loaded with LoadScene
//   camera:        required         camera rig: a camera YAML path, or a mapping
//                                   {file: path, vehicle_from_cam: mount} (ParseCameraRig,
//                                   camera_io.h); the camera rides on the ego car
//   rate_hz:       Hz               frame rate (> 0, at most 1000)     default 20
//   duration_s:    s, required      length of the run (> 0, at most 3600). Frames are
//                                   k = 0 .. N-1 at t = k / rate_hz with
//                                   N = floor(duration_s * rate_hz + 1e-9) + 1: the first frame
//                                   is at t = 0, the last at or before duration_s (6 s at
//                                   20 Hz: 121 frames, the last at t = 6 s)
//   sun:           mapping          overrides the scene's sun direction; the sun's colour,
//                                   intensity and size stay the scene's
//     elevation_deg: deg            -90 to 90                          default: the scene's
//     azimuth_deg:   deg            from +x towards +y                 default: the scene's
//   exposure:      -                renderer exposure (> 0)            default 0.6
//   ego:           motion, required the camera car (no name, livery or relative_to)
//   opponents:     list             the other cars, ids 1..N in this order, each:
//     name:        string           unique among the opponents         default "car<id>"
//     livery:      colour           a colour name or quoted "#rrggbb" (ParseColor, track.h);
//                                   replaces the asset's livery        default: the asset's
//     relative_to: track | ego      track: s and d are track coordinates; ego: s and d are
//                                   offsets added to the ego's s and d at the same t (s along
//                                   the centreline, so a car 30 m ahead on a curve stays 30 m
//                                   of centreline ahead). yaw is relative to the track in
//                                   both cases                         default track
//     (the motion keys below)
//   motion (ego and each opponent): either keyframes, or a constant speed in a lane
//     keyframes:   list             at least one; t strictly increasing; the first at t <= 0,
//                                   the last at or after the last frame's time, each:
//       t:         s, required      time
//       s:         m, required      along the track (or offset from the ego)
//       d:         m                across, left positive (or offset)  default 0
//       yaw_deg:   deg              relative to the track direction    default 0
//     or, instead of keyframes:
//     s:           m, required      at t = 0
//     d:           m                constant                           default 0
//     speed_mps:   m/s              constant ds/dt, s(t) = s + speed_mps * t; >= 0 for cars
//                                   relative to the track, any sign relative to the ego
//                                                                      default 0
//     yaw_deg:     deg              constant                           default 0
//   expect:        mapping          expectations for `sparksim run` (the evaluator reads them)
//     detector:    string           e.g. "oracle:paper_like"           default "" (the run's)
//     min_recall:  -                overall detection rate at 2 m, 0 to 1  default: no limit
//     max_ate_m:   m                overall ATE, nuScenes-style at 2 m (> 0) default: no limit
//     max_aoe_deg: deg              overall AOE, nuScenes-style at 2 m (> 0, <= 180)
//                                                                      default: no limit
//     min_found_2d: -               fraction of the cars in view the keypoint source finds
//                                   (2D IoU >= 0.5 with the amodal box), 0 to 1
//                                                                      default: no limit
//     max_keypoint_error_px: px     median error of the found cars' visible keypoints (> 0)
//                                                                      default: no limit
//     range_bins:  list             limits per range bin, each:
//       range_m:   [min, max], m, required   0 <= min < max; the cars whose range lies in
//                                   [min, max) and their detections (scenario_run.h)
//       min_recall, max_ate_m, max_aoe_deg, min_found_2d, max_keypoint_error_px: as above
//
// Interpolation: each coordinate (s, d, yaw) of a keyframed motion is a piecewise cubic
// Hermite curve through the keyframes with monotone slopes (PCHIP: Fritsch-Carlson with the
// weighted harmonic mean of Fritsch-Butland at interior keyframes and the shape-preserving
// three-point formula at the ends, as MATLAB pchip and SciPy PchipInterpolator). It passes
// through every keyframe exactly, is C1, stays monotone between keyframes where the keyframe
// values are monotone (s never runs backwards while the keyframes' s increase) and never
// overshoots a local extreme (a lane change in d does not swing past its target). Two
// keyframes give linear motion. Before the first and after the last keyframe the motion holds
// the end values.
//
// Checks at load time (each an InputError naming file, line and key):
// - keyframes out of time order (the later keyframe's `t`), the first keyframe after t = 0 or
//   the last before the last frame (that keyframe's `t`);
// - at every frame, every car (relative cars resolved) on the road: s within [0, length] on
//   open tracks and |d| <= track width / 2 (the car's key, e.g. `opponents[1]`);
// - at every frame, every car's footprint (yawed in the track frame) clear of the barrier faces
//   of the segment it stands on (width / 2 + kerb + run-off from the centreline);
// - at every frame, no two cars (the ego included) whose plan-view footprints
//   (options.car_length x options.car_width, grown by min_gap_m / 2 on every side) overlap:
//   the later car's key (the ego is first, then opponents in order) and the time;
// - a missing scene or camera file (the `scene` / `camera` key);
// - range bins with min >= max (`range_m`).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sparksim/asset/asset.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/scene/frame_plan.h"
#include "sparksim/scene/track.h"

namespace sparksim {

struct Keyframe {
  double t = 0.0;    // s
  double s = 0.0;    // m
  double d = 0.0;    // m
  double yaw = 0.0;  // rad
};

// One car's path over time in track coordinates (or offsets from the ego; see ScenarioCar).
struct Motion {
  // Keyframed: t strictly increasing, at least one. Constant speed: exactly one keyframe (the
  // pose at its t) and `speed` set.
  std::vector<Keyframe> keyframes;
  std::optional<double> speed;  // m/s: s(t) = keyframes[0].s + speed * (t - keyframes[0].t)

  // The pose at time t (see the interpolation rules above); outside the keyframes' times the
  // end values are held (constant-speed motions extrapolate). Requires at least one keyframe.
  CarOnTrack At(double t) const;
  // The rates of At's coordinates at time t (the derivative of the interpolation; zero where
  // the end values are held, the speed for constant-speed motions): the plan's motion over a
  // frame's window.
  CarOnTrackRate RateAt(double t) const;
};

// A motion with keyframes through `keyframes` (t strictly increasing; not checked here).
Motion KeyframedMotion(std::vector<Keyframe> keyframes);
// A car driving at constant `speed` (m/s) from (s, d) at t = 0 with constant yaw.
Motion ConstantSpeedMotion(double s, double d, double speed, double yaw = 0.0);

struct Limits {
  std::optional<double> min_recall;  // 0..1
  std::optional<double> max_ate_m;   // m
  std::optional<double> max_aoe;     // rad
  // The keypoint source in 2D (sparksim/detector/keypoint_accuracy.h): the fraction of cars in
  // view it finds (2D IoU >= 0.5), and the median error of their visible keypoints, px.
  std::optional<double> min_found_2d;           // 0..1
  std::optional<double> max_keypoint_error_px;  // px

  bool empty() const;
};

// The fields of Limits, in the order of the checks, with how the expect: block writes them:
// the parser, ConfigJson and the checks (sparksim/harness/metrics.h) go through this table.
struct LimitField {
  std::optional<double> Limits::*member;
  const char* yaml_key;  // in the expect: block: "max_aoe_deg"
  const char* json_key;  // in ConfigJson (the stored unit): "max_aoe"
  double lo;             // bounds of the value as written
  bool lo_inclusive;
  double hi;
  bool hi_inclusive;
  double scale;        // the value as written to the stored unit (deg to rad)
  const char* bounds;  // the message when out of bounds: "must be within [0, 1]"
};
const std::vector<LimitField>& LimitFields();

struct RangeLimits {
  double min_m = 0.0;  // bin is [min_m, max_m)
  double max_m = 0.0;
  Limits limits;
};

struct Expectations {
  std::string detector;  // "" when not given
  Limits overall;
  std::vector<RangeLimits> range_bins;
  int line = 0;  // line of the `expect` key, for messages
};

struct ScenarioCar {
  std::string name;
  Motion motion;
  bool relative_to_ego = false;           // s and d are offsets from the ego's
  std::optional<Eigen::Vector3f> livery;  // linear RGB; unset: the asset's own colour
};

struct ScenarioLoadOptions {
  double car_length = 5.233;  // m, footprint for the overlap check (EAV24)
  double car_width = 1.900;   // m
  double min_gap_m = 0.0;     // m, required clearance between two footprints (>= 0)

  // The options for a car asset of dimensions `car` (no gap).
  static ScenarioLoadOptions ForCar(const CarDimensions& car) {
    return {car.length, car.width, 0.0};
  }
  // Throws std::invalid_argument unless length and width are positive and the gap >= 0.
  void Check() const;
};

class Scenario : public FrameSource {
 public:
  const std::string& name() const { return name_; }
  const std::string& path() const { return path_; }  // the file it was loaded from
  const std::string& description() const { return description_; }
  double rate_hz() const { return rate_hz_; }
  double duration_s() const { return duration_s_; }
  const Motion& ego() const { return ego_; }
  const std::vector<ScenarioCar>& opponents() const { return opponents_; }
  const std::optional<Expectations>& expectations() const { return expectations_; }
  // The evaluation's ground-truth policy (`ground_truth_min_visible:`): count only the cars
  // with at least this many visible keypoints, the others DontCare; 0 (default) every car.
  int ground_truth_min_visible() const { return ground_truth_min_visible_; }
  // The scene's sun with the overridden direction; unset when the scenario has no `sun`.
  const std::optional<Sun>& sun() const { return sun_; }
  const std::optional<double>& exposure() const { return exposure_; }
  // Time of frame k, s: k / rate_hz.
  double FrameTime(std::int64_t frame) const { return static_cast<double>(frame) / rate_hz_; }

  // The poses at time t: the ego, and the opponents resolved to absolute track coordinates
  // (s wrapped on closed tracks). Throws std::out_of_range when a car leaves an open track.
  CarOnTrack EgoAt(double t) const;
  std::vector<CarOnTrack> OpponentsAt(double t) const;

  // FrameSource. scenes() holds the one scene; Plan() ignores the seed and throws
  // std::out_of_range unless 0 <= frame < num_frames().
  const std::vector<Scene>& scenes() const override { return scenes_; }
  const CameraConfig& camera() const override { return camera_; }
  std::int64_t num_frames() const override { return num_frames_; }
  FramePlan Plan(std::int64_t frame, std::uint64_t seed) const override;
  std::string ConfigJson() const override;

 private:
  friend class ScenarioParser;
  Scenario() = default;

  std::string name_;
  std::string path_;
  std::string description_;
  std::string scene_path_;  // as written in the file
  std::vector<Scene> scenes_;
  CameraConfig camera_;
  double rate_hz_ = 20.0;
  double duration_s_ = 0.0;
  int ground_truth_min_visible_ = 0;
  std::int64_t num_frames_ = 0;
  Motion ego_;
  std::vector<ScenarioCar> opponents_;
  std::optional<Expectations> expectations_;
  std::optional<Sun> sun_;
  std::optional<double> exposure_;
};

// Loads a scenario file strictly (keys and checks above). Throws InputError naming file,
// line and key on bad input, including a missing file; errors inside the scene or camera file
// name that file.
std::unique_ptr<Scenario> LoadScenario(const std::string& path,
                                       const ScenarioLoadOptions& options = {});
// The same from YAML text; `name` stands in for the file name in messages, and relative paths
// resolve against its directory.
std::unique_ptr<Scenario> LoadScenarioFromString(const std::string& text, const std::string& name,
                                                 const ScenarioLoadOptions& options = {});

}  // namespace sparksim
