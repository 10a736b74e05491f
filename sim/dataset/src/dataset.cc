#include "sparksim/dataset/dataset.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <stdexcept>

#include "journal.h"
#include "merge.h"
#include "sparksim/asset/asset.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_lock.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/hex.h"
#include "sparksim/core/interrupt.h"
#include "sparksim/core/parallel.h"
#include "sparksim/core/progress.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/geometry/random.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/frame_placer.h"
#include "sparksim/render/stage.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using internal::MergeWriter;
using internal::Unit;

constexpr const char* kTmpPrefix = ".tmp.";  // file_util's temporary names

std::string Join(const std::string& dir, const std::string& name) {
  return (fs::path(dir) / name).string();
}

// dataset.json: everything that determines the output bytes (not the shard, not the thread
// count, not the output path).
Json RunConfigJson(const FrameSource& source, const std::string& source_file,
                   const std::string& asset_path, const CarAsset& car, const DatasetOptions& o) {
  Json j;
  j["format"] = "sparksim-dataset";
  j["version"] = 2;  // 2: the journal (.sparksim/), the inputs' hashes
  j["source_file"] = source_file;
  j["source"] = Json::parse(source.ConfigJson());
  // The asset's content, not only its path: shards or a resume with a changed car (a keypoint
  // moved) must not join the dataset.
  Json keypoints = Json::array();
  for (const Eigen::Vector3d& k : car.keypoints) keypoints.push_back({k.x(), k.y(), k.z()});
  j["asset"] = {{"path", asset_path},
                {"fnv1a64", Hex(PurposeId(ReadFile(asset_path)), 16)},
                {"dims", {car.dims.length, car.dims.width, car.dims.height}},
                {"keypoints", keypoints}};
  j["seed"] = o.seed;
  j["num_frames"] = o.num_frames;
  j["formats"] = o.formats.names();
  j["labels_only"] = o.labels_only;
  j["overlay"] = o.overlay;
  j["jpeg_quality"] = o.jpeg_quality;
  j["resolution_scale"] = o.resolution_scale;
  j["pack"] = o.pack;
  j["kitti"] = {{"crop", o.kitti.crop},
                {"crop_width", o.kitti.crop_width},
                {"crop_height", o.kitti.crop_height},
                {"box", KittiBoxName(o.kitti.box)}};
  j["render"] = {{"spp", o.render.spp},
                 {"edge_spp", o.render.edge_spp},
                 {"adaptive", o.render.adaptive},
                 {"edge_luminance", o.render.edge_luminance},
                 {"edge_depth", o.render.edge_depth},
                 {"shadows", o.render.shadows}};
  return j;
}

// The locks a run holds on its output (LockOutput).
struct OutputLocks {
  FileLock directory, shard;
};

bool IsTemporary(const std::string& name) { return name.rfind(kTmpPrefix, 0) == 0; }

// The frame a temporary file belongs to (".tmp.<pid>.<NNNNNN>.ext"), or -1.
std::int64_t TmpFileFrame(const std::string& filename) {
  if (!IsTemporary(filename)) return -1;
  const auto pid_end = filename.find('.', std::char_traits<char>::length(kTmpPrefix));
  if (pid_end == std::string::npos) return -1;
  std::size_t i = pid_end + 1, j = i;
  while (j < filename.size() && std::isdigit(static_cast<unsigned char>(filename[j]))) ++j;
  if (j == i) return -1;
  return std::stoll(filename.substr(i, j - i));
}

// Removes the temporary files a killed run left behind: those of this shard's frames, and
// (unsharded) every other one. Only ever called under the run's lock.
void RemoveStaleTemporaries(const std::string& out, const Shard& shard, int pack) {
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    if (!IsTemporary(name)) continue;
    const std::int64_t frame = TmpFileFrame(name);
    if (shard.count == 1 || (frame >= 0 && shard.Owns(frame, pack))) fs::remove(entry.path());
  }
}

// The names a dataset run writes at the top of its directory: what --force may delete.
std::vector<std::string> DatasetEntries(const std::string& out) {
  std::vector<std::string> names = {"dataset.json", "manifest.json", "gt", "splits",
                                    fs::path(internal::RunStateDir(out)).filename().string()};
  DatasetSettings settings;
  settings.out = out;
  for (const DatasetOutput& output : DatasetOutputs()) {
    for (const std::string& name : output.make(settings)->Entries()) names.push_back(name);
  }
  return names;
}

