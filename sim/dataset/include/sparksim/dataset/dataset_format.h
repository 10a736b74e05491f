// A dataset format: the files it writes of each frame, what it adds to the merge, and its line
// in the registry. YOLO-pose, KITTI and COCO are adapters of this interface
// (format_yolo.h, format_kitti.h, format_coco.h), and so are the camera images and overlays,
// which are written once for every format that uses them.
//
// A run hands each frame to every selected output (WriteFrame: in parallel, in any order),
// after the frame pipeline made the rig camera's frame and the cameras the output asked for.
// The merge (an unsharded run as it goes, or `dataset merge` after the last shard) reads every
// frame's labels back in frame order: each output prepares its data of a frame in parallel
// (MergeData) and takes it in frame order (Merge::Add), then writes its merge files
// (Merge::Finish). The manifest lists each frame's files: gt/ first, then each output's
// (ManifestFiles) in registry order.
//
// Adding a format: a file pair with a DatasetFormat subclass and its factory, and one line in
// the registry (Registry() in dataset_format.cc); docs/architecture.md shows one.
// RegisterDatasetFormat adds one at run time (tests, tools built on the library).
#pragma once

#include <any>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sparksim/io/kitti_format.h"
#include "sparksim/render/frame.h"

namespace sparksim {

// The formats a run writes (`--format yolo,kitti,coco`): names of registered formats, kept in
// registry order.
class DatasetFormats {
 public:
  DatasetFormats() = default;
  // Adds a registered format; OptionError("formats", ...) for a name that is not one.
  void Add(std::string_view name);
  bool Has(std::string_view name) const;
  bool empty() const { return names_.empty(); }
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::vector<std::string> names_;
};

// "yolo,kitti,coco" (any subset of the registered formats, comma separated) -> formats;
// OptionError("formats", ...) otherwise.
DatasetFormats ParseDatasetFormats(const std::string& text);

// What decides a dataset's files: DatasetOptions' part of them, from the options of a run or
// from the dataset.json of a merge.
struct DatasetSettings {
  std::string out;              // the output directory
  std::int64_t num_frames = 0;  // frames 0 .. num_frames - 1
  int pack = 1;                 // frames per labels file
  DatasetFormats formats;       // the selected formats
  bool labels_only = false;     // no images
  bool overlay = false;         // overlays/
  int jpeg_quality = 95;        // images/ and overlays/
  KittiOptions kitti;           // the KITTI camera and box
  std::uint64_t seed = 0;       // the source's seed (image descriptions)

  std::string FrameName(std::int64_t frame) const;      // dataset/layout.h
  std::string Path(const std::string& relative) const;  // out/relative
};

// A frame as the outputs see it: its place in the dataset, the frame pipeline's frame of the
// rig's camera (labels always; images unless labels only, when an output uses them) and of the
// output's own cameras (DatasetFormat::Cameras, in order).
struct DatasetFrame {
  std::int64_t index = 0;
  std::string name;   // the frame's file stem, FrameName(index)
  std::string split;  // train | val | test
  const Frame* camera = nullptr;
  std::span<const Frame> cameras;
};

// What the manifest and the merge know of a frame (read back from its labels).
struct MergeFrame {
  std::int64_t index = 0;
  std::string split, scene;
  double time_s = 0.0;
  std::size_t cars = 0;
  int in_view = 0;
  std::vector<std::any> data;  // each selected output's MergeData, in registry order
};

class DatasetFormat {
 public:
  explicit DatasetFormat(const DatasetSettings& settings) : settings_(settings) {}
  virtual ~DatasetFormat() = default;
  DatasetFormat(const DatasetFormat&) = delete;
  DatasetFormat& operator=(const DatasetFormat&) = delete;

