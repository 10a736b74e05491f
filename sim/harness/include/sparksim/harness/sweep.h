// Sensitivity sweeps (`sparksim sweep SWEEP.yaml --out DIR`): the detector's pose errors over a
// grid of opponent geometry (range, relative heading, lateral offset) and detector settings
// (keypoint noise, t_vis, PnP method, camera calibration error), labels only.
//
// Each geometry cell places one opponent on the scene's track ahead of the ego: its box centre
// `range` metres from the camera (along the track direction, `lateral` metres to the left of
// the ego's line), turned by `heading` relative to the track (0: driving away from the
// camera). The frame is labelled once (exact visibility against the car itself and the track);
// then every detector variant runs `repeats` times on it, each repeat with its own oracle seed
// (CounterRng(seed, cell, repeat)), and the errors of the detections matched to the car
// (source id) are aggregated per (geometry x variant) cell.
//
// YAML keys (every key optional unless marked; unknown keys are errors with file, line, key):
//   name:               string      default: the file stem
//   scene:              path, required (relative to this file)
//   camera:             camera rig, required (camera YAML path or {file, vehicle_from_cam})
//   ego:                {s: m, d: m}                      default {s: 100, d: 0}
//   range_m:            axis, m      camera to the box centre          default [5, 120, 5]
//   heading_deg:        axis, deg    relative heading                  default [0, 345, 15]
//   lateral_m:          axis, m      offset of the opponent's line     default [2]
//   detector:           oracle preset or YAML (the base noise model), or onnx:MODEL.onnx (a
//                       keypoint network on rendered cells, below)      default "exact"
//   noise_px:           axis, px     replaces the base's pixel_sigma_px default: the base's
//   t_vis:              axis                                          default [0.5]
//   pnp:                list of methods (sqpnp, epnp, iterative, ransac) default [sqpnp]
//   focal_error:        axis         relative error of the detector's fx, fy  default [0]
//   distortion_error:   axis         relative error of its k1, k2, k3  default [0]
//   repeats:            int >= 1                                       default 4
//   seed:               int                                            default 1
// Motion (the rolling-shutter study; any of these keys makes every cell a moving frame):
//   ego_speed_mps:      axis, m/s    the ego's speed along the track          default [0]
//   ego_yaw_rate_deg_s: axis, deg/s  the ego's yaw rate (turning left > 0)     default [0]
//   relative_speed_mps: axis, m/s    the opponent's speed minus the ego's    default [0]
//   readout_ms:         axis, ms     the camera's readout (its exposure kept) default the camera's
//   pnp_row_time:       list of off (SPARK's PnP as published), rotation, full: the
//                       row-time-aware variants (sparksim/detector/pnp.h)  default [off]
// and the CSV gains the columns ego_speed_mps, ego_yaw_rate_deg_s, relative_speed_mps,
// readout_ms and pnp_row_time after the others.
// An axis is a list of values, or {from: a, to: b, step: s} (inclusive of b within 1e-9).
//
// With `detector: onnx:MODEL.onnx` (relative to this file; its sidecar gives the input size
// and thresholds, docs/detector.md) every geometry cell is rendered at the camera's size, once
// per repeat (each repeat with its own anti-aliasing seed, so repeats differ by sampling only),
// and the network runs on the image; `noise_px` is refused (the network makes its own errors).
// The car's detection is the highest-scored one whose 2D box overlaps its amodal box by
// IoU >= 0.5. Extra keys: `edge_spp` (int, default 16) and `spp` (default 1) of the render.
//
// Output: DIR/sweep.csv, one row per cell (columns in SweepCsvHeader()), then DIR/plots/*.png
// from tools/plot_sweep.py when Debian's python3-matplotlib is present.
//   errors per matched detection: translation = BEV (ego x-y) distance of the box origins,
//   depth = |z| and lateral = |x| differences in the camera frame, yaw = smallest yaw
//   difference in the ego frame; per cell the detection rate (matched detections / repeats)
//   and the median and 90th percentile of each error (empty when nothing was detected).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sparksim/asset/asset.h"
#include "sparksim/detector/onnx_yolo_pose.h"
#include "sparksim/detector/oracle_keypoints.h"
#include "sparksim/detector/pnp.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/renderer.h"
#include "sparksim/scene/frame_plan.h"