// The directory's entries other than temporaries and the run's own state, sorted.
std::vector<std::string> UserVisibleEntries(const std::string& out) {
  std::vector<std::string> names;
  if (!fs::exists(out)) return names;
  const std::string state = fs::path(internal::RunStateDir(out)).filename().string();
  for (const auto& entry : fs::directory_iterator(out)) {
    const std::string name = entry.path().filename().string();
    if (!IsTemporary(name) && name != state) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string SomeNames(const std::vector<std::string>& names) {
  std::string text;
  for (std::size_t i = 0; i < names.size() && i < 5; ++i) text += (i ? ", " : "") + names[i];
  if (names.size() > 5) text += ", ... (" + std::to_string(names.size()) + " in all)";
  return text;
}

// The first top-level key of dataset.json that differs between two configurations.
std::string FirstDifference(const std::string& existing, const std::string& wanted) {
  try {
    const Json a = Json::parse(existing), b = Json::parse(wanted);
    for (auto it = b.begin(); it != b.end(); ++it) {
      if (!a.contains(it.key()) || a.at(it.key()) != it.value()) return it.key();
    }
  } catch (const Json::exception&) {
  }
  return "dataset.json";
}

// Takes the run's locks: an unsharded run (and --force) the directory's alone; a shard the
// directory's shared with the other shards, and its own.
void LockOutput(const DatasetOptions& o, OutputLocks& locks) {
  const std::string state = internal::RunStateDir(o.out);
  std::error_code ec;
  fs::create_directories(state, ec);
  if (ec) throw OutputError(state, ec.message());
  const bool whole = o.shard.count == 1;
  const std::string busy = "is being written by another sparksim process (it holds ";
  const std::string lock = (fs::path(state) / "lock").string();
  CheckInput(
      locks.directory.TryLock(lock, whole ? FileLock::Mode::kExclusive : FileLock::Mode::kShared),
      o.out, 0, "--out", busy + lock + (whole ? "; wait for it, or for the shards, to end)" : ")"));
  if (whole) return;
  const std::string shard_lock = internal::JournalPath(o.out, o.shard) + ".lock";
  CheckInput(locks.shard.TryLock(shard_lock, FileLock::Mode::kExclusive), o.out, 0, "--shard",
             busy + shard_lock + ": shard " + std::to_string(o.shard.index) + "/" +
                 std::to_string(o.shard.count) + " is running)");
}

// --force: an unsharded run clears a directory that holds a sparksim dataset and nothing else;
// a shard forgets its own frames (its journal), keeping the other shards'.
void ClearOutput(const DatasetOptions& o, const std::string& config_text) {
  const std::string config_path = Join(o.out, "dataset.json");
  if (o.shard.count > 1) {
    CheckInput(ReadFile(config_path) == config_text, config_path, 0,
               FirstDifference(ReadFile(config_path), config_text),
               "the other shards' frames were made with another configuration, and --force with "
               "--shard replaces only this shard's: delete the directory first");
    fs::remove(internal::JournalPath(o.out, o.shard));
    RemoveStaleTemporaries(o.out, o.shard, o.pack);
    return;
  }
  const std::string state = internal::RunStateDir(o.out);
  for (const auto& entry : fs::directory_iterator(o.out)) {
    if (entry.path() == fs::path(state)) continue;
    fs::remove_all(entry.path());
  }
  for (const auto& entry : fs::directory_iterator(state)) {
    if (entry.path().filename() != "lock") fs::remove_all(entry.path());
  }
}

// Makes `out` ready for this run: created, locked, cleared (--force) or checked against the
// configuration it holds (resume, other shards). A directory sparksim did not make is never
// written into, and never cleared.
void PrepareOutput(const DatasetOptions& o, const std::string& config_text, OutputLocks& locks) {
  const std::string config_path = Join(o.out, "dataset.json");
  CheckInput(!fs::exists(o.out) || fs::is_directory(o.out), o.out, 0, "--out",
             "is not a directory");
  const std::vector<std::string> entries = UserVisibleEntries(o.out);
  const bool force = o.existing == ExistingOutput::kForce;
  if (!entries.empty() && !fs::exists(config_path)) {
    throw InputError(o.out, 0, "--out",
                     force ? "holds no dataset.json, so sparksim did not make it: --force clears "
                             "only a sparksim dataset, and would delete " +
                                 SomeNames(entries) + ". Choose another directory"
                           : "is not empty and holds no dataset.json (it holds " +
                                 SomeNames(entries) + "): choose another directory");
  }
  if (force && !entries.empty() && o.shard.count == 1) {
    const std::vector<std::string> ours = DatasetEntries(o.out);
    std::vector<std::string> foreign;
    for (const std::string& name : entries) {
      if (std::find(ours.begin(), ours.end(), name) == ours.end()) foreign.push_back(name);
    }
    CheckInput(foreign.empty(), o.out, 0, "--out",
               "holds a dataset and " + SomeNames(foreign) +
                   ", which sparksim did not write: --force deletes only a dataset's own files; "
                   "move them out first");
  }
  LockOutput(o, locks);
  if (force && !entries.empty()) {
    ClearOutput(o, config_text);
  } else if (!entries.empty()) {
    const std::string existing = ReadFile(config_path);
    if (existing != config_text) {
      throw InputError(config_path, 0, FirstDifference(existing, config_text),
                       "the output directory holds a dataset made with another configuration "
                       "(pass --force to replace it)");
    }
    CheckInput(o.existing == ExistingOutput::kResume || o.shard.count > 1, o.out, 0, "--out",
               "is not empty: pass --resume to complete it or --force to start again");
  }
  if (o.shard.count == 1 || !entries.empty()) RemoveStaleTemporaries(o.out, o.shard, o.pack);
  if (!fs::exists(config_path)) WriteTextAtomically(config_path, config_text);
}

// The packs a run makes (a pack of one frame when unpacked): the shard's, less those an
// earlier run completed (--resume) and that verify against the journal's record.
std::vector<char> PacksToMake(const DatasetOptions& o, DatasetRunStats& stats) {
  const std::int64_t num_packs = (o.num_frames + o.pack - 1) / o.pack;
  std::vector<char> todo(static_cast<std::size_t>(num_packs), 0);
  std::map<std::int64_t, internal::JournalEntry> journal;
  if (o.existing == ExistingOutput::kResume) journal = internal::ReadJournals(o.out);
  std::vector<std::string> damage(static_cast<std::size_t>(num_packs));
  tbb::parallel_for(std::int64_t{0}, num_packs, [&](std::int64_t p) {
    const std::int64_t first = p * o.pack;
    if (!o.shard.Owns(first, o.pack)) return;
    const std::int64_t size = std::min<std::int64_t>(o.pack, o.num_frames - first);
    const std::optional<std::string> problem = internal::VerifyUnit(o.out, journal, first, size);
    if (problem && problem->empty()) return;
    if (problem) damage[static_cast<std::size_t>(p)] = *problem;
    todo[static_cast<std::size_t>(p)] = 1;
  });
  for (std::int64_t p = 0; p < num_packs; ++p) {
    const std::int64_t first = p * o.pack;
    if (!o.shard.Owns(first, o.pack)) continue;
    const std::int64_t size = std::min<std::int64_t>(o.pack, o.num_frames - first);
    (todo[static_cast<std::size_t>(p)] ? stats.frames_written : stats.frames_skipped) += size;
    const std::string& d = damage[static_cast<std::size_t>(p)];
    if (!d.empty()) {
      stats.frames_damaged += size;
      if (stats.damage.size() < 10) {
        stats.damage.push_back((o.pack > 1 ? "the pack at frame " : "frame ") +
                               std::to_string(first) + ": " + d);
      }
    }
  }
  return todo;
}

// A frame's labels texts: gt/ first, then the outputs' LabelsDirs in order.
struct FrameTexts {
  std::vector<std::string> texts;
  std::string split;
};

// A run: the source's frames through the frame pipeline and the selected outputs.
class DatasetRun {
 public:
  DatasetRun(const FrameSource& source, const std::string& source_file, const CarAsset& car,
             const DatasetOptions& o);

  // Frame k: every file but its labels files, whose texts it returns, and what the merge needs
  // of it (when `merge_frame` is given).
  FrameTexts Process(std::int64_t k, MergeFrame* merge_frame);
  // The labels files of the frames [first, first + texts.size()): a pack or (unpacked) one
  // frame, its completion mark.
  void WriteLabels(std::int64_t first, std::span<const FrameTexts> texts) const;
  // Every file of the frames [first, first + texts.size()) (labels files first), for the
  // journal.
  std::vector<std::string> UnitFiles(std::int64_t first, std::span<const FrameTexts> texts) const;

  std::int64_t cars_labelled() const { return cars_labelled_.load(); }
  void set_merge(const MergeWriter* merge) { merge_ = merge; }

 private:
  // Per-thread frames, their buffers reused from frame to frame.
  struct Workspace {
    Frame camera;
    std::vector<Frame> cameras;  // each output's own, in order
  };

  const DatasetOptions& o_;
  const DatasetSettings settings_;
  std::vector<std::unique_ptr<DatasetFormat>> outputs_;
  // Each output's cameras: their indices in the pipeline.
  std::vector<std::vector<int>> output_cameras_;
  std::vector<std::string> labels_dirs_;  // gt, then the outputs'
  FramePlacer placer_;
  std::optional<FramePipeline> pipeline_;
  tbb::enumerable_thread_specific<Workspace> workspaces_;
  std::atomic<std::int64_t> cars_labelled_{0};
  const MergeWriter* merge_ = nullptr;
};

DatasetRun::DatasetRun(const FrameSource& source, const std::string& source_file,
                       const CarAsset& car, const DatasetOptions& o)
    : o_(o),
      settings_(o.Settings()),
      outputs_(MakeDatasetOutputs(settings_)),
      placer_(source, source_file, car) {
  const CameraConfig rig = ScaledRig(source.camera(), o.resolution_scale);
  FrameOptions frame_options;
  frame_options.render = o.render;
  frame_options.labels.visibility = source.visibility();
  frame_options.images =
      !o.labels_only && std::any_of(outputs_.begin(), outputs_.end(),
                                    [](const auto& output) { return output->ReadsCameraImages(); });
  if (!o.labels_only) {
    std::vector<CameraIntrinsics> cameras = {rig.intrinsics};
    for (const auto& output : outputs_) {
      for (const CameraIntrinsics& c : output->Cameras(rig.intrinsics)) cameras.push_back(c);
    }
    CheckImageMemory(cameras, tbb::this_task_arena::max_concurrency(), "resolution_scale",
                     rig.sensor);
  }
  // Set-up in parallel: the labeler's hulls and every scene's track and BVHs (a shard of a
  // few frames may not use them all; a run of thousands does).
  tbb::parallel_invoke([&] { pipeline_.emplace(car, rig, frame_options); },
                       [&] { placer_.BuildAll(); });
  labels_dirs_ = {"gt"};
  for (const auto& output : outputs_) {
    std::vector<int>& cameras = output_cameras_.emplace_back();
    for (const CameraIntrinsics& c : output->Cameras(rig.intrinsics)) {
      cameras.push_back(pipeline_->AddCamera(c, !o.labels_only));
    }
    for (const std::string& dir : output->LabelsDirs()) labels_dirs_.push_back(dir);
  }
}

FrameTexts DatasetRun::Process(std::int64_t k, MergeFrame* merge_frame) {
  Workspace& ws = workspaces_.local();
  const FramePlacer::Frame f = placer_.Place(k, o_.seed, &*pipeline_);
  const FramePlan& plan = f.plan;
  const Stage& stage = *f.stage;
  const PlacedFrame& placed = f.placed;
  pipeline_->Shoot(stage, plan, placed, o_.seed, 0, ws.camera);
  ws.camera.labels.split = plan.split;
  const JsonLayout layout = o_.pack > 1 ? JsonLayout::kOneLine : JsonLayout::kIndented;
  FrameTexts texts;
  texts.split = plan.split;
  texts.texts.push_back(FrameLabelsToJson(ws.camera.labels, layout));
  DatasetFrame frame;
  frame.index = k;
  frame.name = settings_.FrameName(k);
  frame.split = plan.split;
  frame.camera = &ws.camera;
  for (std::size_t i = 0; i < outputs_.size(); ++i) {
    const std::vector<int>& cameras = output_cameras_[i];
    ws.cameras.resize(std::max(ws.cameras.size(), cameras.size()));
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      pipeline_->Shoot(stage, plan, placed, o_.seed, cameras[c], ws.cameras[c]);
      ws.cameras[c].labels.split = plan.split;
    }
    frame.cameras = std::span<const Frame>(ws.cameras.data(), cameras.size());
    outputs_[i]->WriteFrame(frame, texts.texts);
  }
  std::int64_t in_view = 0;
  for (const CarLabel& c : ws.camera.labels.cars) in_view += c.in_view ? 1 : 0;
  cars_labelled_ += in_view;
  if (merge_frame) *merge_frame = merge_->Prepare(k, ws.camera.labels);
  return texts;
}

void DatasetRun::WriteLabels(std::int64_t first, std::span<const FrameTexts> texts) const {
  // The outputs' directories first, gt/ last: gt/ marks the frames complete.
  for (std::size_t d = labels_dirs_.size(); d-- > 0;) {
    const std::string path =
        Join(o_.out, FrameLabelsLocation(first, o_.num_frames, o_.pack, labels_dirs_[d]).file);
    if (o_.pack <= 1) {
      WriteTextAtomically(path, texts[0].texts[d]);
      continue;
    }
    std::vector<std::string_view> lines;
    lines.reserve(2 * texts.size());
    for (const FrameTexts& t : texts) {
      lines.push_back(t.texts[d]);
      lines.push_back("\n");
    }
    WriteTextAtomically(path, lines);
  }
}

std::vector<std::string> DatasetRun::UnitFiles(std::int64_t first,
                                               std::span<const FrameTexts> texts) const {
  std::vector<std::string> files;
  for (const std::string& dir : labels_dirs_) {
    files.push_back(FrameLabelsLocation(first, o_.num_frames, o_.pack, dir).file);
  }
  for (std::size_t i = 0; i < texts.size(); ++i) {
    for (const auto& output : outputs_) {
      output->ManifestFiles(first + static_cast<std::int64_t>(i), texts[i].split, files);
    }
  }
  // A format may list its labels file (a pack's, for each of its frames) again.
  std::vector<std::string> unique;
  for (std::string& f : files) {
    if (std::find(unique.begin(), unique.end(), f) == unique.end()) unique.push_back(std::move(f));
  }
  return unique;
}

}  // namespace

