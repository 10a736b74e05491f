// Dataset generation: the frames of a FrameSource (a scripted scenario or a random dataset
// configuration) labelled, rendered, and written as YOLO-pose, KITTI and COCO datasets beside
// the per-frame labels.json they all derive from. Sharded (`--shard i/N` writes exactly the
// frames the unsharded run would give shard i) and resumable (every file is written under a
// temporary name and renamed; a frame is complete once its labels.json exists, which is
// written last).
//
// Layout of the output directory (NNNNNN: the frame index, zero-padded to 6 digits or more):
//   dataset.json                      the run's configuration; resumed runs and shards must match
//   gt/NNNNNN.json                    labels.json of the camera image (distortion included);
//                                     written last: the frame's completion mark
//   gt/PPPPPP.jsonl                   with --pack N > 1 instead: the labels.json of frames
//                                     PPPPPP .. PPPPPP + N - 1, one per line (nlohmann's dump()
//                                     layout); written last: the pack's completion mark
//   images/{split}/NNNNNN.jpg         the camera image                       (yolo, coco)
//   labels/{split}/NNNNNN.txt         YOLO-pose labels                        (yolo)
//   overlays/{split}/NNNNNN.jpg       the image with its labels drawn         (--overlay)
//   kitti/image_2/NNNNNN.png          the rectified (pinhole) image, optionally cropped (kitti)
//   kitti/label_2/NNNNNN.txt, kitti/calib/NNNNNN.txt
//   kitti/gt/NNNNNN.json              labels.json of the rectified camera     (kitti; packed
//                                     as kitti/gt/PPPPPP.jsonl with --pack)
// and, once every frame is complete (an unsharded run writes them as its frames complete, in
// frame order, under temporary names renamed at its end; MergeDataset reads the frames back):
//   manifest.json                     configuration, seed, versions, per-frame records
//   splits/{split}.txt                frame names per split
//   data.yaml                         Ultralytics dataset file                (yolo)
//   annotations/keypoints_{split}.json  COCO keypoints                        (coco)
//   kitti/ImageSets/{split}.txt                                               (kitti)
// Splits that have no frame get no files. Each format's files come from its adapter
// (dataset_format.h: format_yolo.h, format_kitti.h, format_coco.h, format_images.h), the
// frames from the frame pipeline (sparksim/render/frame.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sparksim/dataset/dataset_format.h"
#include "sparksim/dataset/layout.h"
#include "sparksim/io/kitti_format.h"
#include "sparksim/render/renderer.h"
#include "sparksim/scene/frame_plan.h"

namespace sparksim {

class Progress;

struct Shard {
  int index = 0;  // 0 .. count - 1
  int count = 1;
  // Frame k belongs to shard k mod count (interleaved, so shards get equal work); with packs
  // of `pack` frames, pack p = k / pack belongs to shard p mod count.
  bool Owns(std::int64_t frame, int pack = 1) const { return (frame / pack) % count == index; }
};

// "i/N" -> Shard; std::invalid_argument otherwise.
Shard ParseShard(const std::string& text);

enum class ExistingOutput {
  kRefuse,  // a non-empty output directory is an error (other shards' files excepted)
  kResume,  // keep complete frames, redo the others
  kForce,   // delete the directory's contents first
};

struct DatasetOptions {
  std::string out;                // output directory
  std::int64_t num_frames = 0;    // frames 0 .. num_frames - 1 (> 0)
  std::uint64_t seed = 0;         // the source's draws and the anti-aliasing jitter
  DatasetFormats formats;         // at least one
  bool labels_only = false;       // labels and label files only, no images
  bool overlay = false;           // overlays/ with the labels drawn
  int jpeg_quality = 95;          // images/ and overlays/
  double resolution_scale = 1.0;  // scales the camera's image size and intrinsics
  KittiOptions kitti;             // rectified camera, crop, 2D box source
  RenderOptions render;           // spp, edge_spp, adaptive, shadows (seed, exposure and
                                  // supersample_boxes are set per frame)
  int pack = 1;  // frames per labels file: 1 writes gt/NNNNNN.json per frame, N > 1 writes
                 // gt/PPPPPP.jsonl per N frames (for labels-only runs of many frames: a file
                 // per frame costs more than labelling it); at most 100,000
  Shard shard;
  ExistingOutput existing = ExistingOutput::kRefuse;
  int threads = 0;  // worker threads, 0: all cores
  // Counts this shard's frames as they are made (task "dataset"; frames an earlier run
  // completed as resumed); null: none. Decides nothing in the files.
  Progress* progress = nullptr;

  // OptionError naming the field ("num_frames", "render.edge_spp", "kitti.crop_width").
  void Check() const;
  // The part of the options that decides the files (the formats' settings).
  DatasetSettings Settings() const;
};

// The most frames one dataset holds: a run keeps a byte per unit of completion, and 100 M is
// a hundred times the largest datasets the paper's networks are trained on.
inline constexpr std::int64_t kMaxDatasetFrames = 100'000'000;

struct DatasetRunStats {
  std::int64_t frames_written = 0;  // by this run
  std::int64_t frames_skipped = 0;  // already complete (resume), verified
  std::int64_t frames_damaged = 0;  // recorded complete, found damaged, made again (resume)
  std::vector<std::string> damage;  // the first few of them: "frame 17: gt/000017.json: ..."
  std::int64_t cars_labelled = 0;   // cars in view in the frames written
  bool finalized = false;           // manifest and split files written
};

// Generates the frames of this shard. `source_file` is recorded in the manifest. Throws
// InputError (exit code 2) for an output directory that is not empty (see ExistingOutput),
// holds another configuration, or a source frame that cannot be placed.
DatasetRunStats RunDataset(const FrameSource& source, const std::string& source_file,
                           const std::string& asset_path, const DatasetOptions& options);

// Writes manifest.json and the split, data.yaml, COCO and ImageSets files of a complete
// output directory (all shards done). Returns the number of frames; throws InputError naming
// the first missing frame when some are incomplete.
std::int64_t MergeDataset(const std::string& out);

}  // namespace sparksim
