#include "sparksim/dataset/format_kitti.h"

#include "sparksim/core/file_util.h"
#include "sparksim/dataset/layout.h"
#include "sparksim/io/image_io.h"
#include "sparksim/io/kitti_format.h"
#include "sparksim/io/labels_json.h"

namespace sparksim {
namespace {

class KittiMerge : public DatasetFormat::Merge {
 public:
  explicit KittiMerge(const DatasetSettings& settings)
      : settings_(settings), image_sets_(settings.Path("kitti/ImageSets")) {}
  void Add(const MergeFrame& f, const std::any&) override {
    image_sets_.Add(f.split, settings_.FrameName(f.index));
  }
  void Finish(const std::map<std::string, std::int64_t>&) override { image_sets_.Finish(); }

 private:
  const DatasetSettings settings_;
  SplitListFiles image_sets_;
};

class KittiFormat : public DatasetFormat {
 public:
  std::vector<std::string> Entries() const override { return {"kitti"}; }
  using DatasetFormat::DatasetFormat;
  std::vector<CameraIntrinsics> Cameras(const CameraIntrinsics& rig) const override {
    return {KittiCamera(rig, settings().kitti)};
  }
  std::vector<std::string> LabelsDirs() const override { return {"kitti/gt"}; }

  void WriteFrame(const DatasetFrame& f, std::vector<std::string>& labels_texts) const override {
    const Frame& kitti = f.cameras[0];
    const DatasetSettings& s = settings();
    if (!kitti.image.rgb.data.empty()) {
      ImageWriteOptions write;
      write.description = kitti.image_description;
      WriteImage(s.Path("kitti/image_2/" + f.name + ".png"), kitti.image.rgb, write);
    }
    WriteTextAtomically(s.Path("kitti/label_2/" + f.name + ".txt"),
                        KittiLabelText(kitti.labels, s.kitti.box));
    WriteTextAtomically(
        s.Path("kitti/calib/" + f.name + ".txt"),
        KittiCalibText(kitti.labels.camera, kitti.labels.vehicle_from_cam.inverse()));
    labels_texts.push_back(
        FrameLabelsToJson(kitti.labels, s.pack > 1 ? JsonLayout::kOneLine : JsonLayout::kIndented));
  }

  void ManifestFiles(std::int64_t frame, const std::string&,
                     std::vector<std::string>& files) const override {
    const DatasetSettings& s = settings();
    const std::string name = s.FrameName(frame);
    if (!s.labels_only) files.push_back("kitti/image_2/" + name + ".png");
    files.push_back("kitti/label_2/" + name + ".txt");
    files.push_back("kitti/calib/" + name + ".txt");
    files.push_back(FrameLabelsLocation(frame, s.num_frames, s.pack, "kitti/gt").file);
  }

  std::unique_ptr<Merge> StartMerge() const override {
    return std::make_unique<KittiMerge>(settings());
  }
};

}  // namespace

std::unique_ptr<DatasetFormat> MakeKittiFormat(const DatasetSettings& settings) {
  return std::make_unique<KittiFormat>(settings);
}

}  // namespace sparksim
