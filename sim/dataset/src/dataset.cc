#include "sparksim/dataset/dataset.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core/version.hpp>
#include <optional>
#include <span>
#include <sstream>
#include <stdexcept>

#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/json_writer.h"
#include "sparksim/core/parallel.h"
#include "sparksim/geometry/random.h"
#include "sparksim/io/coco_format.h"
#include "sparksim/io/frame_dir.h"
#include "sparksim/io/image_io.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/io/overlay.h"
#include "sparksim/io/yolo_format.h"
#include "sparksim/render/labeler.h"
#include "sparksim/render/stage.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr const char* kSplits[] = {"train", "val", "test"};
constexpr const char* kTmpPrefix = ".tmp.";  // file_util's temporary names

std::string Join(const std::string& dir, const std::string& name) {
  return (fs::path(dir) / name).string();
}

Json FormatsJson(const DatasetFormats& f) {
  Json j = Json::array();
  if (f.yolo) j.push_back("yolo");
  if (f.kitti) j.push_back("kitti");
  if (f.coco) j.push_back("coco");
  return j;
}

const char* KittiBoxName(KittiOptions::Box box) {
  switch (box) {
    case KittiOptions::Box::kAmodal:
      return "amodal";
    case KittiOptions::Box::kMask:
      return "mask";
    case KittiOptions::Box::kKeypoints:
      return "keypoints";
  }
  return "amodal";
}

// dataset.json: everything that determines the output bytes (not the shard, not the thread
// count, not the output path).
Json RunConfigJson(const FrameSource& source, const std::string& source_file,
                   const std::string& asset_path, const DatasetOptions& o) {
  Json j;
  j["format"] = "sparksim-dataset";
  j["version"] = 1;
  j["source_file"] = source_file;
  j["source"] = Json::parse(source.ConfigJson());
  j["asset"] = asset_path;
  j["seed"] = o.seed;
  j["num_frames"] = o.num_frames;
  j["formats"] = FormatsJson(o.formats);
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

bool DirectoryEmpty(const std::string& dir) { return !fs::exists(dir) || fs::is_empty(dir); }

// The frame a temporary file belongs to (".tmp.<pid>.<NNNNNN>.ext"), or -1.
std::int64_t TmpFileFrame(const std::string& filename) {
  if (filename.rfind(kTmpPrefix, 0) != 0) return -1;
  const auto pid_end = filename.find('.', std::char_traits<char>::length(kTmpPrefix));
  if (pid_end == std::string::npos) return -1;
  std::size_t i = pid_end + 1, j = i;
  while (j < filename.size() && std::isdigit(static_cast<unsigned char>(filename[j]))) ++j;
  if (j == i) return -1;
  return std::stoll(filename.substr(i, j - i));
}

// Removes the temporary files a killed run left behind: those of this shard's frames, and
// (unsharded) every other one.
void RemoveStaleTemporaries(const std::string& out, const Shard& shard, int pack) {
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    if (name.rfind(kTmpPrefix, 0) != 0) continue;
    const std::int64_t frame = TmpFileFrame(name);
    if (shard.count == 1 || (frame >= 0 && shard.Owns(frame, pack))) fs::remove(entry.path());
  }
}

// Makes `out` ready for this run: created, emptied (--force) or checked against the
// configuration it holds (resume, other shards).
void PrepareOutput(const DatasetOptions& o, const std::string& config_text) {
  const std::string config_path = Join(o.out, "dataset.json");
  if (o.existing == ExistingOutput::kForce && fs::exists(o.out)) {
    for (const auto& entry : fs::directory_iterator(o.out)) fs::remove_all(entry.path());
  }
  if (!DirectoryEmpty(o.out)) {
    CheckInput(fs::is_directory(o.out), o.out, 0, "--out", "is not a directory");
    CheckInput(fs::exists(config_path), o.out, 0, "--out",
               "is not empty and holds no dataset.json: choose another directory or pass "
               "--force to delete its contents");
    const std::string existing = ReadFile(config_path);
    if (existing != config_text) {
      // Name the first top-level key that differs.
      std::string key = "dataset.json";
      try {
        const Json a = Json::parse(existing), b = Json::parse(config_text);
        for (auto it = b.begin(); it != b.end(); ++it) {
          if (!a.contains(it.key()) || a.at(it.key()) != it.value()) {
            key = it.key();
            break;
          }
        }
      } catch (const Json::exception&) {
      }
      throw InputError(config_path, 0, key,
                       "the output directory holds a dataset made with another configuration "
                       "(pass --force to replace it)");
    }
    CheckInput(o.existing == ExistingOutput::kResume || o.shard.count > 1, o.out, 0, "--out",
               "is not empty: pass --resume to complete it or --force to start again");
    RemoveStaleTemporaries(o.out, o.shard, o.pack);
  }
  fs::create_directories(o.out);
  if (!fs::exists(config_path)) WriteTextAtomically(config_path, config_text);
}

