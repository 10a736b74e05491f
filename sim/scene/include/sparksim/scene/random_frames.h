// Randomised datasets: a YAML configuration of distributions (scenes, ego position, number of
// opponents, their range and relative heading, sun, livery, exposure, split) and a sampler that
// turns (seed, frame) into a FramePlan (frame_plan.h). A RandomFrames is a FrameSource without
// an end (num_frames() == -1).
//
// Conventions (DESIGN.md): metres and radians inside, degrees only in YAML keys named `*_deg`.
// The targets the sampler draws are the label definitions of labeler.cc, so the labels
// reproduce them:
// - range: distance from the camera centre (world_from_ego * vehicle_from_cam) to the centre of
//   the car's 3D box (the vehicle-frame origin raised by half the box height along the car's
//   z), the label's `distance_m`;
// - relative heading: yaw of the opponent's x axis in the camera's ground frame (forward: the
//   optical axis projected on the world x-y plane, left: z cross forward), 0 = the opponent
//   drives away from the camera, counter-clockwise positive, the label's `heading` in
//   [0, 2 pi).
//
// YAML keys. Every key is optional unless marked required; an unknown or unused key is an
// error naming file, line and key (InputError, exit code 2). Relative paths are resolved
// against the directory of this file. A distribution {min, max} is uniform on [min, max)
// (integers: on min..max inclusive) and needs min <= max; a plain number instead of the
// mapping fixes the value (min = max). A {min, max} mapping that gives only one of the two
// keeps the default of the other.
//
//   scenes:          list, required   at least one, each:
//     file:          path, required   scene YAML (scenes/), loaded with LoadScene
//     weight:        -                relative frequency (> 0)           default 1
//   camera:          required         camera rig: a camera YAML path, or a mapping
//                                     {file: path, vehicle_from_cam: mount} (ParseCameraRig,
//                                     camera_io.h); the camera rides on the ego car
//   cars:            {min, max} int   opponents per frame, 0 <= min <= max <= 8 default 1, 4
//   range_m:         {min, max} m     camera-to-box-centre distance (label distance_m);
//                                     0 < min                            default 5, 120
//   heading_deg:     {min, max} deg   relative heading (label heading); max - min <= 360;
//                                     drawn values are wrapped to [0, 360) default 0, 360
//   lateral_m:       {min, max} m     the opponent's d on the track, drawn uniformly from this
//                                     interval intersected with the road band
//                                     |d| <= width / 2 - car_width / 2 of the frame's scene
//                                     (which must not be empty)          default -6, 6
//   ego:             mapping          the camera car (yaw 0: it drives along the track)
//     d_m:           {min, max} m     its d, intersected with the road band like lateral_m
//                                                                        default -4, 4
//                                     Its s is uniform over the track: [0, length) on closed
//                                     tracks; on open tracks [r, length - r - camera_x -
//                                     range_m.max) with r the footprint's half diagonal and
//                                     camera_x the camera's mount ahead of the ego's origin, so
//                                     that the farthest range fits ahead (an error when that
//                                     interval is empty)
//     max_attempts:  int              ego draws per frame (1 to 10000), see below default 10
//   sun:             mapping          replaces the scene's sun direction in every frame (the
//                                     defaults apply when the key is left out); the sun's
//                                     colour, intensity and size stay the scene's
//     elevation_deg: {min, max} deg   -90 to 90                          default 15, 75
//     azimuth_deg:   {min, max} deg   from +x towards +y; max - min <= 360 default 0, 360
//   night:           mapping          some frames at night under the scenes' floodlights (each
//                                     scene's night: block, or its defaults; docs/shading.md)
//     probability:   -                a frame's chance, 0 to 1           default 0
//   appearance:      mapping          each frame's look in place of its scene's (docs/shading.md);
//                                     labels are unchanged by it
//     pbr:           -                a frame's chance of the physically based model under
//                                     Preetham's sky (else the flat model and the scene's
//                                     gradient), 0 to 1                  default 0
//     turbidity:     {min, max}       Preetham's haze, 2 to 10           default 2, 6
//     textures:      -                a frame's chance of surface textures, with a seed of its
//                                     own, 0 to 1                        default 0
//   livery:          list of colours  one drawn uniformly per car (ParseColor, track.h: a name
//                                     or a quoted "#rrggbb"); [] keeps the asset's colour
//                                                                        default []
//   exposure:        {min, max}       renderer exposure (> 0)            default 0.45, 0.8
//   split:           mapping          fractions of frames, each >= 0, summing to 1 (within
//                                     1e-9); keys left out are 0 when the mapping is given
//     train, val, test: -                                                default 0.8, 0.1, 0.1
//   min_gap_m:       m                plan-view clearance between the footprints of any two
//                                     cars, the ego included (>= 0)      default 0.5
//   max_attempts:    int              lateral draws per car (1 to 10000) default 50
//   image_margin_px: px               the box centre must project inside the image grown by
//                                     this margin on every side (negative: shrunk; more than
//                                     minus half the smaller image side) default 0
//   motion:          mapping          the cars' rates over the frame's window, which a camera
//                                     shutter (camera_io.h) turns into rolling-shutter shear
//                                     and motion blur; left out: every car at rest. Each key
//                                     left out is 0:
//     ego_speed_mps:      {min, max} m/s    the ego's ds/dt, 0 to 150
//     ego_yaw_rate_deg_s: {min, max} deg/s  its yaw rate relative to the track, |.| <= 180
//     relative_speed_mps: {min, max} m/s    an opponent's ds/dt minus the ego's, |.| <= 100
//     lateral_speed_mps:  {min, max} m/s    an opponent's dd/dt, |.| <= 20
//   sensor:          mapping          frame-by-frame changes to the camera's sensor (a camera
//                                     with a sensor other than ideal; docs/camera.md); each
//                                     key left out keeps the camera's value:
//     read_noise_e:        {min, max} e-    read noise, 0 to 1000
//     ae_target:           {min, max}       auto-exposure's target (bright and dark frames)
//     white_balance_scale: {min, max}       the red and blue gains each multiplied by a draw
//                                           (a colour cast), 0.5 to 2
//
// Sampling of frame k with seed S. Every draw comes from CounterRng(S, k, purpose) (random.h),
// so a plan is a pure function of (configuration, S, k):
//   "scene"      the scene, by weight;
//   "cars"       the number of opponents n;
//   car i        (purpose HashCombine(PurposeId("car"), i), i = 0 .. n-1): its targets, range r
//                and heading h, then its livery; fixed for the frame;
//   "ego"        s, then d, once per ego attempt a = 0, 1, ...;
//   lateral i, a (purpose HashCombine(HashCombine(PurposeId("lateral"), i), a)): the d of each
//                of car i's placement attempts under ego attempt a;
//   "sun"        elevation, then azimuth;  "exposure";  "split";  "night" with `night`;
//   "appearance" with `appearance`: pbr, turbidity, textures, then the texture seed;
//   "sensor"     with `sensor`: read noise, auto-exposure target, red then blue white-balance
//                scale (each drawn only when its key is given);
//   "motion"     with `motion`: the ego's speed, then its yaw rate; motion i (purpose
//                HashCombine(PurposeId("motion"), i), i the opponent's index in the plan): its
//                relative speed, then its lateral speed. New purposes leave every other draw,
//                so a configuration without `motion` gives the same plans as before the key.
// Placing car i (in order, under one ego draw), attempt by attempt (up to max_attempts): draw
// d; walk forward along the track from the ego's s at that d (at most 2 r + car_length, never a
// full lap, never past the end of an open track) and find, in order, every s where the
// camera-to-box-centre distance crosses r. The walk runs on the box centre interpolated along
// s, computed once per scene at load time (polynomials of degree 5 in cells of at most 1 m that
// never straddle a segment join or a bank or grade knot, checked against Track::WorldFromTrack
// to 1e-10 m; a cell that fails the check is evaluated with WorldFromTrack). It skips only
// stretches that bounds on the distance's first and second derivatives along s prove free of
// crossings, and halves the cells it cannot skip down to 1 cm, so that no crossing is skipped
// unless it lies within 1 cm of another one (a 1 cm piece whose ends are on the same side of r
// is taken to hold none, one whose ends are on opposite sides one); each crossing is solved by
// Newton's method to 1e-10 m of s, and the exact distance there (WorldFromTrack) must be within
// 1e-6 m of r. At each crossing the yaw relative to the track is solved in closed form so that
// the relative heading is h exactly (banking and grade included), and the candidate is
// accepted when
//   - its box centre is in front of the camera, inside the lens model's valid region and
//     projects inside the image grown by image_margin_px;
//   - its footprint does not come closer than min_gap_m to the ego's or an already placed
//     car's (FootprintsOverlap with margin min_gap_m / 2 on each);
//   - its whole footprint (length x width, yawed) lies on the road: every corner's |d| <=
//     width / 2 (corners mapped to track coordinates near the car by Newton's method on the
//     interpolated surface, and with Track::ProjectToTrack unless that puts them more than
//     1e-7 m inside the edge);
// the checks are made on the interpolated track frame first, to reject, and on the exact pose
// (Track::WorldFromTrack) to accept (the road check, done within 1e-10 m of it, excepted).
// Otherwise the next crossing is tried, then the next d. A car not placed after max_attempts
// leaves the ego attempt incomplete: the ego is re-drawn (the targets stay) until one ego
// attempt places every car, up to ego.max_attempts; failing that, the attempt that placed the
// most cars (the earliest among equals) is kept and its unplaced cars are dropped (the frame
// has fewer opponents; Sample() reports them). So the placed cars' ranges and headings follow
// the configured distributions closely (with the default configuration 0.07 % of the cars are
// dropped, most of them far away on the esses), while the ego's s leans away from places where
// the drawn ranges cannot be seen (the middle of tight corners, the end of an open track).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sparksim/asset/asset.h"
#include "sparksim/core/yaml_reader.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/scene/frame_plan.h"
#include "sparksim/scene/track.h"

