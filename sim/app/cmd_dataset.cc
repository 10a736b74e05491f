// `sparksim dataset`: YOLO-pose, KITTI and COCO datasets from a scripted scenario or a random
// dataset configuration, sharded and resumable; `sparksim dataset merge` completes a sharded
// run. The layout is documented in sim/dataset/include/sparksim/dataset/dataset.h and
// docs/datasets.md.
#include <tbb/global_control.h>

#include <chrono>
#include <iostream>
#include <memory>
#include <optional>

#include "commands.h"
#include "option_flags.h"
#include "sparksim/asset/asset.h"
#include "sparksim/core/data_dir.h"
#include "sparksim/core/error.h"
#include "sparksim/core/progress.h"
#include "sparksim/dataset/dataset.h"
#include "sparksim/scene/frame_source.h"

namespace sparksim {
namespace {

struct DatasetArgs {
  std::string scenario;
  std::string random;
  std::string asset = "assets/eav24/eav24.glb";
  std::int64_t frames = 0;
  std::uint64_t seed = 0;
  std::string format = "yolo,kitti,coco";
  std::string out;
  std::string shard = "0/1";
  bool resume = false;
  bool force = false;
  bool labels_only = false;
  bool overlay = false;
  int jpeg_quality = 95;
  double resolution_scale = 1.0;
  int spp = 1;
  int edge_spp = 16;
  bool no_adaptive = false;
  bool no_shadows = false;
  bool kitti_crop = false;
  std::string kitti_box = "amodal";
  int threads = 0;
  int pack = 1;
  bool quiet = false;
  std::string merge_dir;
};

// The flags of DatasetOptions' fields whose names differ.
constexpr FlagRename kDatasetFlags[] = {
    {"num_frames", "--frames"}, {"formats", "--format"}, {"box", "--kitti-box"}};

void RunDatasetCommand(const DatasetArgs& a) {
  CheckInput(a.scenario.empty() != a.random.empty(), "", 0, "--scenario/--random",
             "give exactly one of them");
  CheckInput(!(a.resume && a.force), "", 0, "--resume/--force", "give at most one of them");
  DatasetOptions o;
  o.out = a.out;
  o.seed = a.seed;
  o.labels_only = a.labels_only;
  o.overlay = a.overlay;
  o.jpeg_quality = a.jpeg_quality;
  o.resolution_scale = a.resolution_scale;
  o.render.spp = a.spp;
  o.render.edge_spp = a.edge_spp;
  o.render.adaptive = !a.no_adaptive;
  o.render.shadows = !a.no_shadows;
  o.kitti.crop = a.kitti_crop;
  o.threads = a.threads;
  o.pack = a.pack;
  o.existing = a.resume  ? ExistingOutput::kResume
               : a.force ? ExistingOutput::kForce
                         : ExistingOutput::kRefuse;
  try {
    o.formats = ParseDatasetFormats(a.format);
    o.kitti.box = ParseKittiBox(a.kitti_box);
  } catch (const OptionError& e) {
    ThrowAsFlag(e, kDatasetFlags);
  }
  try {
    o.shard = ParseShard(a.shard);
  } catch (const std::invalid_argument& e) {
    throw InputError("", 0, "--shard", e.what());
  }

  const std::string asset = FindData(a.asset);
  const CarAsset car = LoadCarAsset(asset);
  const bool scenario = !a.scenario.empty();
  const std::string source_file = scenario ? a.scenario : a.random;
  const std::unique_ptr<FrameSource> source = LoadFrameSource(
      scenario ? FrameSourceKind::kScenario : FrameSourceKind::kRandom, source_file, car.dims);
  o.num_frames = a.frames > 0 ? a.frames : source->num_frames();
  CheckInput(o.num_frames > 0, "", 0, "--frames", "required with --random (a positive count)");
  try {
    o.Check();
  } catch (const OptionError& e) {
    ThrowAsFlag(e, kDatasetFlags);
  }
  std::optional<tbb::global_control> limit;
  if (a.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, a.threads);

  Progress progress(StderrProgressOptions(a.quiet), std::cerr);
  o.progress = &progress;
  const auto start = std::chrono::steady_clock::now();
  DatasetRunStats stats;
  try {
    stats = RunDataset(*source, source_file, asset, o);
  } catch (const OptionError& e) {
    ThrowAsFlag(e, kDatasetFlags);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const std::string& d : stats.damage) std::cerr << "damaged, made again: " << d << "\n";
  std::cerr << "dataset " << a.out << ": " << stats.frames_written << " frames written";
  if (stats.frames_damaged > 0) std::cerr << " (" << stats.frames_damaged << " of them damaged)";
  if (stats.frames_skipped > 0) {
    std::cerr << ", " << stats.frames_skipped << " already complete and verified";
  }
  std::cerr << " (" << stats.cars_labelled << " cars in view) in " << seconds << " s";
  if (o.shard.count > 1) {
    std::cerr << "; shard " << o.shard.index << "/" << o.shard.count
              << " done: run `sparksim dataset merge " << a.out << "` after the last shard";
  }
  std::cerr << "\n";
}

}  // namespace

void RegisterDatasetCommand(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<DatasetArgs>();
  CLI::App* cmd = app.add_subcommand(
      "dataset", "Generate a YOLO-pose / KITTI / COCO dataset (sharded, resumable)");
  cmd->add_option("--scenario", a->scenario, "Scripted scenario YAML (its frames)");
  cmd->add_option("--random", a->random, "Random dataset configuration YAML");
  cmd->add_option("--asset", a->asset, "Car asset")->capture_default_str();
  cmd->add_option("--frames", a->frames,
                  "Number of frames (required with --random; default: the scenario's)");
  cmd->add_option("--seed", a->seed, "Seed of every random draw")
      ->check(SeedValidator())
      ->capture_default_str();
  cmd->add_option("--format", a->format, "Formats: any of yolo,kitti,coco")->capture_default_str();
  cmd->add_option("--out", a->out, "Output directory");
  cmd->add_option("--shard", a->shard,
                  "This process's shard i/N (frames k with k mod N = i; with --pack, packs)")
      ->capture_default_str();
  cmd->add_option("--pack", a->pack,
                  "Frames per labels file: N > 1 writes gt/PPPPPP.jsonl, N labels.json per "
                  "file, one per line (for long labels-only runs)")
      ->capture_default_str();
  cmd->add_flag("--resume", a->resume, "Complete an interrupted run: redo only unfinished frames");
  cmd->add_flag("--force", a->force, "Delete the output directory's contents first");
  cmd->add_flag("--labels-only", a->labels_only, "Labels and label files only, no images");
  cmd->add_flag("--overlay", a->overlay, "Also write overlays/ (keypoints, 2D and 3D boxes)");
  cmd->add_option("--jpeg-quality", a->jpeg_quality, "JPEG quality 1-100")->capture_default_str();
  cmd->add_option("--resolution-scale", a->resolution_scale,
                  "Scale the camera's image size and intrinsics (0.5: 960x540)")
      ->capture_default_str();
  cmd->add_option("--spp", a->spp, "Samples per pixel away from edges")->capture_default_str();
  cmd->add_option("--edge-spp", a->edge_spp, "Samples per pixel at edges")->capture_default_str();
  cmd->add_flag("--no-adaptive", a->no_adaptive, "Every pixel gets --edge-spp samples");
  cmd->add_flag("--no-shadows", a->no_shadows, "No sun shadows");
  cmd->add_flag("--kitti-crop", a->kitti_crop,
                "KITTI: centre-crop the rectified image to 1242x375 (principal point shifted)");
  cmd->add_option("--kitti-box", a->kitti_box,
                  "KITTI 2D boxes from: amodal (projected mesh), mask (instance ids), keypoints")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads (0: all cores)")->capture_default_str();
  AddQuietFlag(*cmd, a->quiet);

  CLI::App* merge = cmd->add_subcommand(
      "merge", "Write the manifest and split files of a sharded run once every shard is done");
  merge->add_option("dir", a->merge_dir, "The shards' common output directory")->required();
  merge->callback([a, &exit_code] {
    const std::int64_t n = MergeDataset(a->merge_dir);
    std::cerr << "merged " << a->merge_dir << ": " << n << " frames\n";
    exit_code = 0;
  });
  cmd->callback([a, cmd, merge, &exit_code] {
    if (merge->parsed()) return;
    CheckInput(!a->out.empty(), "", 0, "--out", "required");
    RunDatasetCommand(*a);
    exit_code = 0;
  });
}

}  // namespace sparksim