namespace sparksim {

class Progress;

struct SweepConfig {
  std::string name;
  std::string scene_path;
  CameraConfig camera;
  double ego_s = 100.0, ego_d = 0.0;
  std::vector<double> range_m, heading_deg, lateral_m;
  OracleOptions base;
  std::string network;  // ONNX model path; empty: the oracle `base`
  YoloPoseOptions network_options;
  RenderOptions render;          // for a network
  std::vector<double> noise_px;  // empty: the base's
  std::vector<double> t_vis;
  std::vector<PnpMethod> pnp;
  std::vector<double> focal_error, distortion_error;
  int repeats = 4;
  std::uint64_t seed = 1;
  // Motion: on when any of its keys is given.
  bool motion = false;
  std::vector<double> ego_speed_mps = {0.0}, ego_yaw_rate_deg_s = {0.0},
                      relative_speed_mps = {0.0}, readout_ms;  // readout: the camera's when empty
  std::vector<PnpOptions::RowTime> pnp_row_time = {PnpOptions::RowTime::kOff};
};

// Loads a sweep file strictly. Throws InputError (file, line, key).
SweepConfig LoadSweep(const std::string& path);

struct SweepCell {
  double range_m = 0, heading_deg = 0, lateral_m = 0;
  double noise_px = 0, t_vis = 0, focal_error = 0, distortion_error = 0;
  PnpMethod pnp = PnpMethod::kSqpnp;
  double ego_speed_mps = 0, ego_yaw_rate_deg_s = 0, relative_speed_mps = 0, readout_ms = 0;
  PnpOptions::RowTime pnp_row_time = PnpOptions::RowTime::kOff;
  int visible_keypoints = 0;  // of the labelled car
  int repeats = 0, detected = 0;
  double detection_rate = 0;
  // median and 90th percentile; NaN when nothing was detected
  double translation_median = 0, translation_p90 = 0;
  double depth_median = 0, depth_p90 = 0;
  double lateral_median = 0, lateral_p90 = 0;
  double yaw_median_deg = 0, yaw_p90_deg = 0;
};

struct SweepOptions {
  std::string asset = "assets/eav24/eav24.glb";
  int threads = 0;
  // With a network: each cell's rendered frames, as DIR/GGGGGG_rR/rgb.jpg (JPEG q95, the
  // dataset's encoding) and labels.json, for cell G and repeat R. Empty: none.
  std::string frames_dir;
  // Counts the geometry cells, one frame each (task "sweep"); null: none.
  Progress* progress = nullptr;
};

struct SweepResult {
  bool motion = false;           // the config's: the CSV's motion columns
  std::vector<SweepCell> cells;  // geometry-major, then variant, in axis order
  std::int64_t pose_evaluations = 0;
};

// Runs the grid. Deterministic: the same config gives the same cells whatever the threads.
SweepResult RunSweep(const SweepConfig& config, const SweepOptions& options = {});

// The frame of geometry cell `cell` (frame number `cell`): on scene 0, the ego at (ego_s,
// ego_d), the opponent's box centre `range_m` from the camera along the track, `lateral_m` to
// the left of the ego's line, turned by `heading_deg`. Every command renders it alike
// (`sparksim render --scene S --ego s=..,d=.. --car s=..,d=..,yaw_deg=.. --frame cell`).
// Moving (the motion keys): the ego at `ego_speed_mps` along the track turning at
// `ego_yaw_rate_deg_s`, the opponent at ego_speed_mps + relative_speed_mps (positions at the
// timestamp as above).
FramePlan SweepCellPlan(const SweepConfig& config, const CarDimensions& car, std::int64_t cell,
                        double range_m, double heading_deg, double lateral_m,
                        double ego_speed_mps = 0.0, double ego_yaw_rate_deg_s = 0.0,
                        double relative_speed_mps = 0.0);
// The seed of repeat `repeat` (the oracle's, and with the cell's frame number the render's).
std::uint64_t SweepRepeatSeed(std::uint64_t seed, int repeat);

// The CSV's header, with the motion columns when `motion`.
std::string SweepCsvHeader(bool motion = false);
std::string SweepCsv(const SweepResult& result);  // header + rows, '\n'-terminated

}  // namespace sparksim