// Per-thread image buffers, reused from frame to frame.
struct Workspace {
  RenderResult image;
  RenderResult kitti_image;
};

// What the merge needs of a frame: its manifest record and, for COCO, its image prepared.
struct MergeFrame {
  std::string split, scene;
  double time_s = 0.0;
  std::size_t cars = 0;
  int in_view = 0;
  CocoKeypointsWriter::PreparedImage coco;
};

MergeFrame MakeMergeFrame(const FrameLabels& labels, std::int64_t k, std::int64_t num_frames,
                          const CocoKeypointsWriter* coco) {
  MergeFrame f;
  f.split = labels.split;
  f.scene = labels.scene;
  f.time_s = labels.time_s;
  f.cars = labels.cars.size();
  for (const CarLabel& c : labels.cars) f.in_view += c.in_view ? 1 : 0;
  if (coco) {
    f.coco = coco->Prepare(
        k + 1, "images/" + labels.split + "/" + FrameName(k, num_frames) + ".jpg", labels);
  }
  return f;
}

// Consecutive frames [first, first + count) on their way through ForEachUnit: a pack, or
// UnitFrames(1) frames when unpacked.
struct Unit {
  std::int64_t first = 0, count = 0;
  std::vector<MergeFrame> frames;  // what the merge needs of them (when merging)
  std::exception_ptr error;
};

std::int64_t UnitFrames(int pack) { return pack > 1 ? pack : 64; }

// The units of [0, num_frames) through `make`, in parallel with a few units in flight, then
// `take`, in frame order. An error in `make` is raised when its unit's turn comes, so the first
// bad frame in frame order is the one reported.
void ForEachUnit(std::int64_t num_frames, std::int64_t unit_frames,
                 const std::function<void(Unit&)>& make, const std::function<void(Unit&)>& take) {
  std::int64_t next = 0;
  tbb::parallel_pipeline(static_cast<std::size_t>(2 * tbb::this_task_arena::max_concurrency() + 2),
                         tbb::make_filter<void, std::shared_ptr<Unit>>(
                             tbb::filter_mode::serial_in_order,
                             [&](tbb::flow_control& fc) -> std::shared_ptr<Unit> {
                               if (next >= num_frames) {
                                 fc.stop();
                                 return nullptr;
                               }
                               auto u = std::make_shared<Unit>();
                               u->first = next;
                               u->count = std::min(unit_frames, num_frames - next);
                               next += u->count;
                               return u;
                             }) &
                             tbb::make_filter<std::shared_ptr<Unit>, std::shared_ptr<Unit>>(
                                 tbb::filter_mode::parallel,
                                 [&](std::shared_ptr<Unit> u) {
                                   try {
                                     make(*u);
                                   } catch (...) {
                                     u->error = std::current_exception();
                                   }
                                   return u;
                                 }) &
                             tbb::make_filter<std::shared_ptr<Unit>, void>(
                                 tbb::filter_mode::serial_in_order, [&](std::shared_ptr<Unit> u) {
                                   if (u->error) {
                                     std::rethrow_exception(u->error);
                                   }
                                   take(*u);
                                 }));
}

// The files made of every frame: manifest.json, splits/, COCO's annotations/, KITTI's
// ImageSets/ and data.yaml. They are written as the frames come, in frame order (memory holds
// a few units and COCO's image entries), and committed by Finish, the manifest last.
class MergeWriter {
 public:
  // Reads `out`/dataset.json.
  explicit MergeWriter(std::string out);

  std::int64_t num_frames() const { return num_frames_; }
  int pack() const { return pack_; }
  bool coco() const { return formats_.coco; }
  std::int64_t unit_frames() const { return UnitFrames(pack_); }

