#include "sparksim/dataset/format_coco.h"

#include "sparksim/core/file_util.h"
#include "sparksim/io/coco_format.h"

namespace sparksim {
namespace {

using PreparedImage = CocoKeypointsWriter::PreparedImage;

// Each split's file streamed as its frames come (CocoKeypointsStream).
class CocoMerge : public DatasetFormat::Merge {
 public:
  explicit CocoMerge(const DatasetSettings& settings) : settings_(settings) {}
  void Add(const MergeFrame& f, const std::any& data) override {
    Split& s = splits_[f.split];
    if (!s.stream) {
      s.file = std::make_unique<AtomicFile>(
          settings_.Path("annotations/keypoints_" + f.split + ".json"));
      s.stream = std::make_unique<CocoKeypointsStream>(
          [file = s.file.get()](std::string_view text) { file->Append(text); });
    }
    s.stream->Add(std::any_cast<const PreparedImage&>(data));
  }
  void Finish(const std::map<std::string, std::int64_t>&) override {
    for (auto& [split, s] : splits_) {
      s.stream->Finish();
      s.file->Commit();
    }
  }

 private:
  struct Split {
    std::unique_ptr<AtomicFile> file;
    std::unique_ptr<CocoKeypointsStream> stream;
  };
  const DatasetSettings settings_;
  std::map<std::string, Split> splits_;
};

class CocoFormat : public DatasetFormat {
 public:
  std::vector<std::string> Entries() const override { return {"annotations"}; }
  using DatasetFormat::DatasetFormat;
  void WriteFrame(const DatasetFrame&, std::vector<std::string>&) const override {}
  std::any MergeData(std::int64_t frame, const FrameLabels& labels) const override {
    return preparer_.Prepare(
        frame + 1, "images/" + labels.split + "/" + settings().FrameName(frame) + ".jpg", labels);
  }
  std::unique_ptr<Merge> StartMerge() const override {
    return std::make_unique<CocoMerge>(settings());
  }

 private:
  const CocoKeypointsWriter preparer_;
};

}  // namespace

std::unique_ptr<DatasetFormat> MakeCocoFormat(const DatasetSettings& settings) {
  return std::make_unique<CocoFormat>(settings);
}

}  // namespace sparksim
