#include "sparksim/dataset/format_yolo.h"

#include <filesystem>

#include "sparksim/core/file_util.h"
#include "sparksim/io/yolo_format.h"

namespace sparksim {
namespace {

// data.yaml. Ultralytics needs a train and a val split; a small dataset may have drawn no frame
// for one of them, which then names the other's images (said in a comment).
class YoloMerge : public DatasetFormat::Merge {
 public:
  explicit YoloMerge(const DatasetSettings& settings) : settings_(settings) {}
  void Add(const MergeFrame&, const std::any&) override {}
  void Finish(const std::map<std::string, std::int64_t>& split_counts) override {
    const auto has = [&](const std::string& split) { return split_counts.count(split) > 0; };
    std::vector<std::string> splits;
    for (const char* s : {"train", "val", "test"}) {
      if (has(s)) splits.push_back(s);
    }
    std::string missing;
    for (const char* required : {"train", "val"}) {
      if (!has(required)) {
        splits.push_back(required);
        missing = required;
      }
    }
    const std::string root = std::filesystem::absolute(settings_.out).lexically_normal().string();
    std::string yaml = YoloDataYaml(root, splits);
    if (!missing.empty()) {
      const std::string other =
          missing == "val" ? (has("train") ? "train" : "test") : (has("val") ? "val" : "test");
      const std::string line = missing + ": images/" + missing;
      const auto at = yaml.find(line);
      if (at != std::string::npos) {
        yaml.replace(at, line.size(),
                     missing + ": images/" + other + "  # no frame of this dataset fell in '" +
                         missing + "'");
      }
    }
    WriteTextAtomically(settings_.Path("data.yaml"), yaml);
  }

 private:
  const DatasetSettings settings_;
};

class YoloFormat : public DatasetFormat {
 public:
  std::vector<std::string> Entries() const override { return {"labels", "data.yaml"}; }
  using DatasetFormat::DatasetFormat;
  void WriteFrame(const DatasetFrame& f, std::vector<std::string>&) const override {
    WriteTextAtomically(settings().Path(LabelsFile(f.split, f.name)),
                        YoloLabelText(f.camera->labels));
  }
  void ManifestFiles(std::int64_t frame, const std::string& split,
                     std::vector<std::string>& files) const override {
    files.push_back(LabelsFile(split, settings().FrameName(frame)));
  }
  std::unique_ptr<Merge> StartMerge() const override {
    return std::make_unique<YoloMerge>(settings());
  }

 private:
  static std::string LabelsFile(const std::string& split, const std::string& name) {
    return "labels/" + split + "/" + name + ".txt";
  }
};

}  // namespace

std::unique_ptr<DatasetFormat> MakeYoloFormat(const DatasetSettings& settings) {
  return std::make_unique<YoloFormat>(settings);
}

}  // namespace sparksim