  // The unit's frames (u.frames, moved out), in frame order.
  void Add(Unit& u);
  // Throws std::logic_error unless every frame was added.
  void Finish();

 private:
  struct Split {
    std::int64_t count = 0;
    std::string names;  // frame names not yet written to the lists
    std::unique_ptr<AtomicFile> list, kitti_list;
    std::unique_ptr<AtomicFile> coco_file;
    std::unique_ptr<CocoKeypointsStream> coco;
  };
  Split& SplitNamed(const std::string& split);
  void FlushNames(Split& s, std::size_t at_least);
  void WriteRecord(std::int64_t k, const MergeFrame& r);

  static constexpr std::size_t kFlush = 1 << 20;
  std::string out_;
  Json config_;
  std::int64_t num_frames_ = 0;
  DatasetFormats formats_;
  bool labels_only_ = false, overlay_ = false;
  int pack_ = 1;
  std::map<std::string, Split> splits_;
  std::unique_ptr<AtomicFile> manifest_;
  JsonWriter manifest_text_{kFlush + 8192, 1};  // nlohmann's dump(1) layout
  std::int64_t next_ = 0;                       // the next frame to add
};

// Fills the frames of `u` not marked in `have` (all when it is empty) from their labels files.
void ReadFrames(const std::string& out, const MergeWriter& merge, const std::vector<char>& have,
                Unit& u);

}  // namespace

DatasetFormats ParseDatasetFormats(const std::string& text) {
  DatasetFormats f;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "yolo") {
      f.yolo = true;
    } else if (item == "kitti") {
      f.kitti = true;
    } else if (item == "coco") {
      f.coco = true;
    } else {
      throw std::invalid_argument("unknown format '" + item + "' (expected yolo, kitti, coco)");
    }
  }
  if (!f.yolo && !f.kitti && !f.coco) throw std::invalid_argument("no format given");
  return f;
}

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
  if (out.empty()) throw std::invalid_argument("--out: required");
  if (num_frames <= 0) throw std::invalid_argument("--frames: must be positive");
  if (!formats.yolo && !formats.kitti && !formats.coco) {
    throw std::invalid_argument("--format: at least one of yolo, kitti, coco");
  }
  if (labels_only && overlay) {
    throw std::invalid_argument("--overlay: needs images (drop --labels-only)");
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    throw std::invalid_argument("--jpeg-quality: must be in 1..100");
  }
  if (!(resolution_scale > 0.0 && resolution_scale <= 4.0)) {
    throw std::invalid_argument("--resolution-scale: must be in (0, 4]");
  }
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count) {
    throw std::invalid_argument("--shard: needs 0 <= i < N");
  }
  if (threads < 0) throw std::invalid_argument("--threads: must be >= 0");
  if (pack < 1 || pack > 100000) throw std::invalid_argument("--pack: must be in 1..100000");
  kitti.Check();
  render.Check();
}

std::string FrameName(std::int64_t frame, std::int64_t num_frames) {
  int digits = 6;
  for (std::int64_t n = 1000000; n < num_frames && digits < 19; n *= 10) ++digits;
  std::string s = std::to_string(frame);
  if (static_cast<int>(s.size()) < digits) s.insert(0, digits - s.size(), '0');
  return s;
}

LabelsLocation FrameLabelsLocation(std::int64_t frame, std::int64_t num_frames, int pack,
                                   const std::string& dir) {
  if (pack <= 1) return {dir + "/" + FrameName(frame, num_frames) + ".json", 0};
  const std::int64_t first = frame / pack * pack;
  return {dir + "/" + FrameName(first, num_frames) + ".jsonl", static_cast<int>(frame - first) + 1};
}

std::string FrameImageDescription(const std::string& scene, std::uint64_t seed, std::int64_t frame,
                                  const CameraIntrinsics& c) {
  Json meta;
  meta["scene"] = scene;
  meta["seed"] = seed;
  meta["frame"] = frame;
  meta["camera"] = {{"width", c.width}, {"height", c.height}, {"fx", c.fx},    {"fy", c.fy},
                    {"cx", c.cx},       {"cy", c.cy},         {"dist", c.dist}};
  return meta.dump();
}

std::uint64_t FrameRenderSeed(std::uint64_t seed, std::int64_t frame) {
  return HashCombine(seed, static_cast<std::uint64_t>(frame));
}