Shard ParseShard(const std::string& text) {
  Shard s;
  const auto slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    std::size_t used_i = 0, used_n = 0;
    s.index = std::stoi(text.substr(0, slash), &used_i);
    s.count = std::stoi(text.substr(slash + 1), &used_n);
    if (used_i != slash || used_n != text.size() - slash - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw std::invalid_argument("expected i/N, got '" + text + "'");
  }
  if (s.count < 1 || s.index < 0 || s.index >= s.count) {
    throw std::invalid_argument("needs 0 <= i < N, got '" + text + "'");
  }
  return s;
}

void DatasetOptions::Check() const {
  if (out.empty()) throw OptionError("out", "required");
  if (num_frames <= 0) throw OptionError("num_frames", "must be positive");
  if (num_frames > kMaxDatasetFrames) {
    throw OptionError("num_frames", "at most " + std::to_string(kMaxDatasetFrames) +
                                        " frames in one dataset (a run keeps a byte per frame "
                                        "or pack); make several datasets");
  }
  if (formats.empty()) throw OptionError("formats", "at least one format");
  if (labels_only && overlay) throw OptionError("overlay", "needs images (drop labels only)");
  if (jpeg_quality < 1 || jpeg_quality > 100)
    throw OptionError("jpeg_quality", "must be in 1..100");
  if (!(resolution_scale > 0.0 && resolution_scale <= 4.0)) {
    throw OptionError("resolution_scale", "must be in (0, 4]");
  }
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count) {
    throw OptionError("shard", "needs 0 <= i < N");
  }
  if (threads < 0) throw OptionError("threads", "must be >= 0");
  if (pack < 1 || pack > 100000) throw OptionError("pack", "must be in 1..100000");
  try {
    kitti.Check();
    render.Check();
  } catch (const OptionError& e) {
    throw OptionError(
        (e.key() == "crop_width" || e.key() == "crop_height" || e.key() == "box" ? "kitti."
                                                                                 : "render.") +
            e.key(),
        e.message());
  }
}

