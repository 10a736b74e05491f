#include "frame_args.h"

#include <stdexcept>
#include <utility>

#include "option_flags.h"
#include "sparksim/core/data_dir.h"
#include "sparksim/core/error.h"
#include "sparksim/scene/frame_source.h"
#include "sparksim/scene/planned_frames.h"

namespace sparksim {
namespace {

// "A:B" -> frames A .. B-1.
std::vector<std::int64_t> ParseFrameRange(const std::string& text) {
  const auto colon = text.find(':');
  std::int64_t a = 0, b = 0;
  try {
    if (colon == std::string::npos) throw std::invalid_argument("");
    std::size_t used_a = 0, used_b = 0;
    a = std::stoll(text.substr(0, colon), &used_a);
    b = std::stoll(text.substr(colon + 1), &used_b);
    if (used_a != colon || used_b != text.size() - colon - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw InputError("", 0, "--frames", "expected A:B (frames A .. B-1), got '" + text + "'");
  }
  CheckInput(0 <= a && a < b, "", 0, "--frames", "needs 0 <= A < B, got '" + text + "'");
  std::vector<std::int64_t> frames;
  for (std::int64_t k = a; k < b; ++k) frames.push_back(k);
  return frames;
}

}  // namespace

void AddFrameOptions(CLI::App& cmd, FrameArgs& args, bool multiple_frames) {
  cmd.add_option("--scenario", args.scenario, "Scripted scenario YAML (scenarios/)");
  cmd.add_option("--random", args.random, "Random dataset configuration YAML (with --seed)");
  cmd.add_option("--seed", args.seed, "Seed of the random frames and the anti-aliasing jitter")
      ->check(SeedValidator())
      ->capture_default_str();
  cmd.add_option("--frame", args.frame,
                 "Frame of the scenario or random configuration; with --scene, the frame's "
                 "number (labels.frame and, with --seed, the anti-aliasing jitter)")
      ->capture_default_str();
  if (multiple_frames) {
    cmd.add_option("--frames", args.frames, "Frames A:B (A .. B-1), each into OUT/NNNNNN/");
  }
  cmd.add_option("--scene", args.scene, "Scene YAML (scenes/), for a frame built here");
  cmd.add_option("--camera", args.camera, "Camera YAML (with --scene)")->capture_default_str();
  cmd.add_option("--asset", args.asset, "Car asset (glTF or assimp + keypoints.yaml)")
      ->capture_default_str();
  cmd.add_option("--ego", args.ego,
                 "Ego car in track coordinates: s=M,d=M[,yaw_deg=D][,speed_mps=V]"
                 "[,yaw_rate_deg_s=W] (the rates matter under a camera shutter)")
      ->capture_default_str();
  cmd.add_option("--car", args.cars,
                 "An opponent: s=M,d=M[,yaw_deg=D][,livery=COLOUR][,speed_mps=V][,lateral_mps=V]"
                 "[,yaw_rate_deg_s=W] (repeat for more cars)");
}

FrameSelection::FrameSelection(const FrameArgs& args) : seed_(args.seed) {
  const int sources = !args.scenario.empty() + !args.random.empty() + !args.scene.empty();
  CheckInput(sources == 1, "", 0, "--scenario/--random/--scene", "give exactly one of them");
  car_ = LoadCarAsset(FindData(args.asset));
  bool command_line = false;
  if (!args.scenario.empty() || !args.random.empty()) {
    const bool scenario = !args.scenario.empty();
    source_file_ = scenario ? args.scenario : args.random;
    source_ = LoadFrameSource(scenario ? FrameSourceKind::kScenario : FrameSourceKind::kRandom,
                              source_file_, car_.dims);
  } else {
    CheckInput(args.frames.empty(), "", 0, "--frames", "only with --scenario or --random");
    Scene scene = LoadScene(args.scene);
    CameraConfig camera = LoadCameraYaml(FindData(args.camera));
    source_ =
        std::make_unique<PlannedFrames>(std::move(scene), std::move(camera),
                                        ParsePlannedFrame(args.ego, args.cars, "--ego", "--car"));
    source_file_ = args.scene;
    command_line = true;
  }
  CheckInput(args.scene.empty() || args.cars.empty() || command_line, "", 0, "--car",
             "only with --scene");
  if (!args.frames.empty()) {
    CheckInput(!command_line, "", 0, "--frames", "only with --scenario or --random");
    frames_ = ParseFrameRange(args.frames);
  } else {
    frames_ = {args.frame};
  }
  const std::int64_t n = source_->num_frames();
  for (std::int64_t k : frames_) {
    CheckInput(
        k >= 0 && (n < 0 || k < n), source_file_, 0, args.frames.empty() ? "--frame" : "--frames",
        "frame " + std::to_string(k) + " is outside the source's " + std::to_string(n) + " frames");
  }
  // A frame given on the command line names no file: its errors name the flags.
  placer_ = std::make_unique<FramePlacer>(*source_, command_line ? "" : source_file_, car_,
                                          command_line ? "--ego/--car s" : "");
}

}  // namespace sparksim