CameraIntrinsics ScaleIntrinsics(const CameraIntrinsics& camera, double scale) {
  if (scale == 1.0) return camera;
  CameraIntrinsics in = camera;
  in.width = static_cast<int>(std::lround(in.width * scale));
  in.height = static_cast<int>(std::lround(in.height * scale));
  in.fx *= scale;
  in.fy *= scale;
  in.cx = (in.cx + 0.5) * scale - 0.5;  // pixel-centre convention
  in.cy = (in.cy + 0.5) * scale - 0.5;
  return in;
}

DatasetRunStats RunDataset(const FrameSource& source, const std::string& source_file,
                           const std::string& asset_path, const DatasetOptions& o) {
  o.Check();
  CheckInput(source.num_frames() < 0 || o.num_frames <= source.num_frames(), source_file, 0,
             "--frames",
             "the scenario has " + std::to_string(source.num_frames()) + " frames, asked for " +
                 std::to_string(o.num_frames));
  const std::string config_text = RunConfigJson(source, source_file, asset_path, o).dump(2) + "\n";
  PrepareOutput(o, config_text);

  // The packs this run makes (a pack of one frame when unpacked): this shard's, less those an
  // earlier run completed (--resume).
  const std::int64_t num_packs = (o.num_frames + o.pack - 1) / o.pack;
  std::vector<char> todo(static_cast<std::size_t>(num_packs), 0);
  DatasetRunStats stats;
  const auto pack_size = [&](std::int64_t first) {
    return std::min<std::int64_t>(o.pack, o.num_frames - first);
  };
  for (std::int64_t p = 0; p < num_packs; ++p) {
    const std::int64_t first = p * o.pack;
    if (!o.shard.Owns(first, o.pack)) continue;
    const std::string gt = Join(o.out, FrameLabelsLocation(first, o.num_frames, o.pack).file);
    if (o.existing == ExistingOutput::kResume && fs::exists(gt)) {
      stats.frames_skipped += pack_size(first);
      continue;
    }
    todo[static_cast<std::size_t>(p)] = 1;
    stats.frames_written += pack_size(first);
  }
  const bool packed = o.pack > 1;
  const JsonLayout layout = packed ? JsonLayout::kOneLine : JsonLayout::kIndented;

  const CarAsset car = LoadCarAsset(asset_path);
  CameraConfig camera = source.camera();
  camera.intrinsics = ScaleIntrinsics(camera.intrinsics, o.resolution_scale);
  const Camera cam(camera.intrinsics);
  const CameraIntrinsics kitti_intrinsics = KittiCamera(camera.intrinsics, o.kitti);
  const Camera kitti_cam(kitti_intrinsics);
  const Eigen::Isometry3d cam_from_vehicle = camera.vehicle_from_cam.inverse();
  const bool images = !o.labels_only;
  std::unique_ptr<RayTable> rays, kitti_rays;
  if (images && (o.formats.yolo || o.formats.coco || o.overlay)) {
    rays = std::make_unique<RayTable>(cam);
  }
  if (images && o.formats.kitti) kitti_rays = std::make_unique<RayTable>(kitti_cam);
  const std::vector<Scene>& scenes = source.scenes();
  // Embree worlds are moved per frame: a stage per thread, sharing each scene's geometry.
  StagePool stages(scenes, car);
  // Set-up in parallel: the labeler's hulls and every scene's track and BVHs (a shard of a
  // few frames may not use them all; a run of thousands does).
  std::optional<Labeler> labeler_storage;
  tbb::parallel_invoke([&] { labeler_storage.emplace(car); }, [&] { stages.BuildAll(); });
  const Labeler& labeler = *labeler_storage;

  tbb::enumerable_thread_specific<Workspace> workspaces;
  std::atomic<std::int64_t> cars_labelled{0};
  // An unsharded run merges as it goes: the frames pass to the merge in frame order.
  std::optional<MergeWriter> merge;
  if (o.shard.count == 1) merge.emplace(o.out);
  const CocoKeypointsWriter coco_preparer;
  // One frame: every file but its labels.json (and KITTI's), whose text it returns, and what
  // the merge needs of it (when `merge_frame` is given).
  struct FrameText {
    std::string gt, kitti_gt;
  };
  const auto process = [&](std::int64_t k, MergeFrame* merge_frame) -> FrameText {
    Workspace& ws = workspaces.local();
    const FramePlan plan = source.Plan(k, o.seed);
    CheckInput(plan.scene >= 0 && plan.scene < static_cast<int>(scenes.size()), source_file, 0,
               "scene", "frame " + std::to_string(k) + " names no scene");
    Stage& stage = stages.Local(plan.scene);
    PlacedFrame placed;
    try {
      placed = PlaceFrame(stage, plan, camera);
    } catch (const std::out_of_range& e) {
      throw InputError(source_file, 0, "frame " + std::to_string(k),
                       std::string("a car is off the track: ") + e.what());
    }
    const World& world = stage.world();
    const std::string name = FrameName(k, o.num_frames);
    FrameText text;
    const auto fill = [&](FrameLabels& labels) {
      labels.seed = o.seed;
      labels.frame = k;
      labels.time_s = plan.time_s;
      labels.scene = stage.scene().name;
      labels.split = plan.split;
      labels.vehicle_from_cam = camera.vehicle_from_cam;
    };
    RenderOptions render = o.render;
    render.seed = FrameRenderSeed(o.seed, k);
    render.exposure = static_cast<float>(plan.exposure);

    FrameLabels labels = labeler.Label(world, cam, placed.world_from_cam);
    fill(labels);
    if (rays) {
      render.supersample_boxes = SupersampleBoxes(labels);
      RenderInto(world, *rays, placed.world_from_cam, stage.shading(), placed.lighting, render,
                 ws.image);
      labeler.AddImageMeasurements(world, *rays, placed.world_from_cam, ws.image.ids, labels);
      ImageWriteOptions write;
      write.jpeg_quality = o.jpeg_quality;
      write.description = FrameImageDescription(labels.scene, o.seed, k, camera.intrinsics);
      if (o.formats.yolo || o.formats.coco) {
        WriteImage(Join(o.out, "images/" + plan.split + "/" + name + ".jpg"), ws.image.rgb, write);
      }
      if (o.overlay) {
        WriteImage(Join(o.out, "overlays/" + plan.split + "/" + name + ".jpg"),
                   DrawOverlay(ws.image.rgb, labels), write);
      }
    }
    if (o.formats.yolo) {
      WriteTextAtomically(Join(o.out, "labels/" + plan.split + "/" + name + ".txt"),
                          YoloLabelText(labels));
    }
    if (o.formats.kitti) {
      FrameLabels kitti = labeler.Label(world, kitti_cam, placed.world_from_cam);
      fill(kitti);
      if (kitti_rays) {
        render.supersample_boxes = SupersampleBoxes(kitti);
        RenderInto(world, *kitti_rays, placed.world_from_cam, stage.shading(), placed.lighting,
                   render, ws.kitti_image);
        labeler.AddImageMeasurements(world, *kitti_rays, placed.world_from_cam, ws.kitti_image.ids,
                                     kitti);
        ImageWriteOptions write;
        write.description = FrameImageDescription(kitti.scene, o.seed, k, kitti_intrinsics);
        WriteImage(Join(o.out, "kitti/image_2/" + name + ".png"), ws.kitti_image.rgb, write);
      }
      WriteTextAtomically(Join(o.out, "kitti/label_2/" + name + ".txt"),
                          KittiLabelText(kitti, o.kitti.box));
      WriteTextAtomically(Join(o.out, "kitti/calib/" + name + ".txt"),
                          KittiCalibText(kitti_intrinsics, cam_from_vehicle));
      text.kitti_gt = FrameLabelsToJson(kitti, layout);
    }
    std::int64_t in_view = 0;
    for (const CarLabel& c : labels.cars) in_view += c.in_view ? 1 : 0;
    cars_labelled += in_view;
    text.gt = FrameLabelsToJson(labels, layout);
    if (merge_frame) {
      *merge_frame =
          MakeMergeFrame(labels, k, o.num_frames, o.formats.coco ? &coco_preparer : nullptr);
    }
    return text;
  };

  // The labels files of the frames [first, first + texts.size()), a pack or (unpacked) one
  // frame: its completion mark.
  const auto write_labels = [&](std::int64_t first, std::span<const FrameText> texts) {
    const auto write = [&](const std::string& dir, std::string FrameText::*member) {
      const std::string path =
          Join(o.out, FrameLabelsLocation(first, o.num_frames, o.pack, dir).file);
      if (!packed) {
        WriteTextAtomically(path, texts[0].*member);
        return;
      }
      std::vector<std::string_view> lines;
      lines.reserve(2 * texts.size());
      for (const FrameText& t : texts) {
        lines.push_back(t.*member);
        lines.push_back("\n");
      }
      WriteTextAtomically(path, lines);
    };
    if (o.formats.kitti) write("kitti/gt", &FrameText::kitti_gt);
    write("gt", &FrameText::gt);
  };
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
    std::vector<FrameText> texts(frames.size());
    // Each frame to its end even when another unit's error cancels the pipeline (parallel.h):
    // a frame cut short would leave a pack with empty lines or a half-rendered image behind
    // a completion mark. The first error in frame order is raised.
    const std::vector<std::exception_ptr> errors =
        ParallelForEachIndex(frames.size(), [&](std::size_t i) {
          const std::int64_t k = frames[i];
          MergeFrame* merge_frame =
              merge ? &u.frames[static_cast<std::size_t>(k - u.first)] : nullptr;
          tbb::this_task_arena::isolate([&] { texts[i] = process(k, merge_frame); });
          if (!packed) write_labels(k, std::span<const FrameText>(&texts[i], 1));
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
        ReadFrames(o.out, *merge, made, u);
      }
      std::rethrow_exception(*failed);
    }
    if (packed && !frames.empty()) write_labels(u.first, texts);
    if (merge) ReadFrames(o.out, *merge, made, u);
  };
  ForEachUnit(o.num_frames, UnitFrames(o.pack), make, [&](Unit& u) {
    if (merge) merge->Add(u);
  });
  stats.cars_labelled = cars_labelled;
  if (merge) {
    merge->Finish();
    stats.finalized = true;
  }
  return stats;
}