DatasetSettings DatasetOptions::Settings() const {
  DatasetSettings s;
  s.out = out;
  s.num_frames = num_frames;
  s.pack = pack;
  s.formats = formats;
  s.labels_only = labels_only;
  s.overlay = overlay;
  s.jpeg_quality = jpeg_quality;
  s.kitti = kitti;
  s.seed = seed;
  return s;
}

DatasetRunStats RunDataset(const FrameSource& source, const std::string& source_file,
                           const std::string& asset_path, const DatasetOptions& o) {
  o.Check();
  if (source.num_frames() >= 0 && o.num_frames > source.num_frames()) {
    throw OptionError("num_frames", source_file + " has " + std::to_string(source.num_frames()) +
                                        " frames, asked for " + std::to_string(o.num_frames));
  }
  const CarAsset car = LoadCarAsset(asset_path);
  const std::string config_text =
      RunConfigJson(source, source_file, asset_path, car, o).dump(2) + "\n";
  OutputLocks locks;
  PrepareOutput(o, config_text, locks);
  internal::JournalWriter journal(o.out, o.shard);
  DatasetRunStats stats;
  const std::vector<char> todo = PacksToMake(o, stats);
  const bool packed = o.pack > 1;
  DatasetRun run(source, source_file, car, o);
  // An unsharded run merges as it goes: the frames pass to the merge in frame order.
  std::optional<MergeWriter> merge;
  if (o.shard.count == 1) merge.emplace(o.out);
  if (merge) run.set_merge(&*merge);
  ProgressTask progress(o.progress, "dataset", stats.frames_written + stats.frames_skipped,
                        stats.frames_skipped);

  // Units (a pack, or 64 frames unpacked) run in parallel, and the frames of a unit too, each
  // frame on its thread's workspace; a frame's own parallel work (rendering) is isolated so
  // that a waiting thread never starts another frame on the same workspace. Frames an earlier
  // run completed are read back for the merge.
  const auto make = [&](Unit& u) {
    std::vector<std::int64_t> frames;  // made now
    std::vector<char> made(static_cast<std::size_t>(u.count), 0);
    for (std::int64_t k = u.first; k < u.first + u.count; ++k) {
      if (!todo[static_cast<std::size_t>(k / o.pack)]) continue;
      frames.push_back(k);
      made[static_cast<std::size_t>(k - u.first)] = 1;
    }
    if (merge) u.frames.resize(static_cast<std::size_t>(u.count));
    std::vector<FrameTexts> texts(frames.size());
    // Each frame to its end even when another unit's error cancels the pipeline (parallel.h):
    // a frame cut short would leave a pack with empty lines or a half-rendered image behind
    // a completion mark. The first error in frame order is raised.
    const std::vector<std::exception_ptr> errors =
        ParallelForEachIndex(frames.size(), [&](std::size_t i) {
          ThrowIfInterrupted();  // between frames: a frame under way is finished or dropped whole
          const std::int64_t k = frames[i];
          MergeFrame* merge_frame =
              merge ? &u.frames[static_cast<std::size_t>(k - u.first)] : nullptr;
          tbb::this_task_arena::isolate([&] { texts[i] = run.Process(k, merge_frame); });
          if (!packed) {
            const std::span<const FrameTexts> one(&texts[i], 1);
            run.WriteLabels(k, one);
            journal.Record(k, 1, run.UnitFiles(k, one));
          }
          progress.Add();
        });
    const auto failed = std::find_if(errors.begin(), errors.end(),
                                     [](const std::exception_ptr& e) { return e != nullptr; });
    if (failed != errors.end()) {
      // Unpacked, a frame an earlier run completed may come before it: read back first.
      const std::int64_t k = frames[static_cast<std::size_t>(failed - errors.begin())];
      if (merge && !packed) {
        for (std::int64_t j = k; j < u.first + u.count; ++j) {
          made[static_cast<std::size_t>(j - u.first)] = 1;
        }
        internal::ReadFrames(*merge, made, u);
      }
      std::rethrow_exception(*failed);
    }
    if (packed && !frames.empty()) {
      run.WriteLabels(u.first, texts);
      journal.Record(u.first, u.count, run.UnitFiles(u.first, texts));
    }
    if (merge) internal::ReadFrames(*merge, made, u);
  };
  internal::ForEachUnit(o.num_frames, UnitFrames(o.pack), make, [&](Unit& u) {
    if (merge) merge->Add(u);
  });
  progress.End();
  stats.cars_labelled = run.cars_labelled();
  if (merge) {
    merge->Finish();
    stats.finalized = true;
  }
  return stats;
}

}  // namespace sparksim