namespace sparksim {

namespace internal {
struct CentrePath;  // random_frames.cc
}

struct RandomFramesLoadOptions {
  double car_length = 5.233;  // m, footprint (EAV24)
  double car_width = 1.900;   // m, footprint and road band
  double car_height = 0.96;   // m, 3D box height: the box centre is at half of it

  // The options for a car asset of dimensions `car`.
  static RandomFramesLoadOptions ForCar(const CarDimensions& car) {
    return {car.length, car.width, car.height};
  }
  // Throws std::invalid_argument unless all three are positive and finite.
  void Check() const;
};

// A uniform distribution on [min, max) (min == max: that value).
struct UniformRange {
  double min = 0.0;
  double max = 0.0;

  bool operator==(const UniformRange&) const = default;
};

// The parsed configuration, in SI units (angles in radians).
struct RandomFramesConfig {
  struct SceneEntry {
    std::string file;  // as written in the YAML
    std::string path;  // resolved against the configuration file
    double weight = 1.0;
  };
  std::vector<SceneEntry> scenes;
  int cars_min = 1;
  int cars_max = 4;
  UniformRange range_m{5.0, 120.0};
  UniformRange heading{0.0, 6.283185307179586};  // rad
  UniformRange lateral_m{-6.0, 6.0};
  UniformRange ego_d_m{-4.0, 4.0};
  int ego_max_attempts = 10;
  UniformRange sun_elevation{0.2617993877991494, 1.3089969389957472};  // rad (15 to 75 deg)
  UniformRange sun_azimuth{0.0, 6.283185307179586};                    // rad
  double night_probability = 0.0;
  bool appearance = false;  // the `appearance` key is given
  double pbr_probability = 0.0;
  UniformRange turbidity{2.0, 6.0};
  double textures_probability = 0.0;
  std::vector<std::string> livery_names;  // as written
  std::vector<Eigen::Vector3f> liveries;  // linear RGB
  UniformRange exposure{0.45, 0.8};
  double split_train = 0.8;
  double split_val = 0.1;
  double split_test = 0.1;
  double min_gap_m = 0.5;
  int max_attempts = 50;
  double image_margin_px = 0.0;
  // The cars' motion over the frame's window (it shows only through a camera shutter):
  // unset, every car is at rest.
  struct Motion {
    UniformRange ego_speed_mps{0.0, 0.0};       // the ego's ds/dt
    UniformRange ego_yaw_rate{0.0, 0.0};        // rad/s, the ego's dyaw/dt
    UniformRange relative_speed_mps{0.0, 0.0};  // an opponent's ds/dt minus the ego's
    UniformRange lateral_speed_mps{0.0, 0.0};   // an opponent's dd/dt
  };
  std::optional<Motion> motion;
  // Frame-by-frame sensor changes; unset: none.
  struct Sensor {
    std::optional<UniformRange> read_noise_e, ae_target, white_balance_scale;
  };
  std::optional<Sensor> sensor;
};

// The targets drawn for one opponent and what became of them.
struct SampledCar {
  double range_m = 0.0;    // drawn camera-to-box-centre distance, m
  double heading = 0.0;    // drawn relative heading, rad, wrapped to [0, 2 pi)
  double lateral_m = 0.0;  // d of the placement (of the last attempt when dropped), m
  int attempts = 0;        // lateral draws used
  int plan_index = -1;     // index into FramePlan::cars; -1: dropped after max_attempts
};

// One sampled frame: the plan and, for every opponent drawn, its targets.
struct RandomFrame {
  FramePlan plan;
  std::vector<SampledCar> cars;  // in draw order; the placed ones are plan.cars in this order
  int ego_attempt = 1;           // the ego draw used, 1-based
};

class RandomFrames : public FrameSource {
 public:
  const std::vector<Scene>& scenes() const override { return scenes_; }
  const CameraConfig& camera() const override { return camera_; }
  std::int64_t num_frames() const override { return -1; }
  // Sample(frame, seed).plan.
  FramePlan Plan(std::int64_t frame, std::uint64_t seed) const override;
  // {"type": "random", scenes (file as written, name, weight, FNV-1a 64 of the file's bytes),
  // camera (intrinsics, vehicle_from_cam 4x4 row-major), the car dimensions, and every
  // distribution in SI units}, nlohmann::ordered_json, compact.
  std::string ConfigJson() const override;