std::int64_t MergeDataset(const std::string& out) {
  MergeWriter merge(out);
  ForEachUnit(
      merge.num_frames(), merge.unit_frames(), [&](Unit& u) { ReadFrames(out, merge, {}, u); },
      [&](Unit& u) { merge.Add(u); });
  merge.Finish();
  return merge.num_frames();
}

namespace {

MergeWriter::MergeWriter(std::string out) : out_(std::move(out)) {
  const std::string config_path = Join(out_, "dataset.json");
  CheckInput(fs::exists(config_path), out_, 0, "dataset.json",
             "not a dataset directory (no dataset.json)");
  try {
    config_ = Json::parse(ReadFile(config_path));
  } catch (const Json::exception& e) {
    throw InputError(config_path, 0, "", std::string("malformed JSON: ") + e.what());
  }
  const auto get = [&](const char* key) -> const Json& {
    CheckInput(config_.contains(key), config_path, 0, key, "missing");
    return config_.at(key);
  };
  num_frames_ = get("num_frames").get<std::int64_t>();
  for (const Json& f : get("formats")) {
    formats_.yolo |= f == "yolo";
    formats_.kitti |= f == "kitti";
    formats_.coco |= f == "coco";
  }
  labels_only_ = get("labels_only").get<bool>();
  overlay_ = get("overlay").get<bool>();
  pack_ = config_.value("pack", 1);  // absent in datasets written before packs
  CheckInput(pack_ >= 1, config_path, 0, "pack", "must be >= 1");

  // manifest.json: the header, then the frames as they come; the split counts at the end.
  manifest_ = std::make_unique<AtomicFile>(Join(out_, "manifest.json"));
  Json header;
  header["format"] = "sparksim-dataset-manifest";
  header["version"] = 1;
  header["versions"] = {{"sparksim", SPARKSIM_VERSION},
                        {"embree", EmbreeVersion()},
                        {"opencv", CV_VERSION},
                        {"openimageio", OpenImageIoVersion()}};
  header["config"] = config_;
  JsonWriter& w = manifest_text_;
  w.BeginObject();
  for (auto it = header.begin(); it != header.end(); ++it) {
    w.Key(it.key());
    WriteJsonValue(w, it.value());
  }
  w.Key("frames");
  w.BeginArray();
}

MergeWriter::Split& MergeWriter::SplitNamed(const std::string& split) {
  const auto it = splits_.find(split);
  if (it != splits_.end()) return it->second;
  Split& s = splits_[split];
  s.list = std::make_unique<AtomicFile>(Join(out_, "splits/" + split + ".txt"));
  if (formats_.kitti) {
    s.kitti_list = std::make_unique<AtomicFile>(Join(out_, "kitti/ImageSets/" + split + ".txt"));
  }
  if (formats_.coco) {
    s.coco_file =
        std::make_unique<AtomicFile>(Join(out_, "annotations/keypoints_" + split + ".json"));
    s.coco = std::make_unique<CocoKeypointsStream>(
        [file = s.coco_file.get()](std::string_view text) { file->Append(text); });
  }
  return s;
}

void MergeWriter::FlushNames(Split& s, std::size_t at_least) {
  if (s.names.size() < at_least) return;
  s.list->Append(s.names);
  if (s.kitti_list) s.kitti_list->Append(s.names);
  s.names.clear();
}

void MergeWriter::WriteRecord(std::int64_t k, const MergeFrame& r) {
  const std::string name = FrameName(k, num_frames_);
  const LabelsLocation gt = FrameLabelsLocation(k, num_frames_, pack_);
  JsonWriter& w = manifest_text_;
  w.BeginObject();
  w.Key("frame");
  w.Integer(k);
  w.Key("name");
  w.PlainString(name);
  w.Key("split");
  w.String(r.split);
  w.Key("scene");
  w.String(r.scene);
  w.Key("time_s");
  w.Double(r.time_s);
  w.Key("cars");
  w.Integer(r.cars);
  w.Key("cars_in_view");
  w.Integer(r.in_view);
  w.Key("files");
  w.BeginArray();
  w.String(gt.file);
  if (!labels_only_ && (formats_.yolo || formats_.coco)) {
    w.String("images/" + r.split + "/" + name + ".jpg");
  }
  if (formats_.yolo) w.String("labels/" + r.split + "/" + name + ".txt");
  if (overlay_) w.String("overlays/" + r.split + "/" + name + ".jpg");
  if (formats_.kitti) {
    if (!labels_only_) w.PlainString("kitti/image_2/" + name + ".png");
    w.PlainString("kitti/label_2/" + name + ".txt");
    w.PlainString("kitti/calib/" + name + ".txt");
    w.PlainString(FrameLabelsLocation(k, num_frames_, pack_, "kitti/gt").file);
  }
  w.EndArray();
  if (gt.line > 0) {  // the frame's line in its gt pack
    w.Key("gt_line");
    w.Integer(gt.line);
  }
  w.EndObject();
  if (w.size() >= kFlush) manifest_->Append(w.Drain());
}

void MergeWriter::Add(Unit& u) {
  if (u.first != next_ || static_cast<std::int64_t>(u.frames.size()) != u.count) {
    throw std::logic_error("MergeWriter: frames out of order");
  }
  for (std::int64_t i = 0; i < u.count; ++i) {
    const std::int64_t k = u.first + i;
    MergeFrame& f = u.frames[static_cast<std::size_t>(i)];
    Split& s = SplitNamed(f.split);
    ++s.count;
    s.names += FrameName(k, num_frames_);
    s.names += '\n';
    FlushNames(s, kFlush);
    if (s.coco) s.coco->Add(f.coco);
    WriteRecord(k, f);
  }
  next_ += u.count;
  u.frames = {};
}

void MergeWriter::Finish() {
  if (next_ != num_frames_) throw std::logic_error("MergeWriter: frames missing");
  for (auto& [split, s] : splits_) {
    FlushNames(s, 0);
    s.list->Commit();
    if (s.kitti_list) s.kitti_list->Commit();
    if (s.coco) {
      s.coco->Finish();
      s.coco_file->Commit();
    }
  }
  if (formats_.yolo) {
    // Ultralytics needs a train and a val split; a small dataset may have drawn no frame for
    // one of them, which then names the other's images (said in a comment).
    std::vector<std::string> yolo_splits;
    for (const char* s : kSplits) {
      if (splits_.count(s)) yolo_splits.push_back(s);
    }
    std::string missing;
    for (const char* required : {"train", "val"}) {
      if (!splits_.count(required)) {
        yolo_splits.push_back(required);
        missing = required;
      }
    }
    std::string yaml = YoloDataYaml(fs::absolute(out_).lexically_normal().string(), yolo_splits);
    if (!missing.empty()) {
      const std::string other = missing == "val" ? (splits_.count("train") ? "train" : "test")
                                                 : (splits_.count("val") ? "val" : "test");
      const std::string line = missing + ": images/" + missing;
      const auto at = yaml.find(line);
      if (at != std::string::npos) {
        yaml.replace(at, line.size(),
                     missing + ": images/" + other + "  # no frame of this dataset fell in '" +
                         missing + "'");
      }
    }
    WriteTextAtomically(Join(out_, "data.yaml"), yaml);
  }
  JsonWriter& w = manifest_text_;
  w.EndArray();
  w.Key("split_counts");
  w.BeginObject();
  for (const auto& [split, s] : splits_) {
    w.Key(split);
    w.Integer(s.count);
  }
  w.EndObject();
  w.EndObject();
  manifest_->Append(w.Drain());
  manifest_->Append("\n");
  manifest_->Commit();
}

void ReadFrames(const std::string& out, const MergeWriter& merge, const std::vector<char>& have,
                Unit& u) {
  const std::int64_t num_frames = merge.num_frames();
  const int pack = merge.pack();
  u.frames.resize(static_cast<std::size_t>(u.count));
  const auto missing = [&](const std::string& gt, std::int64_t frame) {
    return InputError(gt, 0, "",
                      (pack > 1 ? "the pack of frames " + std::to_string(frame) + ".." +
                                      std::to_string(std::min(frame + pack, num_frames) - 1)
                                : "frame " + std::to_string(frame)) +
                          " is missing: run the remaining shards, or the run again with --resume");
  };
  const CocoKeypointsWriter coco_preparer;
  const auto take = [&](std::int64_t i, const FrameLabels& labels) {
    u.frames[static_cast<std::size_t>(i)] =
        MakeMergeFrame(labels, u.first + i, num_frames, merge.coco() ? &coco_preparer : nullptr);
  };
  const auto wanted = [&](std::int64_t i) {
    return have.empty() || !have[static_cast<std::size_t>(i)];
  };
  bool any = false;
  for (std::int64_t i = 0; i < u.count; ++i) any = any || wanted(i);
  if (!any) return;
  if (pack == 1) {
    for (std::int64_t i = 0; i < u.count; ++i) {
      if (!wanted(i)) continue;
      const std::string gt = Join(out, FrameLabelsLocation(u.first + i, num_frames, 1).file);
      if (!fs::exists(gt)) throw missing(gt, u.first + i);
      try {
        take(i, FrameLabelsFromJson(ReadFile(gt)));
      } catch (const std::invalid_argument& e) {
        throw InputError(gt, 0, "", e.what());
      }
    }
    return;
  }
  const std::string gt = Join(out, FrameLabelsLocation(u.first, num_frames, pack).file);
  if (!fs::exists(gt)) throw missing(gt, u.first);
  const std::string text = ReadFile(gt);
  const std::vector<std::string_view> lines = PackLines(text);
  if (static_cast<std::int64_t>(lines.size()) < u.count) {
    throw InputError(gt, static_cast<int>(lines.size()) + 1, "",
                     "the pack ends after " + std::to_string(lines.size()) + " of its " +
                         std::to_string(u.count) + " frames");
  }
  const bool torn_tail = !text.empty() && text.back() != '\n';
  CheckInput(static_cast<std::int64_t>(lines.size()) == u.count && !torn_tail, gt,
             static_cast<int>(u.count) + 1, "",
             "the pack holds more than its " + std::to_string(u.count) + " frames");
  for (std::int64_t i = 0; i < u.count; ++i) {
    if (!wanted(i)) continue;
    const int line = static_cast<int>(i) + 1;
    FrameLabels labels;
    try {
      labels = FrameLabelsFromJson(std::string(lines[static_cast<std::size_t>(i)]));
      if (labels.frame != u.first + i) {
        throw InputError(
            gt, line, "frame",
            "is " + std::to_string(labels.frame) + ", expected " + std::to_string(u.first + i));
      }
      take(i, labels);
    } catch (const std::invalid_argument& e) {
      throw InputError(gt, line, "", e.what());
    }
  }
}

}  // namespace

}  // namespace sparksim
