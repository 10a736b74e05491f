// The dataset's merge (private to sparksim_dataset): the units of frames a run makes and a
// merge reads, in parallel and then in frame order, and the writer of the files made of every
// frame (manifest.json, splits/ and each output's merge files).
#pragma once

#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sparksim/core/file_util.h"
#include "sparksim/core/json_writer.h"
#include "sparksim/dataset/dataset_format.h"

namespace sparksim::internal {

// Consecutive frames [first, first + count) on their way through ForEachUnit: a pack, or
// UnitFrames(1) frames when unpacked.
struct Unit {
  std::int64_t first = 0, count = 0;
  std::vector<MergeFrame> frames;  // what the merge needs of them (when merging)
  std::exception_ptr error;
};

// The units of [0, num_frames) through `make`, in parallel with a few units in flight, then
// `take`, in frame order. An error in `make` is raised when its unit's turn comes, so the first
// bad frame in frame order is the one reported.
void ForEachUnit(std::int64_t num_frames, std::int64_t unit_frames,
                 const std::function<void(Unit&)>& make, const std::function<void(Unit&)>& take);

// The settings a dataset.json records (MergeWriter, resumed runs); InputError naming the file
// and key when one is missing or malformed.
DatasetSettings SettingsFromConfig(const std::string& out, const nlohmann::ordered_json& config,
                                   const std::string& config_path);

// The files made of every frame: manifest.json, splits/ and the selected outputs' merge files
// (COCO's annotations/, KITTI's ImageSets/, YOLO's data.yaml). They are written as the frames
// come, in frame order (memory holds a few units and COCO's image entries), and committed by
// Finish, the manifest last.
class MergeWriter {
 public:
  // Reads `out`/dataset.json.
  explicit MergeWriter(std::string out);
  ~MergeWriter();

  const DatasetSettings& settings() const { return settings_; }
  std::int64_t unit_frames() const;

  // What the merge needs of frame `frame`, from its labels (in parallel).
  MergeFrame Prepare(std::int64_t frame, const FrameLabels& labels) const;
  // The unit's frames (u.frames, moved out), in frame order.
  void Add(Unit& u);
  // Throws std::logic_error unless every frame was added.
  void Finish();

 private:
  void WriteRecord(const MergeFrame& f);

  static constexpr std::size_t kFlush = 1 << 20;
  std::string out_;
  nlohmann::ordered_json config_;
  DatasetSettings settings_;
  std::vector<std::unique_ptr<DatasetFormat>> outputs_;
  std::vector<std::unique_ptr<DatasetFormat::Merge>> merges_;  // one per output, or null
  SplitListFiles splits_;
  std::map<std::string, std::int64_t> split_counts_;
  std::unique_ptr<AtomicFile> manifest_;
  JsonWriter manifest_text_{kFlush + 8192, 1};  // nlohmann's dump(1) layout
  std::vector<std::string> files_;              // one frame's, reused
  std::int64_t next_ = 0;                       // the next frame to add
};

// Fills the frames of `u` not marked in `have` (all when it is empty) from their labels files.
void ReadFrames(const MergeWriter& merge, const std::vector<char>& have, Unit& u);

}  // namespace sparksim::internal