  // The plan of frame `frame` (>= 0) with the drawn targets; see the sampling above.
  RandomFrame Sample(std::int64_t frame, std::uint64_t seed) const;

  const RandomFramesConfig& config() const { return config_; }
  const RandomFramesLoadOptions& options() const { return options_; }

  // Reads the configuration from a parsed file and calls file.Finish(); what the loaders below
  // use.
  static std::unique_ptr<RandomFrames> FromYaml(YamlFile& file,
                                                const RandomFramesLoadOptions& options);

 private:
  // What the sampler needs per scene, computed once.
  struct SceneBounds {
    UniformRange ego_s;      // m
    UniformRange ego_d;      // m, ego.d_m within the road band
    UniformRange lateral;    // m, lateral_m within the road band
    double edge_margin = 0;  // m, half diagonal of the footprint (open-track ends)
    // The box centre along the track as piecewise polynomials in s (immutable, shared by
    // copies).
    std::shared_ptr<const internal::CentrePath> path;
  };

  RandomFrames() = default;

  RandomFramesConfig config_;
  RandomFramesLoadOptions options_;
  std::vector<Scene> scenes_;
  std::vector<std::uint64_t> scene_hashes_;  // FNV-1a 64 of each scene file
  std::vector<SceneBounds> bounds_;
  std::vector<double> cumulative_weight_;  // normalised, last = 1
  CameraConfig camera_;
  std::optional<Camera> lens_;
};

// Loads a random dataset configuration strictly (see the keys above) with its scenes and
// camera. Throws InputError naming file, line and key on bad input (a missing scene file names
// the `scenes[i].file` key; errors inside a scene or camera file name that file), and
// std::invalid_argument when `options` fail Check().
std::unique_ptr<RandomFrames> LoadRandomFrames(const std::string& path,
                                               const RandomFramesLoadOptions& options = {});
// The same from YAML text; `name` stands in for the file name in messages, and relative paths
// resolve against its directory.
std::unique_ptr<RandomFrames> LoadRandomFramesFromString(
    const std::string& text, const std::string& name, const RandomFramesLoadOptions& options = {});

}  // namespace sparksim