  // True when it reads the rig camera's images (which are then rendered unless labels only).
  virtual bool ReadsCameraImages() const { return false; }
  // The cameras it needs beside the rig's (`rig`: the rig camera's intrinsics, scaled), made
  // for every frame on the same mount. KITTI's rectified pinhole camera is one.
  virtual std::vector<CameraIntrinsics> Cameras(const CameraIntrinsics& rig) const { return {}; }
  // Directories of per-frame labels files it keeps beside gt/ (KITTI's kitti/gt), laid out
  // and packed like gt/ and written just before it (gt/ marks a frame complete).
  virtual std::vector<std::string> LabelsDirs() const { return {}; }
  // The names it writes at the top of the dataset directory ("kitti", "data.yaml"): what
  // `--force` may delete there. A format that writes elsewhere and does not name it makes
  // `--force` refuse the directory.
  virtual std::vector<std::string> Entries() const { return {}; }

  // Writes the frame's files, and its texts for LabelsDirs() into `labels_texts` (one per
  // directory, in order). Called in parallel on frames in any order.
  virtual void WriteFrame(const DatasetFrame& frame,
                          std::vector<std::string>& labels_texts) const = 0;

  // The frame's files for the manifest, relative to the output directory, in order.
  virtual void ManifestFiles(std::int64_t frame, const std::string& split,
                             std::vector<std::string>& files) const {}

  // The merge. MergeData of a frame is made in parallel from its labels (gt/); Merge::Add
  // takes it in frame order; Merge::Finish writes the output's merge files, given how many
  // frames each split has (only splits with frames).
  class Merge {
   public:
    virtual ~Merge() = default;
    virtual void Add(const MergeFrame& frame, const std::any& data) = 0;
    virtual void Finish(const std::map<std::string, std::int64_t>& split_counts) = 0;
  };
  virtual std::any MergeData(std::int64_t frame, const FrameLabels& labels) const { return {}; }
  virtual std::unique_ptr<Merge> StartMerge() const { return nullptr; }

 protected:
  const DatasetSettings& settings() const { return settings_; }

 private:
  DatasetSettings settings_;
};

// Files listing the frame names of each split (splits/{split}.txt, KITTI's
// ImageSets/{split}.txt), a name per line in frame order: written as the frames come, each
// file begun when its split first appears, committed by Finish.
class SplitListFiles {
 public:
  // Files `dir`/{split}.txt.
  explicit SplitListFiles(std::string dir);
  ~SplitListFiles();
  void Add(const std::string& split, std::string_view name);
  void Finish();

 private:
  struct List;
  std::string dir_;
  std::map<std::string, std::unique_ptr<List>> lists_;
};

// A line of the registry: the output's name, how a dataset's settings select it, and its
// factory. Formats are selected by name (`--format`); the camera images and the overlays by
// rules of their own.
struct DatasetOutput {
  using Factory = std::function<std::unique_ptr<DatasetFormat>(const DatasetSettings&)>;
  std::string name;
  Factory make;
  // A format includes the camera images (images/{split}/NNNNNN.jpg, written once for all):
  // YOLO and COCO do.
  bool camera_images = false;
  // Selects an output that is not a format (is not named by --format); null for formats.
  std::function<bool(const DatasetSettings&)> selected;

  bool is_format() const { return !selected; }
};

// A registry line: a format selected by its name, or an output selected by a rule.
DatasetOutput DatasetFormatLine(std::string name, DatasetOutput::Factory make,
                                bool camera_images = false);
DatasetOutput DatasetOutputWhen(std::string name, DatasetOutput::Factory make,
                                std::function<bool(const DatasetSettings&)> selected);

// The registry, in manifest order.
const std::vector<DatasetOutput>& DatasetOutputs();
// Adds a format at the end of the registry (before any dataset is made; not thread-safe).
// std::invalid_argument when the name is taken.
void RegisterDatasetFormat(DatasetOutput output);

// The outputs `settings` select, made, in registry order.
std::vector<std::unique_ptr<DatasetFormat>> MakeDatasetOutputs(const DatasetSettings& settings);

}  // namespace sparksim
