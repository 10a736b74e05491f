// `sparksim detect`: runs the SPARK detector over frames written by `sparksim render` or
// `sparksim dataset` and writes per-frame detections (JSON) and KITTI-format label files with
// scores (DetectFrames, sparksim/detector_pipeline.h):
//   OUT/detections/NAME.json   DetectionsToJson (sparksim/detector/detection3d.h)
//   OUT/keypoints2d/NAME.json  every 2D detection of the keypoint source, also those the
//                              visibility filter or PnP discarded (KeypointDetectionsToJson)
//   OUT/kitti/NAME.txt         label_2 lines with a 16th score column
//   OUT/summary.json           counts, the detector and PnP settings, mean timings, the
//                              keypoints' 2D accuracy against the labels by range
// With --eval, also the 3D metrics against the frames' labels (as `sparksim eval`):
//   OUT/metrics.json, OUT/metrics.md
#include <iostream>
#include <memory>
#include <optional>

#include "commands.h"
#include "detector_args.h"
#include "eval_report.h"
#include "option_flags.h"
#include "sparksim/core/progress.h"

namespace sparksim {
namespace {

struct DetectArgs {
  std::string frames;
  std::string out;
  std::optional<std::uint64_t> seed;
  bool force = false;
  bool eval = false;
  GroundTruthPolicy ground_truth;
  std::string annotation = "exact";
  int threads = 0;
  bool quiet = false;
  DetectorArgs detector;
};

nlohmann::ordered_json AnnotationJson(const AnnotationOptions& o) {
  nlohmann::ordered_json j;
  j["name"] = o.name;
  for (const AnnotationField& f : AnnotationFields()) j[f.key] = o.*f.value;
  return j;
}

void RunDetect(const DetectArgs& a) {
  const DetectorPipelineOptions options = DetectorOptionsFromArgs(a.detector);
  DetectRunOptions run;
  run.frames_dir = a.frames;
  run.out = a.out;
  run.seed = a.seed;
  run.threads = a.threads;
  run.force = a.force;
  run.keep_results = a.eval;
  run.annotation = LoadAnnotationOptions(a.annotation);
  Progress progress(StderrProgressOptions(a.quiet), std::cerr);
  run.progress = &progress;
  const DetectRunResult r = DetectFrames(options, run);
  std::cerr << "detect: " << r.frames << " frames, " << r.keypoint_detections
            << " keypoint detections -> " << r.detections << " 3D detections ("
            << r.discarded.too_few_points << " with too few points, "
            << r.discarded.solver_failed + r.discarded.behind_camera + r.discarded.below_road
            << " implausible) -> " << a.out << "\n";
  if (!a.eval) return;
  nlohmann::ordered_json extra;
  extra["detector"] = options.detector.Describe();
  extra["latency"] = {{"keypoints_ms_per_frame", r.keypoint_ms_per_frame()},
                      {"pnp_us_per_detection", r.pnp_us_per_detection()}};
  extra["keypoints"] = nlohmann::ordered_json::parse(r.keypoint_accuracy.ToJson());
  std::string policy = a.ground_truth.Describe();
  if (!run.annotation.exact()) {
    policy += "; the labels annotated as `" + run.annotation.name + "` (annotation noise)";
    extra["annotation"] = AnnotationJson(run.annotation);
  }
  WriteEvalReport(ApplyGroundTruthPolicy(EvalFramesOf(r), a.ground_truth, EvalOptions{}), policy,
                  a.out, extra, r.keypoint_accuracy.ToMarkdown(), {});
}

}  // namespace

void RegisterDetectCommand(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<DetectArgs>();
  CLI::App* cmd = app.add_subcommand(
      "detect", "Run the SPARK detector (keypoints -> visibility filter -> PnP) over frames");
  cmd->add_option("--frames", a->frames, "Frames: a `render` output or a `dataset` directory")
      ->required();
  cmd->add_option("--out", a->out, "Output directory")->required();
  cmd->add_option("--seed", a->seed, "Seed of the oracle's noise (default: each frame's seed)")
      ->check(SeedValidator());
  AddDetectorOptions(*cmd, a->detector);
  cmd->add_flag("--force", a->force, "Replace the detections of an earlier run in --out");
  cmd->add_flag("--eval", a->eval,
                "Also score the detections against the frames' labels (OUT/metrics.json, .md)");
  cmd->add_option("--gt-min-visible", a->ground_truth.min_visible,
                  "With --eval: count only the cars with at least this many visible keypoints, "
                  "the others DontCare (0: every car in view)")
      ->check(CLI::Range(0, 9))
      ->capture_default_str();
  cmd->add_option("--annotation", a->annotation,
                  "The labels as a real dataset's annotators would have made them, before the "
                  "detector and --eval see them: exact (as labelled), paper (SPARK's dataset) or "
                  "an annotation YAML")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads (0: all cores)")->capture_default_str();
  AddQuietFlag(*cmd, a->quiet);
  cmd->callback([a, &exit_code] {
    RunDetect(*a);
    exit_code = 0;
  });
}

}  // namespace sparksim
